"""Speed of every gyroaid Allan-family estimator against allantools on the same data and τ
lists, and OADEV at every τ on 10⁴ … 10⁶ samples.

Usage (allantools from a virtual environment outside the repo):

    python3 bench/peers/allan_vs_allantools.py [--repeats 3] [--scale 1.0]

1. Makes seeded records (numpy default_rng(14)) and writes them as raw little-endian f64 to a
   temporary directory outside the repo:
   - 10⁶ gyro-like rate samples (bias 0.4, white 0.35, a slow random walk) for the O(N)
     estimators (ADEV, OADEV, MDEV, TDEV, HDEV, OHDEV, TOTDEV, TIE rms) at octave factors;
   - 2000 phase points (random-walk plus white FM, integrated) for MTOTDEV, TTOTDEV, HTOTDEV
     and MTIE, whose allantools versions loop in Python (O(N·m) per τ: at 10⁴ points they take
     minutes);
   - 2000 phase points for Theo1 (allantools: a double Python loop);
   - OADEV at every τ: gyroaid on 10⁴, 10⁵ and 10⁶ samples, allantools on 10⁴ (at 10⁵ it
     would take minutes).
   `--scale` multiplies every size (0.1 for a quick look).
2. Times allantools (best of --repeats) and the `allan_estimators_bench` example of
   gyroaid-analysis (built with `cargo build --release`, skipped with --no-build; best of --repeats, no confidence intervals as
   allantools computes none) on the same files and factors.
3. Checks that the deviations agree (1e-9 relative; Theo1 by factor m, as allantools reports
   τ = m τ₀ where gyroaid reports 0.75 m τ₀) and prints the times and ratios. The machine is
   shared: read the ratios as ratios of best-of-N times taken in one run.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import allantools

from noise_vs_peers import best_of  # this script's folder is on the path when it runs

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def octave(limit):
    ms, m = [], 1
    while m <= limit:
        ms.append(m)
        m *= 2
    return ms


EXAMPLE = os.path.join(REPO, "target", "release", "examples", "allan_estimators_bench")


def ours(path, rate, kind, repeats, specs):
    cmd = [EXAMPLE, path, str(rate), kind, str(repeats)]
    out = subprocess.run(cmd + [f"{e}={','.join(map(str, ms)) if ms != 'all' else 'all'}"
                                for e, ms in specs],
                         cwd=REPO, check=True, capture_output=True, text=True)
    return {r["estimator"]: r for r in json.loads(out.stdout)["results"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--no-build", action="store_true",
                    help="use the example as last built (target/release/examples)")
    args = ap.parse_args()
    rng = np.random.default_rng(14)
    tmp = tempfile.mkdtemp(prefix="gyroaid-allan-bench-")
    if not args.no_build:
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "gyroaid-analysis",
                        "--example", "allan_estimators_bench"], cwd=REPO, check=True)

    def write(name, v):
        p = os.path.join(tmp, name)
        np.asarray(v, dtype="<f8").tofile(p)
        return p

    def gyro(n):
        return 0.4 + 0.35 * rng.standard_normal(n) + 1e-4 * np.cumsum(rng.standard_normal(n))

    def phase(n):
        y = 1e-3 * rng.standard_normal(n - 1) + 1e-5 * np.cumsum(rng.standard_normal(n - 1))
        return np.concatenate([[0.0], np.cumsum(y)])

    n_big, n_mid, n_theo = (int(v * args.scale) for v in (1_000_000, 2000, 2000))
    fs = 100.0
    y = gyro(n_big)
    x_mid = phase(n_mid)
    x_theo = phase(n_theo)
    n_ph = n_big + 1
    plan = [
        # (record, data, rate, data_type for allantools, [(estimator, factors)])
        ("rate", y, fs, "freq", [
            ("adev", octave((n_ph - 1) // 4)), ("oadev", octave((n_ph - 1) // 4)),
            ("mdev", octave((n_ph - 1) // 3)), ("tdev", octave((n_ph - 1) // 3)),
            ("hdev", octave((n_ph - 1) // 6)), ("ohdev", octave((n_ph - 1) // 4)),
            ("totdev", octave((n_ph - 1) // 2)), ("tierms", octave(n_ph // 2)),
        ]),
        ("phase", x_mid, 1.0, "phase", [
            ("mtotdev", octave((n_mid - 1) // 3)), ("ttotdev", octave((n_mid - 1) // 3)),
            ("htotdev", octave((n_mid - 2) // 3)),
            ("mtie", octave(n_mid // 2)),
        ]),
        ("phase", x_theo, 1.0, "phase", [("theo1", octave(n_theo // 2)[1:])]),
    ]
    rows, worst_all = [], 0.0
    for kind, data, rate, at_kind, specs in plan:
        path = write(f"{kind}_{len(data)}.f64", data)
        mine = ours(path, rate, "frequency" if at_kind == "freq" else "phase", args.repeats, specs)
        for est, ms in specs:
            t_at, (at_t, at_dev, _, _) = best_of(
                args.repeats,
                lambda: getattr(allantools, est)(data, rate=rate, data_type=at_kind,
                                                 taus=np.array(ms) / rate))
            at_m = [int(round(t * rate)) for t in at_t]
            got = dict(zip(mine[est]["m"], mine[est]["deviation"]))
            common = [m for m in at_m if m in got]
            assert len(common) == len(ms), (est, ms, at_m, sorted(got))
            worst = max(abs(got[m] / d - 1.0) for m, d in zip(at_m, at_dev))
            assert worst < 1e-9, f"{est}: {worst:.2e} from allantools"
            worst_all = max(worst_all, worst)
            rows.append((f"{est} ({len(data)} {kind}, {len(ms)} taus)", t_at,
                         mine[est]["seconds"]))

    # OADEV at every τ.
    for n in sorted({int(v * args.scale) for v in (10_000, 100_000, 1_000_000)}):
        path = write(f"all_{n}.f64", gyro(n))
        mine = ours(path, fs, "frequency", 1 if n >= 100_000 else args.repeats,
                    [("oadev", "all")])["oadev"]
        peer = None
        if n <= 10_000 * max(args.scale, 1.0):
            data = np.fromfile(path, dtype="<f8")
            ms = np.array(mine["m"])
            peer, (at_t, at_dev, _, _) = best_of(
                args.repeats, lambda: allantools.oadev(data, rate=fs, data_type="freq",
                                                       taus=ms / fs))
            worst = np.max(np.abs(np.array(mine["deviation"]) / at_dev - 1.0))
            assert len(at_dev) == len(ms) and worst < 1e-9, f"all-tau: {worst:.2e}"
            worst_all = max(worst_all, worst)
        rows.append((f"oadev every tau ({n}, {len(mine['m'])} taus)", peer, mine["seconds"]))

    print(f"allantools {allantools.__version__}, numpy {np.__version__}, "
          f"python {sys.version.split()[0]}, repeats {args.repeats}, gyroaid threads: all cores")
    print(f"agreement with allantools: worst relative difference {worst_all:.1e}")
    print(f"{'':46s}{'allantools s':>13s}{'gyroaid s':>11s}{'ratio':>9s}")
    for name, peer, mine in rows:
        p = f"{peer:13.3f}" if peer is not None else f"{'—':>13s}"
        r = f"{peer / mine:8.1f}x" if peer is not None else f"{'':>9s}"
        print(f"{name:46s}{p}{mine:11.4f}{r}")
    for f in os.listdir(tmp):
        os.remove(os.path.join(tmp, f))
    os.rmdir(tmp)


if __name__ == "__main__":
    main()
