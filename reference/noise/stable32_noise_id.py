"""Evidence for the noise-identification rules of crates/analysis/src/allan/ci.rs.

Re-implements, independently of the Rust code, the rules that reproduce Stable32 1.60's
`Alpha` column, and counts the rows of the 17 Stable32 result files in stable32/ (7 octave
files with bounds, 10 all-tau files) that each rule is needed for: every variant drops one rule.
Also runs allantools' own noise-identification pieces on the same rows.

    python3 reference/noise/stable32_noise_id.py

Not needed by the tests (they hold the same rules and assert every row); the table it prints
is the one in README.md, "How Stable32 identifies the noise type".
Tool versions: NumPy 2.4.6, allantools 2024.06, Python 3.11.7.
"""

import contextlib
import io
import pathlib
import warnings

import allantools as at
import numpy as np
from allantools import ci

HERE = pathlib.Path(__file__).parent / "stable32"


def column(name):
    return np.array([float(l.split()[0]) for l in open(HERE / name)
                     if l.strip() and not l.lstrip().startswith("#")])


def rows(name):
    out = []
    for l in open(HERE / name):
        if l.strip() and not l.lstrip().startswith("#"):
            c = l.split()
            out.append((int(c[0]), int(c[2]), int(c[3])))  # m, n (#), alpha
    return out


PHASE = column("PHASE.DAT")
PINK = column("pink_frequency.txt")
OCXO = column("ocxo_frequency.txt") / 1e7 - 1.0

OCTAVE = [("phase_dat_oadev_octave.txt", PHASE, "phase", "oadev"),
          ("phase_dat_adev_octave.txt", PHASE, "phase", "adev"),
          ("s32_oadev_octave.txt", PINK, "freq", "oadev"),
          ("ocxo_oadev_octave.txt", OCXO, "freq", "oadev"),
          ("ocxo_adev_octave.txt", OCXO, "freq", "adev"),
          ("ocxo_mdev_octave.txt", OCXO, "freq", "mdev"),
          ("ocxo_hdev_octave.txt", OCXO, "freq", "hdev")]
ALLTAU = [(f"phase_dat_{k}.txt", PHASE, "phase", k) for k in ("adev", "oadev", "mdev", "hdev", "ohdev")] + \
         [(f"stable32_{k}_alltau.txt", OCXO, "freq", k) for k in ("adev", "oadev", "mdev", "hdev", "ohdev")]
STOP_RATIO = {"adev": 5, "hdev": 5, "oadev": 4, "mdev": 4, "ohdev": 4}
A2MU = {1: -2, 0: -1, -1: 0, -2: 1, -3: 2, -4: 3}


def b1_theory(n, mu):
    n = float(n)
    if mu == 2:
        return n * (n + 1) / 6
    if mu == 1:
        return n / 2
    if mu == 0:
        return n * np.log(n) / (2 * (n - 1) * np.log(2))
    if mu == -1:
        return 1.0
    if mu == -2:
        return (n * n - 1) / (1.5 * n * (n - 1))
    return n * (1 - n ** mu) / (2 * (n - 1) * (1 - 2.0 ** mu))


def rn_theory(m, alpha):
    if alpha == 2:
        return 1 / m
    return 1.5 * np.log(256 / 27) / (1.038 + 3 * np.log(np.pi * m))


def terms(kind, n_phase, m):
    return {"adev": (n_phase - 1) // m - 1, "oadev": n_phase - 2 * m, "mdev": n_phase - 3 * m + 1,
            "hdev": (n_phase - 1) // m - 2, "ohdev": n_phase - 3 * m}[kind]


def acf_alpha(z, phase, d_max, scale, detrend):
    if detrend:
        z = ci.detrend(z, deg=2 if phase else 1)
    d = 0
    while True:
        zm = z - z.mean()
        r1 = np.sum(zm[:-1] * zm[1:]) / np.sum(zm * zm)
        if scale:
            r1 *= (len(z) - 1) / len(z)
        delta = r1 / (1 + r1)
        if delta < 0.25 or d >= d_max:
            return int(-np.round(2 * delta) - 2 * d) + (2 if phase else 0)
        z = np.diff(z)
        d += 1


def identify(data, dtype, kind, m, o):
    d_max = 3 if "h" in kind else 2
    a_min = -4 if d_max == 3 else -2
    x = data if dtype == "phase" else np.concatenate([[0.0], np.cumsum(data)])
    y = np.diff(x)
    n_avg = len(y) // m
    if dtype == "freq" and n_avg >= 30:
        a = acf_alpha(y[:n_avg * m].reshape(-1, m).mean(1), False, d_max, o["scale"], o["detrend"])
        return max(a_min, min(2, a))
    if dtype == "phase" and len(x[::m]) >= 30:
        a = acf_alpha(x[::m].astype(float), True, d_max, o["scale"], o["detrend"])
        return max(a_min, min(2, a))
    ya = y[:n_avg * m].reshape(-1, m).mean(1)
    if len(ya) < 3:
        return 0
    b1 = np.var(ya, ddof=1) / (np.mean(np.diff(ya) ** 2) / 2)
    n = max(2, terms(kind, len(x), m) if o["n_terms"] else n_avg)
    cands = list(range(1, a_min - 1, -1))
    a = cands[-1]
    for hi, lo in zip(cands[:-1], cands[1:]):
        if b1 < np.sqrt(b1_theory(n, A2MU[hi]) * b1_theory(n, A2MU[lo])):
            a = hi
            break
    if a == 1:
        if o["rn_all"] or kind == "mdev":
            avar = at.adev(x, data_type="phase", taus=[m])[1][0] ** 2
            mvar = at.mdev(x, data_type="phase", taus=[m])[1][0] ** 2
            a = 2 if mvar / avar < np.sqrt(rn_theory(m, 2) * rn_theory(m, 1)) else 1
        else:
            a = 2  # allantoolkit: first alpha with mu = -2
    return a


def agreement(o):
    ok_oct = ok_all = total = 0
    for name, data, dtype, kind in OCTAVE + ALLTAU:
        rs = rows(name)
        n_rate = len(data) if dtype == "freq" else len(data) - 1
        prev = None
        for i, (m, _, s32) in enumerate(rs):
            if o["limit"] == "stop":
                within = n_rate // m >= 2 * STOP_RATIO[kind]
            elif o["limit"] == "none":
                within = True
            else:  # repeat only at the last tau of the run
                within = i < len(rs) - 1
            a = identify(data, dtype, kind, m, o) if within or prev is None else prev
            prev = a
            total += 1
            ok_all += a == s32
            ok_oct += (a == s32) and (name, data, dtype, kind) in OCTAVE
    return ok_oct, ok_all, total


def allantools_pieces(data, dtype, kind, m):
    """allantools 2024.06: autocorr_noise_id, else its b1/b1_boundary/rn/rn_boundary."""
    d_max = 3 if "h" in kind else 2
    x = data if dtype == "phase" else np.concatenate([[0.0], np.cumsum(data)])
    try:
        return "acf", ci.autocorr_noise_id(data, m, data_type=dtype, dmin=0, dmax=d_max)[0]
    except NotImplementedError:
        pass
    b1 = ci.b1(x, m, 1.0)
    n = (len(x) - 1) // m
    if b1 > ci.b1_boundary(-3, n):
        b = -4
    elif b1 > ci.b1_boundary(-2, n):
        b = -3
    elif b1 > ci.b1_boundary(-1, n):
        b = -2
    else:
        b = 0 if ci.rn(x, m, 1.0) < ci.rn_boundary(m, 0) else -1
    return "b1", b + 2


def main():
    warnings.filterwarnings("ignore")
    base = dict(scale=True, detrend=False, n_terms=True, rn_all=True, limit="stop")
    variants = [("all rules", {}),
                ("ACF with allantools' detrending", dict(detrend=True)),
                ("ACF without the (N-1)/N factor", dict(scale=False)),
                ("B1 with N = number of averages", dict(n_terms=False)),
                ("R(n) only for MDEV (else alpha 2)", dict(rn_all=False)),
                ("no identification limit", dict(limit="none")),
                ("repeat alpha only at the last tau", dict(limit="last"))]
    with contextlib.redirect_stdout(io.StringIO()):
        results = [(name, agreement({**base, **change})) for name, change in variants]
    print("variant                               octave rows   all rows")
    for name, (ok_oct, ok_all, total) in results:
        print(f"{name:36s}  {ok_oct:3d}/78      {ok_all:4d}/{total}")
    counts = {}
    with contextlib.redirect_stdout(io.StringIO()):
        for files, label in ((OCTAVE, "octave"), (OCTAVE + ALLTAU, "all")):
            for name, data, dtype, kind in files:
                for m, _, s32 in rows(name):
                    method, a = allantools_pieces(data, dtype, kind, m)
                    c = counts.setdefault((label, method), [0, 0])
                    c[0] += a == s32
                    c[1] += 1
    for (label, method), (ok, tot) in sorted(counts.items()):
        print(f"allantools {method:3s} ({label} files): {ok}/{tot} agree")


if __name__ == "__main__":
    main()
