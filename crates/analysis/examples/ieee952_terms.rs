//! Prints the IEEE-952 terms (slope-line readings and the fit) of real static gyro records:
//! the three ADIS16405 axes (100 Hz, 2.78 h) and the static segment of the PX4 sample log
//! (250 Hz, from 7.46 s on), from the overlapping Allan deviation at octave `τ`.
//!
//! ```text
//! cargo run --release -p gyroaid-analysis --example ieee952_terms -- ADIS_GYRO_CSV PX4_SENSOR_COMBINED_CSV
//! ```
//!
//! The ADIS file is `adis16405_imu1_gyro_dps.csv` (deg/s, CC BY-NC-SA, not in the repository);
//! the PX4 file is `sample_sensor_combined_0.csv` (rad/s).

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::ieee952;
use gyroaid_analysis::progress::NoProgress;

fn columns(path: &str, names: &[&str]) -> Result<Vec<Vec<f64>>, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty file")?.split(',').collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| h == n)
                .ok_or(format!("no column {n}"))
        })
        .collect::<Result<_, _>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        for (o, &i) in out.iter_mut().zip(&idx) {
            o.push(cells[i].trim().parse::<f64>()?);
        }
    }
    Ok(out)
}

fn show(label: &str, rate_rad_s: &[f64], fs: f64) -> Result<(), Box<dyn std::error::Error>> {
    let opts = AllanOptions {
        kind: AllanKind::Overlapping,
        taus: TauSpec::Octave,
        confidence: Some(allan::ci::ONE_SIGMA),
    };
    let pts = allan::compute(rate_rad_s, DataKind::Rate, fs, &opts, &NoProgress)?;
    let analysis = ieee952::analyse(&pts);
    println!("{label}");
    if std::env::var("SHOW_POINTS").is_ok() {
        for w in pts.windows(2) {
            let s = (w[1].deviation / w[0].deviation).ln() / (w[1].tau_s / w[0].tau_s).ln();
            println!(
                "    tau {:9.3} adev {:.4e} n {:8} slope→next {:+.3}",
                w[0].tau_s, w[0].deviation, w[0].n, s
            );
        }
    }
    print!("{}", analysis.table());
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (adis, px4) = (
        args.get(1).ok_or("usage: ieee952_terms ADIS_CSV PX4_CSV")?,
        args.get(2).ok_or("usage: ieee952_terms ADIS_CSV PX4_CSV")?,
    );
    let deg = std::f64::consts::PI / 180.0;
    let a = columns(adis, &["gyro_x_dps", "gyro_y_dps", "gyro_z_dps"])?;
    for (axis, col) in ["x", "y", "z"].iter().zip(&a) {
        let rad: Vec<f64> = col.iter().map(|v| v * deg).collect();
        show(&format!("ADIS16405 {axis}"), &rad, 100.0)?;
    }
    let p = columns(
        px4,
        &["timestamp", "gyro_rad[0]", "gyro_rad[1]", "gyro_rad[2]"],
    )?;
    let t0 = p[0][0];
    let start = p[0]
        .iter()
        .position(|t| (t - t0) * 1e-6 >= 7.46)
        .ok_or("no static segment")?;
    for (axis, col) in ["x", "y", "z"].iter().zip(&p[1..]) {
        show(&format!("PX4 static {axis}"), &col[start..], 250.0)?;
    }
    Ok(())
}
