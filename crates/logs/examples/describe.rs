//! Prints what a log holds (`Log::describe`) and how fast it reads: every field of every topic
//! of every log in the file, from bytes in memory, in MB/s (10^6 bytes per second).
//!
//! `cargo run -p gyroaid-logs --release --example describe -- FILE...`

use std::time::Instant;

use gyroaid_logs::Request;

fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        eprintln!("usage: describe FILE...");
        std::process::exit(2);
    }
    for f in files {
        let bytes = match std::fs::read(&f) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("{f}: {e}");
                continue;
            }
        };
        let t0 = Instant::now();
        let log = match gyroaid_logs::from_bytes(&f, bytes.clone()) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("{e}");
                continue;
            }
        };
        let mut samples = 0usize;
        for i in 0..log.log_count() {
            let Ok(topics) = log.topics(i) else { continue };
            for t in topics {
                if let Ok(table) = log.read(&Request::default().log(i).topic(t.id())) {
                    samples += table.time_s.len() * (table.columns.len() + 1);
                }
            }
        }
        let s = t0.elapsed().as_secs_f64();
        print!("{}", log.describe(8));
        println!(
            "read all: {samples} values in {:.1} ms, {:.0} MB/s",
            s * 1e3,
            bytes.len() as f64 / s / 1e6
        );
    }
}
