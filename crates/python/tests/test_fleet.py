"""gyroaid.summarize under Dask against the command line: the rows a Dask bag computes over a
folder of logs (local threaded scheduler) must equal, cell for cell, the summary.csv that
`gyroaid noise FOLDER --out DIR` writes for the same logs. Both come from the same Rust code,
so the tolerance is zero: numbers parse to the same double, text is the same text.

Needs the gyroaid binary (GYROAID_BIN, or target/release/gyroaid as `cargo build --release`
leaves it) and dask; each is skipped with a notice when absent."""

import csv
import os
import pathlib
import shutil
import subprocess

import pytest

import gyroaid

ROOT = pathlib.Path(__file__).resolve().parents[3]


def cli():
    candidates = [os.environ.get("GYROAID_BIN")]
    target = os.environ.get("CARGO_TARGET_DIR") or str(ROOT / "target")
    candidates.append(str(pathlib.Path(target) / "release" / "gyroaid"))
    candidates.append(shutil.which("gyroaid"))
    for c in candidates:
        if c and pathlib.Path(c).is_file():
            return c
    pytest.skip("the gyroaid binary is not built (cargo build --release, or set GYROAID_BIN)")


def make_logs(exe, folder):
    folder.mkdir()
    for seed in (1, 2, 3):
        subprocess.run(
            [exe, "-q", "simulate", "--duration", "10", "--seed", str(seed),
             "--out", str(folder / f"log{seed}.csv")],
            check=True,
        )
    (folder / "zbroken.csv").write_text("t[s],gyro_x[deg/s]\n0,1\n")


def same(text, value):
    """A summary.csv cell and a summarize() value are the same datum."""
    if value is None:
        return text == ""
    if isinstance(value, bool):
        return text == ("true" if value else "false")
    if isinstance(value, int):
        return int(text) == value
    if isinstance(value, float):
        return float(text) == value
    return text == value


def test_dask_rows_equal_the_command_lines_summary_csv(tmp_path):
    bag = pytest.importorskip("dask.bag", reason="dask is not installed: the Dask path is not tested")
    exe = cli()
    logs = tmp_path / "logs"
    make_logs(exe, logs)
    out = tmp_path / "out"
    run = subprocess.run(
        [exe, "-q", "noise", str(logs), "--columns", "gyro_x,gyro_y", "--out", str(out)],
        capture_output=True, text=True,
    )
    assert run.returncode == 4, run.stderr  # the broken log fails, the others are written
    with open(out / "summary.csv", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        expected = list(reader)

    paths = sorted(str(p) for p in logs.iterdir())
    rows = (
        bag.from_sequence(paths, npartitions=2)
        .map(gyroaid.summarize, kind="noise", columns=["gyro_x", "gyro_y"])
        .flatten()
        .compute(scheduler="threads")
    )
    assert len(rows) == len(expected) == 3 * 2 + 1
    for row, cells in zip(rows, expected):
        assert list(row.keys()) == header
        for h, text in zip(header, cells):
            assert same(text, row[h]), (row["log"], h, text, row[h])
    assert rows[-1]["status"] == "failed" and "zbroken.csv" in rows[-1]["error"]


def test_summarize_refuses_bad_settings(tmp_path):
    log = tmp_path / "x.csv"
    log.write_text("t[s],gyro_x[deg/s]\n0,1\n")
    with pytest.raises(ValueError, match="no_such_flag|no-such-flag"):
        gyroaid.summarize(log, kind="noise", columns="gyro_x", no_such_flag=3)
    with pytest.raises(ValueError, match="noise, filter, delay or tune"):
        gyroaid.summarize(log, kind="simulate")
    with pytest.raises(ValueError, match="--out"):
        gyroaid.summarize(log, kind="noise", columns="gyro_x", out="somewhere")


@pytest.mark.parametrize("command", [["noise", "--columns", "gyro_x,gyro_y"],
                                     ["filter", "--filter", "butterworth:2:50"]])
def test_summary_parquet_equals_summary_csv_read_by_pyarrow(tmp_path, command):
    """summary.parquet, read by pyarrow (an independent Parquet reader), holds the rows of
    summary.csv cell for cell (tolerance zero), with the documented column types and each
    unit in the field metadata under b"unit"."""
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed")
    exe = cli()
    logs = tmp_path / "logs"
    make_logs(exe, logs)
    out = tmp_path / "out"
    run = subprocess.run([exe, "-q", command[0], str(logs), *command[1:], "--out", str(out)],
                         capture_output=True, text=True)
    assert run.returncode == 4, run.stderr
    if not (out / "summary.parquet").exists():
        pytest.skip("this gyroaid binary is built without the columnar feature")
    with open(out / "summary.csv", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        expected = list(reader)
    table = pq.read_table(out / "summary.parquet")
    assert table.column_names == header
    rows = table.to_pylist()
    assert len(rows) == len(expected) == 3 * 2 + 1  # two columns or axes per log, the failure
    for row, cells in zip(rows, expected):
        for h, text in zip(header, cells):
            assert same(text, row[h]), (row["log"], h, text, row[h])
    for field in table.schema:
        name = field.name
        if name.endswith("]"):
            unit = name[name.index("[") + 1:-1]
            assert field.metadata == {b"unit": unit.encode()}, name
            assert str(field.type) == "double", name
    types = {f.name: str(f.type) for f in table.schema}
    assert types["samples"] == "int64" and types["log"] == "string"
    assert types["status"] == "string" and types["notes"] == "string"
