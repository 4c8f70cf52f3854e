#!/usr/bin/env python3
"""Reading speed of gyroaid's log readers against pyulog (ULog) and orangebox (blackbox).

For each log given (default: the PX4 and Betaflight samples of the datasets folder, $GYROAID_DATA
or the team's folder beside the repository), reads the three
gyro axes with the peer (best of 3) and with gyroaid (the `read` bench of gyroaid-logs in its
timed mode, best of 7), and prints MB/s of both and their ratio. Both open the file from disk
(in the page cache after the first run) and decode to arrays in memory:

- pyulog: `ULog(path, ["sensor_combined"])`, then the `gyro_rad[0..2]` arrays;
- orangebox: `Parser.load(path)`, then `gyroADC[0..2]` of every main frame into lists.

    python3 bench/peers/logs_vs_pyulog_orangebox.py [FILE ...]

pyulog installs from PyPI (`pip install pyulog`). orangebox 0.5.0's wheel declares a console
script that current pip rejects; unpack it instead and put it on the path:
`pip download --no-deps orangebox==0.5.0 -d /tmp/ob && cd /tmp/ob && python -m zipfile -e
orangebox-0.5.0-py3-none-any.whl x`, then run with `PYTHONPATH=/tmp/ob/x`.
"""
import os
import re
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHARED = os.environ.get("GYROAID_DATA") or os.path.join(os.path.dirname(REPO), "shared", "data")
DEFAULTS = [
    os.path.join(SHARED, "px4-ulog-sample", "sample.ulg"),
    os.path.join(SHARED, "betaflight-cs110", "example_smooth_tune.BBL"),
]


def read_pyulog(path):
    from pyulog import ULog

    d = ULog(path, ["sensor_combined"]).get_dataset("sensor_combined").data
    return [d[f"gyro_rad[{k}]"] for k in range(3)]


def read_orangebox(path):
    from orangebox import Parser

    p = Parser.load(path)
    idx = [p.field_names.index(f"gyroADC[{k}]") for k in range(3)]
    cols = [[], [], []]
    for frame in p.frames():
        for c, i in zip(cols, idx):
            c.append(frame.data[i])
    return cols


def best_of(f, path, n=3):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        f(path)
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    files = sys.argv[1:] or [f for f in DEFAULTS if os.path.exists(f)]
    if not files:
        sys.exit(f"no logs given and none in {SHARED}")
    for path in files:
        size_mb = os.path.getsize(path) / 1e6
        with open(path, "rb") as f:
            ulog = f.read(4) == b"ULog"
        name, peer = ("pyulog", read_pyulog) if ulog else ("orangebox", read_orangebox)
        peer_s = best_of(peer, path)
        env = dict(os.environ, GYROAID_LOGS_BENCH_FILE=path)
        out = subprocess.run(
            ["cargo", "bench", "-q", "-p", "gyroaid-logs", "--bench", "read"],
            cwd=REPO, env=env, check=True, capture_output=True, text=True,
        ).stdout
        ours_s = float(re.search(r"gyroaid_best_s=([0-9.]+)", out).group(1))
        print(f"{os.path.basename(path)} ({size_mb:.1f} MB): {name} {peer_s * 1e3:.1f} ms "
              f"({size_mb / peer_s:.1f} MB/s), gyroaid {ours_s * 1e3:.2f} ms "
              f"({size_mb / ours_s:.0f} MB/s), ratio {peer_s / ours_s:.0f}x")


if __name__ == "__main__":
    main()
