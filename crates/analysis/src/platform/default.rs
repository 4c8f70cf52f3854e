//! The built-in default platform: the paper's reproduction scenario of docs/design.md §2.

use super::FilterKind;
use super::model::Platform;
use super::render::render_commented;
use super::schema::{
    AccelerometerFile, AxisName, FilterFile, GyroFile, LogFile, NoiseSourceKind, PlatformFile,
    ResponseKind,
};

impl Platform {
    /// The built-in default platform of docs/design.md §2 (the paper's reproduction scenario).
    pub fn paper_default() -> Platform {
        Platform::from_file(&PlatformFile::paper_default())
            .expect("the built-in default platform is valid")
    }
}

impl PlatformFile {
    /// The default platform of docs/design.md §2 as a file.
    ///
    /// * 800 Hz; axes x and y; one gyro per axis: 0.005 °/s/√Hz white noise added at the
    ///   output (flat to Nyquist, as the paper's raw spectrum), 3 °/h bias instability, a
    ///   first-order 50 Hz bandwidth on the rate.
    /// * Three CF-1-class accelerometers, 300 µg RMS over a first-order 100 Hz bandwidth, all
    ///   sensitive along +z, in the paper's triangle with `Lx = Ly = 0.10 m`: A1 at
    ///   `(0, 0.1, 0)`, A2 (the common corner) at the origin, A3 at `(−0.1, 0, 0)`. With the
    ///   array model `a_i = u_i · (f0 + α × r_i + ω × (ω × r_i))` and `u = +z`, the tangential
    ///   term gives `a_i − a_2 = α_x y_i − α_y x_i`, so `αx = (a1 − a2)/Lx` and
    ///   `αy = (a3 − a2)/Ly` (eqs. 13–14) hold with these signs; the centripetal term along z,
    ///   `ω_z (ω·r) − z |ω|²`, vanishes for `z = 0` and `ω_z = 0`.
    /// * Filter: Kalman with R and Q from the specs; baseline Butterworth 2nd order 50 Hz.
    pub fn paper_default() -> PlatformFile {
        let gyro = |axis: AxisName| GyroFile {
            name: None,
            axis,
            noise_density_deg_s_rt_hz: Some(0.005),
            noise_filtered: Some(false),
            bias_instability_deg_h: Some(3.0),
            bandwidth_hz: Some(50.0),
            response: Some(ResponseKind::FirstOrder),
            ..GyroFile::default()
        };
        let accel = |name: &str, column: &str, position_m: [f64; 3]| AccelerometerFile {
            name: Some(name.into()),
            column: Some(column.into()),
            position_m,
            axis: [0.0, 0.0, 1.0],
            noise_rms_ug: Some(300.0),
            noise_filtered: Some(true),
            bandwidth_hz: Some(100.0),
            response: Some(ResponseKind::FirstOrder),
            ..AccelerometerFile::default()
        };
        PlatformFile {
            name: Some("paper-default".into()),
            description: Some(
                "Default platform of docs/design.md §2 (Lin et al. 2011 reproduction)".into(),
            ),
            sample_rate_hz: 800.0,
            axes: vec![AxisName::X, AxisName::Y],
            gyro: vec![gyro(AxisName::X), gyro(AxisName::Y)],
            accelerometer: vec![
                accel("A1", "acc_1", [0.0, 0.1, 0.0]),
                accel("A2", "acc_2", [0.0, 0.0, 0.0]),
                accel("A3", "acc_3", [-0.1, 0.0, 0.0]),
            ],
            filter: FilterFile {
                kind: Some(FilterKind::Kalman),
                noise_source: Some(NoiseSourceKind::Specs),
                butterworth_order: Some(2),
                butterworth_cutoff_hz: Some(50.0),
                pt1_cutoff_hz: Some(50.0),
                bias_random_walk_deg_s2_rt_s: Some(0.01),
                ..FilterFile::default()
            },
            log: LogFile::default(),
        }
    }
}

/// The built-in default platform as a commented TOML file to start from.
pub fn default_platform_toml() -> String {
    render_commented(&PlatformFile::paper_default())
}
