"""Golden values from allantools for gyroaid's estimators beyond the classic five:
TDEV, TOTDEV, MTOTDEV, TTOTDEV, HTOTDEV, Theo1, TheoBR, TheoH, TIE rms and MTIE.

Run:  python3 reference/noise/gen_allan_more.py
Writes reference/noise/allan_more_golden.json. Records: PHASE.DAT (phase, 1001 points), the
OCXO (y = f/1e7 - 1, 19982 points; its first 2000 for the O(N m) estimators) read from
stable32/, and two seeded records stored as integer counts (value = offset + count * lsb, as in
gen_allan.py). TheoBR and TheoH are not in allantools 2024.06: they are formed here from
allantools' oadev and theo1 with NIST SP 1065 eqs. 31-32 (see allan/theo.rs):
  TheoBR(m) = Theo1(m) * mean_{i=0..k} OAVAR(9+3i)/Theo1(12+4i),  k = floor(0.1 N/3 - 3),
  TheoH = OADEV for m < 0.2 (N-1), TheoBR for even m with 0.75 m >= 0.2 (N-1).
allantools reports Theo1 at tau = m tau0; gyroaid at 0.75 m tau0 (the golden keeps m).

Tolerance used by crates/analysis/tests/noise_allan_more.rs: 1e-10 relative.
"""
import json
import os
import numpy as np
import allantools as at

HERE = os.path.dirname(os.path.abspath(__file__))
S32 = os.path.join(HERE, "stable32")


def column(name):
    vals = []
    with open(os.path.join(S32, name)) as fh:
        for line in fh:
            t = line.strip()
            if t and not t.startswith("#"):
                vals.append(float(t))
    return np.array(vals)


rng = np.random.default_rng(1065)
records = {}
raw = {}


def quantize(name, v, offset, lsb, rate, kind):
    counts = np.round((v - offset) / lsb).astype(np.int64)
    data = offset + counts.astype(np.float64) * lsb
    records[name] = (data, rate, kind)
    raw[name] = {"offset": offset, "lsb": lsb, "counts": [int(c) for c in counts],
                 "sample_rate_hz": rate, "data_type": kind}


phase_dat = column("PHASE.DAT")
records["phase_dat"] = (phase_dat, 1.0, "phase")
raw["phase_dat"] = {"file": "PHASE.DAT", "data_type": "phase", "sample_rate_hz": 1.0}
ocxo = column("ocxo_frequency.txt") / 1.0e7 - 1.0
records["ocxo"] = (ocxo, 1.0, "freq")
raw["ocxo"] = {"file": "ocxo_frequency.txt", "transform": "f/1e7 - 1", "data_type": "freq",
               "sample_rate_hz": 1.0}
records["ocxo2k"] = (ocxo[:2000], 1.0, "freq")
raw["ocxo2k"] = {"file": "ocxo_frequency.txt", "transform": "f/1e7 - 1, first 2000",
                 "data_type": "freq", "sample_rate_hz": 1.0}
# Random-walk plus white FM as phase at 10 Hz (x in s), with a frequency offset.
n = 1200
y = 1e-3 * rng.standard_normal(n - 1) + 1e-5 * np.cumsum(rng.standard_normal(n - 1)) + 2e-3
x = np.concatenate([[0.0], np.cumsum(y)]) / 10.0
quantize("rw_phase", x, 0.0, 1e-9, 10.0, "phase")
# A gyro-like rate at 100 Hz: bias 0.4, white, a slow random walk (units of the data).
n = 3000
g = 0.4 + 0.35 * rng.standard_normal(n) + 2e-3 * np.cumsum(rng.standard_normal(n))
quantize("gyro", g, 0.4, 1e-5, 100.0, "freq")

BASE_MS = [1, 2, 3, 4, 5, 7, 10, 16, 33, 64, 100, 128, 256, 333, 500, 1000, 1024, 4096, 6000]


def theo1_var(data, rate, kind, m):
    t, d, e, ns = at.theo1(data, rate=rate, data_type=kind, taus=[m / rate])
    assert len(t) == 1 and int(round(t[0] * rate)) == m
    return d[0] ** 2


def oavar(data, rate, kind, m):
    t, d, e, ns = at.oadev(data, rate=rate, data_type=kind, taus=[m / rate])
    return d[0] ** 2


def theobr(data, rate, kind, ms, n_phase):
    k = int(np.floor(0.1 * n_phase / 3.0 - 3.0))
    ratio = np.mean([oavar(data, rate, kind, 9 + 3 * i) / theo1_var(data, rate, kind, 12 + 4 * i)
                     for i in range(k + 1)])
    return [float(np.sqrt(ratio * theo1_var(data, rate, kind, m))) for m in ms], ratio


out = {"generator": "reference/noise/gen_allan_more.py", "allantools": at.__version__,
       "numpy": np.__version__, "records": raw, "results": []}


def emit(name, est, ms, dev, ns=None, extra=None):
    row = {"record": name, "estimator": est, "m": [int(m) for m in ms],
           "deviation": [float(v) for v in dev]}
    if ns is not None:
        row["n"] = [int(v) for v in ns]
    if extra:
        row.update(extra)
    out["results"].append(row)
    print(f"{name:10s} {est:8s} {len(ms):3d} factors")


plan = {
    "phase_dat": ["tdev", "totdev", "mtotdev", "ttotdev", "htotdev", "theo1", "theobr", "theoh",
                  "tierms", "mtie"],
    "ocxo": ["tdev", "totdev", "tierms", "mtie"],
    "ocxo2k": ["mtotdev", "ttotdev", "htotdev", "theo1", "theobr", "theoh"],
    "rw_phase": ["tdev", "totdev", "mtotdev", "ttotdev", "htotdev", "theo1", "theobr", "theoh",
                 "tierms", "mtie"],
    "gyro": ["tdev", "totdev", "mtotdev", "htotdev", "theo1", "tierms", "mtie"],
}
import sys as _sys
for name, ests in ([] if "--mp-only" in _sys.argv else plan.items()):
    data, rate, kind = records[name]
    n_phase = len(data) + (1 if kind == "freq" else 0)
    n_freq = n_phase - 1
    for est in ests:
        if est in ("tdev",):
            ms = [m for m in BASE_MS if m <= (n_phase - 1) // 3] + [(n_phase - 1) // 3]
        elif est == "totdev":
            ms = [m for m in BASE_MS if m <= n_phase - 1] + [(n_phase - 1) // 2, n_phase - 1]
        elif est in ("mtotdev", "ttotdev"):
            ms = [m for m in BASE_MS if 3 * m <= n_phase - 1 and m <= 500] + [(n_phase - 1) // 3]
        elif est == "htotdev":
            ms = [m for m in BASE_MS if 3 * m <= n_freq - 1 and m <= 500] + [(n_freq - 1) // 3]
        elif est in ("tierms", "mtie"):
            ms = [m for m in BASE_MS if m <= n_phase - 2] + [n_phase - 2]
        else:
            ms = [2, 4, 10, 16, 36, 64, 100, 256, 500, 1000]
            ms = [m for m in ms if m <= n_phase - 1]
            ms.append((n_phase - 1) // 2 * 2)
        ms = sorted(set(ms))
        if est in ("tdev", "totdev", "mtotdev", "ttotdev", "htotdev", "theo1", "tierms", "mtie"):
            fn = getattr(at, est)
            t, dev, err, ns = fn(data, rate=rate, data_type=kind, taus=[m / rate for m in ms])
            got_ms = [int(round(v * rate)) for v in t]
            assert got_ms == ms, (name, est, ms, got_ms)
            emit(name, est, ms, dev, ns)
        elif est == "theobr":
            dev, ratio = theobr(data, rate, kind, ms, n_phase)
            emit(name, est, ms, dev, extra={"bias_ratio": float(ratio)})
        elif est == "theoh":
            switch = 0.2 * (n_phase - 1)
            avar_ms = [m for m in BASE_MS if m < switch]
            theo_ms = sorted(set(m for m in [2 * int(np.ceil(switch / 0.75 / 2)), 400, 600,
                                              1000, (n_phase - 1) // 2 * 2]
                                 if m % 2 == 0 and 0.75 * m >= switch and m <= n_phase - 1))
            t, d, e, ns = at.oadev(data, rate=rate, data_type=kind,
                                   taus=[m / rate for m in avar_ms])
            tb, ratio = theobr(data, rate, kind, theo_ms, n_phase)
            emit(name, est, avar_ms + theo_ms, list(d) + tb)

def add_mp_references(out):
    """TIE rms and MTIE at the largest factors rest on a few differences of the integrated
    phase, where allantools' plain cumsum loses digits: every TIE/MTIE row also gets a 50-digit
    mpmath value (`mp_deviation`) from the same float64 inputs."""
    import mpmath as mp
    mp.mp.dps = 50
    for row in out["results"]:
        if row["estimator"] not in ("tierms", "mtie"):
            continue
        data, rate, kind = records[row["record"]]
        v = [mp.mpf(float(d)) for d in data]
        if kind == "freq":
            mean = sum(v) / len(v)
            x = [mp.mpf(0)]
            for d in v:
                x.append(x[-1] + (d - mean) / rate)
        else:
            x = v
        vals = []
        for m in row["m"]:
            n = len(x) - m
            if row["estimator"] == "tierms":
                vals.append(float(mp.sqrt(sum((x[i + m] - x[i]) ** 2 for i in range(n)) / n)))
            else:
                vals.append(float(max(max(x[i:i + m + 1]) - min(x[i:i + m + 1])
                                      for i in range(n)) if m < 64 else mtie_mp(x, m)))
        row["mp_deviation"] = vals
        worst = max(abs(a / b - 1.0) for a, b in zip(row["deviation"], vals))
        print(f"{row['record']:10s} {row['estimator']:8s} allantools vs mpmath {worst:.2e}")


def mtie_mp(x, m):
    # Sliding extrema with deques (exact comparisons of the mp values).
    from collections import deque
    qmax, qmin, best = deque(), deque(), None
    for k, v in enumerate(x):
        while qmax and x[qmax[-1]] <= v:
            qmax.pop()
        qmax.append(k)
        while qmin and x[qmin[-1]] >= v:
            qmin.pop()
        qmin.append(k)
        if qmax[0] <= k - m - 1:
            qmax.popleft()
        if qmin[0] <= k - m - 1:
            qmin.popleft()
        if k >= m:
            d = x[qmax[0]] - x[qmin[0]]
            best = d if best is None or d > best else best
    return best


import sys
path = os.path.join(HERE, "allan_more_golden.json")
if "--mp-only" in sys.argv:
    # Add the mpmath references to an existing golden without rerunning allantools.
    with open(path) as fh:
        out = json.load(fh)
add_mp_references(out)
with open(path, "w") as fh:
    json.dump(out, fh)
