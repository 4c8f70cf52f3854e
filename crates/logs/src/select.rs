//! Field selection: one spelling for both formats.
//!
//! A request names a field exactly (`gyro_rad[0]`, `rcCommand[3]`), a range of array elements
//! with both ends included (`gyroADC[0..2]`), or a whole array by its base name (`gyroUnfilt`,
//! `motor`, or `motor[..]`), which takes its elements in index order.
//!
//! [`resolve`] is the one place these spellings are decided: the flight-log readers resolve
//! their fields with it, and [`expand`] puts the same rules in front of the CSV and columnar
//! readers, whose column requests name single columns.

use crate::csv::units::{UnitSuffix, split_name_unit};

/// The columns `spec` stands for among `names` (a log's column names, without units), as
/// column specs: `spec` itself when a column has that name; else the elements of a range
/// (`gyroADC[0..2]`) or of a whole array (`gyroADC`, `gyroADC[..]`) in index order, each
/// carrying the unit `spec` states (`gyroADC[deg/s]` gives `gyroADC[0][deg/s]`, ...); else
/// `spec` as given, a range written out element by element, so that the reader names the
/// column that is missing beside the ones there are.
pub fn expand(spec: &str, names: &[&str]) -> Vec<String> {
    let text = spec.trim();
    let split = split_name_unit(text);
    // A unit the reader knows is kept apart; `[0..2]` or `[..]` in last place is no unit.
    let (name, unit) = match split.unit {
        UnitSuffix::Known(_) => (split.name.as_str(), &text[split.name.len()..]),
        _ => (text, ""),
    };
    if names.contains(&name) {
        return vec![spec.to_string()];
    }
    match resolve(name, names) {
        Ok(ix) => ix
            .into_iter()
            .map(|i| format!("{}{unit}", names[i]))
            .collect(),
        Err(_) => match split_range(name) {
            Some((base, Some((lo, hi)))) if hi - lo < 1024 => {
                (lo..=hi).map(|k| format!("{base}[{k}]{unit}")).collect()
            }
            _ => vec![spec.to_string()],
        },
    }
}

/// Resolves `spec` against the field names of one topic (in their order), giving indexes into
/// `names`. `Err` carries the name that is missing (the spec itself, or the first missing element
/// of a range).
pub(crate) fn resolve(spec: &str, names: &[&str]) -> Result<Vec<usize>, String> {
    let spec = spec.trim();
    if let Some(i) = names.iter().position(|n| *n == spec) {
        return Ok(vec![i]);
    }
    if let Some((base, range)) = split_range(spec) {
        return match range {
            Some((lo, hi)) => {
                let mut out = Vec::with_capacity(hi.saturating_sub(lo) + 1);
                for k in lo..=hi {
                    let name = format!("{base}[{k}]");
                    match names.iter().position(|n| *n == name) {
                        Some(i) => out.push(i),
                        None => return Err(name),
                    }
                }
                Ok(out)
            }
            None => whole_array(base, names).ok_or_else(|| spec.to_string()),
        };
    }
    whole_array(spec, names).ok_or_else(|| spec.to_string())
}

/// `base[a..b]` gives `(base, Some((a, b)))` when `a <= b`; `base[..]` gives `(base, None)`.
fn split_range(spec: &str) -> Option<(&str, Option<(usize, usize)>)> {
    let inner = spec.strip_suffix(']')?;
    let open = inner.rfind('[')?;
    let (base, body) = (&inner[..open], &inner[open + 1..]);
    if base.is_empty() {
        return None;
    }
    if body == ".." {
        return Some((base, None));
    }
    let (lo, hi) = body.split_once("..")?;
    let (lo, hi) = (lo.trim().parse().ok()?, hi.trim().parse().ok()?);
    (lo <= hi).then_some((base, Some((lo, hi))))
}

/// The elements `base[0]`, `base[1]`, ... present in `names`, in index order.
fn whole_array(base: &str, names: &[&str]) -> Option<Vec<usize>> {
    let mut found: Vec<(usize, usize)> = names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| {
            let k = n.strip_prefix(base)?.strip_prefix('[')?.strip_suffix(']')?;
            Some((k.parse::<usize>().ok()?, i))
        })
        .collect();
    if found.is_empty() {
        return None;
    }
    found.sort_unstable();
    Some(found.into_iter().map(|(_, i)| i).collect())
}

/// A capped, comma-separated listing: the first `cap` items, then how many more there are.
pub(crate) fn capped_list<I: IntoIterator<Item = String>>(items: I, cap: usize) -> String {
    let items: Vec<String> = items.into_iter().collect();
    let shown = items.len().min(cap.max(1));
    let mut s = items[..shown].join(", ");
    if items.len() > shown {
        s.push_str(&format!(", ... and {} more", items.len() - shown));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: [&str; 7] = [
        "time",
        "gyroADC[0]",
        "gyroADC[1]",
        "gyroADC[2]",
        "motor[1]",
        "motor[0]",
        "esc[0].rpm",
    ];

    #[test]
    fn exact_range_and_whole_array() {
        assert_eq!(resolve("time", &NAMES), Ok(vec![0]));
        assert_eq!(resolve("gyroADC[0..2]", &NAMES), Ok(vec![1, 2, 3]));
        assert_eq!(resolve("gyroADC[1..1]", &NAMES), Ok(vec![2]));
        assert_eq!(resolve("gyroADC", &NAMES), Ok(vec![1, 2, 3]));
        assert_eq!(resolve("motor[..]", &NAMES), Ok(vec![5, 4]));
        assert_eq!(resolve("esc[0].rpm", &NAMES), Ok(vec![6]));
    }

    #[test]
    fn missing_names_are_reported() {
        assert_eq!(resolve("gyroADC[0..3]", &NAMES), Err("gyroADC[3]".into()));
        assert_eq!(resolve("gyro", &NAMES), Err("gyro".into()));
        assert_eq!(
            resolve("gyroADC[2..0]", &NAMES),
            Err("gyroADC[2..0]".into())
        );
        assert_eq!(resolve("esc", &NAMES), Err("esc".into()));
    }

    #[test]
    fn expand_follows_resolve_and_keeps_the_unit() {
        let e = |spec: &str| expand(spec, &NAMES);
        assert_eq!(e("gyroADC"), ["gyroADC[0]", "gyroADC[1]", "gyroADC[2]"]);
        assert_eq!(
            e("gyroADC[deg/s]"),
            [
                "gyroADC[0][deg/s]",
                "gyroADC[1][deg/s]",
                "gyroADC[2][deg/s]"
            ]
        );
        assert_eq!(
            e("gyroADC[1..2][rad/s]"),
            ["gyroADC[1][rad/s]", "gyroADC[2][rad/s]"]
        );
        assert_eq!(e("motor[..]"), ["motor[0]", "motor[1]"]);
        assert_eq!(e("gyroADC[1]"), ["gyroADC[1]"]);
        assert_eq!(e("time[us]"), ["time[us]"]);
        // Missing: as given, a range element by element, so the reader names what is missing.
        assert_eq!(e("gyro"), ["gyro"]);
        assert_eq!(e("accSmooth[0..1]"), ["accSmooth[0]", "accSmooth[1]"]);
        // A column named like an array's base wins over the array.
        assert_eq!(expand("gyro", &["gyro", "gyro[0]"]), ["gyro"]);
    }

    #[test]
    fn listing_is_capped() {
        let l = capped_list((0..5).map(|i| i.to_string()), 3);
        assert_eq!(l, "0, 1, 2, ... and 2 more");
        assert_eq!(capped_list(["a".to_string()], 3), "a");
    }
}
