"""The README's "From Python" section: its install command is the one CI runs (.ci/run), and its
example prints what the README shows."""

import contextlib
import io
import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[3] / "README.md"


def blocks(lang):
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## From Python") :]
    section = section[: section.index("\n## ", 1)]
    return re.findall(r"```" + lang + r"\n(.*?)```", section, re.S)


def test_install_command_is_the_one_ci_runs():
    (sh,) = blocks("sh")
    assert sh.strip() == "pip install ./crates/python"
    ci = (README.parent / ".ci" / "run").read_text(encoding="utf-8")
    assert 'pip" install ./crates/python' in ci


def test_example_prints_what_the_readme_shows():
    (code,) = blocks("python")
    (shown,) = blocks("text")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    assert out.getvalue() == shown
