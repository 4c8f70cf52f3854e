//! The log readers against independent decoders and on damaged copies.
//!
//! - PX4 ULog against pyulog 1.3.0's `ulog2csv` export of the same file, and blackbox against
//!   orangebox 0.5.0's export (both in the team's datasets folder, see `reference/logs/README.md`): every
//!   value equal to the export's printed digits, sample counts equal. pyulog prints a float32 as
//!   its shortest round-trip digits, so "equal" is: the digits parsed as f32 are the same f32.
//!   The tests print a skip notice when the shared data are absent.
//! - Small logs the tests write themselves (multi-instance and nested ULog topics, several
//!   blackbox logs in one file).
//! - Parquet, Arrow IPC and .npy files written by pyarrow and numpy
//!   (`reference/columnar/make_columnar.py`), values equal to what the script wrote.
//! - Truncated and corrupted copies, made in temporary folders: a clear error naming the file
//!   and the byte offset, or counted skips; never a panic, never a wrong value.

use std::path::{Path, PathBuf};

use gyroaid_logs::{Error, Format, Request, Scaling, Table, Unit};

mod blackbox_exports;
mod blackbox_written;
#[cfg(feature = "columnar")]
mod columnar;
mod damaged;
mod detect;
mod ulog_exports;
mod ulog_written;

/// A dataset file, or `None` after a skip notice.
fn shared(rel: &str) -> Option<PathBuf> {
    gyroaid_testkit::data::data(rel)
}

const ULG: &str = "px4-ulog-sample/sample.ulg";
const ULG_CSV: &str = "px4-ulog-sample/sample_sensor_combined_0.csv";
const BBL: &str = "betaflight-cs110/example_smooth_tune.BBL";
const BBL_CSV: &str = "betaflight-cs110/example_smooth_tune_main.csv";

/// Header and rows of a CSV export (no quoting in these files).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn column<'t>(t: &'t Table, name: &str) -> &'t gyroaid_logs::Column {
    t.columns
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// A fixed-seed generator for damage positions (splitmix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn open_bytes(name: &str, b: &[u8]) -> Result<gyroaid_logs::Log, Error> {
    gyroaid_logs::from_bytes(name, b.to_vec())
}
