//! The integration tests of `gyroaid-analysis`, one module per feature, in one test binary (one
//! link instead of one per file). Shared helpers come from `gyroaid-testkit`; the MIMU4444
//! reader the array tests share is below.

mod array_calibrate; // calibration of an accelerometer array from still orientations
mod array_eval; // leave-one-out evaluation on a gyro array
mod faults; // the fault-injection table of the guarded filter
mod filter_spec; // the one filter-spec spelling: parsing, printing, errors, the built chain
mod filter_views; // the filter report's figure data: spectrograms against scipy, the busiest excerpt, measured against analytic delay
mod noise_all_tau; // OADEV at every tau (FFT path) against the direct sums
mod noise_allan; // the Allan family against allantools, Stable32, NIST SP 1065 and R avar
mod noise_allan_more; // TDEV, the total deviations, the Theo family, TIE against allantools and Stable32
mod noise_files; // the reference files of reference/noise the noise modules share
mod noise_ieee952; // IEEE-952 terms on synthetic five-term noise
mod noise_ieee952_trust; // IEEE-952 terms against the curve: ADIS, PX4, simulated gyros
mod noise_levels; // the paper's noise level against closed forms
mod noise_offset; // a 1e7 offset (raw OCXO readings in Hz) against a 50-digit reference
mod noise_welch; // Welch PSD against scipy.signal
mod notch_specs; // the rpm and dyn-notch spec stages: scipy iirnotch cascades, the core RpmNotch, a stepped tone
mod optimal_end_to_end; // the model filter on simulated logs
mod optimal_filter; // the model filter, the optimum and the smoother, analytically
mod sim_kinematics; // the simulator's rigid-body kinematics against closed forms
mod sim_motion_file; // motion files and simulated columns
mod sim_noise; // the sensor noise models' spectra and Allan deviations
mod sim_platform; // platform files: validation, units, the default platform
mod stabilize_fig10; // the paper's Fig. 10 comparison
mod stabilize_loop; // the stabilization loop: simulated against analytic
mod views; // spectrogram and throttle map against scipy, the busiest window against brute force

use gyroaid_analysis::calibrate::ArrayRecord;
use gyroaid_analysis::platform::Platform;

/// The platform's gyro and accelerometer columns of a MIMU4444 CSV, as an [`ArrayRecord`].
pub fn read_mimu(path: &std::path::Path, platform: &Platform) -> ArrayRecord {
    let gyros: Vec<&str> = platform.gyros.iter().map(|g| g.column.as_str()).collect();
    let accels: Vec<&str> = platform
        .accelerometers
        .iter()
        .map(|a| a.column.as_str())
        .collect();
    let c = gyroaid_testkit::mimu::read(path, &gyros, &accels);
    ArrayRecord {
        sample_rate_hz: platform.sample_rate_hz,
        gyro_rad_s: c.gyro,
        accel_m_s2: c.accel,
        flagged: c.flagged,
    }
}

/// The example platform file `examples/platforms/<name>`.
pub fn example_platform(name: &str) -> std::path::PathBuf {
    gyroaid_testkit::workspace_root()
        .join("examples/platforms")
        .join(name)
}
