"""Golden Welch PSDs and periodograms from scipy.signal for gyroaid's psd module.

Run:  python3 reference/noise/gen_welch.py
Writes reference/noise/welch_golden.json: the input records (seeded, numpy default_rng) and, per
case, scipy's arguments and output. Tolerance used by crates/analysis/tests/analysis/noise_welch.rs: 1e-10
relative to the largest bin of each case (bins many decades below the peak are compared with the
same absolute tolerance, since their relative value is rounding noise in scipy too).
"""
import json
import warnings
import numpy as np
import scipy
import scipy.signal as sig

rng = np.random.default_rng(20261213)
fs1 = 800.0
n1 = 4099  # odd record length
t1 = np.arange(n1) / fs1
x1 = (0.1 * rng.standard_normal(n1) + 0.3 * np.sin(2 * np.pi * 37.0 * t1)
      + 0.02 * t1 + 5.0)  # white + tone + drift + offset
fs2 = 100.0
n2 = 1000
x2 = np.cumsum(rng.standard_normal(n2)) * 0.01 + rng.standard_normal(n2)

records = {"x1": (x1, fs1), "x2": (x2, fs2)}
cases = []

def welch_case(name, rec, **kw):
    x, fs = records[rec]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        f, p = sig.welch(x, fs=fs, **kw)
    cases.append({"name": name, "record": rec, "kind": "welch", "args": kw,
                  "frequency_hz": f.tolist(), "power": p.tolist()})

def pgram_case(name, rec, **kw):
    x, fs = records[rec]
    f, p = sig.periodogram(x, fs=fs, **kw)
    cases.append({"name": name, "record": rec, "kind": "periodogram", "args": kw,
                  "frequency_hz": f.tolist(), "power": p.tolist()})

welch_case("defaults", "x1")
for w in ["hann", "hamming", "blackman", "boxcar", "flattop", "bartlett"]:
    welch_case(f"window_{w}_512", "x1", window=w, nperseg=512)
welch_case("nperseg_500_noverlap_100", "x1", nperseg=500, noverlap=100)
welch_case("nperseg_300_nfft_1024", "x1", nperseg=300, nfft=1024)
welch_case("odd_nperseg_301", "x1", nperseg=301, noverlap=150, window="hamming")
welch_case("detrend_none", "x1", nperseg=400, detrend=False)
welch_case("detrend_linear", "x1", nperseg=400, detrend="linear")
welch_case("spectrum_flattop", "x1", nperseg=1024, window="flattop", scaling="spectrum")
welch_case("median_odd_segments", "x1", nperseg=512, average="median")
welch_case("median_even_segments", "x2", nperseg=200, noverlap=0, average="median")
welch_case("median_linear_blackman", "x2", nperseg=128, window="blackman", detrend="linear", average="median")
welch_case("nperseg_longer_than_record", "x2", nperseg=2000)
welch_case("x2_defaults", "x2")
pgram_case("periodogram_defaults", "x1")
pgram_case("periodogram_hann_nfft", "x2", window="hann", nfft=1500)
pgram_case("periodogram_spectrum_linear", "x2", detrend="linear", scaling="spectrum")

out = {
    "generator": "reference/noise/gen_welch.py",
    "scipy": scipy.__version__, "numpy": np.__version__,
    "records": {k: {"sample_rate_hz": fs, "x": v.tolist()} for k, (v, fs) in records.items()},
    "cases": cases,
}
with open(__file__.replace("gen_welch.py", "welch_golden.json"), "w") as fh:
    json.dump(out, fh)
print(len(cases), "cases")
