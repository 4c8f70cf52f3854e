"""In-process timing of the gyroaid Python package against allantools and scipy, same array.

Usage (in a virtual environment with the package, numpy, scipy and allantools installed):

    pip install ./crates/python allantools scipy
    python bench/peers/python_vs_allantools_scipy.py [--samples 10000000] [--repeats 3]

1. Generates a seeded record (numpy default_rng(7): bias 0.4 + white 0.35 + a slow random walk,
   100 Hz, the record of bench/peers/noise_vs_peers.py) in memory.
2. Times, best of --repeats, on that one numpy array: allantools.oadev (data_type="freq",
   octave taus) against gyroaid.allan(kind="oadev", taus="octave") both with its confidence
   intervals and noise identification (the default) and without (confidence=None, what
   allantools computes); scipy.signal.welch(nperseg=4096) against gyroaid.welch(nperseg=4096).
3. Checks that the results agree (OADEV 1e-9 relative on the common taus, Welch 1e-10 relative)
   and prints the speed ratios (peer time / gyroaid time). No CSV parsing is involved, unlike
   the command-line comparison. The machine may be shared: read the ratios as ratios of
   best-of-N times taken in one run.
"""

import argparse
import os
import time

import allantools
import numpy as np
import scipy
import scipy.signal

import gyroaid


def best(f, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=float, default=1e7)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n = int(args.samples)
    rate_hz = 100.0
    rng = np.random.default_rng(7)
    y = 0.4 + 0.35 * rng.standard_normal(n) + np.cumsum(1e-4 * rng.standard_normal(n))

    print(f"{n} samples, best of {args.repeats}; gyroaid {gyroaid.__version__}, "
          f"allantools {allantools.__version__}, scipy {scipy.__version__}, "
          f"numpy {np.__version__}, {os.cpu_count()} CPUs")

    t_at, (at_tau, at_dev, _, _) = best(
        lambda: allantools.oadev(y, rate=rate_hz, data_type="freq", taus="octave"), args.repeats)
    t_ga, ga = best(lambda: gyroaid.allan(y, rate_hz, kind="oadev", taus="octave"), args.repeats)
    t_gn, gn = best(lambda: gyroaid.allan(y, rate_hz, kind="oadev", taus="octave", confidence=None),
                    args.repeats)
    for a in (ga, gn):
        common = np.intersect1d(np.round(a.tau_s, 9), np.round(at_tau, 9))
        for tau in common:
            i, j = np.argmin(abs(a.tau_s - tau)), np.argmin(abs(at_tau - tau))
            assert abs(a.deviation[i] / at_dev[j] - 1) < 1e-9, (tau, a.deviation[i], at_dev[j])

    t_sw, (sf, sp) = best(lambda: scipy.signal.welch(y, fs=rate_hz, nperseg=4096), args.repeats)
    t_gw, (gf, gp) = best(lambda: gyroaid.welch(y, rate_hz, nperseg=4096), args.repeats)
    np.testing.assert_allclose(gp, sp, rtol=1e-10, atol=1e-14 * sp.max())
    np.testing.assert_allclose(gf, sf, rtol=1e-12)

    print(f"oadev octave   allantools {t_at:8.3f} s   gyroaid {t_ga:7.3f} s (with CI)  "
          f"ratio {t_at / t_ga:6.1f}")
    print(f"oadev octave   allantools {t_at:8.3f} s   gyroaid {t_gn:7.3f} s (no CI)    "
          f"ratio {t_at / t_gn:6.1f}")
    print(f"welch 4096     scipy      {t_sw:8.3f} s   gyroaid {t_gw:7.3f} s            "
          f"ratio {t_sw / t_gw:6.1f}")


if __name__ == "__main__":
    main()
