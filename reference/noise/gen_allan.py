"""Golden Allan-family deviations from allantools for gyroaid's allan module.

Run:  python3 reference/noise/gen_allan.py
Writes reference/noise/allan_golden.json with the seeded input records and, per record and
estimator, allantools' (taus, devs, ns) at explicit averaging factors. Every value is also
recomputed here with an independent numpy long-double implementation on the mean-removed data
(`check_rel` in the JSON is the worst relative difference between the two) so a golden that
allantools itself got wrong through cancellation would show up.

Tolerance used by crates/analysis/tests/analysis/noise_allan.rs: 1e-10 relative.
"""
import json
import numpy as np
import allantools as at

rng = np.random.default_rng(952)

def flicker(n, rng):
    # 1/f noise by FFT shaping (amplitude ∝ f^-1/2).
    w = rng.standard_normal(n)
    spec = np.fft.rfft(w)
    f = np.arange(len(spec), dtype=float)
    f[0] = 1.0
    spec /= np.sqrt(f)
    spec[0] = 0.0
    return np.fft.irfft(spec, n)

# Records are stored as integer counts: value = offset + count * lsb, evaluated in float64 here
# and in the Rust test in the same order, so both sides see bit-identical inputs (and the JSON
# stays small). The quantization is like an ADC's.
records = {}
raw = {}
def quantize(name, v, offset, lsb, rate, kind="freq"):
    counts = np.round((v - offset) / lsb).astype(np.int64)
    data = offset + counts.astype(np.float64) * lsb
    records[name] = (data, rate)
    raw[name] = {"offset": offset, "lsb": lsb, "counts": [int(c) for c in counts],
                 "sample_rate_hz": rate, "data_type": kind}
# White FM, zero mean.
quantize("white", rng.standard_normal(16384), 0.0, 1e-4, 1.0)
# MEMS-gyro-like at 100 Hz: bias 0.4, white 0.35, flicker, slow random walk (deg/s).
n = 50_000
fl = flicker(n, rng)
g = 0.4 + 0.35 * rng.standard_normal(n) + 0.02 * fl / np.std(fl) + 1e-4 * np.cumsum(rng.standard_normal(n))
quantize("gyro_bias", g, 0.4, 1e-5, 100.0)
# OCXO-like fractional frequency: mean 1.3e-8, noise 1e-10, random-walk FM.
n = 16384
y = 1.3e-8 + 1e-10 * rng.standard_normal(n) + 1e-12 * np.cumsum(rng.standard_normal(n))
quantize("ocxo_like", y, 1.3e-8, 1e-14, 1.0)
# Phase record (integrated white FM + white PM), 4001 points at 10 Hz.
n = 4001
x = np.concatenate([[0.0], np.cumsum(rng.standard_normal(n - 1))]) * 0.1 + 0.05 * rng.standard_normal(n)
quantize("phase", x, 0.0, 1e-5, 10.0, "phase")


def ld_phase(data, kind, rate):
    d = np.asarray(data, dtype=np.longdouble)
    if kind == "freq":
        d = d - d.mean()
        return np.concatenate([[0], np.cumsum(d)]) / np.longdouble(rate)
    return d


def ld_var(z, name, m, tau0):
    N = len(z)
    tau = m * tau0
    if name == "oadev":
        d = z[2*m:] - 2*z[m:N-m] + z[:N-2*m]
        return (d*d).sum() / (2 * tau**2 * len(d)), len(d)
    if name == "adev":
        zz = z[::m]
        d = zz[2:] - 2*zz[1:-1] + zz[:-2]
        return (d*d).sum() / (2 * tau**2 * len(d)), len(d)
    if name == "ohdev":
        d = z[3*m:] - 3*z[2*m:N-m] + 3*z[m:N-2*m] - z[:N-3*m]
        return (d*d).sum() / (6 * tau**2 * len(d)), len(d)
    if name == "hdev":
        zz = z[::m]
        d = zz[3:] - 3*zz[2:-1] + 3*zz[1:-2] - zz[:-3]
        return (d*d).sum() / (6 * tau**2 * len(d)), len(d)
    if name == "mdev":
        d = z[2*m:] - 2*z[m:N-m] + z[:N-2*m]
        c = np.concatenate([[0], np.cumsum(d)])
        s = c[m:] - c[:-m]
        s = s[:N - 3*m + 1]
        return (s*s).sum() / (2 * m**2 * tau**2 * len(s)), len(s)
    raise ValueError(name)


funcs = {"adev": at.adev, "oadev": at.oadev, "mdev": at.mdev, "hdev": at.hdev, "ohdev": at.ohdev}
out = {"generator": "reference/noise/gen_allan.py", "allantools": at.__version__,
       "numpy": np.__version__, "records": {}, "results": []}
for name, (data, rate) in records.items():
    kind = "phase" if name == "phase" else "freq"
    out["records"][name] = raw[name]
    n_phase = len(data) + (1 if kind == "freq" else 0)
    z = ld_phase(data, kind, rate)
    for est, fn in funcs.items():
        d = 3 if "hdev" in est else 2
        ms = sorted(set([1, 2, 3, 5, 7, 10, 16, 33, 64, 100, 256, 1000, 1024, 4096, 5000]
                        + [n_phase // (2 * d)]))
        ms = [m for m in ms if m <= (n_phase - 1) // (2 * d)]
        taus = [m / rate for m in ms]
        t, dev, err, ns = fn(data, rate=rate, data_type=kind, taus=taus)
        check = 0.0
        for tt, dv, nn in zip(t, dev, ns):
            m = int(round(tt * rate))
            v, cnt = ld_var(z, est, m, 1.0 / rate)
            check = max(check, abs(float(np.sqrt(v)) / dv - 1.0))
            assert cnt == nn, (name, est, m, cnt, nn)
        out["results"].append({"record": name, "estimator": est,
                               "m": [int(round(tt * rate)) for tt in t],
                               "tau_s": [float(v) for v in t], "deviation": [float(v) for v in dev],
                               "n": [int(v) for v in ns], "check_rel": check})
        print(f"{name:10s} {est:6s} {len(t):3d} taus, allantools vs long double: {check:.2e}")

with open(__file__.replace("gen_allan.py", "allan_golden.json"), "w") as fh:
    json.dump(out, fh)
