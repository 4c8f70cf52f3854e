//! The fault-injection table of `gyroaid_analysis::faults` (also shown in the reproduce
//! report). Pass criteria: no fault on a clean run; accelerometer faults detected within 0.25 s,
//! no error beyond 6σ of the gyro (the fallback is the gyro itself: its largest sample over
//! ~10⁴ is about 4σ), back to the Kalman filter within 2 s of the end; gyro saturation and
//! spikes counted without taking the accelerometers out.
//!
//! `cargo test --release -p gyroaid-analysis --test faults -- --nocapture` prints the table.

use gyroaid_analysis::faults::{Fault, injection_table};

#[test]
fn fault_injection_table() {
    let rows = injection_table(8);
    println!(
        "| fault | detection [s] | largest error [σ_gyro] | recovery [s] | faults | gyro events |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    for o in &rows {
        let f = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "—".into());
        println!(
            "| {} | {} | {:.2} | {} | {} | {} |",
            o.description,
            f(o.detection_s),
            o.max_error_sigma,
            f(o.recovery_s),
            o.faults,
            o.gyro_events
        );
    }
    for o in &rows {
        let fault = o.fault;
        match fault {
            Fault::None => {
                assert_eq!(o.faults, 0, "false alarm on a clean run");
                assert_eq!(o.gyro_events, 0);
                assert!(o.max_error_sigma < 6.0);
            }
            Fault::AccelDead | Fault::AccelStuck | Fault::AccelNoisy | Fault::AccelBiasStep => {
                let d = o.detection_s.expect("fault not detected");
                assert!((0.0..=0.25).contains(&d), "{fault:?}: detected after {d} s");
                assert!(
                    o.max_error_sigma < 6.0,
                    "{fault:?}: error {} σ",
                    o.max_error_sigma
                );
                assert_eq!(o.faults, 1, "{fault:?}: detected {} times", o.faults);
                let r = o.recovery_s.expect("no recovery");
                assert!(r <= 2.0, "{fault:?}: recovery after {r} s");
            }
            Fault::GyroSaturation | Fault::GyroSpikes => {
                assert!(o.gyro_events > 0, "{fault:?} not counted");
                assert_eq!(
                    o.faults, 0,
                    "{fault:?} must not take the accelerometers out"
                );
                assert!(
                    o.max_error_sigma < 6.0,
                    "{fault:?}: error {} σ",
                    o.max_error_sigma
                );
            }
        }
    }
}
