#!/usr/bin/env python3
"""Golden data for the sensor-aware model filter (gyroaid-analysis `optimal`, gyroaid-core
`model_kalman`), made with scipy and filterpy, independently of the Rust code.

Run from the repository root:

    python3 reference/optimal/make_optimal_goldens.py

Writes, in this folder:

* dare.json        -- discrete Riccati equations: random models and the default platform's
                      models, solved by scipy.linalg.solve_discrete_are; P and the gain K.
* model.json       -- the default platform's continuous model of the x axis built here from the
                      sensor specifications (states [rate, accel, gyro, accel channel]) and its
                      exact discretization (scipy.linalg.expm, Van Loan).
* filterpy.json    -- traces of filterpy's KalmanFilter (predict, update) on the default
                      platform's model and on the gyro-only model, started at the steady
                      posterior covariance, on measurements simulated from the model.
* metrics.json     -- the metrics of the default platform's estimators as frequency-domain
                      integrals (trapezoid on a 200001-point log grid), the optimum from the
                      8-state model's Riccati solution, and the open-loop LOS bound (the M1
                      model augmented with the 1 Hz high-passed angle).

Everything is SI (rad, rad/s, rad/s^2, s, Hz); seeds are fixed, so the output is the same on
every run.
"""
import json
import os
import platform as pyplatform

import filterpy
import numpy as np
import scipy
import scipy.linalg as sl
import scipy.signal as ss
from filterpy.kalman import KalmanFilter

HERE = os.path.dirname(os.path.abspath(__file__))
D2R = np.pi / 180
TOOL = {
    "python": pyplatform.python_version(),
    "numpy": np.__version__,
    "scipy": scipy.__version__,
    "filterpy": filterpy.__version__,
    "rng": "numpy.random.default_rng (PCG64)",
}

# --- The default platform (x axis): 800 Hz; gyro 0.005 deg/s/rtHz flat to Nyquist after a
# first-order 50 Hz bandwidth; CF-1 accelerometers, 300 ug RMS inside a first-order 100 Hz
# bandwidth, triangle with L = 0.1 m: alpha_x = (a1 - a2)/L.
FS = 800.0
T = 1 / FS
NG = 0.005 * D2R
RG = NG**2 * FS / 2
FG, FA = 50.0, 100.0
WG, WA = 2 * np.pi * FG, 2 * np.pi * FA
G0 = 9.80665
NA_ACC = 300e-6 * G0 / np.sqrt(np.pi * FA / 2)  # density of one accelerometer, m/s^2/rtHz
NAL = np.sqrt(2) * NA_ACC / 0.1  # density of alpha_x, rad/s^2/rtHz
JERK = 0.1 * D2R * (2 * np.pi * 20) ** 2  # default jerk density, rad/s^3/rtHz
R_FLOOR = 1e-12  # of the channel's stationary noise variance, for a channel without white noise


def van_loan(a, w, t):
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a
    m[:n, n:] = w
    m[n:, n:] = a.T
    f = sl.expm(m * t)
    phi = f[n:, n:].T
    q = phi @ f[:n, n:]
    return phi, (q + q.T) / 2


def motion_rw(nj):
    a = np.array([[0, 1], [0, 0.0]])
    b = np.array([0, nj])
    return a, b, np.array([1.0, 0]), np.array([0, 1.0])


def motion_m1():
    """M1: 0.01 (deg/s)^2/Hz through HP2 0.5 Hz x LP4 20 Hz (analog Butterworth)."""
    b1, a1 = ss.butter(2, 2 * np.pi * 0.5, "high", analog=True)
    b2, a2 = ss.butter(4, 2 * np.pi * 20, "low", analog=True)
    a, b, c, d = ss.tf2ss(np.polymul(b1, b2), np.polymul(a1, a2))
    assert np.abs(d).max() == 0
    return a, b[:, 0] * np.sqrt(0.01) * D2R, c[0], (c @ a)[0]


def m1_psd(f):
    w = 2 * np.pi * f
    b1, a1 = ss.butter(2, 2 * np.pi * 0.5, "high", analog=True)
    b2, a2 = ss.butter(4, 2 * np.pi * 20, "low", analog=True)
    h = ss.freqs(b1, a1, w)[1] * ss.freqs(b2, a2, w)[1]
    return 0.01 * D2R**2 * np.abs(h) ** 2


def model(motion, with_accel=True):
    am, bm, cw, ca = motion
    nm = am.shape[0]
    n = nm + (2 if with_accel else 1)
    a = np.zeros((n, n))
    a[:nm, :nm] = am
    a[nm, :nm] = WG * cw
    a[nm, nm] = -WG
    g = np.zeros((n, 2))
    g[:nm, 0] = bm
    if with_accel:
        a[nm + 1, :nm] = WA * ca
        a[nm + 1, nm + 1] = -WA
        g[nm + 1, 1] = WA * NAL
    w = g @ g.T / 2
    phi, q = van_loan(a, w, T)
    m = 2 if with_accel else 1
    h = np.zeros((m, n))
    h[0, nm] = 1
    r = np.zeros((m, m))
    r[0, 0] = RG
    if with_accel:
        h[1, nm + 1] = 1
        r[1, 1] = R_FLOOR * NAL**2 * WA / 4  # stationary variance of the AR(1) channel noise
    rate = np.zeros(n)
    rate[:nm] = cw
    return dict(a=a, w=w, phi=phi, q=q, h=h, r=r, rate=rate)


def steady(m):
    p = sl.solve_discrete_are(m["phi"].T, m["h"].T, m["q"], m["r"])
    s = m["h"] @ p @ m["h"].T + m["r"]
    k = p @ m["h"].T @ np.linalg.inv(s)
    ikh = np.eye(len(p)) - k @ m["h"]
    post = ikh @ p @ ikh.T + k @ m["r"] @ k.T
    return p, k, post, ikh @ m["phi"]


def mat(a):
    return [list(map(float, row)) for row in np.atleast_2d(a)]


def dare_cases():
    rng = np.random.default_rng(13)
    cases = []
    for n, m in [(1, 1), (2, 1), (3, 2), (4, 2), (6, 2), (8, 1), (8, 2)]:
        for trial in range(2):
            phi = rng.normal(size=(n, n)) / np.sqrt(n)
            # Some trials with an unstable mode (observable), as the random walk of a model.
            if trial == 1:
                phi = phi * (1.05 / max(abs(np.linalg.eigvals(phi))))
            b = rng.normal(size=(n, n))
            q = b @ b.T * 0.1
            h = rng.normal(size=(m, n))
            c = rng.normal(size=(m, m))
            r = c @ c.T + 0.5 * np.eye(m)
            mm = dict(phi=phi, q=(q + q.T) / 2, h=h, r=(r + r.T) / 2)
            p, k, post, cl = steady(mm)
            cases.append(
                dict(name=f"random n={n} m={m} #{trial}", n=n, m=m, phi=mat(phi), q=mat(mm["q"]),
                     h=mat(h), r=mat(mm["r"]), p=mat(p), k=mat(k), p_posterior=mat(post))
            )
    for name, mm in [
        ("default platform x, 4 states", model(motion_rw(JERK))),
        ("default platform x, gyro only, 3 states", model(motion_rw(JERK), with_accel=False)),
        ("default platform x, M1 optimum, 8 states", model(motion_m1())),
    ]:
        p, k, post, cl = steady(mm)
        n, m = mm["phi"].shape[0], mm["h"].shape[0]
        cases.append(dict(name=name, n=n, m=m, phi=mat(mm["phi"]), q=mat(mm["q"]), h=mat(mm["h"]),
                          r=mat(mm["r"]), p=mat(p), k=mat(k), p_posterior=mat(post)))
    return cases


def filterpy_trace(mm, steps, seed):
    rng = np.random.default_rng(seed)
    n, m = mm["phi"].shape[0], mm["h"].shape[0]
    p, k, post, cl = steady(mm)
    # Measurements simulated from the model itself.
    lq = np.linalg.cholesky(mm["q"] + 1e-30 * np.eye(n))
    lr = np.linalg.cholesky(mm["r"])
    x = np.zeros(n)
    zs = []
    for _ in range(steps):
        x = mm["phi"] @ x + lq @ rng.normal(size=n)
        zs.append(mm["h"] @ x + lr @ rng.normal(size=m))
    kf = KalmanFilter(dim_x=n, dim_z=m)
    kf.F = mm["phi"]
    kf.H = mm["h"]
    kf.Q = mm["q"]
    kf.R = mm["r"]
    kf.x = np.zeros((n, 1))
    kf.P = post.copy()
    xs = []
    for z in zs:
        kf.predict()
        kf.update(z.reshape(m, 1))
        xs.append(kf.x[:, 0].copy())
    return dict(n=n, m=m, phi=mat(mm["phi"]), q=mat(mm["q"]), h=mat(mm["h"]), r=mat(mm["r"]),
                p_posterior=mat(post), z=mat(np.array(zs)), x=mat(np.array(xs)))


# --- Metrics as frequency-domain integrals.
FGRID = np.geomspace(1e-5, FS / 2, 200001)


def resp_ss(cl, k, c, f):
    z1 = np.exp(-2j * np.pi * f * T)
    n = cl.shape[0]
    mm = np.eye(n)[None] - cl[None] * z1[:, None, None]
    x = np.linalg.solve(mm, np.broadcast_to(k, (len(z1),) + k.shape))
    return np.einsum("i,fij->fj", c, x)


def s_na(f):
    phi = np.exp(-WA * T)
    q = NAL**2 * WA / 4 * (1 - phi**2)
    return 2 * T * q / np.abs(1 - phi * np.exp(-2j * np.pi * f * T)) ** 2


def metrics(fg, fa, label):
    f = FGRID
    w = 2 * np.pi * f
    noise = np.trapezoid(np.abs(fg) ** 2 * 2 * T * RG + np.abs(fa) ** 2 * s_na(f), f)
    d = fg / (1 + 1j * f / FG) + fa * 1j * w / (1 + 1j * f / FA)
    dist = np.trapezoid(np.abs(d - 1) ** 2 * m1_psd(f), f)
    out = dict(label=label, static_level_rad_s_rt_hz=float(np.sqrt(noise / (FS / 2))),
               rate_error_rms_rad_s=float(np.sqrt(noise + dist)))
    for fr in (2.0, 15.0):
        i = int(np.argmin(np.abs(f - fr)))
        assert abs(f[i] / fr - 1) < 1e-4
        # evaluate exactly at fr rather than the nearest grid point
    return out, d


def sine(fg_fun, fa_fun, fr):
    fr = np.array([fr])
    d = fg_fun(fr) / (1 + 1j * fr / FG) + fa_fun(fr) * 1j * 2 * np.pi * fr / (1 + 1j * fr / FA)
    d = d[0]
    return dict(freq_hz=float(fr[0]), amplitude_error=float(abs(d) - 1),
                delay_s=float(-np.angle(d) / (2 * np.pi * fr[0])), vector_error=float(abs(d - 1)))


def metric_cases():
    out = []
    # Raw gyro and Butterworth.
    one = lambda f: np.ones_like(f) + 0j
    zero = lambda f: np.zeros_like(f) + 0j
    b, a = ss.butter(2, 50, fs=FS)
    bw = lambda f: ss.freqz(b, a, f, fs=FS)[1]
    # The paper's filter, R and Q from the specs.
    qa = 2 * (300e-6 * G0) ** 2 / 0.01
    qs = T * T * qa
    pp = (qs + np.sqrt(qs * qs + 4 * qs * RG)) / 2
    kp = pp / (pp + RG)
    pg = lambda f: kp / (1 - (1 - kp) * np.exp(-2j * np.pi * f * T))
    pa = lambda f: T * (1 - kp) / (1 - (1 - kp) * np.exp(-2j * np.pi * f * T))
    mm = model(motion_rw(JERK))
    p, k, post, cl = steady(mm)
    c = mm["rate"]
    mg = lambda f: resp_ss(cl, k, c, np.atleast_1d(f))[:, 0]
    ma = lambda f: resp_ss(cl, k, c, np.atleast_1d(f))[:, 1]
    for label, fg, fa in [("raw gyro", one, zero), ("Butterworth 50 Hz, order 2", bw, zero),
                          ("paper's filter", pg, pa), ("model filter, 4 states, default jerk", mg, ma)]:
        m, _ = metrics(fg(FGRID), fa(FGRID), label)
        m["sines"] = [sine(fg, fa, 2.0), sine(fg, fa, 15.0)]
        out.append(m)
    out[2]["gain"] = float(kp)
    mo = model(motion_m1())
    p, k, post, cl = steady(mo)
    c = mo["rate"]
    fo = resp_ss(cl, k, c, FGRID)
    m, _ = metrics(fo[:, 0], fo[:, 1], "causal optimum, 8 states (M1)")
    m["riccati_rate_error_rms_rad_s"] = float(np.sqrt(c @ post @ c))
    out.append(m)
    return out


def los_bound():
    """The open-loop LOS bound: the M1 model augmented with u = s/(s^2 + sqrt2 w s + w^2) omega
    (the LOS angle through a 2nd-order Butterworth high-pass at 1 Hz); posterior std of u."""
    mo = model(motion_m1())
    n = mo["a"].shape[0]
    w = 2 * np.pi * 1.0
    a = np.zeros((n + 2, n + 2))
    a[:n, :n] = mo["a"]
    a[n, n + 1] = 1
    a[n + 1, n] = -w * w
    a[n + 1, n + 1] = -np.sqrt(2) * w
    a[n + 1, :n] = mo["rate"]
    ww = np.zeros((n + 2, n + 2))
    ww[:n, :n] = mo["w"]
    phi, q = van_loan(a, ww, T)
    h = np.zeros((2, n + 2))
    h[:, :n] = mo["h"]
    # scipy's solve_discrete_are loses the relative accuracy of this small entry (P_uu is 1e-7
    # of the largest entry of P; its result is 0.23 % low), so the bound comes from the plain
    # Riccati recursion over 50000 steps (62 s of data; it has settled to 1e-15 after 20000);
    # scipy's value is kept beside it.
    r = mo["r"]
    p = q.copy()
    eye = np.eye(n + 2)
    for _ in range(50000):
        s = h @ p @ h.T + r
        k = p @ h.T @ np.linalg.inv(s)
        post = (eye - k @ h) @ p @ (eye - k @ h).T + k @ r @ k.T
        p = phi @ post @ phi.T + q
    v = post[n + 1, n + 1]
    _, _, post_scipy, _ = steady(dict(phi=phi, q=q, h=h, r=r))
    return float(np.sqrt(v)), float(np.sqrt(post_scipy[n + 1, n + 1]))


def dump(name, obj):
    obj = dict(tool=TOOL, **obj)
    with open(os.path.join(HERE, name), "w") as f:
        json.dump(obj, f, indent=1, allow_nan=False)
        f.write("\n")


def main():
    dump("dare.json", dict(
        convention="P = phi P phi^T - phi P h^T (h P h^T + r)^-1 h P phi^T + q "
                   "(scipy solve_discrete_are(phi^T, h^T, q, r)); K = P h^T (h P h^T + r)^-1",
        cases=dare_cases()))
    mm = model(motion_rw(JERK))
    dump("model.json", dict(
        states=["rate", "accel", "gyro", "accel channel"],
        sample_period_s=T, jerk_density_rad_s3_rt_hz=JERK,
        a=mat(mm["a"]), w=mat(mm["w"]), phi=mat(mm["phi"]), q=mat(mm["q"]), h=mat(mm["h"]),
        r=mat(mm["r"])))
    dump("filterpy.json", dict(cases=[
        dict(name="default platform x, 4 states", **filterpy_trace(model(motion_rw(JERK)), 2000, 1)),
        dict(name="default platform x, gyro only", **filterpy_trace(
            model(motion_rw(JERK), with_accel=False), 2000, 2)),
    ]))
    dump("metrics.json", dict(
        grid="trapezoid on numpy.geomspace(1e-5, 400, 200001) Hz",
        motion="M1: 0.01 (deg/s)^2/Hz, analog Butterworth HP2 0.5 Hz x LP4 20 Hz",
        los_bound_rad=los_bound()[0],
        los_bound_scipy_dare_rad=los_bound()[1],
        cases=metric_cases()))


if __name__ == "__main__":
    main()
