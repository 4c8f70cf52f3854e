"""50-digit references for a large offset: the OCXO's raw readings in Hz (1e7 + ~0.13, the
counter's float64 values as given) through OADEV, MDEV, ADEV, HDEV, OHDEV, TOTDEV and TIE rms
at a few factors; and PHASE.DAT (phase data) shifted by 10⁶ s (the float64 sums 10⁶ + x) through
OADEV, MDEV, TOTDEV and TIE rms. All computed with mpmath from exactly those float64 inputs (the
mean removed in 50 digits, so nothing here depends on float64 cancellation).

Run:  python3 reference/noise/gen_offset.py   (writes offset_golden.json)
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
# Phase in samples (tau0 = 1 s): N + 1 points of the N readings.
z = [mp.mpf(0)]
for v in y:
    z.append(z[-1] + (v - mean))
N = len(z)


def second(zz, i, m):
    return zz[i + 2 * m] - 2 * zz[i + m] + zz[i]


def third(zz, i, m):
    return zz[i + 3 * m] - 3 * zz[i + 2 * m] + 3 * zz[i + m] - zz[i]


def totdev(z, m):
    # SP 1065 eq. 25: odd reflection of the phase at both ends, N - 2 terms.
    N = len(z)
    last = N - 1

    def ext(k):
        if k < 0:
            return 2 * z[0] - z[-k]
        if k > last:
            return 2 * z[last] - z[2 * last - k]
        return z[k]

    s = sum((ext(i - m) - 2 * z[i] + ext(i + m)) ** 2 for i in range(1, N - 1))
    return mp.sqrt(s / (2 * m * m * (N - 2)))


out = {"generator": "reference/noise/gen_offset.py", "mpmath": mp.__version__, "file": "ocxo_frequency.txt",
       "results": []}
for m in [1, 10, 100, 1000]:
    s = sum(second(z, i, m) ** 2 for i in range(N - 2 * m))
    oadev = mp.sqrt(s / (2 * m * m * (N - 2 * m)))
    d2 = [second(z, i, m) for i in range(N - 2 * m)]
    c = [mp.mpf(0)]
    for v in d2:
        c.append(c[-1] + v)
    n = N - 3 * m + 1
    ms = sum((c[j + m] - c[j]) ** 2 for j in range(n))
    mdev = mp.sqrt(ms / (2 * m ** 4 * n))
    zz = z[::m]
    a = [second(zz, i, 1) ** 2 for i in range(len(zz) - 2)]
    adev = mp.sqrt(sum(a) / (2 * m * m * len(a)))
    h = [third(zz, i, 1) ** 2 for i in range(len(zz) - 3)]
    hdev = mp.sqrt(sum(h) / (6 * m * m * len(h)))
    oh = [third(z, i, m) ** 2 for i in range(N - 3 * m)]
    ohdev = mp.sqrt(sum(oh) / (6 * m * m * len(oh)))
    tie = [(z[i + m] - z[i]) ** 2 for i in range(N - m)]
    tierms = mp.sqrt(sum(tie) / len(tie))
    row = {"m": m, "oadev": oadev, "mdev": mdev, "adev": adev, "hdev": hdev, "ohdev": ohdev,
           "totdev": totdev(z, m), "tierms": tierms}
    out["results"].append({k: (v if k == "m" else float(v)) for k, v in row.items()})
    print(m, *(f"{k} {mp.nstr(v, 15)}" for k, v in row.items() if k != "m"))

# PHASE.DAT + 1e6 (s), tau0 = 1 s: phase data with a large offset.
ph = [float(l) for l in open(os.path.join(HERE, "stable32", "PHASE.DAT"))
      if l.strip() and not l.lstrip().startswith("#")]
xs = [1e6 + v for v in ph]
x = [mp.mpf(v) for v in xs]
out["phase_offset"] = {"file": "PHASE.DAT", "offset": 1e6, "results": []}
P = len(x)
for m in [1, 10, 100]:
    d2 = [second(x, i, m) for i in range(P - 2 * m)]
    oadev = mp.sqrt(sum(v * v for v in d2) / (2 * m * m * len(d2)))
    c = [mp.mpf(0)]
    for v in d2:
        c.append(c[-1] + v)
    n = P - 3 * m + 1
    mdev = mp.sqrt(sum((c[j + m] - c[j]) ** 2 for j in range(n)) / (2 * m ** 4 * n))
    tie = [(x[i + m] - x[i]) ** 2 for i in range(P - m)]
    row = {"m": m, "oadev": oadev, "mdev": mdev, "totdev": totdev(x, m),
           "tierms": mp.sqrt(sum(tie) / len(tie))}
    out["phase_offset"]["results"].append({k: (v if k == "m" else float(v)) for k, v in row.items()})
    print("phase", m, *(f"{k} {mp.nstr(v, 15)}" for k, v in row.items() if k != "m"))
with open(os.path.join(HERE, "offset_golden.json"), "w") as fh:
    json.dump(out, fh, indent=1)
