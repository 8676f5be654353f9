//! Running a sweep on this machine: cell after cell through `amr run`'s machinery (so
//! trained maze policies are reused through their checkpoints and interrupted jobs
//! resume), then one CSV over every cell with the cell's settings as columns.

use super::{file_name, Sweep};
use crate::error::{Error, Result};
use crate::record::results::{self, ResultRow};
use crate::run::{run_scenario, RunOptions};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Runs every cell of `sweep`, writing each cell's recording to `out/cells/` and the
/// merged per-seed table to `out/NAME.csv`; returns the CSV's path.
pub fn run(sweep: &Sweep, out: &Path, options: &RunOptions) -> Result<PathBuf> {
    let cells_dir = out.join("cells");
    std::fs::create_dir_all(&cells_dir).map_err(|source| Error::Io {
        path: cells_dir.clone(),
        source,
    })?;
    let mut rows: Vec<(usize, ResultRow)> = Vec::new();
    for (i, cell) in sweep.cells.iter().enumerate() {
        let mut s = cell.scenario.clone();
        s.record.path = cells_dir.join(format!("{}.rrd", file_name(&cell.name)));
        if !options.quiet {
            eprintln!(
                "sweep {}: cell {}/{}: {}",
                sweep.name,
                i + 1,
                sweep.cells.len(),
                cell.name
            );
        }
        run_scenario(&s, options)?;
        for r in results::read(&s.record.path)? {
            rows.push((i, r));
        }
    }
    let csv = out.join(format!("{}.csv", file_name(&sweep.name)));
    let text = render(sweep, &rows);
    std::fs::write(&csv, text).map_err(|source| Error::Io {
        path: csv.clone(),
        source,
    })?;
    Ok(csv)
}

/// One row per cell, method, seed and suite: the cell's name and settings, then every
/// metric any cell recorded (empty where a cell has none).
pub fn render(sweep: &Sweep, rows: &[(usize, ResultRow)]) -> String {
    let mut metrics: Vec<String> = Vec::new();
    for (_, r) in rows {
        for k in r.metrics.keys() {
            if !metrics.contains(k) {
                metrics.push(k.clone());
            }
        }
    }
    let axes: Vec<&str> = sweep.axes.iter().map(|a| a.key.as_str()).collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "cell,{},method,seed,suite,{}",
        axes.join(","),
        metrics.join(",")
    );
    let quote = |s: &str| {
        if s.contains(',') || s.contains('"') {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_owned()
        }
    };
    for (ci, r) in rows {
        let cell = &sweep.cells[*ci];
        let settings: Vec<String> = cell.settings.iter().map(|(_, v)| quote(v)).collect();
        let values: Vec<String> = metrics
            .iter()
            .map(|m| r.metrics.get(m).map(|v| v.to_string()).unwrap_or_default())
            .collect();
        let _ = writeln!(
            out,
            "{},{},{},{},{},{}",
            quote(&cell.name),
            settings.join(","),
            r.method,
            r.seed,
            r.suite,
            values.join(",")
        );
    }
    out
}
