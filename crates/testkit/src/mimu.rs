//! The MIMU4444 array recording (8 IMUs; the datasets' `mimu4444-array/exp*.csv`) as columns.
//!
//! A minimal reader on purpose: the format is fixed by the dataset's README (one header line,
//! plain decimals, comma-separated), and the tests that use it must not depend on the reader
//! under test in `crates/cli/src/io`.

use std::path::Path;

/// The chosen columns of a MIMU4444 CSV, in the units of the file (rad/s, m/s²).
#[derive(Clone, Debug, Default)]
pub struct MimuColumns {
    /// One column per requested gyro, in request order.
    pub gyro: Vec<Vec<f64>>,
    /// One column per requested accelerometer, in request order.
    pub accel: Vec<Vec<f64>>,
    /// Rows whose saturation flag (`sat`) is nonzero.
    pub flagged: Vec<bool>,
}

/// Reads the gyro and accelerometer columns named (as in the header) and the `sat` flag.
pub fn read(path: &Path, gyro_columns: &[&str], accel_columns: &[&str]) -> MimuColumns {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header line").split(',').collect();
    let idx = |name: &str| {
        header
            .iter()
            .position(|h| h.trim() == name)
            .unwrap_or_else(|| panic!("{}: no column {name:?}", path.display()))
    };
    let gi: Vec<usize> = gyro_columns.iter().map(|c| idx(c)).collect();
    let ai: Vec<usize> = accel_columns.iter().map(|c| idx(c)).collect();
    let si = idx("sat");
    let mut out = MimuColumns {
        gyro: vec![Vec::new(); gi.len()],
        accel: vec![Vec::new(); ai.len()],
        flagged: Vec::new(),
    };
    let mut cells: Vec<f64> = Vec::with_capacity(header.len());
    for (k, line) in lines.enumerate() {
        cells.clear();
        cells.extend(line.split(',').map(|c| {
            c.trim()
                .parse::<f64>()
                .unwrap_or_else(|e| panic!("{}:{}: {c:?}: {e}", path.display(), k + 2))
        }));
        for (c, &i) in out.gyro.iter_mut().zip(&gi) {
            c.push(cells[i]);
        }
        for (c, &i) in out.accel.iter_mut().zip(&ai) {
            c.push(cells[i]);
        }
        out.flagged.push(cells[si] != 0.0);
    }
    out
}
