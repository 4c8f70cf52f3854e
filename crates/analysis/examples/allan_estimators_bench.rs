//! Times every estimator of `allan` on one record of raw little-endian f64 values, for
//! `bench/peers/allan_vs_allantools.py`, which times allantools on the same file and τ lists.
//!
//! ```text
//! cargo run --release -p gyroaid-analysis --example allan_estimators_bench -- \
//!     FILE SAMPLE_RATE_HZ phase|frequency REPEATS ESTIMATOR=M1,M2,... [ESTIMATOR=all ...]
//! ```
//!
//! `ESTIMATOR` is a Stable32 short name (`adev`, `totdev`, `theo1`, …, as `AllanKind::name`);
//! `all` instead of the factors asks for OADEV at every τ (`TauSpec::All`, the FFT path).
//! Prints one JSON object: per estimator the best wall time over `REPEATS` runs (without
//! confidence intervals, as allantools computes them), the factors and the deviations.

use std::time::Instant;

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::progress::NoProgress;
use serde_json::json;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let usage = "usage: allan_estimators_bench FILE SAMPLE_RATE_HZ phase|frequency REPEATS ESTIMATOR=M1,M2,...";
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 6 {
        return Err(usage.into());
    }
    let bytes = std::fs::read(&args[1])?;
    let data: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    let fs: f64 = args[2].parse()?;
    let data_kind = match args[3].as_str() {
        "phase" => DataKind::Phase,
        "frequency" => DataKind::Frequency,
        other => return Err(format!("data kind {other:?}: phase or frequency").into()),
    };
    let repeats: usize = args[4].parse::<usize>()?.max(1);
    let mut results = Vec::new();
    for spec in &args[5..] {
        let (name, factors) = spec.split_once('=').ok_or(usage)?;
        let kind = AllanKind::from_name(name).ok_or(format!("unknown estimator {name:?}"))?;
        let taus = if factors == "all" {
            TauSpec::All
        } else {
            TauSpec::Factors(
                factors
                    .split(',')
                    .map(str::parse)
                    .collect::<Result<Vec<usize>, _>>()?,
            )
        };
        let opts = AllanOptions {
            kind,
            taus,
            confidence: None,
        };
        let mut best = f64::INFINITY;
        let mut pts = Vec::new();
        for _ in 0..repeats {
            let t = Instant::now();
            pts = allan::compute(&data, data_kind, fs, &opts, &NoProgress)?;
            best = best.min(t.elapsed().as_secs_f64());
        }
        results.push(json!({
            "estimator": name,
            "seconds": best,
            "m": pts.iter().map(|p| p.m).collect::<Vec<_>>(),
            "deviation": pts.iter().map(|p| p.deviation).collect::<Vec<_>>(),
        }));
    }
    println!(
        "{}",
        json!({
            "samples": data.len(),
            "threads": rayon::current_num_threads(),
            "results": results,
        })
    );
    Ok(())
}
