#!/usr/bin/env python3
"""Whole-process timing of two jobs, gyroaid against the Python pipeline an analyst would write.

    python3 bench/peers/end_to_end.py [--rows 10000000] [--repeats 3] [--quick]
        [--file PATH] [--gyroaid PATH] [--jobs noise,filter]

The log: a CSV of `--rows` rows at 800 Hz (10^7 rows: 3.5 h, about 290 MB) with the columns
`t[s],gyro_x[deg/s],gyro_y[deg/s]` (stamps with 5 decimals, so exact multiples of 1.25 ms;
rates with 5 decimals: bias + white noise + a slow random walk, numpy default_rng(18)),
generated once OUTSIDE the repository (default /tmp/gyroaid-bench/e2e_rows<N>.csv).
`--quick` uses 2*10^5 rows and one repeat, a smoke run of the whole script.

The jobs, each run as a fresh process (interpreter start-up and imports included, as a user
pays them; the file is in the page cache for both after the first run):

- `noise`: pandas.read_csv, then for each of gyro_x and gyro_y scipy.signal.welch (fs = 800 Hz,
  Hann, nperseg = the segment gyroaid uses by default, written explicitly on both sides,
  noverlap = nperseg/2, constant detrend, mean) and allantools.oadev (data_type "freq", rate
  800 Hz, the octave taus gyroaid uses, passed explicitly); against
  `gyroaid noise --columns gyro_x,gyro_y --nperseg N --taus octave --out DIR -q`, which also
  writes psd.csv, adev.csv and results.json (and fits the IEEE-952 terms).
- `filter`: pandas.read_csv, scipy.signal.butter(2, 50, fs=800, output="sos") applied with
  sosfilt to gyro_x and gyro_y, started in the steady state of the first sample
  (`zi = sosfilt_zi(sos) * x[0]`, as gyroaid starts its low-passes), the two filtered columns
  added to the frame and DataFrame.to_csv of all five; against
  `gyroaid filter --filter butterworth:2:50 --out FILE.csv -q`, which writes the same five
  columns (`t[s]`, the raw `gyro_x[deg/s]`, `gyro_y[deg/s]`, `rate_butterworth_x[deg/s]`,
  `rate_butterworth_y[deg/s]`).

Before timing, both sides' outputs are compared: the OADEV at every tau (same count, same taus,
1e-9 relative), the Welch PSD (same frequencies, 1e-9 relative on the sum and 1e-6 on each
bin), the filtered rates (same header, 1e-9 deg/s). The script stops if they differ. Runs alternate
(Python, gyroaid, Python, ...) and the best of `--repeats` is kept for each. The machine is
usually shared: read the ratios (taken in the same minutes) rather than the seconds. The CPU
seconds (user + system over all threads, of the run with the best wall time) are printed too:
on a loaded machine they move less than wall times, and their ratio says how much work each
side does (gyroaid's runs on every core, the Python pipeline on one).
"""
import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from csv_read_vs_pandas import bench_file

FS_HZ = 800.0

PY_NOISE = r"""
import sys, numpy as np, pandas as pd, scipy.signal, allantools
path, nperseg, taus_file, out = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
taus = np.loadtxt(taus_file)
df = pd.read_csv(path)
res = {}
for c in ("gyro_x", "gyro_y"):
    x = df[f"{c}[deg/s]"].to_numpy()
    f, p = scipy.signal.welch(x, fs=800.0, nperseg=nperseg)
    t, d, _, _ = allantools.oadev(x, rate=800.0, data_type="freq", taus=taus)
    res[c + "_f"], res[c + "_psd"], res[c + "_tau"], res[c + "_oadev"] = f, p, t, d
if out != "-":
    np.savez(out, **res)
"""

PY_FILTER = r"""
import sys, pandas as pd, scipy.signal
path, out = sys.argv[1], sys.argv[2]
df = pd.read_csv(path)
sos = scipy.signal.butter(2, 50.0, fs=800.0, output="sos")
zi = scipy.signal.sosfilt_zi(sos)
for c in ("x", "y"):
    x = df[f"gyro_{c}[deg/s]"].to_numpy()
    df[f"rate_butterworth_{c}[deg/s]"] = scipy.signal.sosfilt(sos, x, zi=zi * x[0])[0]
df.to_csv(out, index=False)
"""


def generate(path, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    rng = np.random.default_rng(18)
    chunk = 1_000_000
    walk = np.zeros(2)
    with open(path + ".part", "w") as f:
        f.write("t[s],gyro_x[deg/s],gyro_y[deg/s]\n")
        for start in range(0, rows, chunk):
            n = min(chunk, rows - start)
            t = np.arange(start, start + n) * (1.0 / FS_HZ)
            steps = 2e-5 * rng.standard_normal((n, 2))
            rw = walk + np.cumsum(steps, axis=0)
            walk = rw[-1]
            g = np.array([0.05, -0.02]) + 0.1 * rng.standard_normal((n, 2)) + rw
            np.savetxt(f, np.column_stack([t, g]), fmt="%.5f", delimiter=",")
    os.replace(path + ".part", path)


def default_nperseg(n):
    """gyroaid's default: the largest power of two up to 16384 that gives at least 8 segments."""
    m = 16384
    while m > 16 and (n - m // 2) // (m // 2) < 8:
        m //= 2
    return m


def run(cmd):
    """Wall time and CPU time (user + system, all threads) of one run of `cmd`."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def read_gyroaid_csv(path):
    import pandas

    df = pandas.read_csv(path)
    return list(df.columns), df.to_numpy(dtype=float)


def column(header, data, name):
    return data[:, header.index(name)]


def check_noise(tmp, ours_dir):
    ref = np.load(os.path.join(tmp, "py_noise.npz"))
    h_adev, adev = read_gyroaid_csv(os.path.join(ours_dir, "adev.csv"))
    h_psd, psd = read_gyroaid_csv(os.path.join(ours_dir, "psd.csv"))
    worst_dev, worst_psd, worst_bin = 0.0, 0.0, 0.0
    taus, f = column(h_adev, adev, "tau[s]"), column(h_psd, psd, "frequency[Hz]")
    for c in ("gyro_x", "gyro_y"):
        assert len(taus) == len(ref[c + "_tau"]), f"{c}: tau lists differ in length"
        assert np.allclose(taus, ref[c + "_tau"], rtol=1e-12, atol=0), f"{c}: taus differ"
        ours = column(h_adev, adev, f"{c}_oadev[deg/s]")
        worst_dev = max(worst_dev, np.max(np.abs(ours / ref[c + "_oadev"] - 1.0)))
        assert len(f) == len(ref[c + "_f"]) and np.allclose(f, ref[c + "_f"], rtol=1e-12), \
            f"{c}: Welch frequencies differ"
        p, ref_p = column(h_psd, psd, f"psd_{c}[deg^2/s^2/Hz]"), ref[c + "_psd"]
        worst_psd = max(worst_psd, abs(p.sum() / ref_p.sum() - 1.0))
        worst_bin = max(worst_bin, np.max(np.abs(p[1:] / ref_p[1:] - 1.0)))
    assert worst_dev < 1e-9, f"OADEV differs from allantools by {worst_dev:.1e}"
    assert worst_psd < 1e-9, f"Welch total power differs from scipy by {worst_psd:.1e}"
    assert worst_bin < 1e-6, f"a Welch bin differs from scipy by {worst_bin:.1e}"
    return (f"OADEV max rel diff {worst_dev:.1e} ({len(taus)} octave taus), Welch total power "
            f"{worst_psd:.1e}, worst bin {worst_bin:.1e} ({len(f)} bins, nperseg {2 * (len(f) - 1)})")


def check_filter(py_out, ours_out):
    h_ref, ref = read_gyroaid_csv(py_out)
    h_ours, ours = read_gyroaid_csv(ours_out)
    assert ours.shape[0] == ref.shape[0], "row counts differ"
    worst = 0.0
    assert h_ours == h_ref, f"columns differ: {h_ours} vs {h_ref}"
    for name in h_ref[1:]:
        worst = max(worst, np.max(np.abs(column(h_ours, ours, name) - column(h_ref, ref, name))))
    assert worst < 1e-9, f"filtered rates differ by {worst:.1e} deg/s"
    return f"filtered gyro_x, gyro_y max abs diff {worst:.1e} deg/s"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=10_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="2e5 rows, one repeat: a smoke run")
    ap.add_argument("--file", default=None)
    ap.add_argument("--gyroaid", default=None, help="the gyroaid binary (default: build it)")
    ap.add_argument("--jobs", default="noise,filter")
    args = ap.parse_args()
    if args.quick:
        args.rows, args.repeats = 200_000, 1
    path = args.file or f"/tmp/gyroaid-bench/e2e_rows{args.rows}.csv"
    repo, size_mb = bench_file(path, args.rows, generate)
    exe = args.gyroaid
    if exe is None:
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "gyroaid"], cwd=repo, check=True)
        exe = os.path.join(repo, "target", "release", "gyroaid")
    py = sys.executable
    jobs = args.jobs.split(",")
    nperseg = default_nperseg(args.rows)

    import pandas, scipy, allantools
    print(f"file {path}: {args.rows} rows, {size_mb:.0f} MB; best of {args.repeats} alternating runs")
    print(f"python {sys.version.split()[0]}, pandas {pandas.__version__}, scipy {scipy.__version__}, "
          f"allantools {allantools.__version__}, numpy {np.__version__}; {os.cpu_count()} CPUs")
    results = []
    with tempfile.TemporaryDirectory(prefix="gyroaid-e2e-") as tmp:
        if "noise" in jobs:
            ours_dir = os.path.join(tmp, "noise")
            ours = [exe, "noise", "--columns", "gyro_x,gyro_y", "--nperseg", str(nperseg),
                    "--taus", "octave", "--out", ours_dir, "-q", path]
            run(ours)
            h_adev, adev = read_gyroaid_csv(os.path.join(ours_dir, "adev.csv"))
            taus_file = os.path.join(tmp, "taus.txt")
            np.savetxt(taus_file, adev[:, 0], fmt="%.17g")
            peer = [py, "-c", PY_NOISE, path, str(nperseg), taus_file, os.path.join(tmp, "py_noise.npz")]
            run(peer)
            print("noise agreement:", check_noise(tmp, ours_dir), flush=True)
            peer[-1] = "-"
            results.append(("noise: read + Welch + OADEV octave", "pandas + scipy + allantools",
                            peer, ours))
        if "filter" in jobs:
            py_out, ours_out = os.path.join(tmp, "py_filter.csv"), os.path.join(tmp, "filter.csv")
            peer = [py, "-c", PY_FILTER, path, py_out]
            ours = [exe, "filter", "--filter", "butterworth:2:50", "--out", ours_out, "-q", path]
            run(peer)
            run(ours)
            print("filter agreement:", check_filter(py_out, ours_out), flush=True)
            results.append(("filter: read + Butterworth + write", "pandas + sosfilt + to_csv",
                            peer, ours))
        load_before = os.getloadavg()
        print("\n| job | Python pipeline | gyroaid | ratio | CPU s, Python / gyroaid | CPU ratio |")
        print("| --- | --- | --- | --- | --- | --- |")
        for name, peer_name, peer, ours in results:
            best_peer, best_ours = (float("inf"),) * 2, (float("inf"),) * 2
            for _ in range(args.repeats):
                best_peer = min(best_peer, run(peer))
                best_ours = min(best_ours, run(ours))
            print(f"| {name} | {peer_name} {best_peer[0]:.2f} s | {best_ours[0]:.3f} s "
                  f"| {best_peer[0] / best_ours[0]:.1f}x | {best_peer[1]:.2f} / {best_ours[1]:.2f} "
                  f"| {best_peer[1] / best_ours[1]:.1f}x |", flush=True)
        load_after = os.getloadavg()
        print(f"\nload average (1 min) {load_before[0]:.2f} before the timed runs, "
              f"{load_after[0]:.2f} after")


if __name__ == "__main__":
    main()
