#!/usr/bin/env python3
"""Reading speed of gyroaid's CSV reader against pandas.read_csv, on the same file.

Generates (once) a 10^7-row CSV with four numeric columns `t[s],a,b,c` OUTSIDE the repository
(default /tmp/gyroaid-bench/rows1e7.csv, about 480 MB), builds the `csv_speed` example of
gyroaid-logs, then reads the file alternately with pandas.read_csv (default C engine) and with
gyroaid (`csv_speed FILE 1`: the columns a, b, c and the time column, checked) --repeats times,
and prints MB/s of both (best wall time), their ratio, the CPU seconds of the best runs and the
load average before and after, so that numbers taken on a shared machine can be judged.

    python3 bench/peers/csv_read_vs_pandas.py [--rows N] [--file PATH] [--repeats 3]

Both readers decode every column they read to float64 and keep it in memory; the file is in the
page cache for both (each is run more than once and the best time is kept).
"""
import argparse
import os
import re
import resource
import subprocess
import sys
import time

import numpy as np
import pandas as pd


def generate(path, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    rng = np.random.default_rng(1)
    chunk = 1_000_000
    with open(path + ".part", "w") as f:
        f.write("t[s],a,b,c\n")
        for start in range(0, rows, chunk):
            n = min(chunk, rows - start)
            t = (np.arange(start, start + n) * 0.001)
            a = rng.random(n) - 0.5
            b = rng.random(n) * 10
            c = rng.random(n)
            block = np.column_stack([t, a, b, c])
            np.savetxt(f, block, fmt=["%.6f", "%.9f", "%.9f", "%.9f"], delimiter=",")
    os.replace(path + ".part", path)


def bench_file(path, rows, make):
    """The repository and the size (MB) of the benchmark file `path`, made by `make(path, rows)`
    unless it exists; a path inside the repository is refused."""
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    if os.path.abspath(path).startswith(repo + os.sep):
        sys.exit("the benchmark file must be outside the repository")
    if not os.path.exists(path):
        print(f"generating {path} ({rows} rows) ...", flush=True)
        make(path, rows)
    return repo, os.path.getsize(path) / 1e6


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=10_000_000)
    ap.add_argument("--file", default=None)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    path = args.file or f"/tmp/gyroaid-bench/rows{args.rows:.0e}.csv".replace("+0", "")
    repo, size_mb = bench_file(path, args.rows, generate)

    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "gyroaid-logs", "--example", "csv_speed"],
        cwd=repo, check=True,
    )
    exe = os.path.join(repo, "target", "release", "examples", "csv_speed")
    load_before = os.getloadavg()
    peer, ours = (float("inf"), 0.0), (float("inf"), 0.0)
    for _ in range(args.repeats):
        cpu0, t0 = time.process_time(), time.perf_counter()
        df = pd.read_csv(path)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        assert df.shape == (args.rows, 4), df.shape
        del df
        peer = min(peer, (wall, cpu))
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = subprocess.run([exe, path, "1"], check=True, capture_output=True, text=True).stdout
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        ours = min(ours, (float(re.search(r"best ([0-9.]+) s", out).group(1)), cpu))
    load_after = os.getloadavg()
    print(f"load average (1 min) {load_before[0]:.2f} before, {load_after[0]:.2f} after; "
          f"{os.cpu_count()} cores")
    print(f"pandas {pd.__version__}: best {peer[0]:.3f} s, {size_mb / peer[0]:.0f} MB/s "
          f"(CPU {peer[1]:.2f} s)")
    print(f"gyroaid: best {ours[0]:.3f} s, {size_mb / ours[0]:.0f} MB/s "
          f"(CPU {ours[1]:.2f} s for the process, {size_mb / ours[1]:.0f} MB per CPU-second)")
    print(f"file {size_mb:.0f} MB; gyroaid/pandas speed ratio {peer[0] / ours[0]:.2f}")


if __name__ == "__main__":
    main()
