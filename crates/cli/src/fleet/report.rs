//! `summary.html`: the logs of a multi-log run side by side — a bar chart of one result per
//! log and column (the ARW for `noise`), the key columns, and the whole summary table.

use serde_json::Value;

use super::summary::Summary;
use crate::report::{Axis, Cell, Figure, Report, Table};

/// A header cell `name[unit]` split into name and unit.
fn split_header(h: &str) -> (&str, &str) {
    match h.split_once('[') {
        Some((name, unit)) => (name, unit.trim_end_matches(']')),
        None => (h, ""),
    }
}

fn cell(v: Option<&Value>) -> Cell {
    match v {
        None | Some(Value::Null) => Cell::empty(),
        Some(Value::Number(n)) if n.is_u64() || n.is_i64() => Cell::text(n.to_string()),
        Some(Value::Number(n)) => Cell::num(n.as_f64().unwrap_or(f64::NAN), 4),
        Some(Value::String(s)) => Cell::text(s.clone()),
        Some(v) => Cell::text(v.to_string()),
    }
}

fn table(caption: &str, summary: &Summary, heads: &[&str]) -> Table {
    let mut t = Table::new(caption);
    for h in heads {
        let (name, unit) = split_header(h);
        t.column(name, unit);
    }
    for r in &summary.rows {
        let failed = r.get("status").and_then(Value::as_str) == Some("failed");
        t.row(heads.iter().map(|h| {
            let c = cell(r.get(h));
            if failed && *h == "status" { c.bad() } else { c }
        }));
    }
    t
}

/// The page.
pub fn summary_report(summary: &Summary, command_line: &[String]) -> Report {
    let kind = summary.kind;
    let mut report = Report::new(format!(
        "gyroaid {}: {} logs compared",
        kind.command(),
        summary.logs()
    ));
    report.subtitle(format!(
        "{} logs, {} failed; one result folder per log beside this page, all values in summary.csv and summary.json",
        summary.logs(),
        summary.failed()
    ));
    report.command_line(command_line.iter().cloned());

    // The plotted value per log (categories) and group (column, axis or signal); a delay
    // signal measured at several frequencies shows its first.
    let (value, group) = kind.plotted();
    let mut logs: Vec<String> = Vec::new();
    let mut groups: Vec<String> = Vec::new();
    for r in &summary.rows {
        if r.get("status").and_then(Value::as_str) != Some("ok") {
            continue;
        }
        let log = r
            .get("log")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        if !logs.contains(&log) {
            logs.push(log);
        }
        let g = r
            .get(group)
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let s = report.section("Comparison");
    if !logs.is_empty() {
        let (name, unit) = split_header(value);
        let labels: Vec<String> = logs
            .iter()
            .map(|l| {
                std::path::Path::new(l)
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| l.clone())
            })
            .collect();
        let mut fig = Figure::bars(
            format!("{name} per log and {group}"),
            &labels,
            Axis::linear(name, unit),
        );
        for g in &groups {
            let values: Vec<f64> = logs
                .iter()
                .map(|l| {
                    summary
                        .rows
                        .iter()
                        .find(|r| {
                            r.get("log").and_then(Value::as_str) == Some(l.as_str())
                                && r.get(group).and_then(Value::as_str) == Some(g.as_str())
                        })
                        .and_then(|r| r.get(value))
                        .and_then(Value::as_f64)
                        .unwrap_or(f64::NAN)
                })
                .collect();
            fig.plot().bar_group(g.clone(), &values);
        }
        fig.plot().bar_values(3);
        fig.caption(format!(
            "{value} of each log (bars left out where the value is missing); the logs in the order of the tables below."
        ));
        s.figure(fig);
    }
    let mut key: Vec<&str> = vec!["log", "status"];
    key.extend(kind.key_columns());
    s.table(table("Key results per log", summary, &key));
    if summary.failed() > 0 {
        s.table(table(
            "Logs that failed",
            &Summary {
                kind,
                header: summary.header.clone(),
                rows: summary
                    .rows
                    .iter()
                    .filter(|r| r.get("status").and_then(Value::as_str) == Some("failed"))
                    .cloned()
                    .collect(),
            },
            &["log", "format", "error"],
        ));
    }
    let all: Vec<&str> = summary.header.iter().map(String::as_str).collect();
    report
        .section("All values")
        .table(table("The summary table (summary.csv)", summary, &all));
    report
}
