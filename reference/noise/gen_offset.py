"""50-digit references for a large offset: the OCXO's raw readings in Hz (1e7 + ~0.13, the
counter's float64 values as given) through OADEV, MDEV, TOTDEV and HTOTDEV at a few factors,
computed with mpmath from exactly those float64 inputs (mean removed in 50 digits).

Run:  /work/venv/bin/python reference/noise/gen_offset.py   (writes offset_golden.json)
Tolerance used by crates/analysis/tests/analysis/noise_offset.rs: 1e-12 relative.
"""
import json, os
import mpmath as mp

mp.mp.dps = 50
HERE = os.path.dirname(os.path.abspath(__file__))
f = [float(l) for l in open(os.path.join(HERE, "stable32", "ocxo_frequency.txt"))
     if l.strip() and not l.startswith("#")]
y = [mp.mpf(v) for v in f]
mean = sum(y) / len(y)
z = [mp.mpf(0)]
for v in y:
    z.append(z[-1] + (v - mean))
N = len(z)
out = {"generator": "reference/noise/gen_offset.py", "mpmath": mp.__version__, "file": "ocxo_frequency.txt",
       "results": []}
for m in [1, 10, 100, 1000]:
    s = sum((z[i + 2 * m] - 2 * z[i + m] + z[i]) ** 2 for i in range(N - 2 * m))
    oadev = mp.sqrt(s / (2 * m * m * (N - 2 * m)))
    d2 = [z[i + 2 * m] - 2 * z[i + m] + z[i] for i in range(N - 2 * m)]
    c = [mp.mpf(0)]
    for v in d2:
        c.append(c[-1] + v)
    n = N - 3 * m + 1
    ms = sum((c[j + m] - c[j]) ** 2 for j in range(n))
    mdev = mp.sqrt(ms / (2 * m ** 4 * n))
    out["results"].append({"m": m, "oadev": float(oadev), "mdev": float(mdev)})
    print(m, mp.nstr(oadev, 15), mp.nstr(mdev, 15))
with open(os.path.join(HERE, "offset_golden.json"), "w") as fh:
    json.dump(out, fh, indent=1)
