#!/usr/bin/env python3
"""Golden data for the tracking notches of the filter specs (`rpm:…`, `dyn-notch:…`).

Run from the repository root:

    python3 reference/filter_spec/make_notch_goldens.py

It writes `rpm_static.json` next to itself: for a few sample rates, specs and constant motor
frequencies, the input record and the output of the equivalent chain of static notches made
with scipy, `iirnotch` at every harmonic `h·f_m` (in gyroaid's order: motor by motor, the
harmonics ascending), cascaded with `sosfilt` from the steady state of the first sample
(`sosfilt_zi · x[0]`, as gyroaid starts its stages). A harmonic inside the fade band
(`min_hz … min_hz + 50 Hz`) is the notch blended with its input, `w·notch + (1 − w)·x`, whose
section is `(w·b + (1 − w)·a) / a`; a harmonic above `0.48 fs` is off (left out), as the core's
`rpm` module documents. Deterministic: numpy.random.default_rng with a fixed seed.
"""

import json
import sys
from pathlib import Path

import numpy as np
import scipy
import scipy.signal

OUT = Path(__file__).resolve().parent / "rpm_static.json"
FADE_HZ = 50.0
SEED = 20261217
N = 3000

CASES = [
    # (name, fs, harmonics, min_hz, q, motor frequencies Hz)
    ("quad_4k", 4000.0, 3, 100.0, 5.0, [170.0, 195.5, 230.0, 251.25]),
    ("fade_and_ceiling_1k", 1000.0, 3, 100.0, 5.0, [120.0, 180.0]),
    ("one_motor_8k_q3", 8000.0, 2, 80.0, 3.0, [333.0]),
]


def sections(fs, harmonics, min_hz, q, motors):
    rows, centres, weights = [], [], []
    for f in motors:
        for h in range(1, harmonics + 1):
            c = h * f
            if c > 0.48 * fs:
                continue  # off above 0.48 fs
            w = min(max((c - min_hz) / FADE_HZ, 0.0), 1.0)
            b, a = scipy.signal.iirnotch(c, q, fs=fs)
            rows.append(np.concatenate([w * b + (1.0 - w) * a, a]))
            centres.append(c)
            weights.append(w)
    return np.array(rows), centres, weights


def main():
    rng = np.random.default_rng(SEED)
    cases = []
    for name, fs, harmonics, min_hz, q, motors in CASES:
        sos, centres, weights = sections(fs, harmonics, min_hz, q, motors)
        t = np.arange(N) / fs
        x = 0.3 + 0.05 * rng.standard_normal(N)
        for c in centres:
            x += np.sin(2 * np.pi * c * t + rng.uniform(0, 2 * np.pi))
        zi = scipy.signal.sosfilt_zi(sos) * x[0]
        y, _ = scipy.signal.sosfilt(sos, x, zi=zi)
        cases.append(
            {
                "name": name,
                "sample_rate_hz": fs,
                "spec": f"rpm:{harmonics}:{min_hz:g}:{q:g}",
                "motor_hz": motors,
                "centres_hz": centres,
                "weights": weights,
                "input": x.tolist(),
                "output": y.tolist(),
            }
        )
    doc = {
        "tool": {
            "generator": "reference/filter_spec/make_notch_goldens.py",
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "rng": f"numpy.random.default_rng({SEED}) (PCG64)",
        },
        "cases": cases,
    }
    OUT.write_text(json.dumps(doc, allow_nan=False, separators=(",", ":")) + "\n")
    print(f"wrote {OUT}: {len(cases)} cases")


if __name__ == "__main__":
    main()
