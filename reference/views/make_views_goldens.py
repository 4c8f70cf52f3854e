#!/usr/bin/env python3
"""Golden reference data for the views of gyroaid-analysis (spectrogram, throttle map).

Run from the repository root:

    python3 reference/views/make_views_goldens.py

It writes spectrogram.json next to itself. Deterministic (numpy.random.default_rng, fixed seed);
floats round-trip exactly, missing values are null. See README.md.
"""

import json
import sys
from pathlib import Path

import numpy as np
import scipy
import scipy.signal

OUT_DIR = Path(__file__).resolve().parent
TOOL = {
    "generator": "reference/views/make_views_goldens.py",
    "python": sys.version.split()[0],
    "numpy": np.__version__,
    "scipy": scipy.__version__,
    "rng": "numpy.random.default_rng (PCG64)",
}
SEED = 20260115
FS = 1000.0
N = 5000


def signal():
    rng = np.random.default_rng(SEED)
    t = np.arange(N) / FS
    # A chirp from 50 to 400 Hz (a motor spinning up), a fixed 120 Hz line, white noise.
    x = (np.sin(2 * np.pi * (50 * t + 0.5 * 70 * t ** 2)) + 0.3 * np.sin(2 * np.pi * 120 * t)
         + 0.05 * rng.standard_normal(N) + 0.2)
    throttle = 10.0 + 80.0 * t / t[-1] + 3.0 * np.sin(2 * np.pi * 0.7 * t)
    return x, throttle


def throttle_map(f, t_idx_start, nperseg, sxx, throttle, bins, lo, hi):
    """Mean PSD per throttle bin, the bins equal in [lo, hi]: independent numpy binning."""
    power = np.zeros((bins, len(f)))
    count = np.zeros(bins, dtype=int)
    left = 0
    for k, s in enumerate(t_idx_start):
        m = throttle[s:s + nperseg].mean()
        if m < lo or m > hi:
            left += 1
            continue
        b = min(int((m - lo) / (hi - lo) * bins), bins - 1)
        power[b] += sxx[:, k]
        count[b] += 1
    out = [[None] * len(f) if count[b] == 0 else (power[b] / count[b]).tolist()
           for b in range(bins)]
    return out, count.tolist(), left


def main():
    x, throttle = signal()
    cases = []
    for name, kw in [
        ("defaults", {}),
        ("hann-128-64-nfft256-linear", dict(window="hann", nperseg=128, noverlap=64, nfft=256,
                                            detrend="linear")),
        ("tukey0.5-101-spectrum", dict(window=("tukey", 0.5), nperseg=101, noverlap=20,
                                       scaling="spectrum")),
    ]:
        f, t, sxx = scipy.signal.spectrogram(x, fs=FS, **kw)
        nperseg = kw.get("nperseg", 256)
        noverlap = kw.get("noverlap", nperseg // 8)
        starts = [k * (nperseg - noverlap) for k in range(len(t))]
        case = {"name": name, "kwargs": {k: list(v) if isinstance(v, tuple) else v
                                         for k, v in kw.items()},
                "frequency_hz": f.tolist(), "time_s": t.tolist(),
                "power_time_major": sxx.T.ravel().tolist()}
        if name == "defaults":
            pm, count, left = throttle_map(f, starts, nperseg, sxx, throttle, 8, 20.0, 80.0)
            case["throttle_map"] = {"bins": 8, "throttle_min": 20.0, "throttle_max": 80.0,
                                    "power": pm, "segments": count, "left_out": left}
        cases.append(case)
        print(f"{name}: {len(f)} frequencies x {len(t)} segments")
    text = json.dumps({"tool": TOOL, "sample_rate_hz": FS, "input": x.tolist(),
                       "throttle": throttle.tolist(), "cases": cases},
                      allow_nan=False, separators=(",", ":"))
    (OUT_DIR / "spectrogram.json").write_text(text + "\n")
    print(f"wrote spectrogram.json: {len(text) / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
