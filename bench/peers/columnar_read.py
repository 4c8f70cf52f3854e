"""`gyroaid noise` on a Parquet log against the same log as CSV: whole processes, same data.

Usage (pyarrow from a virtual environment outside the repo):

    python3 bench/peers/columnar_read.py [--rows 10000000] [--repeats 3]

1. Generates a seeded log (numpy default_rng(18): 800 Hz, t[s] and three gyro columns in
   deg/s, white noise plus a bias) and writes it to a temporary directory outside the repo
   twice: as CSV (numbers printed with repr, shortest round-trip, as gyroaid writes them) and as
   Parquet (snappy, pyarrow's default; units in the field metadata key `unit`).
2. Builds `gyroaid` (release) and times `gyroaid -q --json noise LOG --columns
   gyro_x,gyro_y,gyro_z` on each file, alternating CSV and Parquet runs, best of --repeats.
3. Checks that both runs give the same noise results (1e-12 relative) and prints both times,
   the file sizes and the ratio Parquet / CSV. The machine is shared: read the ratio as the
   ratio of best-of-N times taken in one run, alternated so both see the same load.
"""
import argparse
import json
import os
import subprocess
import tempfile
import time

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq


def timed(cmd):
    t = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return time.perf_counter() - t, json.loads(out.stdout)


def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in ("source", "log", "out", "files")}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def close(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, (int, float)):
        return abs(a - b) <= 1e-12 * max(abs(a), abs(b))
    return a == b


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=10_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n = args.rows
    rng = np.random.default_rng(18)
    t = np.arange(n) / 800.0
    gyro = [b + 0.5 * rng.standard_normal(n) for b in (0.1, -0.2, 0.3)]
    tmp = tempfile.mkdtemp(prefix="gyroaid-columnar-bench-")
    csv_path = os.path.join(tmp, "log.csv")
    pq_path = os.path.join(tmp, "log.parquet")
    names = ["t", "gyro_x", "gyro_y", "gyro_z"]
    units = ["s", "deg/s", "deg/s", "deg/s"]
    # pyarrow's CSV writer prints doubles in their shortest round-trip form.
    csv_table = pa.table([t, *gyro], names=[f"{a}[{u}]" for a, u in zip(names, units)])
    pacsv.write_csv(csv_table, csv_path, pacsv.WriteOptions(quoting_style="none"))
    schema = pa.schema([pa.field(a, pa.float64(), metadata={"unit": u}) for a, u in zip(names, units)])
    pq.write_table(pa.table([t, *gyro], schema=schema), pq_path)

    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "gyroaid"], cwd=repo, check=True)
    exe = os.path.join(repo, "target", "release", "gyroaid")

    def cmd(path, k):
        return [exe, "-q", "--json", "noise", path, "--columns", "gyro_x,gyro_y,gyro_z",
                "--out", os.path.join(tmp, f"out-{k}")]

    best = {"csv": float("inf"), "parquet": float("inf")}
    results = {}
    for r in range(args.repeats):
        for kind, path in (("csv", csv_path), ("parquet", pq_path)):
            dt, out = timed(cmd(path, f"{kind}{r}"))
            best[kind] = min(best[kind], dt)
            results[kind] = strip(out)
    same = close(results["csv"], results["parquet"])
    mb = lambda p: os.path.getsize(p) / 1e6
    print(f"rows: {n}, CSV {mb(csv_path):.0f} MB, Parquet {mb(pq_path):.0f} MB (snappy)")
    print(f"gyroaid noise, CSV:     {best['csv']:.3f} s (best of {args.repeats})")
    print(f"gyroaid noise, Parquet: {best['parquet']:.3f} s (best of {args.repeats})")
    print(f"Parquet / CSV: {best['parquet'] / best['csv']:.3f}  (results agree: {same})")
    if not same:
        raise SystemExit("the two runs disagree")


if __name__ == "__main__":
    main()
