"""Peak memory and speed of `gyroaid filter` on a long log, against the main binary.

Usage:

    /work/venv/bin/python bench/peers/filter_memory.py [--rows 100000000] [--main PATH]
        [--keep DIR]

1. Checks the free disk space of the temporary folder (`df`; a row of the simulated log is
   about 120 bytes, so 10⁸ rows need 12 GB, and the filtered output about as much again) and
   stops if it is short.
2. Makes the log OUTSIDE the repository with `gyroaid simulate` (800 Hz, seeded) of this
   checkout (`target/release/gyroaid`, built with `cargo build --release -p gyroaid`).
3. Runs `gyroaid filter LOG --out OUT` of this checkout and of the main binary (`--main`,
   default `/work/main/target/release/gyroaid`) in turn, each under `/usr/bin/time -v` when
   it exists (else `resource.getrusage(RUSAGE_CHILDREN)`), and prints peak RSS and rows/s of
   each and the ratio of their rows/s. The machine is shared: read the ratio (both measured in
   the same minute), not the absolute times.
4. Removes the log and the outputs (unless `--keep DIR` names a folder to make them in).

`simulate` holds its rows in memory (at most 4×10⁷ samples); a longer log is made from
several simulated pieces, their time column shifted, appended to one file.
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
PIECE_ROWS = 10_000_000


def make_log(path, rows):
    """Appends simulated pieces of at most PIECE_ROWS rows; the stamps continue."""
    made = 0
    with open(path, "wb") as out:
        while made < rows:
            n = min(PIECE_ROWS, rows - made)
            piece = path + ".piece.csv"
            subprocess.run([OURS, "-q", "simulate", "--duration", str(n / RATE_HZ),
                            "--seed", str(18 + made), "--out", piece], check=True)
            with open(piece, "rb") as f:
                header = f.readline()
                if made == 0:
                    out.write(header)
                offset_s = made / RATE_HZ
                for line in f:
                    if offset_s:
                        t, rest = line.split(b",", 1)
                        line = repr(float(t) + offset_s).encode() + b"," + rest
                    out.write(line)
            os.remove(piece)
            made += n


def run(binary, log, out):
    timer = shutil.which("time") or ("/usr/bin/time" if os.path.exists("/usr/bin/time") else None)
    cmd = [binary, "-q", "filter", log, "--out", out]
    start = time.perf_counter()
    if timer:
        p = subprocess.run([timer, "-v"] + cmd, capture_output=True, text=True)
        wall = time.perf_counter() - start
        if p.returncode:
            sys.exit(f"{binary} failed: {p.stderr[-2000:]}")
        rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
    else:
        before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        subprocess.run(cmd, check=True)
        wall = time.perf_counter() - start
        rss_kb = max(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, before)
    return wall, rss_kb


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=100_000_000)
    ap.add_argument("--main", default="/work/main/target/release/gyroaid")
    ap.add_argument("--keep")
    args = ap.parse_args()
    folder = args.keep or tempfile.mkdtemp(prefix="gyroaid-filter-memory-")
    if os.path.abspath(folder).startswith(REPO):
        sys.exit("make the log outside the repository")
    os.makedirs(folder, exist_ok=True)
    need = args.rows * 120 * 2.2
    free = shutil.disk_usage(folder).free
    print(subprocess.run(["df", "-h", folder], capture_output=True, text=True).stdout.strip())
    if free < need:
        sys.exit(f"{folder}: {free / 1e9:.1f} GB free, {need / 1e9:.1f} GB needed; use --rows")
    log = os.path.join(folder, "long.csv")
    try:
        t0 = time.perf_counter()
        make_log(log, args.rows)
        print(f"log: {args.rows} rows, {os.path.getsize(log) / 1e9:.2f} GB "
              f"(made in {time.perf_counter() - t0:.0f} s)")
        results = {}
        for name, binary in [("this checkout", OURS), ("main", args.main)]:
            if not os.path.exists(binary):
                print(f"{name}: {binary} missing, skipped")
                continue
            wall, rss_kb = run(binary, log, os.path.join(folder, "out.csv"))
            os.remove(os.path.join(folder, "out.csv"))
            results[name] = args.rows / wall
            print(f"{name:14s} peak RSS {rss_kb / 1024:8.0f} MB  {wall:7.1f} s  "
                  f"{args.rows / wall / 1e6:6.2f} Mrows/s")
        if len(results) == 2:
            print(f"rows/s ratio this checkout / main: "
                  f"{results['this checkout'] / results['main']:.2f}")
    finally:
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
