"""Peak memory and speed of `gyroaid filter` (and `simulate`) on a long log: the streamed path
against the whole log in memory (`--in-memory`) of the same binary, and the main binary.

Usage:

    python3 bench/peers/filter_memory.py [--rows 100000000] [--runs 2]
        [--filter SPEC] [--ours PATH] [--main PATH] [--keep DIR]

1. Checks the free disk space of the temporary folder (`df`; a row of the simulated log is
   about 120 bytes and a row of the filtered output about 200, so 10⁸ rows need 12 GB + 20 GB)
   and stops if it is short: then measure fewer rows (10⁷ and 3×10⁷: the streamed RSS is flat).
2. Makes the log OUTSIDE the repository with one `gyroaid simulate` of this checkout
   (`--ours`, default `target/release/gyroaid`, built with `cargo build --release -p
   gyroaid`; it writes in blocks), under `/usr/bin/time -v`: its peak RSS is printed too.
3. Runs `gyroaid filter LOG --filter SPEC --out OUT` of this checkout (streamed), the same
   with `--in-memory`, and another binary to compare with (`--main PATH`, say a build of the last
   release; skipped when not given or missing), alternating, `--runs` times
   each, each under `/usr/bin/time -v` (else `getrusage`); prints the best time and the peak
   RSS of each, and the ratio of rows/s of the streamed run to the in-memory run. The machine
   is shared: read the ratios (measured in the same minutes), not the absolute times.
4. Removes the log and the outputs (unless `--keep DIR` names a folder to make them in).
"""
import argparse
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OURS = os.path.join(REPO, "target", "release", "gyroaid")
RATE_HZ = 800.0
LOG_ROW_BYTES = 120
OUT_ROW_BYTES = 200


def timed(cmd):
    """Wall time (s), peak RSS (kB) and CPU time (user + system, s) of a command."""
    timer = "/usr/bin/time" if os.path.exists("/usr/bin/time") else None
    start = time.perf_counter()
    if timer:
        p = subprocess.run([timer, "-v"] + cmd, capture_output=True, text=True)
        wall = time.perf_counter() - start
        if p.returncode:
            sys.exit(f"{cmd}: failed: {p.stderr[-2000:]}")
        rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
        cpu = sum(float(re.search(rf"{k} time \(seconds\): ([0-9.]+)", p.stderr).group(1))
                  for k in ["User", "System"])
    else:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, check=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        rss_kb = after.ru_maxrss
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, rss_kb, cpu


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=100_000_000)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--filter", default="kalman")
    ap.add_argument("--ours", default=OURS)
    ap.add_argument("--main", default=None)
    ap.add_argument("--keep")
    args = ap.parse_args()
    folder = args.keep or tempfile.mkdtemp(prefix="gyroaid-filter-memory-")
    if os.path.abspath(folder).startswith(REPO):
        sys.exit("make the log outside the repository")
    os.makedirs(folder, exist_ok=True)
    need = args.rows * (LOG_ROW_BYTES + OUT_ROW_BYTES) * 1.1
    free = shutil.disk_usage(folder).free
    print(subprocess.run(["df", "-h", folder], capture_output=True, text=True).stdout.strip())
    if free < need:
        sys.exit(f"{folder}: {free / 1e9:.1f} GB free, {need / 1e9:.1f} GB needed; use --rows")
    log = os.path.join(folder, "long.csv")
    out = os.path.join(folder, "out.csv")
    try:
        ours = args.ours
        wall, rss_kb, _ = timed([ours, "-q", "simulate", "--duration", repr(args.rows / RATE_HZ),
                              "--seed", "18", "--out", log])
        print(f"simulate: {args.rows} rows, {os.path.getsize(log) / 1e9:.2f} GB in {wall:.1f} s, "
              f"peak RSS {rss_kb / 1024:.0f} MB")
        runs = [("streamed", [ours]), ("in memory", [ours, "--in-memory"])]
        if args.main and os.path.exists(args.main):
            runs.append(("main", [args.main]))
        elif args.main:
            print(f"main: {args.main} missing, skipped")
        best = {}
        for _ in range(args.runs):
            for name, (binary, *flag) in runs:
                cmd = [binary, "-q", "filter", log, "--filter", args.filter, "--out", out] + flag
                wall, rss_kb, cpu = timed(cmd)
                os.remove(out)
                print(f"  {name:10s} {wall:7.1f} s  CPU {cpu:7.1f} s  peak RSS {rss_kb / 1024:8.0f} MB",
                      flush=True)
                w, r, c = best.get(name, (float("inf"), 0, float("inf")))
                best[name] = (min(w, wall), max(r, rss_kb), min(c, cpu))
        print(f"filter --filter {args.filter}, {args.rows} rows, best of {args.runs}:")
        for name, (wall, rss_kb, cpu) in best.items():
            print(f"  {name:10s} peak RSS {rss_kb / 1024:8.0f} MB  {wall:7.1f} s  CPU {cpu:7.1f} s  "
                  f"{args.rows / wall / 1e6:6.2f} Mrows/s")
        for peer in ["in memory", "main"]:
            if peer in best:
                print(f"ratio streamed / {peer}: rows/s {best[peer][0] / best['streamed'][0]:.2f}, "
                      f"rows per CPU second {best[peer][2] / best['streamed'][2]:.2f}")
    finally:
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
