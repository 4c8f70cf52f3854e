#!/usr/bin/env python3
"""Golden reference data for gyroaid-core, made with scipy and filterpy.

Run from the repository root:

    python3 reference/core/make_core_goldens.py

It writes, next to itself:

    butterworth.json                  Butterworth designs (scipy.signal.butter, sos) and responses
    butterworth_sosfilt_lowpass.json  scipy.signal.sosfilt outputs of the low-pass designs
    butterworth_sosfilt_highpass.json scipy.signal.sosfilt outputs of the high-pass designs
    pt1.json                          Betaflight-style PT1 low-pass: gain, response, lfilter output
    kalman.json                       scalar rate Kalman filter (filterpy), four cases
    bias_kalman.json                  two-state [rate, alpha bias] Kalman filter (filterpy)

Everything is deterministic: numpy.random.default_rng with the fixed seeds below. The JSON holds
floats written by Python's json (repr, round-trip exact); missing values are null, never NaN
(json.dump(allow_nan=False) enforces it). See README.md for the schema and the conventions.
"""

import json
import math
import sys
import warnings
from pathlib import Path

import filterpy
import numpy as np
import scipy
import scipy.linalg
import scipy.signal
from filterpy.kalman import KalmanFilter

OUT_DIR = Path(__file__).resolve().parent

TOOL = {
    "generator": "reference/core/make_core_goldens.py",
    "python": sys.version.split()[0],
    "numpy": np.__version__,
    "scipy": scipy.__version__,
    "filterpy": filterpy.__version__,
    "rng": "numpy.random.default_rng (PCG64)",
}

SEED_BUTTERWORTH_INPUT = 20110101
SEED_PT1_INPUT = 20110102
SEED_KALMAN = {"a": 20110201, "b": 20110202, "c": 20110203, "d": 20110204}
SEED_BIAS_KALMAN = 20110301

G_M_S2 = 9.80665
DEG = math.pi / 180.0


def write_json(name, obj):
    path = OUT_DIR / name
    text = json.dumps(obj, allow_nan=False, separators=(",", ":"))
    path.write_text(text + "\n")
    print(f"wrote {path.relative_to(OUT_DIR.parent.parent)}: {len(text) / 1e6:.2f} MB")


def frequency_grid(sample_rate_hz, cutoff_hz):
    """40 log-spaced frequencies from fs*1e-4 to 0.98*fs/2, plus the cutoff, sorted."""
    freqs = np.geomspace(sample_rate_hz * 1e-4, 0.98 * sample_rate_hz / 2.0, 40)
    freqs = np.unique(np.append(freqs, float(cutoff_hz)))
    assert freqs.size == 41 and freqs[0] > 0 and freqs[-1] < sample_rate_hz / 2
    return freqs


# --------------------------------------------------------------------------------------------
# Accurate evaluation of one second-order section, independent of scipy's freqz.
#
# With u = exp(-j w), write u = 1 + d, d = exp(-j w) - 1 = -2 sin^2(w/2) - j sin(w) (no
# cancellation). B(u) = b0 + b1 u + b2 u^2 = s0 + s1 d + s2 d^2 with s0 = b0+b1+b2,
# s1 = b1+2 b2, s2 = b2, evaluated in numpy.longdouble (x86-64: 64-bit mantissa). This avoids
# the cancellation of the direct form near a zero at z = 1 (high-pass at low frequency), where
# freqz loses about eps/w^2 relative accuracy.
# Group delay (samples) of B/A: tau = Re(u B'(u)/B(u)) - Re(u A'(u)/A(u)), with
# u B'(u) = b1 u + 2 b2 u^2 = (b1+2b2) + (b1+4b2) d + 2 b2 d^2.
# --------------------------------------------------------------------------------------------
LD = np.longdouble


def _poly_delta(c0, c1, c2, d):
    s0 = LD(c0) + LD(c1) + LD(c2)
    s1 = LD(c1) + 2 * LD(c2)
    s2 = LD(c2)
    return s0 + s1 * d + s2 * d * d


def _upoly_prime_delta(c1, c2, d):
    t0 = LD(c1) + 2 * LD(c2)
    t1 = LD(c1) + 4 * LD(c2)
    t2 = 2 * LD(c2)
    return t0 + t1 * d + t2 * d * d


def _delta(freqs_hz, sample_rate_hz):
    w = 2 * LD(np.pi) * np.asarray(freqs_hz, dtype=LD) / LD(sample_rate_hz)
    half = np.sin(w / 2)
    return -2 * half * half - 1j * np.sin(w)  # complex longdouble (clongdouble)


def section_response_accurate(row, freqs_hz, sample_rate_hz):
    b0, b1, b2, a0, a1, a2 = row
    assert a0 == 1.0
    d = _delta(freqs_hz, sample_rate_hz).astype(np.clongdouble)
    return _poly_delta(b0, b1, b2, d) / _poly_delta(a0, a1, a2, d)


def section_group_delay_accurate(row, freqs_hz, sample_rate_hz):
    b0, b1, b2, a0, a1, a2 = row
    d = _delta(freqs_hz, sample_rate_hz).astype(np.clongdouble)
    num = _upoly_prime_delta(b1, b2, d) / _poly_delta(b0, b1, b2, d)
    den = _upoly_prime_delta(a1, a2, d) / _poly_delta(a0, a1, a2, d)
    return np.real(num) - np.real(den)


def section_dc_zero_count(row):
    """Number of zeros of b0 + b1 u + b2 u^2 at u = 1 (exact in these designs)."""
    b0, b1, b2 = row[:3]
    count = 0
    if b0 + b1 + b2 == 0.0:
        count = 1
        # Deflate: b0 + b1 u + b2 u^2 = (1 - u)(c0 + c1 u) with c0 = b0, c1 = -b2.
        if b2 != 0.0 and b0 - b2 == 0.0:  # c0 + c1 = 0 -> second zero at u = 1
            count = 2
    return count


def continuous_phase(sos, freqs_hz, sample_rate_hz, btype):
    """Continuous phase (rad) of the cascade at freqs_hz.

    For each section, evaluate its response on a dense grid from (almost) 0 Hz up to the
    largest requested frequency, np.unwrap along the grid, and sum the sections. The start of
    each section's unwrapped phase is pinned to its known limit at f -> 0+: 0 for a section with
    no zero at z = 1 (its DC value is real and positive), and +m*pi/2 for a section with m zeros
    at z = 1 (each factor (1 - z^-1) has phase pi/2 - w/2). The total is thus 0 at f -> 0 for
    low-pass and +order*pi/2 at f -> 0+ for high-pass (the analog prototype's s^n / B(s)).
    """
    fmax = float(np.max(freqs_hz))
    dense = np.concatenate(
        [
            np.geomspace(sample_rate_hz * 1e-9, sample_rate_hz * 1e-3, 2001),
            np.linspace(sample_rate_hz * 1e-3, fmax, 400001),
            np.asarray(freqs_hz, dtype=float),
        ]
    )
    dense = np.unique(dense[dense <= fmax])
    idx = np.searchsorted(dense, freqs_hz)
    assert np.all(dense[idx] == freqs_hz)
    total = np.zeros(len(freqs_hz))
    max_step = 0.0
    for row in sos:
        h = section_response_accurate(row, dense, sample_rate_hz).astype(np.complex128)
        ph = np.unwrap(np.angle(h))
        max_step = max(max_step, float(np.max(np.abs(np.diff(ph)))))
        limit = section_dc_zero_count(row) * np.pi / 2
        ph = ph + 2 * np.pi * np.round((limit - ph[0]) / (2 * np.pi))
        assert abs(ph[0] - limit) < 1e-3, (ph[0], limit)
        total += ph[idx]
    # The grid is dense enough: no step between neighbours comes near pi.
    assert max_step < 0.2, max_step
    return total


def continuous_phase_from_zpk(z, p, k, freqs_hz, sample_rate_hz):
    """Closed-form check: arg k + sum arg(1 - z_i u) - sum arg(1 - p_i u), u = exp(-jw).

    Every factor has a non-negative real part (|p| < 1; the zeros lie at +-1), so each principal
    angle is already continuous on (0, pi).
    """
    w = 2 * np.pi * np.asarray(freqs_hz) / sample_rate_hz
    u = np.exp(-1j * w)
    ph = np.full(w.shape, np.angle(k))
    for zi in z:
        ph += np.angle(1 - zi * u)
    for pi_ in p:
        ph -= np.angle(1 - pi_ * u)
    return ph


def cascade_df1_longdouble(sos, x):
    """Check for sosfilt: the same cascade as direct form I, in long double, from rest."""
    sig = np.asarray(x, dtype=LD)
    for row in sos:
        b0, b1, b2, _, a1, a2 = (LD(v) for v in row)
        y = np.empty_like(sig)
        x1 = x2 = y1 = y2 = LD(0)
        for i, xi in enumerate(sig):
            yi = b0 * xi + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2
            x2, x1, y2, y1 = x1, xi, y1, yi
            y[i] = yi
        sig = y
    return sig.astype(np.float64)


def rel_err(a, b):
    a = np.asarray(a)
    b = np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


def butterworth():
    rng = np.random.default_rng(SEED_BUTTERWORTH_INPUT)
    x = rng.standard_normal(3000) + 1.0
    design_cases = []
    outputs = {"lowpass": [], "highpass": []}
    worst = {}
    near_singular = []
    worst_sosfilt = (0.0, "")
    for btype in ["lowpass", "highpass"]:
        for order in range(1, 9):
            for cutoff_hz, fs in [(50, 800), (5, 1000), (300, 8000), (0.5, 100), (180, 400)]:
                sos = scipy.signal.butter(order, cutoff_hz, btype=btype, output="sos", fs=fs)
                z, p, k = scipy.signal.butter(order, cutoff_hz, btype=btype, output="zpk", fs=fs)
                freqs = frequency_grid(fs, cutoff_hz)
                _, h = scipy.signal.sosfreqz(sos, worN=freqs, fs=fs)
                h_exact = np.ones(freqs.shape, dtype=np.clongdouble)
                gd = np.zeros(freqs.shape)
                gd_exact = np.zeros(freqs.shape, dtype=LD)
                for row in sos:
                    b, a = row[:3], row[3:]
                    with warnings.catch_warnings(record=True) as caught:
                        warnings.simplefilter("always")
                        _, g = scipy.signal.group_delay((b, a), w=freqs, fs=fs)
                    if caught:
                        near_singular.append(f"{btype} n={order} fc={cutoff_hz} fs={fs}")
                    gd += g
                    gd_exact += section_group_delay_accurate(row, freqs, fs)
                    h_exact *= section_response_accurate(row, freqs, fs)
                h_exact = h_exact.astype(np.complex128)
                gd_exact = gd_exact.astype(np.float64)
                phase = continuous_phase(sos, freqs, fs, btype)
                phase_zpk = continuous_phase_from_zpk(z, p, k, freqs, fs)
                # Cross-checks (the zpk path is an independent design route: coefficients
                # rounded differently, so only ~1e-9 agreement is expected near sharp poles).
                assert np.max(np.abs(phase - phase_zpk)) < 1e-8, np.max(np.abs(phase - phase_zpk))
                assert np.max(np.abs(np.angle(h_exact * np.exp(-1j * phase)))) < 1e-12
                # Group delay from poles and zeros: tau = sum_p Re(p u/(1-p u)) - sum_z (same).
                u = np.exp(-2j * np.pi * freqs / fs)
                gd_zpk = sum(np.real(pk * u / (1 - pk * u)) for pk in p) - sum(
                    np.real(zk * u / (1 - zk * u)) for zk in z
                )
                assert rel_err(gd_zpk, gd_exact) < 1e-8, rel_err(gd_zpk, gd_exact)
                key = f"{btype} n={order} fc={cutoff_hz} fs={fs}"
                worst[key] = (rel_err(h, h_exact), rel_err(gd, gd_exact))
                case = {
                    "btype": btype,
                    "order": order,
                    "cutoff_hz": float(cutoff_hz),
                    "sample_rate_hz": float(fs),
                    "sos": sos.tolist(),
                    "freqs_hz": freqs.tolist(),
                    "h_re": h.real.tolist(),
                    "h_im": h.imag.tolist(),
                    "gain": np.abs(h).tolist(),
                    "h_re_accurate": h_exact.real.tolist(),
                    "h_im_accurate": h_exact.imag.tolist(),
                    "gain_accurate": np.abs(h_exact).tolist(),
                    "phase_rad": phase.tolist(),
                    "group_delay_samples": gd.tolist(),
                    "group_delay_s": (gd / fs).tolist(),
                    "group_delay_samples_accurate": gd_exact.tolist(),
                    "phase_delay_s": (-phase / (2 * np.pi * freqs)).tolist(),
                    "scipy_vs_accurate": {
                        "h_max_rel": rel_err(h, h_exact),
                        "group_delay_max_rel": rel_err(gd, gd_exact),
                    },
                    "zpk": {
                        "z_re": np.real(z).tolist(),
                        "z_im": np.imag(z).tolist(),
                        "p_re": np.real(p).tolist(),
                        "p_im": np.imag(p).tolist(),
                        "k": float(k),
                    },
                }
                design_cases.append(case)
                y = scipy.signal.sosfilt(sos, x)
                y_ref = cascade_df1_longdouble(sos, x)
                sosfilt_err = float(np.max(np.abs(y - y_ref)) / np.sqrt(np.mean(y_ref**2)))
                assert sosfilt_err < 1e-11, (key, sosfilt_err)
                worst_sosfilt = max(worst_sosfilt, (sosfilt_err, key))
                outputs[btype].append(
                    {
                        "btype": btype,
                        "order": order,
                        "cutoff_hz": float(cutoff_hz),
                        "sample_rate_hz": float(fs),
                        "sos": sos.tolist(),
                        "output": y.tolist(),
                    }
                )
    assert len(design_cases) == 80
    input_obj = {
        "seed": SEED_BUTTERWORTH_INPUT,
        "description": "default_rng(seed).standard_normal(3000) + 1.0, shared by every case",
        "samples": x.tolist(),
    }
    write_json(
        "butterworth.json", {"tool": TOOL, "input": input_obj, "cases": design_cases}
    )
    for btype in ["lowpass", "highpass"]:
        write_json(
            f"butterworth_sosfilt_{btype}.json",
            {"tool": TOOL, "input": input_obj, "cases": outputs[btype]},
        )
    print(f"scipy group_delay warned 'denominator extremely small' for {len(near_singular)} "
          f"sections ({len(set(near_singular))} designs); values kept as scipy returned them")
    print(f"sosfilt vs a long-double direct-form-I cascade: max |dy| / rms(y) = "
          f"{worst_sosfilt[0]:.3e} ({worst_sosfilt[1]})")
    # Report how far scipy's direct-form evaluation is from the accurate one.
    print("max relative error of scipy's sosfreqz h and group_delay vs the accurate evaluation:")
    for btype in ["lowpass", "highpass"]:
        items = [(k_, v) for k_, v in worst.items() if k_.startswith(btype)]
        hk, hv = max(items, key=lambda kv: kv[1][0])
        gk, gv = max(items, key=lambda kv: kv[1][1])
        print(f"  {btype}: h {hv[0]:.3e} ({hk}); group delay {gv[1]:.3e} ({gk})")


def pt1():
    rng = np.random.default_rng(SEED_PT1_INPUT)
    x = rng.standard_normal(3000) + 1.0
    cases = []
    for cutoff_hz, fs in [(50, 800), (100, 8000), (5, 100)]:
        dt_s = 1.0 / fs
        omega = 2.0 * math.pi * cutoff_hz * dt_s
        k = omega / (omega + 1.0)
        b = np.array([k])
        a = np.array([1.0, -(1.0 - k)])
        freqs = frequency_grid(fs, cutoff_hz)
        _, h = scipy.signal.freqz(b, a, worN=freqs, fs=fs)
        _, gd = scipy.signal.group_delay((b, a), w=freqs, fs=fs)
        # One pole inside the unit circle: Re(1 - (1-k) e^{-jw}) > 0, so the principal angle
        # is the continuous phase, 0 at DC.
        phase = np.angle(h)
        y = scipy.signal.lfilter(b, a, x)
        # Cross-check against the Betaflight update y += k (x - y) from y = 0.
        y_loop = np.empty_like(x)
        state = 0.0
        for i, xi in enumerate(x):
            state += k * (xi - state)
            y_loop[i] = state
        assert np.max(np.abs(y - y_loop)) < 1e-13
        # Group delay of one pole p = 1 - k: Re(p u / (1 - p u)), u = exp(-jw).
        u = np.exp(-2j * np.pi * freqs / fs)
        gd_pole = np.real((1 - k) * u / (1 - (1 - k) * u))
        assert rel_err(gd, gd_pole) < 1e-12, rel_err(gd, gd_pole)
        cases.append(
            {
                "cutoff_hz": float(cutoff_hz),
                "sample_rate_hz": float(fs),
                "dt_s": dt_s,
                "omega": omega,
                "k": k,
                "b": b.tolist(),
                "a": a.tolist(),
                "freqs_hz": freqs.tolist(),
                "h_re": h.real.tolist(),
                "h_im": h.imag.tolist(),
                "gain": np.abs(h).tolist(),
                "phase_rad": phase.tolist(),
                "group_delay_samples": gd.tolist(),
                "group_delay_s": (gd / fs).tolist(),
                "phase_delay_s": (-phase / (2 * np.pi * freqs)).tolist(),
                "output": y.tolist(),
            }
        )
    write_json(
        "pt1.json",
        {
            "tool": TOOL,
            "input": {
                "seed": SEED_PT1_INPUT,
                "description": "default_rng(seed).standard_normal(3000) + 1.0, shared by every case",
                "samples": x.tolist(),
            },
            "cases": cases,
        },
    )


def scalar_steady_state(q_step, r):
    p_prior = float(
        scipy.linalg.solve_discrete_are(a=[[1.0]], b=[[1.0]], q=[[q_step]], r=[[r]])[0][0]
    )
    gain = p_prior / (p_prior + r)
    closed = (q_step + math.sqrt(q_step * q_step + 4.0 * q_step * r)) / 2.0
    assert abs(p_prior - closed) <= 1e-9 * closed, (p_prior, closed)
    return {
        "P_prior": p_prior,
        "K": gain,
        "P_post": (1.0 - gain) * p_prior,
        "P_prior_closed_form": closed,
        "K_closed_form": closed / (closed + r),
    }


def run_kalman_case(name, description, seed, steps, t_s, r, q_alpha, q_step, amp, freq_hz, x0, p0,
                    missing_every=None):
    rng = np.random.default_rng(seed)
    k = np.arange(steps)
    t = k * t_s
    rate = amp * np.sin(2 * np.pi * freq_hz * t)
    alpha_true = amp * 2 * np.pi * freq_hz * np.cos(2 * np.pi * freq_hz * t)
    z = rate + rng.standard_normal(steps) * math.sqrt(r)
    alpha = alpha_true + rng.standard_normal(steps) * math.sqrt(q_alpha)
    z_list = z.tolist()
    if missing_every is not None:
        for i in range(steps):
            if i % missing_every == missing_every - 1:
                z_list[i] = None

    kf = KalmanFilter(dim_x=1, dim_z=1, dim_u=1)
    kf.F = np.array([[1.0]])
    kf.B = np.array([[t_s]])
    kf.H = np.array([[1.0]])
    kf.R = np.array([[r]])
    kf.Q = np.array([[q_step]])
    kf.x = np.array([[x0]])
    kf.P = np.array([[p0]])
    rec = {"x": [], "P": [], "K": [], "x_prior": [], "P_prior": []}
    for i in range(steps):
        kf.predict(u=np.array([[alpha[i]]]))
        rec["x_prior"].append(float(kf.x_prior[0, 0]))
        rec["P_prior"].append(float(kf.P_prior[0, 0]))
        if z_list[i] is None:
            kf.update(None)
            gain = 0.0  # no update: x = x_prior, P = P_prior (filterpy leaves kf.K stale)
        else:
            kf.update(z_list[i])
            gain = float(kf.K[0, 0])
        rec["x"].append(float(kf.x[0, 0]))
        rec["P"].append(float(kf.P[0, 0]))
        rec["K"].append(gain)
    # Independent scalar recursion (docs/design.md eqs.; Joseph form as filterpy's update).
    xs, ps = x0, p0
    for i in range(steps):
        xs, ps = xs + t_s * alpha[i], ps + q_step
        if z_list[i] is not None:
            g = ps / (ps + r)
            xs = xs + g * (z_list[i] - xs)
            ps = (1 - g) ** 2 * ps + g * g * r
        assert abs(xs - rec["x"][i]) <= 1e-12 * max(abs(xs), 1e-3 * amp)
        assert abs(ps - rec["P"][i]) <= 1e-12 * ps
    ss = scalar_steady_state(q_step, r)
    if missing_every is None:
        assert abs(rec["K"][-1] - ss["K"]) < 1e-9 * max(ss["K"], 1e-300) or steps < 50
    return {
        "name": name,
        "description": description,
        "seed": seed,
        "steps": steps,
        "T_s": t_s,
        "sample_rate_hz": 1.0 / t_s,
        "R": r,
        "Q": q_alpha,
        "q_step": q_step,
        "x0": x0,
        "P0": p0,
        "sine_amplitude": amp,
        "sine_freq_hz": freq_hz,
        "missing_every": missing_every,
        "t_s": t.tolist(),
        "rate_true": rate.tolist(),
        "alpha_true": alpha_true.tolist(),
        "z": z_list,
        "alpha": alpha.tolist(),
        **rec,
        "steady_state": ss,
    }


def physical_noise(fs):
    r = (0.005 * DEG) ** 2 * (fs / 2.0)  # (rad/s)^2 per sample: N_g^2 * fs/2
    q_alpha = 2.0 * (300e-6 * G_M_S2) ** 2 / 0.1**2  # (rad/s^2)^2: two accelerometers, L = 0.1 m
    return r, q_alpha


def kalman():
    fs = 800.0
    t_s = 1.0 / fs
    r, q_alpha = physical_noise(fs)
    cases = [
        run_kalman_case(
            "physical",
            "SI units: R = (0.005 deg/s/rtHz)^2 * fs/2, Q = 2 (300 ug)^2 / (0.1 m)^2, "
            "q_step = T^2 Q; 2 Hz sine of 1 deg/s",
            SEED_KALMAN["a"], 2000, t_s, r, q_alpha, t_s**2 * q_alpha, 1.0 * DEG, 2.0, 0.0, 1e-2),
        run_kalman_case(
            "paper-literal",
            "raw units: T = 0.00125, R = 35, Q = 0.3, q_step = Q (Gamma = 1); 2 Hz sine of 100",
            SEED_KALMAN["b"], 2000, 0.00125, 35.0, 0.3, 0.3, 100.0, 2.0, 0.0, 35.0),
        run_kalman_case(
            "physical-15hz-x0",
            "as physical, 15 Hz sine, x0 = 0.3, P0 = 1e-6",
            SEED_KALMAN["c"], 2000, t_s, r, q_alpha, t_s**2 * q_alpha, 1.0 * DEG, 15.0, 0.3, 1e-6),
        run_kalman_case(
            "physical-missing",
            "as physical, every 97th gyro sample missing (z null at indices 96, 193, ...): "
            "filterpy update(None)",
            SEED_KALMAN["d"], 2000, t_s, r, q_alpha, t_s**2 * q_alpha, 1.0 * DEG, 2.0, 0.0, 1e-2,
            missing_every=97),
    ]
    write_json("kalman.json", {"tool": TOOL, "cases": cases})
    for c in cases:
        print(f"  kalman {c['name']}: steady K = {c['steady_state']['K']:.6e}, "
              f"P_prior = {c['steady_state']['P_prior']:.6e}")


def bias_kalman():
    fs = 800.0
    t_s = 1.0 / fs
    steps = 3000
    r, q_alpha = physical_noise(fs)
    q_bias = (1e-3) ** 2
    bias = 2.8 * DEG
    amp = 1.0 * DEG
    freq_hz = 2.0
    rng = np.random.default_rng(SEED_BIAS_KALMAN)
    t = np.arange(steps) * t_s
    rate = amp * np.sin(2 * np.pi * freq_hz * t)
    alpha_true = amp * 2 * np.pi * freq_hz * np.cos(2 * np.pi * freq_hz * t)
    z = rate + rng.standard_normal(steps) * math.sqrt(r)
    alpha = alpha_true + bias + rng.standard_normal(steps) * math.sqrt(q_alpha)

    f = np.array([[1.0, -t_s], [0.0, 1.0]])
    b = np.array([[t_s], [0.0]])
    h = np.array([[1.0, 0.0]])
    q = np.diag([t_s**2 * q_alpha, q_bias])
    kf = KalmanFilter(dim_x=2, dim_z=1, dim_u=1)
    kf.F = f
    kf.B = b
    kf.H = h
    kf.R = np.array([[r]])
    kf.Q = q
    kf.x = np.zeros((2, 1))
    kf.P = np.diag([1e-2, 1.0])
    rec = {"x": [], "P": [], "K": [], "x_prior": [], "P_prior": []}
    for i in range(steps):
        kf.predict(u=np.array([[alpha[i]]]))
        rec["x_prior"].append(kf.x_prior[:, 0].tolist())
        rec["P_prior"].append(kf.P_prior.tolist())
        kf.update(z[i])
        rec["x"].append(kf.x[:, 0].tolist())
        rec["P"].append(kf.P.tolist())
        rec["K"].append(kf.K[:, 0].tolist())
    p_prior = scipy.linalg.solve_discrete_are(a=f.T, b=h.T, q=q, r=np.array([[r]]))
    s = float((h @ p_prior @ h.T)[0, 0] + r)
    gain = (p_prior @ h.T / s)[:, 0]
    p_post = (np.eye(2) - np.outer(gain, h[0])) @ p_prior
    # The filter recursion converges to the DARE solution.
    assert np.max(np.abs(np.array(rec["K"][-1]) - gain) / np.abs(gain)) < 1e-6
    case = {
        "name": "bias-physical",
        "description": "state [rate rad/s, alpha bias rad/s^2]; 2 Hz sine of 1 deg/s; measured "
        "alpha = true + 2.8 deg/s^2 + N(0, Q); z = rate + N(0, R)",
        "seed": SEED_BIAS_KALMAN,
        "steps": steps,
        "T_s": t_s,
        "sample_rate_hz": fs,
        "R": r,
        "Q_alpha": q_alpha,
        "q_bias": q_bias,
        "alpha_bias": bias,
        "F": f.tolist(),
        "B": b.tolist(),
        "H": h.tolist(),
        "Q": q.tolist(),
        "x0": [0.0, 0.0],
        "P0": [[1e-2, 0.0], [0.0, 1.0]],
        "sine_amplitude": amp,
        "sine_freq_hz": freq_hz,
        "t_s": t.tolist(),
        "rate_true": rate.tolist(),
        "alpha_true": alpha_true.tolist(),
        "z": z.tolist(),
        "alpha": alpha.tolist(),
        **rec,
        "steady_state": {"P_prior": p_prior.tolist(), "K": gain.tolist(), "P_post": p_post.tolist()},
    }
    write_json("bias_kalman.json", {"tool": TOOL, "cases": [case]})
    print(f"  bias kalman steady K = {gain.tolist()}; final x = {rec['x'][-1]} "
          f"(true bias {bias:.6e})")


def main():
    print("versions:", json.dumps(TOOL))
    butterworth()
    pt1()
    kalman()
    bias_kalman()


if __name__ == "__main__":
    main()
