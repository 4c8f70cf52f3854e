#!/usr/bin/env python3
"""Reading speed of gyroaid's CSV reader against pandas.read_csv, on the same file.

Generates (once) a 10^7-row CSV with four numeric columns `t[s],a,b,c` OUTSIDE the repository
(default /tmp/gyroaid-bench/rows1e7.csv, about 480 MB), then reads it with pandas.read_csv
(default C engine, best of 3) and with gyroaid (the `csv_read` bench in its timed mode, best
of 5), and prints MB/s of both and their ratio.

    /work/venv/bin/python bench/peers/csv_read_vs_pandas.py [--rows N] [--file PATH]

Both readers decode every column to float64 and keep it in memory; the file is in the page
cache for both (each is run more than once and the best time is kept).
"""
import argparse
import os
import re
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
    args = ap.parse_args()
    path = args.file or f"/tmp/gyroaid-bench/rows{args.rows:.0e}.csv".replace("+0", "")
    repo, size_mb = bench_file(path, args.rows, generate)

    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        df = pd.read_csv(path)
        best = min(best, time.perf_counter() - t0)
        assert df.shape == (args.rows, 4), df.shape
    pandas_mb_s = size_mb / best
    print(f"pandas {pd.__version__}: best {best:.3f} s, {pandas_mb_s:.0f} MB/s")

    env = dict(os.environ, GYROAID_CSV_BENCH_FILE=path)
    out = subprocess.run(
        ["cargo", "bench", "-q", "-p", "gyroaid", "--bench", "csv_read"],
        cwd=repo, env=env, check=True, capture_output=True, text=True,
    ).stdout
    ours_s = float(re.search(r"gyroaid_best_s=([0-9.]+)", out).group(1))
    ours_mb_s = size_mb / ours_s
    print(f"gyroaid: best {ours_s:.3f} s, {ours_mb_s:.0f} MB/s")
    print(f"file {size_mb:.0f} MB; gyroaid/pandas speed ratio {ours_mb_s / pandas_mb_s:.2f}")


if __name__ == "__main__":
    main()
