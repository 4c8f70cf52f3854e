"""In-process timing of gyroaid's optimal filter against filterpy and scipy on the same arrays.

Usage (in a virtual environment with the package, numpy, scipy and filterpy installed):

    pip install ./crates/python filterpy scipy
    python bench/peers/python_optimal_vs_filterpy_scipy.py [--samples 1000000] [--repeats 3]

1. Designs the default platform's optimal filter (gyroaid.Optimal(): 4 states, gyro and angular
   acceleration, 800 Hz) and generates a seeded gyro and angular acceleration (numpy
   default_rng(5): a 2 Hz manoeuvre with white noise) in memory.
2. Times, best of --repeats: gyroaid.optimal in float64 and float32 (the design included, as a
   user calls it); scipy.signal.dlsim of the same steady filter (x_k = A x_k-1 + K z_k as a
   state-space system) on the same samples; filterpy's KalmanFilter (predict/update per sample
   at the steady covariance) on the first --filterpy-samples samples only (a Python loop),
   scaled to the whole record.
3. Checks the agreement (dlsim and filterpy within 1e-9 rad/s of the float64 result, float32
   within 2e-5 rad/s) and prints the ratios peer time / gyroaid time. The machine may be
   shared: read the ratios as ratios of best-of-N times taken in one run.
"""

import argparse
import math
import os
import time

import filterpy
import numpy as np
import scipy
import scipy.signal
from filterpy.kalman import KalmanFilter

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
    ap.add_argument("--samples", type=float, default=1e6)
    ap.add_argument("--filterpy-samples", type=float, default=2e4)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n, m = int(args.samples), int(args.filterpy_samples)
    rate_hz = 800.0
    t = np.arange(n) / rate_hz
    rng = np.random.default_rng(5)
    gyro = 0.3 * np.sin(2 * math.pi * 2 * t) + 3e-3 * rng.standard_normal(n)
    alpha = 0.3 * 2 * math.pi * 2 * np.cos(2 * math.pi * 2 * t) + 0.5 * rng.standard_normal(n)
    o = gyroaid.Optimal()
    a, k = o.closed_loop, o.gain
    x_dc = np.linalg.solve(np.eye(len(a)) - a, k @ np.array([gyro[0], 0.0]))
    print(f"{n} samples ({m} for filterpy), best of {args.repeats}; gyroaid "
          f"{gyroaid.__version__}, filterpy {filterpy.__version__}, scipy {scipy.__version__}, "
          f"numpy {np.__version__}, {os.cpu_count()} CPUs")

    t64, y64 = best(lambda: gyroaid.optimal(gyro, alpha, rate_hz), args.repeats)
    g32, a32 = gyro.astype(np.float32), alpha.astype(np.float32)
    t32, y32 = best(lambda: gyroaid.optimal(g32, a32, rate_hz), args.repeats)
    # dlsim's state s_k = x_k-1: s_k+1 = A s_k + K z_k, y_k = A[0] s_k + K[0] z_k.
    system = (a, k, a[:1], k[:1], 1.0 / rate_hz)
    u = np.stack([gyro, alpha], axis=1)
    t_dl, (_, y_dl, _) = best(lambda: scipy.signal.dlsim(system, u, x0=x_dc), args.repeats)

    def run_filterpy():
        kf = KalmanFilter(dim_x=len(a), dim_z=2)
        kf.F, kf.Q, kf.H, kf.R = o.phi, o.q, o.h, o.r
        kf.x = x_dc[:, None].copy()
        kf.P = np.linalg.solve(o.phi, o.p_prior - o.q) @ np.linalg.inv(o.phi.T)
        out = np.empty(m)
        for i in range(m):
            kf.predict()
            kf.update(u[i][:, None])
            out[i] = kf.x[0, 0]
        return out

    t_fp, y_fp = best(run_filterpy, 1)
    err_dl = np.abs(y_dl[:, 0] - y64).max()
    err_fp = np.abs(y_fp - y64[:m]).max()
    err_32 = np.abs(y32 - y64).max()
    assert err_dl < 1e-9 and err_fp < 1e-9 and err_32 < 2e-5, (err_dl, err_fp, err_32)
    print(f"max |difference| from gyroaid float64: dlsim {err_dl:.1e}, filterpy {err_fp:.1e}, "
          f"gyroaid float32 {err_32:.1e} rad/s")
    print(f"gyroaid.optimal float64 {t64 * 1e3:9.1f} ms  ({t64 / n * 1e9:.1f} ns/sample)")
    print(f"gyroaid.optimal float32 {t32 * 1e3:9.1f} ms  ({t32 / n * 1e9:.1f} ns/sample)")
    print(f"scipy.signal.dlsim      {t_dl * 1e3:9.1f} ms  ratio {t_dl / t64:6.1f}")
    t_fp_all = t_fp * n / m
    print(f"filterpy (scaled)       {t_fp_all * 1e3:9.1f} ms  ratio {t_fp_all / t64:6.1f}")


if __name__ == "__main__":
    main()
