//! Reading speed of the two readers, in bytes of log per second.
//!
//! `cargo bench -p gyroaid-logs --bench read` runs criterion (it prints MiB/s) on the PX4 and
//! Betaflight logs of the datasets folder (`gyroaid_testkit::data`): open plus reading the three gyro axes (ULog `sensor_combined`
//! `gyro_rad[0..2]`, blackbox `gyroADC[0..2]`), from bytes already in memory so the disk is not
//! measured. It prints a notice and measures nothing when the datasets are absent.
//!
//! With `GYROAID_LOGS_BENCH_FILE=path` it instead opens and reads that file (from disk, as a
//! user would) a few times and prints `gyroaid_best_s=<s>` and `gyroaid_mb_s=<MB/s>` for
//! `bench/peers/logs_vs_pyulog_orangebox.py`, which compares with pyulog and orangebox.
use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, Throughput};
use gyroaid_logs::{Format, Request};

fn gyro_request(format: Format) -> Request {
    match format {
        Format::Ulog => Request::fields(["gyro_rad[0..2]"]).topic("sensor_combined"),
        Format::Blackbox => Request::fields(["gyroADC[0..2]"]),
    }
}

fn shared(rel: &str) -> Option<Vec<u8>> {
    std::fs::read(gyroaid_testkit::data::data(rel)?).ok()
}

fn timed_runs(path: &str) {
    let size = std::fs::metadata(path).unwrap().len() as f64;
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let start = Instant::now();
        let log = gyroaid_logs::open(path).unwrap();
        let table = log.read(&gyro_request(log.format())).unwrap();
        let s = start.elapsed().as_secs_f64();
        black_box(&table);
        best = best.min(s);
    }
    println!("gyroaid_best_s={best:.5}");
    println!("gyroaid_mb_s={:.1}", size / 1e6 / best);
}

fn main() {
    if let Ok(path) = std::env::var("GYROAID_LOGS_BENCH_FILE") {
        timed_runs(&path);
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    let mut g = c.benchmark_group("read");
    g.sample_size(20);
    for (name, rel) in [
        ("ulog_sensor_combined_gyro", "px4-ulog-sample/sample.ulg"),
        (
            "blackbox_gyroADC",
            "betaflight-cs110/example_smooth_tune.BBL",
        ),
    ] {
        let Some(bytes) = shared(rel) else { continue };
        let format = gyroaid_logs::detect(&bytes).expect("a log");
        let request = gyro_request(format);
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.bench_function(name, |b| {
            b.iter(|| {
                let log = gyroaid_logs::from_bytes(rel, bytes.clone()).expect("log opens");
                log.read(&request).expect("gyro reads").time_s.len()
            })
        });
    }
    g.finish();
    c.final_summary();
}
