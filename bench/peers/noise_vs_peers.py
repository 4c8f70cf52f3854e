"""Side-by-side timing of gyroaid's noise analysis against allantools and scipy, same data.

Usage (peers from a virtual environment outside the repo):

    python3 bench/peers/noise_vs_peers.py [--samples 10000000] [--repeats 5]

1. Generates a seeded record (numpy default_rng(7): bias 0.4 + white 0.35 + a slow random walk,
   100 Hz) and writes it as raw little-endian f64 to a temporary directory outside the repo.
2. Builds the `noise_bench` example of gyroaid-analysis
   (`cargo run --release -p gyroaid-analysis --example noise_bench -- FILE RATE 1` times gyroaid
   once on the file and prints its results) and runs it once for the tau list.
3. Then, --repeats rounds: allantools.oadev (octave taus, the same tau list gyroaid uses),
   gyroaid (one run of the example), scipy.signal.welch (nperseg=4096, otherwise defaults),
   so that the tools see the same load; the best time of each is kept.
4. Checks that the results agree (OADEV 1e-9 relative, Welch total power 1e-9) and prints the
   speed ratios with the load average before and after. The machine is shared: run it when it
   is otherwise idle, and read the ratios as ratios of best-of-N times taken in one run.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy
import scipy.signal
import allantools


def best_of(n, f):
    best, out = float("inf"), None
    for _ in range(n):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    fs = 100.0
    rng = np.random.default_rng(7)
    n = args.samples
    x = 0.4 + 0.35 * rng.standard_normal(n) + 1e-4 * np.cumsum(rng.standard_normal(n))
    tmp = tempfile.mkdtemp(prefix="gyroaid-noise-bench-")
    path = os.path.join(tmp, f"record_{n}.f64")
    x.astype("<f8").tofile(path)

    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "gyroaid-analysis", "--example", "noise_bench"],
                   cwd=repo, check=True)
    exe = os.path.join(repo, "target", "release", "examples", "noise_bench")

    def gyroaid_once():
        out = subprocess.run([exe, path, str(fs), "1"], check=True, capture_output=True, text=True)
        return json.loads(out.stdout)

    # The first run gives the tau list; then the tools alternate, one run each per round, so
    # that both see the same load.
    ours = gyroaid_once()
    taus = np.array(ours["taus"])
    timed = ["oadev_s", "oadev_with_ci_s", "oadev_with_ci_warm_s", "welch_s"]
    load_before = os.getloadavg()
    t_at, t_sp = float("inf"), float("inf")
    for _ in range(args.repeats):
        t, (at_taus, at_dev, _, _) = best_of(1, lambda: allantools.oadev(x, rate=fs, data_type="freq", taus=taus))
        t_at = min(t_at, t)
        run = gyroaid_once()
        for key in timed:
            ours[key] = min(ours[key], run[key])
        t, (f, p) = best_of(1, lambda: scipy.signal.welch(x, fs=fs, nperseg=4096))
        t_sp = min(t_sp, t)
    load_after = os.getloadavg()

    dev_rel = np.max(np.abs(np.array(ours["oadev"]) / at_dev - 1.0))
    pow_rel = abs(ours["welch_power_sum"] / p.sum() - 1.0)
    assert len(at_dev) == len(ours["oadev"]), "tau lists differ"
    assert dev_rel < 1e-9, f"OADEV differs from allantools by {dev_rel:.2e}"
    assert pow_rel < 1e-9 and ours["welch_bins"] == len(p), f"Welch differs from scipy by {pow_rel:.2e}"

    print(f"samples {n}, {len(taus)} octave taus, gyroaid threads {ours['threads']}, repeats {args.repeats}")
    print(f"allantools {allantools.__version__}, scipy {scipy.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")
    print(f"agreement: OADEV max rel diff {dev_rel:.1e}, Welch total power rel diff {pow_rel:.1e}")
    print(f"load average (1 min) {load_before[0]:.2f} before, {load_after[0]:.2f} after; "
          f"{os.cpu_count()} cores; best of {args.repeats} alternating runs")
    print(f"{'':34s}{'peer s':>10s}{'gyroaid s':>11s}{'ratio':>8s}")
    rows = [
        ("OADEV octave", t_at, ours["oadev_s"]),
        ("OADEV octave + noise ID + CIs", t_at, ours["oadev_with_ci_s"]),
        ("  same, phase buffer reused", t_at, ours["oadev_with_ci_warm_s"]),
        ("Welch nperseg=4096", t_sp, ours["welch_s"]),
    ]
    for name, peer, mine in rows:
        print(f"{name:34s}{peer:10.3f}{mine:11.4f}{peer / mine:7.1f}x")
    os.remove(path)
    os.rmdir(tmp)


if __name__ == "__main__":
    main()
