#!/usr/bin/env python3
"""Golden reference data for the flight-controller filters of gyroaid-core.

Run from the repository root:

    python3 reference/core/make_fc_goldens.py

It writes, next to itself:

    notch.json   scipy.signal.iirnotch designs, freqz responses, group delays, lfilter outputs
    pt_n.json    Betaflight's PT2 and PT3 (cutoff-corrected PT1 cascades): gains, responses,
                 lfilter outputs checked against Betaflight's update loop

Deterministic (numpy.random.default_rng with fixed seeds); floats round-trip exactly, no NaN.
See README.md for the schema and the tolerances.
"""

import json
import math
import sys
from pathlib import Path

import mpmath
import numpy as np
import scipy
import scipy.optimize
import scipy.signal

OUT_DIR = Path(__file__).resolve().parent
TOOL = {
    "generator": "reference/core/make_fc_goldens.py",
    "python": sys.version.split()[0],
    "numpy": np.__version__,
    "scipy": scipy.__version__,
    "mpmath": mpmath.__version__,
    "rng": "numpy.random.default_rng (PCG64)",
}
SEED_NOTCH_INPUT = 20260101
SEED_PTN_INPUT = 20260102
# Betaflight's literals (filter.c), for the record: the test uses the exact f64 values.
BETAFLIGHT_CORRECTION = {2: 1.553773974, 3: 1.961459177}


def write_json(name, obj):
    path = OUT_DIR / name
    text = json.dumps(obj, allow_nan=False, separators=(",", ":"))
    path.write_text(text + "\n")
    print(f"wrote {path.relative_to(OUT_DIR.parent.parent)}: {len(text) / 1e6:.2f} MB")


def grid(fs, extra):
    f = np.geomspace(fs * 1e-4, 0.98 * fs / 2, 40)
    return np.unique(np.concatenate([f, np.asarray(extra, dtype=float)]))


def group_delay_exact(b, a, freqs_hz, fs):
    """Re(u B'(u)/B(u)) − Re(u A'(u)/A(u)) at u = exp(−jw), in 40-digit arithmetic (scipy's
    group_delay loses up to ~1e-7 relative next to poles near the unit circle)."""
    mpmath.mp.dps = 40
    out = []
    for f in freqs_hz:
        w = 2 * mpmath.pi * mpmath.mpf(float(f)) / fs
        u = mpmath.e ** (-1j * w)

        def term(c):
            c = [mpmath.mpf(float(v)) for v in c]
            p = sum(ci * u ** i for i, ci in enumerate(c))
            dp = sum(i * ci * u ** i for i, ci in enumerate(c))
            return mpmath.re(dp / p)

        out.append(float(term(b) - term(a)))
    return out


def minus_3db_edges(b, a, fs, lo, hi):
    def excess(f):
        _, h = scipy.signal.freqz(b, a, worN=[f], fs=fs)
        return abs(h[0]) ** 2 - 0.5

    return scipy.optimize.brentq(excess, lo, hi, xtol=1e-14, rtol=1e-15)


def notch():
    x = np.random.default_rng(SEED_NOTCH_INPUT).standard_normal(3000) + 1.0
    cases = []
    for centre, bw, fs in [(220.0, 40.0, 8000.0), (220.0, 40.0, 1000.0), (50.0, 5.0, 800.0),
                           (150.0, 100.0, 1000.0), (1900.0, 300.0, 4000.0), (0.5, 0.1, 100.0),
                           (300.0, 250.0, 1000.0)]:
        q = centre / bw
        b, a = scipy.signal.iirnotch(centre, q, fs=fs)
        lower = minus_3db_edges(b, a, fs, 1e-9 * fs, centre * (1 - 1e-12))
        upper = minus_3db_edges(b, a, fs, centre * (1 + 1e-12), fs / 2 * (1 - 1e-12))
        freqs = grid(fs, [centre, lower, upper])
        _, h = scipy.signal.freqz(b, a, worN=freqs, fs=fs)
        # The group delay is singular at the centre (a zero on the unit circle): leave it out.
        gd_freqs = freqs[np.abs(freqs - centre) > 1e-6 * centre]
        _, gd = scipy.signal.group_delay((b, a), w=gd_freqs, fs=fs)
        gd_exact = group_delay_exact(b, a, gd_freqs, fs)
        gd_rel = float(np.max(np.abs(gd - gd_exact) / np.abs(gd_exact)))
        cases.append({
            "centre_hz": centre, "bandwidth_hz": bw, "q": q, "sample_rate_hz": fs,
            "b": b.tolist(), "a": a.tolist(),
            "freqs_hz": freqs.tolist(), "h_re": h.real.tolist(), "h_im": h.imag.tolist(),
            "gain": np.abs(h).tolist(),
            "group_delay_freqs_hz": gd_freqs.tolist(), "group_delay_samples": gd.tolist(),
            "group_delay_samples_exact": gd_exact, "scipy_group_delay_max_rel": gd_rel,
            "edges_hz": [lower, upper],
            "output": scipy.signal.lfilter(b, a, x).tolist(),
        })
        print(f"notch {centre}/{bw} at {fs}: -3 dB edges {lower:.6f}, {upper:.6f}, "
              f"width {upper - lower:.9f} Hz, scipy group delay off by {gd_rel:.1e}")
    write_json("notch.json", {"tool": TOOL, "input": {"seed": SEED_NOTCH_INPUT,
               "description": "default_rng(seed).standard_normal(3000) + 1.0",
               "samples": x.tolist()}, "cases": cases})


def pt_n():
    x = np.random.default_rng(SEED_PTN_INPUT).standard_normal(3000) + 1.0
    cases = []
    for order in (2, 3):
        correction = 1.0 / math.sqrt(2.0 ** (1.0 / order) - 1.0)
        assert abs(correction - BETAFLIGHT_CORRECTION[order]) < 1e-9
        for cutoff, fs in [(100.0, 8000.0), (250.0, 4000.0), (50.0, 800.0), (5.0, 100.0)]:
            omega = 2 * math.pi * cutoff * correction / fs
            k = omega / (omega + 1.0)
            b = np.array([k ** order])
            a = np.array([1.0])
            for _ in range(order):
                a = np.polymul(a, [1.0, -(1.0 - k)])
            # Betaflight's update loop, stage by stage.
            state = [0.0] * order
            loop = []
            for v in x:
                for i in range(order):
                    state[i] += k * (v - state[i])
                    v = state[i]
                loop.append(v)
            y = scipy.signal.lfilter(b, a, x)
            assert np.max(np.abs(y - np.array(loop))) < 1e-12
            freqs = grid(fs, [cutoff])
            _, h = scipy.signal.freqz(b, a, worN=freqs, fs=fs)
            _, gd = scipy.signal.group_delay((b, a), w=freqs, fs=fs)
            edge = minus_3db_edges(b, a, fs, 1e-6 * cutoff, 0.499 * fs)
            cases.append({
                "order": order, "cutoff_hz": cutoff, "sample_rate_hz": fs,
                "correction": correction, "k": k, "b": b.tolist(), "a": a.tolist(),
                "freqs_hz": freqs.tolist(), "h_re": h.real.tolist(), "h_im": h.imag.tolist(),
                "gain": np.abs(h).tolist(), "group_delay_samples": gd.tolist(),
                "minus_3db_hz": edge, "output": y.tolist(),
            })
            print(f"PT{order} {cutoff} Hz at {fs}: -3 dB at {edge:.4f} Hz")
    write_json("pt_n.json", {"tool": TOOL, "input": {"seed": SEED_PTN_INPUT,
               "description": "default_rng(seed).standard_normal(3000) + 1.0",
               "samples": x.tolist()}, "cases": cases})


def main():
    print("versions:", json.dumps(TOOL))
    notch()
    pt_n()


if __name__ == "__main__":
    main()
