//! Merging a sweep's shards into its table (one CSV row per cell, method, seed and
//! suite, with the cell's settings as columns) and its recording (what produced it,
//! an overview per metric over cells and methods, each cell's training curves).

use super::jobs::{recording_id, shard_path, verify};
use super::{file_name, Sweep};
use crate::analysis::stats::mean_std;
use crate::error::{Error, Result};
use crate::record::blueprint::sweep_layout;
use crate::record::reader::read_scalars;
use crate::record::style::method_color;
use crate::record::{paths, Recorder, SeriesStyle};
use crate::results::{self, csv, ResultRow};
use crate::scenario::Method;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Reads every job's shard; a missing one is an error naming the jobs still to run.
pub fn read_shards(sweep: &Sweep, out: &Path) -> Result<Vec<(usize, ResultRow)>> {
    let missing = missing_jobs(sweep, out);
    if !missing.is_empty() {
        return Err(Error::Usage(format!(
            "{}: {} of {} jobs have no shard in {} yet: {} (run them with --job K, or merge what exists with --collect --partial)",
            sweep.source.display(),
            missing.len(),
            sweep.jobs().len(),
            out.join("jobs").display(),
            join(&missing)
        )));
    }
    read_finished(sweep, out)
}

/// The indices of the jobs whose shard does not exist yet.
pub fn missing_jobs(sweep: &Sweep, out: &Path) -> Vec<usize> {
    let jobs = sweep.jobs();
    let missing = jobs.iter().filter(|j| !shard_path(sweep, out, j).exists());
    missing.map(|j| j.index).collect()
}

fn join(jobs: &[usize]) -> String {
    let names: Vec<String> = jobs.iter().map(usize::to_string).collect();
    names.join(" ")
}

/// The rows of every shard that exists.
fn read_finished(sweep: &Sweep, out: &Path) -> Result<Vec<(usize, ResultRow)>> {
    let mut rows = Vec::new();
    for j in &sweep.jobs() {
        let shard = shard_path(sweep, out, j);
        if shard.exists() {
            verify(sweep, out, j)?;
            for r in results::read(&shard)? {
                rows.push((j.cell, r));
            }
        }
    }
    Ok(rows)
}

/// The sweep's table as CSV.
pub fn render_csv(sweep: &Sweep, rows: &[(usize, ResultRow)]) -> String {
    let metrics = results::metric_names(rows.iter().map(|(_, r)| r));
    let head = ["cell".to_owned()]
        .into_iter()
        .chain(sweep.axes.iter().map(|a| a.key.clone()))
        .chain(["method", "seed", "suite"].map(String::from))
        .chain(metrics.iter().cloned());
    let mut out = csv::line(head);
    for (ci, r) in rows {
        let cell = &sweep.cells[*ci];
        let fields = [cell.name.clone()]
            .into_iter()
            .chain(cell.settings.iter().map(|(_, v)| v.clone()))
            .chain([r.method.clone(), r.seed.to_string(), r.suite.clone()])
            .chain(
                metrics
                    .iter()
                    .map(|m| csv::number(r.metrics.get(m).copied())),
            );
        out += &csv::line(fields);
    }
    out
}

/// A sweep table that holds `collected` (this machine's jobs) and, of `kept` (a table
/// of the same sweep written earlier, e.g. on other machines), the rows of every job
/// `collected` does not hold; rows in the plan's job order. `Err` says why the two
/// cannot be merged: other columns, or a row of no job of this sweep.
pub fn merge_tables(
    sweep: &Sweep,
    kept: &str,
    collected: &str,
) -> std::result::Result<String, String> {
    let (Some(head), Some(kept_head)) = (collected.lines().next(), kept.lines().next()) else {
        return Err("a table without a header line".into());
    };
    if head != kept_head {
        return Err(format!(
            "its columns differ from the collected table's (it has {}, the sweep {}): was it written by another version of the sweep?",
            csv::split(kept_head).len(),
            csv::split(head).len()
        ));
    }
    let jobs = sweep.jobs();
    // A row's job: its cell (column 0), method and seed (after the axis columns).
    let at = 1 + sweep.axes.len();
    let job_of = |line: &str| -> std::result::Result<usize, String> {
        let f = csv::split(line);
        let (cell, method, seed) = (&f[0], f.get(at), f.get(at + 1));
        jobs.iter()
            .find(|j| {
                sweep.cells[j.cell].name == *cell
                    && method.is_some_and(|m| m == j.method.key())
                    && seed.is_some_and(|s| *s == j.seed.to_string())
            })
            .map(|j| j.index)
            .ok_or_else(|| format!("its row {line:?} is no job of this sweep"))
    };
    let mut rows: Vec<(usize, &str)> = Vec::new();
    for line in collected.lines().skip(1) {
        rows.push((job_of(line)?, line));
    }
    let here: std::collections::BTreeSet<usize> = rows.iter().map(|(j, _)| *j).collect();
    for line in kept.lines().skip(1) {
        let job = job_of(line)?;
        if !here.contains(&job) {
            rows.push((job, line));
        }
    }
    // Stable: a job's rows keep their suite order.
    rows.sort_by_key(|(j, _)| *j);
    let mut out = format!("{head}\n");
    for (_, line) in rows {
        out += line;
        out.push('\n');
    }
    Ok(out)
}

/// `(suite, metric)` pairs in first-seen order, and the methods present.
fn series(rows: &[(usize, ResultRow)]) -> (Vec<(String, String)>, Vec<Method>) {
    let mut pairs: Vec<(String, String)> = Vec::new();
    let mut methods: Vec<Method> = Vec::new();
    for (_, r) in rows {
        for k in r.metrics.keys() {
            let p = (r.suite.clone(), k.clone());
            if !pairs.contains(&p) {
                pairs.push(p);
            }
        }
        if let Some(m) = Method::from_key(&r.method) {
            if !methods.contains(&m) {
                methods.push(m);
            }
        }
    }
    methods.sort();
    (pairs, methods)
}

/// The values of `metric` in `suite` over the seeds of one cell and method.
fn values(
    rows: &[(usize, ResultRow)],
    cell: usize,
    m: Method,
    suite: &str,
    metric: &str,
) -> Vec<f64> {
    rows.iter()
        .filter(|(i, r)| *i == cell && r.method == m.key() && r.suite == suite)
        .filter_map(|(_, r)| r.metrics.get(metric).copied())
        .collect()
}

/// Mean ± std over seeds per cell, method and (suite, metric), as a markdown table.
fn summary_markdown(
    sweep: &Sweep,
    rows: &[(usize, ResultRow)],
    missing: &[usize],
    text: &str,
) -> String {
    let (pairs, methods) = series(rows);
    let mut md = format!(
        "# {}\n\n{}\n\nSweep file `{}`, {} cells, {} jobs; rows per seed in the CSV beside this recording.\n\n",
        sweep.name,
        sweep.description,
        sweep.source.display(),
        sweep.cells.len(),
        sweep.jobs().len()
    );
    if !missing.is_empty() {
        let _ = writeln!(
            md,
            "**Partial**: {} of {} jobs not run yet (jobs {}); the means below are over the seeds that exist.\n",
            missing.len(),
            sweep.jobs().len(),
            join(missing)
        );
    }
    md += "| # | cell |\n|---|---|\n";
    for (i, c) in sweep.cells.iter().enumerate() {
        let mark = if sweep.reference == Some(i) {
            " (reference)"
        } else {
            ""
        };
        let _ = writeln!(md, "| {i} | `{}`{mark} |", c.name);
    }
    md += "\n## Mean ± std over seeds\n\n| cell | method | suite | metric | value |\n|---|---|---|---|---|\n";
    for (ci, c) in sweep.cells.iter().enumerate() {
        for &m in &methods {
            for (suite, metric) in &pairs {
                let v = values(rows, ci, m, suite, metric);
                if v.is_empty() {
                    continue;
                }
                let (mean, std) = mean_std(&v);
                let _ = writeln!(
                    md,
                    "| {} | {} | {suite} | {metric} | {mean:.3} ± {std:.3} (n = {}) |",
                    c.name,
                    m.label(),
                    v.len()
                );
            }
        }
    }
    md += "\n## The sweep file\n\n```toml\n";
    md += text;
    md += "\n```\n";
    md
}

/// Writes `OUT/NAME.csv` and `OUT/NAME.rrd` from the shards; returns both paths.
pub fn collect(sweep: &Sweep, out: &Path) -> Result<(PathBuf, PathBuf)> {
    collect_to(sweep, out, None)
}

/// As [`collect`], the recording also streamed to a viewer watching the sweep.
pub fn collect_to(
    sweep: &Sweep,
    out: &Path,
    live: Option<&crate::record::live::Live>,
) -> Result<(PathBuf, PathBuf)> {
    let rows = read_shards(sweep, out)?;
    write_collected(sweep, out, &rows, &[], live)
}

/// As [`collect`] from the shards that exist (at least one), for a sweep still running;
/// also returns the jobs left out, which the recording's summary names.
pub fn collect_partial(sweep: &Sweep, out: &Path) -> Result<(PathBuf, PathBuf, Vec<usize>)> {
    collect_partial_to(sweep, out, None)
}

/// As [`collect_partial`], the recording also streamed to a viewer.
pub fn collect_partial_to(
    sweep: &Sweep,
    out: &Path,
    live: Option<&crate::record::live::Live>,
) -> Result<(PathBuf, PathBuf, Vec<usize>)> {
    let missing = missing_jobs(sweep, out);
    if missing.len() == sweep.jobs().len() {
        return Err(Error::Usage(format!(
            "{}: no job has a shard in {} yet (run them with --job K)",
            sweep.source.display(),
            out.join("jobs").display()
        )));
    }
    let rows = read_finished(sweep, out)?;
    let (csv, rrd) = write_collected(sweep, out, &rows, &missing, live)?;
    Ok((csv, rrd, missing))
}

fn write_collected(
    sweep: &Sweep,
    out: &Path,
    rows: &[(usize, ResultRow)],
    missing: &[usize],
    live: Option<&crate::record::live::Live>,
) -> Result<(PathBuf, PathBuf)> {
    let csv = out.join(format!("{}.csv", file_name(&sweep.name)));
    std::fs::write(&csv, render_csv(sweep, rows)).map_err(|source| Error::Io {
        path: csv.clone(),
        source,
    })?;
    let rrd = out.join(format!("{}.rrd", file_name(&sweep.name)));
    let text = std::fs::read_to_string(&sweep.source).unwrap_or_default();
    let (pairs, methods) = series(rows);
    let layout = sweep_layout(&pairs, &methods);
    let rec = Recorder::create(&rrd, &sweep.name, Some(&recording_id(sweep)), layout, live)?;
    rec.send_name(&sweep.name)?;
    rec.markdown(
        paths::SWEEP_SETTINGS,
        &summary_markdown(sweep, rows, missing, &text),
    )?;
    for (suite, metric) in &pairs {
        for &m in &methods {
            let means: Vec<f64> = (0..sweep.cells.len())
                .map(|ci| {
                    let v = values(rows, ci, m, suite, metric);
                    if v.is_empty() {
                        f64::NAN
                    } else {
                        mean_std(&v).0
                    }
                })
                .collect();
            let overview = paths::sweep_overview(suite, metric, m);
            rec.static_bars(&overview, &means, method_color(m))?;
            // The path: the mean over seeds against the cell index, the reference marked.
            let (cells, finite): (Vec<i64>, Vec<f64>) = means
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(i, &v)| (i as i64, v))
                .unzip();
            rec.curve(
                &paths::sweep_by_cell_mean(suite, metric, m),
                paths::CELL,
                &cells,
                &finite,
                &SeriesStyle {
                    name: format!("{} mean over seeds", m.label()),
                    color: method_color(m),
                    width: 3.5,
                },
            )?;
            if let Some(r) = sweep.reference.filter(|&r| means[r].is_finite()) {
                rec.marker(
                    &paths::sweep_by_cell_reference(suite, metric, m),
                    paths::CELL,
                    r as i64,
                    means[r],
                    &format!("reference: {}", sweep.cells[r].name),
                    [20, 20, 20],
                )?;
            }
            // The spread: each seed's value against the cell index, one series per seed.
            let mut seeds: Vec<i64> = rows.iter().map(|(_, r)| r.seed).collect();
            seeds.sort();
            seeds.dedup();
            for seed in seeds {
                let (cells, values): (Vec<i64>, Vec<f64>) = rows
                    .iter()
                    .filter(|(_, r)| r.method == m.key() && &r.suite == suite && r.seed == seed)
                    .filter_map(|(i, r)| r.metrics.get(metric).map(|v| (*i as i64, *v)))
                    .unzip();
                if cells.is_empty() {
                    continue;
                }
                rec.curve(
                    &paths::sweep_by_cell_seed(suite, metric, m, seed as u64),
                    paths::CELL,
                    &cells,
                    &values,
                    &SeriesStyle {
                        name: format!("{} seed {seed}", m.label()),
                        color: method_color(m),
                        width: 1.0,
                    },
                )?;
            }
        }
    }
    // Each cell's training curves, from its shards, under sweep/curves/CELL/...
    for j in sweep
        .jobs()
        .into_iter()
        .filter(|j| !missing.contains(&j.index))
    {
        let shard = shard_path(sweep, out, &j);
        let curves = read_scalars(&shard, "curves", paths::EPOCH)
            .map_err(|e| Error::Recording(format!("{}: {e}", shard.display())))?;
        let cell = file_name(&sweep.cells[j.cell].name);
        for (entity, values) in curves {
            let rest = entity.trim_start_matches('/').trim_start_matches("curves/");
            // Per-run curves only (they name the seed); the per-method means are derived.
            if !rest.contains("/seed_") {
                continue;
            }
            let (times, vals): (Vec<i64>, Vec<f64>) = values.into_iter().unzip();
            let target = paths::sweep_cell_curve(&cell, rest);
            rec.curve(
                &target,
                paths::EPOCH,
                &times,
                &vals,
                &SeriesStyle {
                    name: format!(
                        "{} {} seed {}",
                        sweep.cells[j.cell].name,
                        j.method.label(),
                        j.seed
                    ),
                    color: method_color(j.method),
                    width: 1.0,
                },
            )?;
        }
    }
    rec.finish()?;
    Ok((csv, rrd))
}
