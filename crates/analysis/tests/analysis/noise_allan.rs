//! Allan-family deviations against independent tools:
//! allantools 2024.06 goldens (reference/noise/allan_golden.json), Stable32 1.60 result files and
//! the NBS14 published values (reference/noise/stable32/, LGPL-3.0 from allantools, see the
//! README there), and the R `avar` reference on the real ADIS16405 record (read from
//! datasets folder when present; `gyroaid_testkit::data`).

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::progress::NoProgress;

use crate::noise_files::{
    golden, nbs14_1000, ocxo_y, read_column, read_s32, s32_tolerance, stable32_text,
};

fn kind_of(name: &str) -> AllanKind {
    match name {
        "adev" => AllanKind::Allan,
        "oadev" => AllanKind::Overlapping,
        "mdev" => AllanKind::Modified,
        "hdev" => AllanKind::Hadamard,
        "ohdev" => AllanKind::OverlappingHadamard,
        other => panic!("estimator {other}"),
    }
}

fn run(
    data: &[f64],
    dk: DataKind,
    fs: f64,
    kind: AllanKind,
    ms: Vec<usize>,
    ci: bool,
) -> Vec<allan::AllanPoint> {
    let opts = AllanOptions {
        kind,
        taus: TauSpec::Factors(ms),
        confidence: ci.then_some(allan::ci::ONE_SIGMA),
    };
    allan::compute(data, dk, fs, &opts, &NoProgress).unwrap()
}

/// allantools goldens: 1e-10 relative (allantools agrees with a long-double numpy
/// implementation to < 2e-14 on these records, see `check_rel` in the JSON).
#[test]
fn matches_allantools_to_1e_10() {
    let g = golden("allan_golden.json");
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for r in g["results"].as_array().unwrap() {
        let rec = &g["records"][r["record"].as_str().unwrap()];
        let (offset, lsb) = (
            rec["offset"].as_f64().unwrap(),
            rec["lsb"].as_f64().unwrap(),
        );
        let data: Vec<f64> = rec["counts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| offset + c.as_i64().unwrap() as f64 * lsb)
            .collect();
        let dk = if rec["data_type"] == "phase" {
            DataKind::Phase
        } else {
            DataKind::Rate
        };
        let fs = rec["sample_rate_hz"].as_f64().unwrap();
        let ms: Vec<usize> = r["m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        let pts = run(
            &data,
            dk,
            fs,
            kind_of(r["estimator"].as_str().unwrap()),
            ms,
            false,
        );
        for (k, p) in pts.iter().enumerate() {
            let want = r["deviation"][k].as_f64().unwrap();
            let rel = (p.deviation / want - 1.0).abs();
            worst = worst.max(rel);
            assert!(
                rel < 1e-10,
                "{} {} m={}: {} vs allantools {}",
                r["record"],
                r["estimator"],
                p.m,
                p.deviation,
                want
            );
            assert_eq!(p.n as u64, r["n"][k].as_u64().unwrap(), "term count");
            assert!((p.tau_s - r["tau_s"][k].as_f64().unwrap()).abs() < 1e-12 * p.tau_s);
            count += 1;
        }
    }
    assert!(count > 250);
    println!("{count} points, worst relative difference vs allantools {worst:.2e}");
}

/// Loads a one-value-per-line file, skipping `#` lines and blank lines.
fn check_alltau(data: &[f64], dk: DataKind, file: &str, kind: AllanKind) -> usize {
    let rows = read_s32(file);
    let pts = run(
        data,
        dk,
        1.0,
        kind,
        rows.iter().map(|r| r.m).collect(),
        false,
    );
    for (r, p) in rows.iter().zip(&pts) {
        assert_eq!(p.m, r.m);
        assert_eq!(p.n, r.n, "{file} m={}: term count", r.m);
        assert!(
            (p.deviation - r.sigma).abs() <= s32_tolerance(r.sigma),
            "{file} m={}: {:.6e} vs Stable32 {:.4e}",
            r.m,
            p.deviation,
            r.sigma
        );
    }
    rows.len()
}

#[test]
fn matches_stable32_all_tau_files() {
    let phase = read_column("PHASE.DAT");
    assert_eq!(phase.len(), 1001);
    let mut rows = 0;
    for (file, kind) in [
        ("phase_dat_adev.txt", AllanKind::Allan),
        ("phase_dat_oadev.txt", AllanKind::Overlapping),
        ("phase_dat_mdev.txt", AllanKind::Modified),
        ("phase_dat_hdev.txt", AllanKind::Hadamard),
        ("phase_dat_ohdev.txt", AllanKind::OverlappingHadamard),
    ] {
        rows += check_alltau(&phase, DataKind::Phase, file, kind);
    }
    let y = ocxo_y();
    assert_eq!(y.len(), 19982);
    for (file, kind) in [
        ("stable32_adev_alltau.txt", AllanKind::Allan),
        ("stable32_oadev_alltau.txt", AllanKind::Overlapping),
        ("stable32_mdev_alltau.txt", AllanKind::Modified),
        ("stable32_hdev_alltau.txt", AllanKind::Hadamard),
        ("stable32_ohdev_alltau.txt", AllanKind::OverlappingHadamard),
    ] {
        rows += check_alltau(&y, DataKind::Rate, file, kind);
    }
    println!("{rows} Stable32 rows agree to the printed 5 digits");
}

#[test]
fn matches_nbs14_published_values() {
    let y = nbs14_1000();
    let file: Vec<f64> = read_column("nbs14_1000_freq.txt");
    assert_eq!(file.len(), 1000);
    for (a, b) in y.iter().zip(&file) {
        assert!(
            (a - b).abs() < 1e-9,
            "generated NBS14 set differs from the file"
        );
    }
    let phase10 = read_column("nbs14_10_phase.txt");
    let freq9 = read_column("nbs14_10_freq.txt");
    let reference = stable32_text("nbs14_reference.csv");
    let mut checked = 0;
    for line in reference.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let kind = match c[1] {
            "ADEV" => AllanKind::Allan,
            "OADEV" => AllanKind::Overlapping,
            "MDEV" => AllanKind::Modified,
            "HDEV" => AllanKind::Hadamard,
            "OHDEV" => AllanKind::OverlappingHadamard,
            _ => continue, // TOTDEV, TDEV, sample std-dev: not implemented here
        };
        let m: usize = c[2].parse().unwrap();
        let want: f64 = c[3].parse().unwrap();
        let got = if c[0] == "nbs14_1000_freq" {
            run(&y, DataKind::Rate, 1.0, kind, vec![m], false)[0].deviation
        } else {
            let a = run(&phase10, DataKind::Phase, 1.0, kind, vec![m], false)[0].deviation;
            let b = run(&freq9, DataKind::Rate, 1.0, kind, vec![m], false)[0].deviation;
            // The 9-point file is diff(phase) + 788.88889 rounded to integers: 1e-6 agreement.
            assert!(
                (a / b - 1.0).abs() < 1e-6,
                "phase and frequency forms differ: {a} vs {b}"
            );
            a
        };
        assert!(
            (got / want - 1.0).abs() < 1e-6,
            "{} {} tau={m}: {got} vs published {want}",
            c[0],
            c[1]
        );
        checked += 1;
    }
    assert_eq!(checked, 25);
}

/// The R `avar` package's overlapping AVAR of the real ADIS16405 record, to 1e-5 relative
/// (the CSV has avar's values to 11 digits; allantools agrees with them to 5.9e-6).
#[test]
fn matches_r_avar_on_adis16405() {
    // CC BY-NC-SA data: never copied into the repository.
    let (Some(csv), Some(reference)) = (
        gyroaid_testkit::data::data("adis16405-static/adis16405_imu1_gyro_dps.csv"),
        gyroaid_testkit::data::data("adis16405-static/avar_adis_av_reference.csv"),
    ) else {
        return;
    };
    let (csv, reference) = (
        std::fs::read_to_string(csv).unwrap(),
        std::fs::read_to_string(reference).unwrap(),
    );
    let mut cols: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(1_000_000)).collect();
    for line in csv.lines().skip(1) {
        for (c, v) in cols.iter_mut().zip(line.split(',')) {
            c.push(v.parse::<f64>().unwrap());
        }
    }
    let mut checked = 0;
    for (ch, col) in ["gyro_x_dps", "gyro_y_dps", "gyro_z_dps"].iter().zip(&cols) {
        let rows: Vec<(usize, f64)> = reference
            .lines()
            .skip(1)
            .filter(|l| l.starts_with(ch))
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                (c[1].parse().unwrap(), c[3].parse().unwrap())
            })
            .collect();
        let pts = run(
            col,
            DataKind::Rate,
            100.0,
            AllanKind::Overlapping,
            rows.iter().map(|r| r.0).collect(),
            false,
        );
        for ((m, avar), p) in rows.iter().zip(&pts) {
            let got = p.deviation * p.deviation;
            assert!(
                (got / avar - 1.0).abs() < 1e-5,
                "{ch} m={m}: {got} vs avar {avar}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 54);
}

/// Noise identification and confidence intervals against Stable32's octave runs (1-σ,
/// "Confidence Factor = 0.683"), every row: our own `α` must be Stable32's (lag-1 ACF with 30 or
/// more averaged points, B1/R(n) below, the previous `τ`'s beyond the identification limit),
/// and the bounds, computed with it, are compared as ratios to each tool's own sigma (the OCXO
/// octave files come from a different Stable32 run, whose sigmas differ by up to 1.2e-3), to
/// 2e-3 relative — what allantools' own tests accept for Greenhall's EDF.
#[test]
fn confidence_intervals_match_stable32_octave_files() {
    let phase = read_column("PHASE.DAT");
    let pink = read_column("pink_frequency.txt");
    let y = ocxo_y();
    let (mut acf_rows, mut b1_rows, mut repeated_rows) = (0, 0, 0);
    let mut checked = 0;
    for (data, dk, file, kind) in [
        (
            &phase,
            DataKind::Phase,
            "phase_dat_oadev_octave.txt",
            AllanKind::Overlapping,
        ),
        (
            &phase,
            DataKind::Phase,
            "phase_dat_adev_octave.txt",
            AllanKind::Allan,
        ),
        (
            &pink,
            DataKind::Rate,
            "s32_oadev_octave.txt",
            AllanKind::Overlapping,
        ),
        (
            &y,
            DataKind::Rate,
            "ocxo_oadev_octave.txt",
            AllanKind::Overlapping,
        ),
        (&y, DataKind::Rate, "ocxo_adev_octave.txt", AllanKind::Allan),
        (
            &y,
            DataKind::Rate,
            "ocxo_mdev_octave.txt",
            AllanKind::Modified,
        ),
        (
            &y,
            DataKind::Rate,
            "ocxo_hdev_octave.txt",
            AllanKind::Hadamard,
        ),
    ] {
        let rows = read_s32(file);
        // Octave set generated by us must be Stable32's.
        let opts = AllanOptions {
            kind,
            taus: TauSpec::Octave,
            confidence: Some(allan::ci::ONE_SIGMA),
        };
        let pts = allan::compute(data, dk, 1.0, &opts, &NoProgress).unwrap();
        assert_eq!(
            pts.iter().map(|p| p.m).collect::<Vec<_>>(),
            rows.iter().map(|r| r.m).collect::<Vec<_>>(),
            "{file}: octave taus"
        );
        let n_rate = if dk == DataKind::Rate {
            data.len()
        } else {
            data.len() - 1
        };
        for (r, p) in rows.iter().zip(&pts) {
            assert_eq!(p.n, r.n, "{file} m={}", r.m);
            assert_eq!(p.alpha, Some(r.alpha), "{file} m={}: noise ID", r.m);
            match region(n_rate, kind, r.m) {
                Region::Acf => acf_rows += 1,
                Region::B1 => b1_rows += 1,
                Region::Repeated => repeated_rows += 1,
            }
            let (lo, hi) = (
                p.ci_low.unwrap() / p.deviation,
                p.ci_high.unwrap() / p.deviation,
            );
            assert!(
                (lo / (r.min / r.sigma) - 1.0).abs() < 2e-3,
                "{file} m={}: low ratio {lo} vs {}",
                r.m,
                r.min / r.sigma
            );
            assert!(
                (hi / (r.max / r.sigma) - 1.0).abs() < 2e-3,
                "{file} m={}: high ratio {hi} vs {}",
                r.m,
                r.max / r.sigma
            );
            checked += 1;
        }
    }
    println!(
        "{checked} CI rows, all with Stable32's alpha: {acf_rows} lag-1 ACF, {b1_rows} B1/R(n), \
         {repeated_rows} beyond the identification limit (previous tau's alpha)"
    );
    assert_eq!(checked, 78);
    assert_eq!((acf_rows, b1_rows, repeated_rows), (61, 10, 7));
}

/// Which rule decides `α` at factor `m` (stated here independently of the library, to count the
/// rows each rule is tested on): at least 30 averages the lag-1 ACF, at least `2r` (Stable32's
/// stop ratio `r`: 5 normal Allan / Hadamard, 4 the others) B1/R(n), else the previous `τ`'s.
enum Region {
    Acf,
    B1,
    Repeated,
}

fn region(n_rate: usize, kind: AllanKind, m: usize) -> Region {
    let stop = match kind {
        AllanKind::Allan | AllanKind::Hadamard => 5,
        _ => 4,
    };
    match n_rate / m {
        a if a >= 30 => Region::Acf,
        a if a >= 2 * stop => Region::B1,
        _ => Region::Repeated,
    }
}

/// Noise identification of whole runs against the `Alpha` column of Stable32's all-`τ` files
/// (PHASE.DAT and the OCXO, 5 estimators each, 2008 rows, log-spaced `m` up to `N/5` or `N/4`):
/// every row must agree. These runs cover the B1/R(n) region and the repeated-`α` region far
/// more densely than the octave files (including flicker PM decided by R(n) for PHASE.DAT and
/// the switches between −1 and −2 at consecutive `m` for the OCXO).
#[test]
fn noise_id_matches_stable32_all_tau_alpha_columns() {
    let phase = read_column("PHASE.DAT");
    let y = ocxo_y();
    let (mut acf_rows, mut b1_rows, mut repeated_rows) = (0, 0, 0);
    for (data, dk, file, kind) in [
        (
            &phase,
            DataKind::Phase,
            "phase_dat_adev.txt",
            AllanKind::Allan,
        ),
        (
            &phase,
            DataKind::Phase,
            "phase_dat_oadev.txt",
            AllanKind::Overlapping,
        ),
        (
            &phase,
            DataKind::Phase,
            "phase_dat_mdev.txt",
            AllanKind::Modified,
        ),
        (
            &phase,
            DataKind::Phase,
            "phase_dat_hdev.txt",
            AllanKind::Hadamard,
        ),
        (
            &phase,
            DataKind::Phase,
            "phase_dat_ohdev.txt",
            AllanKind::OverlappingHadamard,
        ),
        (
            &y,
            DataKind::Rate,
            "stable32_adev_alltau.txt",
            AllanKind::Allan,
        ),
        (
            &y,
            DataKind::Rate,
            "stable32_oadev_alltau.txt",
            AllanKind::Overlapping,
        ),
        (
            &y,
            DataKind::Rate,
            "stable32_mdev_alltau.txt",
            AllanKind::Modified,
        ),
        (
            &y,
            DataKind::Rate,
            "stable32_hdev_alltau.txt",
            AllanKind::Hadamard,
        ),
        (
            &y,
            DataKind::Rate,
            "stable32_ohdev_alltau.txt",
            AllanKind::OverlappingHadamard,
        ),
    ] {
        let rows = read_s32(file);
        let ms: Vec<usize> = rows.iter().map(|r| r.m).collect();
        let opts = AllanOptions {
            kind,
            taus: TauSpec::Factors(ms.clone()),
            confidence: Some(allan::ci::ONE_SIGMA),
        };
        // The α `compute` reports: the noise of the whole run, identified at once.
        let points = allan::compute(data, dk, 1.0, &opts, &NoProgress).unwrap();
        assert_eq!(points.iter().map(|p| p.m).collect::<Vec<_>>(), ms, "{file}");
        let alphas: Vec<i32> = points
            .iter()
            .map(|p| p.alpha.expect("α with intervals"))
            .collect();
        let n_rate = dk.phase_points(data.len()) - 1;
        let mut wrong = Vec::new();
        for (r, a) in rows.iter().zip(&alphas) {
            if *a != r.alpha {
                wrong.push(format!("m={}: {a} vs Stable32 {}", r.m, r.alpha));
            }
            match region(n_rate, kind, r.m) {
                Region::Acf => acf_rows += 1,
                Region::B1 => b1_rows += 1,
                Region::Repeated => repeated_rows += 1,
            }
        }
        assert!(wrong.is_empty(), "{file}: {}", wrong.join(", "));
    }
    println!(
        "all-tau alpha: {} rows agree ({acf_rows} lag-1 ACF, {b1_rows} B1/R(n), \
         {repeated_rows} repeated)",
        acf_rows + b1_rows + repeated_rows
    );
    assert_eq!(acf_rows + b1_rows + repeated_rows, 2008);
}
