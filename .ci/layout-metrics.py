#!/usr/bin/env python3
"""Layout metrics of the workspace: the longest functions, import loops between files, files
over 1,000 lines, and which command modules import another. Standard library only.

    python3 .ci/layout-metrics.py            # crates/*/src
    python3 .ci/layout-metrics.py --top 10   # more of the longest functions

What counts:

- A *function* runs from its `fn` line to its closing brace, both included (nested closures
  and functions count towards the outer one). Comments and blank lines inside count too.
- A file *imports* another when its code names an item of the other: a `use` path, or a
  qualified path (`super::x::f`, `crate::io::Table`, `child::f` for a child module declared in
  the file). Comments, doc links and string literals are ignored; re-exports (`pub use`) are
  followed to the file that defines the item, so using `crate::io::Table` imports
  `io/csv_in.rs`, not `io/mod.rs`. `#[cfg(test)]` modules count like any other code.
- An *import loop* is a strongly connected set of two or more files of one crate; the pairs
  of files that import each other directly are listed too.
"""

import argparse
import collections
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def strip(text):
    """The source with comments and string/char literals blanked (newlines kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            i = j
            continue
        if text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append("".join("\n" if ch == "\n" else " " for ch in text[i:j]))
            i = j
            continue
        m = re.match(r'b?r(#*)"', text[i:i + 40])
        if m and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            end = '"' + m.group(1)
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append('""' + "\n" * text[i:j].count("\n"))
            i = j
            continue
        if c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text[i:j].count("\n"))
            i = j + 1
            continue
        if c == "'":
            m = re.match(r"'(\\.[^']*|[^'\\])'", text[i:i + 12])
            if m:
                out.append("' '")
                i += m.end()
                continue
        out.append(c)
        i += 1
    return "".join(out)


def module_of(path, src):
    """Module path (list) of a file below a crate's src/."""
    rel = path.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts in (["lib"], ["main"]):
        return []
    if parts[-1] == "mod":
        parts = parts[:-1]
    return parts


def expand_use(tree):
    """`a::{b, c::{d, e}}` → [[a, b], [a, c, d], [a, c, e]] (aliases and `self` handled)."""
    tree = re.sub(r"\s+", "", tree)

    def split_top(s):
        parts, depth, cur = [], 0, ""
        for ch in s:
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            if ch == "," and depth == 0:
                parts.append(cur)
                cur = ""
            else:
                cur += ch
        if cur:
            parts.append(cur)
        return parts

    def go(prefix, s):
        if not s:
            return []
        brace = s.find("{")
        if brace >= 0 and s.endswith("}"):
            head = s[:brace].rstrip(":")
            base = prefix + ([p for p in head.split("::") if p] if head else [])
            res = []
            for part in split_top(s[brace + 1:-1]):
                res.extend(go(base, part))
            return res
        s = s.split("as")[0] if re.search(r"\bas\b", s) else s
        segs = [p for p in re.split(r"::", re.sub(r"as[A-Za-z_]\w*$", "", s)) if p]
        if segs and segs[-1] == "self":
            segs = segs[:-1]
        return [prefix + segs]

    return go([], tree)


class Crate:
    def __init__(self, src):
        self.src = src
        self.files = sorted(p for p in src.rglob("*.rs") if p.name != "main.rs" or
                            not (src / "lib.rs").exists())
        self.mod_of = {f: tuple(module_of(f, src)) for f in self.files}
        self.file_of = {m: f for f, m in self.mod_of.items()}
        self.text = {f: strip(f.read_text()) for f in self.files}
        self.reexports = {f: {} for f in self.files}
        for f in self.files:
            for m in re.finditer(r"\bpub(?:\([^)]*\))?\s+use\s+([^;]+);", self.text[f]):
                for path in expand_use(m.group(1)):
                    absolute = self.absolute(f, (), path)
                    if absolute and path[-1] != "*":
                        self.reexports[f][path[-1]] = absolute
                    elif absolute:
                        self.reexports[f].setdefault("*", []).append(absolute[:-1])

    def absolute(self, f, inline, path):
        """The absolute module path of a `use`/qualified path written in file `f` inside the
        inline modules `inline`, or None for an external crate."""
        here = list(self.mod_of[f]) + list(inline)
        if not path:
            return None
        if path[0] == "crate":
            return path[1:]
        if path[0] in ("self", "super"):
            cur = list(here)
            rest = list(path)
            while rest and rest[0] in ("self", "super"):
                if rest.pop(0) == "super":
                    cur = cur[:-1]
            return cur + rest
        # A bare path: a child module of the current module, else an external crate.
        if tuple(here + [path[0]]) in self.file_of:
            return here + path
        return None

    def resolve(self, absolute, depth=0):
        """The file defining the item at `absolute` (following re-exports)."""
        for k in range(len(absolute), -1, -1):
            f = self.file_of.get(tuple(absolute[:k]))
            if f is None:
                continue
            rest = absolute[k:]
            if rest and depth < 8:
                target = self.reexports[f].get(rest[0])
                if target is not None:
                    return self.resolve(list(target) + rest[1:], depth + 1)
            return f
        return None

    def imports(self):
        edges = collections.defaultdict(set)
        for f in self.files:
            text = self.text[f]
            # Inline modules: (name, depth at which they close).
            depth, stack, pos = 0, [], 0
            tokens = re.finditer(
                r"\bmod\s+(\w+)\s*\{|[{}]|\buse\s+([^;]+);|"
                r"\b((?:crate|super|self|[a-z_]\w*)(?:::(?:\w+|\{[^;]*?\}))+)",
                text,
            )
            for m in tokens:
                tok = m.group(0)
                if m.group(1):
                    depth += 1
                    stack.append((m.group(1), depth))
                    continue
                if tok == "{":
                    depth += 1
                    continue
                if tok == "}":
                    if stack and stack[-1][1] == depth:
                        stack.pop()
                    depth -= 1
                    continue
                inline = [s for s, _ in stack]
                paths = expand_use(m.group(2)) if m.group(2) else [m.group(3).split("::")]
                for path in paths:
                    if path and path[-1] == "*":
                        path = path[:-1]
                    absolute = self.absolute(f, inline, path)
                    if absolute is None:
                        continue
                    target = self.resolve(absolute)
                    if target is not None and target != f:
                        edges[f].add(target)
        return edges


def sccs(nodes, edges):
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(comp)

    sys.setrecursionlimit(10000)
    for v in nodes:
        if v not in index:
            visit(v)
    return out


def functions(path):
    """(lines, first line, name) of every function with a body."""
    text = strip(path.read_text())
    res = []
    for m in re.finditer(r"\bfn\s+(\w+)", text):
        # The body opens at the first `{` after the signature, unless a `;` comes first.
        i, depth_paren = m.end(), 0
        while i < len(text):
            ch = text[i]
            if ch in "([<":
                depth_paren += 1
            elif ch in ")]>" and depth_paren:
                depth_paren -= 1
            elif ch == ";" and depth_paren == 0:
                i = -1
                break
            elif ch == "{" and depth_paren == 0:
                break
            i += 1
        if i < 0 or i >= len(text):
            continue
        depth, j = 0, i
        while j < len(text):
            if text[j] == "{":
                depth += 1
            elif text[j] == "}":
                depth -= 1
                if depth == 0:
                    break
            j += 1
        first = text.count("\n", 0, m.start()) + 1
        last = text.count("\n", 0, j) + 1
        res.append((last - first + 1, first, m.group(1)))
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=5)
    args = ap.parse_args()
    crates = sorted((ROOT / "crates").glob("*/src"))
    rel = lambda p: str(p.relative_to(ROOT))

    print("Longest functions (lines, fn line to closing brace):")
    fns = []
    for src in crates:
        for f in src.rglob("*.rs"):
            for lines, line, name in functions(f):
                fns.append((lines, f"{rel(f)}:{line}", name))
    for lines, where, name in sorted(fns, reverse=True)[: args.top]:
        print(f"  {lines:5}  {name:<28} {where}")

    print("\nFiles over 1,000 lines:")
    big = []
    for src in crates:
        for f in sorted(src.rglob("*.rs")):
            n = f.read_text().count("\n")
            if n > 1000:
                big.append((n, rel(f)))
    for n, f in sorted(big, reverse=True):
        print(f"  {n:5}  {f}")
    if not big:
        print("  none")

    total_loops = 0
    print("\nImport loops between files (strongly connected sets of files):")
    command_imports = []
    for src in crates:
        crate = Crate(src)
        edges = crate.imports()
        for comp in sccs(crate.files, edges):
            if len(comp) > 1:
                total_loops += 1
                print(f"  loop: {', '.join(sorted(rel(f) for f in comp))}")
        pairs = sorted({tuple(sorted((rel(a), rel(b)))) for a in edges for b in edges[a]
                        if a in edges.get(b, ())})
        for a, b in pairs:
            print(f"    mutual: {a} <-> {b}")
        commands = src / "commands"
        if commands.is_dir():
            for f in sorted(commands.glob("*.rs")):
                if f.name == "mod.rs":
                    continue
                for g in sorted(edges.get(f, ())):
                    if g.parent == commands and g.name != "mod.rs":
                        command_imports.append(f"{f.stem} -> {g.stem}")
    print(f"  {total_loops} loop(s)")

    print("\nCommands importing another command:")
    for c in command_imports:
        print(f"  {c}")
    if not command_imports:
        print("  none")


if __name__ == "__main__":
    main()
