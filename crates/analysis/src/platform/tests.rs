//! The key table against the three things that must agree with it: the serde schema, the
//! validation, and the reference in `docs/platform-file.md`.

use super::keys::{self, Allowed, Key, Table};
use super::*;

/// The reference, read at build time so an edit to it rebuilds these tests.
const REFERENCE: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../docs/platform-file.md"
));

/// One row of a key table in the reference.
#[derive(Debug)]
struct DocRow {
    key: String,
    unit: String,
    allowed: String,
}

/// The cells of a Markdown table row, split at the pipes that are not escaped (`\|`).
fn cells(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut chars = line.trim().trim_start_matches('|').chars().peekable();
    while let Some(ch) = chars.next() {
        match ch {
            '|' => cells.push(String::new()),
            c => {
                if c == '\\' && chars.peek() == Some(&'|') {
                    chars.next();
                }
                let escaped_pipe = c == '\\';
                if let Some(cell) = cells.last_mut() {
                    cell.push(if escaped_pipe { '|' } else { c });
                }
            }
        }
    }
    if cells.last().is_some_and(|c| c.trim().is_empty()) {
        cells.pop();
    }
    cells.into_iter().map(|c| c.trim().to_string()).collect()
}

/// The key rows of each `## ` section of the reference whose heading names a table (`Top
/// level`, `` `[[gyro]]` ``, `` `[filter]` ``, …), by table name.
fn reference_tables() -> Vec<(String, Vec<DocRow>)> {
    let mut tables: Vec<(String, Vec<DocRow>)> = Vec::new();
    let mut current: Option<usize> = None;
    for line in REFERENCE.lines() {
        if let Some(heading) = line.strip_prefix("## ") {
            current = keys::TABLES
                .iter()
                .find(|t| {
                    if t.name.is_empty() {
                        heading == "Top level"
                    } else {
                        heading.starts_with(&format!("`{}`", t.header()))
                    }
                })
                .map(|t| {
                    tables.push((t.name.to_string(), Vec::new()));
                    tables.len() - 1
                });
            continue;
        }
        let (Some(i), true) = (current, line.starts_with("| `")) else {
            continue;
        };
        let c = cells(line);
        assert!(c.len() >= 3, "a key row has key, unit, allowed, …: {line}");
        tables[i].1.push(DocRow {
            key: c[0].trim_matches('`').to_string(),
            unit: if c[1] == "—" {
                String::new()
            } else {
                c[1].clone()
            },
            allowed: c[2].clone(),
        });
    }
    tables
}

/// The numbers written in a cell (`−1e6 < e ≤ 1e6` gives −1e6 and 1e6).
fn numbers(cell: &str) -> Vec<f64> {
    cell.replace('−', "-")
        .split(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+')))
        .filter_map(|t| t.parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .collect()
}

/// The magnitudes of the bounds a key's entry checks, sorted (`None`: no numeric bounds).
fn bounds(allowed: &Allowed) -> Option<Vec<f64>> {
    let mut b = match *allowed {
        Allowed::Any | Allowed::BelowNyquist | Allowed::OneOf(_) => return None,
        Allowed::Number { lo, hi, .. } => vec![lo.abs(), hi.abs()],
        Allowed::Components { bound } => vec![bound],
        Allowed::Band { hi } => vec![0.0, hi],
        Allowed::Order { lo, hi } => vec![f64::from(lo), f64::from(hi)],
    };
    sorted_unique(&mut b);
    Some(b)
}

fn sorted_unique(v: &mut Vec<f64>) {
    v.sort_by(f64::total_cmp);
    v.dedup();
}

/// Whether the reference's "allowed" cell states what the key allows.
fn states(cell: &str, allowed: &Allowed) -> Result<(), String> {
    match *allowed {
        Allowed::Any => Ok(()),
        Allowed::BelowNyquist if cell.contains("fs/2") => Ok(()),
        Allowed::BelowNyquist => Err("a cutoff below Nyquist should say fs/2".into()),
        Allowed::OneOf(names) => match names.iter().find(|n| !cell.contains(&format!("\"{n}\""))) {
            None => Ok(()),
            Some(n) => Err(format!("\"{n}\" is not listed")),
        },
        _ => {
            let mut written: Vec<f64> = numbers(cell).iter().map(|v| v.abs()).collect();
            sorted_unique(&mut written);
            let checked = bounds(allowed).unwrap_or_default();
            if written == checked {
                Ok(())
            } else {
                Err(format!("bounds {written:?} written, {checked:?} checked"))
            }
        }
    }
}

#[test]
fn the_reference_lists_every_key_with_its_unit_and_range() {
    let reference = reference_tables();
    let names: Vec<&str> = reference.iter().map(|(n, _)| n.as_str()).collect();
    let expected: Vec<&str> = keys::TABLES.iter().map(|t| t.name).collect();
    assert_eq!(
        names, expected,
        "docs/platform-file.md: one section per table"
    );
    let mut wrong = Vec::new();
    for ((_, rows), table) in reference.iter().zip(keys::TABLES) {
        let doc_keys: Vec<&str> = rows.iter().map(|r| r.key.as_str()).collect();
        let table_keys: Vec<&str> = table.keys.iter().map(|k| k.name).collect();
        assert_eq!(
            doc_keys,
            table_keys,
            "docs/platform-file.md, section `{}`: keys in template order",
            table.header()
        );
        for (row, key) in rows.iter().zip(table.keys) {
            if row.unit != key.unit {
                wrong.push(format!(
                    "{}.{}: unit {:?}, not {:?}",
                    table.name, key.name, row.unit, key.unit
                ));
            }
            if let Err(e) = states(&row.allowed, &key.allowed) {
                wrong.push(format!(
                    "{}.{}: {e} ({:?})",
                    table.name, key.name, row.allowed
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "docs/platform-file.md:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn every_comment_names_the_unit() {
    for table in keys::TABLES {
        for key in table.keys {
            assert!(!key.comment.is_empty(), "{}", key.name);
            assert!(
                key.comment.contains(key.unit),
                "{}.{}: comment {:?} without its unit {}",
                table.name,
                key.name,
                key.comment,
                key.unit
            );
        }
    }
}

/// A comment that states a range (`0 < ζ ≤ 10`, `≥ 0`, `1 … 8`) states the checked one: every
/// number beside a comparison is a bound of the key.
#[test]
fn ranges_in_comments_are_the_checked_ranges() {
    for table in keys::TABLES {
        for key in table.keys {
            let words: Vec<&str> = key.comment.split_whitespace().collect();
            let mut stated: Vec<f64> = Vec::new();
            for (i, w) in words.iter().enumerate() {
                if ["<", "≤", ">", "≥", "…"].contains(w) {
                    let beside = [i.checked_sub(1), Some(i + 1)];
                    for word in beside.into_iter().flatten().filter_map(|j| words.get(j)) {
                        stated.extend(
                            numbers(word.trim_start_matches('|'))
                                .iter()
                                .map(|v| v.abs()),
                        );
                    }
                }
            }
            let checked = bounds(&key.allowed).unwrap_or_default();
            for v in stated {
                assert!(
                    checked.contains(&v),
                    "{}.{}: the comment {:?} states {v}, the check {checked:?}",
                    table.name,
                    key.name,
                    key.comment
                );
            }
        }
    }
}

/// A file with every field set, written without `..Default::default()` so that a new field
/// does not compile until it is added here (and then to the key table).
fn every_field_set() -> PlatformFile {
    let gyro = GyroFile {
        name: Some("g".into()),
        axis: AxisName::X,
        column: Some("c".into()),
        column_unit: Some("rad/s".into()),
        noise_density_deg_s_rt_hz: Some(0.005),
        noise_rms_deg_s: Some(0.1),
        noise_filtered: Some(true),
        bias_deg_s: Some(0.1),
        bias_instability_deg_h: Some(3.0),
        bias_instability_band_hz: Some([1e-3, 20.0]),
        rate_random_walk_deg_h_rt_h: Some(0.2),
        scale_factor_error_ppm: Some(-300.0),
        bandwidth_hz: Some(50.0),
        response: Some(ResponseKind::SecondOrder),
        damping: Some(0.5),
        quantization_deg_s: Some(0.01),
        range_deg_s: Some(2000.0),
        g_sensitivity_deg_s_per_g: Some([0.01, -0.02, 0.03]),
    };
    let accelerometer = AccelerometerFile {
        name: Some("a".into()),
        column: Some("ca".into()),
        column_unit: Some("g".into()),
        position_m: [0.0, 0.1, 0.0],
        axis: [0.0, 0.0, 1.0],
        noise_rms_ug: Some(300.0),
        noise_density_ug_rt_hz: Some(25.0),
        noise_filtered: Some(false),
        bandwidth_hz: Some(100.0),
        response: Some(ResponseKind::FirstOrder),
        damping: Some(0.9),
        bias_mg: Some(0.5),
        bias_drift_ug: Some(20.0),
        bias_drift_tau_s: Some(100.0),
        scale_factor_error_ppm: Some(50.0),
        misalignment_mrad: Some([1.0, 2.0, -3.0]),
        quantization_ug: Some(10.0),
        range_g: Some(16.0),
    };
    PlatformFile {
        name: Some("every \"key\"\tset".into()),
        description: Some("line one\nline two".into()),
        sample_rate_hz: 800.0,
        axes: vec![AxisName::X],
        gyro: vec![gyro],
        accelerometer: vec![accelerometer],
        filter: FilterFile {
            kind: Some(FilterKind::BiasAware),
            noise_source: Some(NoiseSourceKind::Explicit),
            r_deg2_s2: Some(0.01),
            q_deg2_s4: Some(5.7),
            butterworth_order: Some(3),
            butterworth_cutoff_hz: Some(40.0),
            pt1_cutoff_hz: Some(30.0),
            bias_random_walk_deg_s2_rt_s: Some(0.02),
            innovation_gate_sigma: Some(4.0),
        },
        log: LogFile {
            time_column: Some("ts".into()),
            exclude_column: Some("sat".into()),
        },
    }
}

/// The keys serde writes for `table` in `root` (the first instance of an array table).
fn serialized_keys(root: &toml::Table, table: &Table) -> Vec<String> {
    let t = match root.get(table.name) {
        _ if table.name.is_empty() => root,
        Some(toml::Value::Array(a)) => a[0].as_table().unwrap(),
        Some(toml::Value::Table(t)) => t,
        other => panic!("table {}: {other:?}", table.name),
    };
    let subtables: Vec<&str> = keys::TABLES.iter().map(|t| t.name).collect();
    let mut keys: Vec<String> = t
        .keys()
        .filter(|k| !(table.name.is_empty() && subtables.contains(&k.as_str())))
        .cloned()
        .collect();
    keys.sort();
    keys
}

#[test]
fn the_key_table_is_the_schema() {
    let root = toml::Table::try_from(every_field_set()).unwrap();
    for table in keys::TABLES {
        let mut listed: Vec<String> = table.keys.iter().map(|k| k.name.to_string()).collect();
        listed.sort();
        assert_eq!(
            serialized_keys(&root, table),
            listed,
            "table `{}`",
            table.name
        );
    }
}

#[test]
fn every_key_renders_and_parses_back() {
    let f = every_field_set();
    let text = render_commented(&f);
    assert!(
        !text.contains("# noise_rms_deg_s ="),
        "every key is set:\n{text}"
    );
    assert_eq!(PlatformFile::from_toml_str(&text, None).unwrap(), f);
}

/// A valid file in which every checked key can be set alone (second-order sensors for
/// `damping`, a drift time constant).
fn valid_base() -> toml::Table {
    let mut f = PlatformFile::paper_default();
    f.gyro[0].response = Some(ResponseKind::SecondOrder);
    f.accelerometer[0].response = Some(ResponseKind::SecondOrder);
    f.accelerometer[0].bias_drift_tau_s = Some(10.0);
    assert!(Platform::from_file(&f).is_ok());
    toml::Table::try_from(f).unwrap()
}

/// The valid base with `key` of the first `table` set to `v`, validated; the error as
/// displayed. A density replaces the RMS (and the RMS the density); explicit R and Q come
/// together, with `noise_source = "explicit"`.
fn with_value(table: &Table, key: &Key, v: toml::Value) -> Result<Platform, String> {
    let mut root = valid_base();
    let t = match table.name {
        "" => &mut root,
        name if table.array => root[name].as_array_mut().unwrap()[0]
            .as_table_mut()
            .unwrap(),
        name => root[name].as_table_mut().unwrap(),
    };
    t.insert(key.name.into(), v);
    let excluded = [
        ("noise_density_deg_s_rt_hz", "noise_rms_deg_s"),
        ("noise_rms_ug", "noise_density_ug_rt_hz"),
    ];
    for (a, b) in excluded {
        for (set, other) in [(a, b), (b, a)] {
            if key.name == set {
                t.remove(other);
            }
        }
    }
    let explicit = toml::Value::String("explicit".into());
    if [keys::filter::R_DEG2_S2.name, keys::filter::Q_DEG2_S4.name].contains(&key.name) {
        t.insert(keys::filter::NOISE_SOURCE.name.into(), explicit.clone());
    }
    if table.name == keys::filter::TABLE.name
        && t.get(keys::filter::NOISE_SOURCE.name) == Some(&explicit)
    {
        t.entry(keys::filter::R_DEG2_S2.name)
            .or_insert(toml::Value::Float(0.01));
        t.entry(keys::filter::Q_DEG2_S4.name)
            .or_insert(toml::Value::Float(5.0));
    }
    let f: PlatformFile = toml::Value::Table(root)
        .try_into()
        .map_err(|e: toml::de::Error| e.to_string())?;
    Platform::from_file(&f).map_err(|e| e.to_string())
}

/// Values just inside and just outside what `allowed` states (at 800 Hz for the cutoffs).
fn inside_and_outside(allowed: &Allowed) -> (Vec<toml::Value>, Vec<toml::Value>) {
    use toml::Value::{Array, Float, Integer, String as Text};
    let v3 = |x: f64| Array(vec![Float(x), Float(0.0), Float(1.0)]);
    match *allowed {
        Allowed::Any => (vec![], vec![]),
        Allowed::Number {
            lo,
            lo_inclusive,
            hi,
        } => {
            // Near an exclusive bottom: a thousandth of the range above it.
            let (lo_in, lo_out) = if lo_inclusive {
                (lo, lo - 1.0)
            } else {
                (lo + 1e-3 * (hi - lo), lo)
            };
            (
                vec![Float(lo_in), Float(hi)],
                vec![Float(lo_out), Float(2.0 * hi), Float(f64::NAN)],
            )
        }
        Allowed::BelowNyquist => (vec![Float(399.0)], vec![Float(0.0), Float(400.0)]),
        Allowed::Components { bound } => (vec![v3(bound)], vec![v3(2.0 * bound), v3(f64::NAN)]),
        Allowed::Band { hi } => {
            let band = |a: f64, b: f64| Array(vec![Float(a), Float(b)]);
            (
                vec![band(1.0, hi)],
                vec![band(1.0, 2.0 * hi), band(2.0, 1.0)],
            )
        }
        Allowed::Order { lo, hi } => (
            vec![Integer(lo.into()), Integer(hi.into())],
            vec![Integer(i64::from(lo) - 1), Integer(i64::from(hi) + 1)],
        ),
        Allowed::OneOf(names) => (
            names.iter().map(|n| Text(n.to_string())).collect(),
            vec![Text("furlong".into())],
        ),
    }
}

#[test]
fn every_key_is_checked_against_its_table_entry() {
    for table in keys::TABLES {
        let prefix = match table.name {
            "" => String::new(),
            name if table.array => format!("{name}[1]."),
            name => format!("{name}."),
        };
        for key in table.keys {
            // The axes are checked for the gyros they need (tested in tests/analysis/sim_platform.rs).
            let axes_list = table.name.is_empty() && key.name == keys::top::AXES.name;
            let (inside, outside) = inside_and_outside(&key.allowed);
            for v in inside.into_iter().filter(|_| !axes_list) {
                let ok = with_value(table, key, v.clone());
                assert!(ok.is_ok(), "{prefix}{} = {v}: {ok:?}", key.name);
            }
            for v in outside {
                let v = if axes_list {
                    toml::Value::Array(vec![v])
                } else {
                    v
                };
                let e =
                    with_value(table, key, v.clone()).expect_err(&format!("{} = {v}", key.name));
                if matches!(key.allowed, Allowed::OneOf(_)) && key.name != "column_unit" {
                    // Enum names: serde rejects the value and lists the names.
                    assert!(e.contains("furlong"), "{prefix}{} = {v}: {e}", key.name);
                    continue;
                }
                let culprit = format!("`{prefix}{}` = ", key.name);
                assert!(
                    e.contains(&culprit) && e.contains("is out of range") && e.contains(key.unit),
                    "{prefix}{} = {v}: {e}",
                    key.name
                );
            }
        }
    }
}

#[test]
fn column_unit_names_are_the_column_units_symbols() {
    for (table, key) in [
        (&keys::gyro::TABLE, &keys::gyro::COLUMN_UNIT),
        (
            &keys::accelerometer::TABLE,
            &keys::accelerometer::COLUMN_UNIT,
        ),
    ] {
        let Allowed::OneOf(names) = key.allowed else {
            panic!("{} lists its units", key.name)
        };
        for name in names {
            let p = with_value(table, key, toml::Value::String(name.to_string())).unwrap();
            let unit = match table.name {
                "gyro" => p.gyros[0].column_unit,
                _ => p.accelerometers[0].column_unit,
            };
            assert_eq!(unit.symbol(), *name);
        }
    }
}
