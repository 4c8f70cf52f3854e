//! Golden files in `reference/` (each made by the script beside it; see its README), read as
//! JSON.

use serde_json::Value;

/// Parses `reference/<rel>` as JSON; panics naming the file when it cannot.
pub fn json(rel: &str) -> Value {
    let path = crate::workspace_root().join("reference").join(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A JSON array of numbers (`null` → NaN).
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect()
}

/// A JSON number.
pub fn float(v: &Value) -> f64 {
    v.as_f64().expect("number")
}
