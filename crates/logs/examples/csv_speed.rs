//! Times the CSV reader on one file, for profiling the row parser without the command line:
//!
//! ```text
//! cargo run --release -p gyroaid-logs --example csv_speed -- FILE [REPEATS] [COLUMN...]
//! ```
//!
//! Reads the named columns (default `a b c`, the columns of the file that
//! `bench/peers/csv_read_vs_pandas.py` writes; the time column is read too) `REPEATS` times
//! (default 5) and prints the best time and MB/s.
use std::time::Instant;

use gyroaid_logs::csv::{ColumnRequest, Input, Quantity, ReadOptions, read_table};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .ok_or("usage: csv_speed FILE [REPEATS] [COLUMN...]")?;
    let repeats: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(5);
    let names: Vec<&str> = if args.len() > 3 {
        args[3..].iter().map(String::as_str).collect()
    } else {
        vec!["a", "b", "c"]
    };
    let requests = names
        .iter()
        .map(|c| ColumnRequest::parse(c, Quantity::Any))
        .collect::<Result<Vec<_>, _>>()?;
    let size_mb = std::fs::metadata(path)?.len() as f64 / 1e6;
    let input = Input::from_arg(path);
    let options = ReadOptions::default();
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        let table = read_table(&input, &requests, &options)?;
        best = best.min(start.elapsed().as_secs_f64());
        std::hint::black_box(&table);
    }
    println!("best {best:.4} s, {:.0} MB/s", size_mb / best);
    Ok(())
}
