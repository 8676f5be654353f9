//! The results table of the compared policies, and the comparison's summary.

use super::{Chosen, Source};
use crate::results::{self, ResultRow};
use std::collections::BTreeMap;
use std::fmt::Write;

/// The columns' per-seed results, one row per suite and metric and one column per
/// compared policy, as Markdown.
pub(super) fn results_table(sources: &[Source], chosen: &[Chosen], titles: &[String]) -> String {
    let mut read: BTreeMap<usize, Vec<ResultRow>> = BTreeMap::new();
    for c in chosen {
        if let std::collections::btree_map::Entry::Vacant(v) = read.entry(c.source) {
            // A recording without results (e.g. one written live and stopped) still compares.
            v.insert(results::read(&sources[c.source].path).unwrap_or_default());
        }
    }
    // Each column's rows (one per suite), found once.
    let rows: Vec<Vec<&ResultRow>> = chosen
        .iter()
        .map(|c| {
            read[&c.source]
                .iter()
                .filter(|r| r.method == c.drawn.policy && r.seed == c.drawn.seed as i64)
                .collect()
        })
        .collect();
    let mut keys: Vec<(String, String)> = Vec::new();
    for column in &rows {
        for r in column {
            for m in r.metrics.keys() {
                let k = (r.suite.clone(), m.clone());
                if !keys.contains(&k) {
                    keys.push(k);
                }
            }
        }
    }
    let cell = |column: &[&ResultRow], suite: &str, metric: &str| -> Option<f64> {
        column
            .iter()
            .find(|r| r.suite == suite)
            .and_then(|r| r.metrics.get(metric).copied())
    };
    // A policy's memory measures repeat in every suite: shown once where they agree.
    let whole_policy = |metric: &str| -> bool {
        if !metric.starts_with("effective_dims") {
            return false;
        }
        let suites: Vec<&String> = keys
            .iter()
            .filter(|k| k.1 == metric)
            .map(|k| &k.0)
            .collect();
        suites.len() > 1
            && rows.iter().all(|column| {
                let mut values = suites.iter().filter_map(|s| cell(column, s, metric));
                let first = values.next();
                values.all(|v| Some(v) == first)
            })
    };
    let mut out = String::new();
    let _ = writeln!(out, "| suite | metric | {} |", titles.join(" | "));
    let _ = writeln!(out, "|---|---|{}", "---|".repeat(titles.len()));
    let row = |out: &mut String, place: &str, suite: &str, metric: &str| {
        let cells: Vec<String> = rows
            .iter()
            .map(|column| cell(column, suite, metric).map_or("-".to_owned(), number))
            .collect();
        let _ = writeln!(out, "| {place} | {metric} | {} |", cells.join(" | "));
    };
    let mut once: Vec<&(String, String)> = Vec::new();
    for k in keys.iter().filter(|k| whole_policy(&k.1)) {
        if !once.iter().any(|o| o.1 == k.1) {
            once.push(k);
        }
    }
    for (suite, metric) in &once {
        row(&mut out, "every suite", suite, metric);
    }
    for (suite, metric) in keys.iter().filter(|k| !whole_policy(&k.1)) {
        // The grid's results have no suite.
        let place = if suite.is_empty() {
            "-"
        } else {
            suite.as_str()
        };
        row(&mut out, place, suite, metric);
    }
    out
}

/// Counts as integers, the rest with four significant digits.
pub(super) fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e9 {
        format!("{v:.0}")
    } else if v.abs() >= 100.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

pub(super) fn summary_markdown(sources: &[Source], titles: &[String], table: &str) -> String {
    let mut out = String::from("# Side by side\n\n");
    for s in sources {
        let _ = writeln!(
            out,
            "- **{}**: `{}` (under `/{}`)",
            s.label,
            s.path.display(),
            s.prefix
        );
    }
    let _ = writeln!(out, "\nColumns: {}.\n\n{table}", titles.join("; "));
    out
}
