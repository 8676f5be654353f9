//! Merging a sweep's shards into its table (one CSV row per cell, method, seed and
//! suite, with the cell's settings as columns) and its recording (what produced it,
//! an overview per metric over cells and methods, each cell's training curves).

use super::jobs::{recording_id, shard_path};
use super::{file_name, Sweep};
use crate::analysis::stats::mean_std;
use crate::error::{Error, Result};
use crate::record::reader::read_scalars;
use crate::record::results::{self, ResultRow};
use crate::record::style::method_color;
use crate::record::{paths, Recorder, SeriesStyle};
use crate::scenario::Method;
use rerun::blueprint::{
    BarChartView, Blueprint, ContainerLike, Grid, Tabs, TextDocumentView, TimePanel, TimeSeriesView,
};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The timeline of the per-seed spread: the cell's index in the sweep.
pub const CELL: &str = "cell";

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
            for r in results::read(&shard)? {
                rows.push((j.cell, r));
            }
        }
    }
    Ok(rows)
}

fn quote(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// The sweep's table as CSV.
pub fn render_csv(sweep: &Sweep, rows: &[(usize, ResultRow)]) -> String {
    let metrics = results::metric_names(rows.iter().map(|(_, r)| r));
    let axes: Vec<String> = sweep.axes.iter().map(|a| quote(&a.key)).collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "cell,{},method,seed,suite,{}",
        axes.join(","),
        metrics.join(",")
    );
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

fn overview_entity(suite: &str, metric: &str, method: Method) -> String {
    if suite.is_empty() {
        format!("sweep/overview/{metric}/{}", method.key())
    } else {
        format!("sweep/overview/{suite}/{metric}/{}", method.key())
    }
}

fn by_cell_root(suite: &str, metric: &str) -> String {
    if suite.is_empty() {
        format!("sweep/by_cell/{metric}")
    } else {
        format!("sweep/by_cell/{suite}/{metric}")
    }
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

/// The metrics a sweep is read by first, in this order: their paths over the cells
/// open the recording (in the grid's results or the maze's `testing` suite).
const HEADLINE: [&str; 8] = [
    "cost",
    "success",
    "effective_dims",
    "effective_dims_late_median",
    "pruned_memory_dim",
    "memory_states",
    "wall_following",
    "diagonal",
];

/// The headline `(suite, metric)` pairs present in the rows.
fn headline(pairs: &[(String, String)]) -> Vec<(String, String)> {
    let suite = if pairs.iter().any(|(s, _)| s == "testing") {
        "testing"
    } else {
        pairs.first().map_or("", |(s, _)| s.as_str())
    };
    HEADLINE
        .iter()
        .filter_map(|m| pairs.iter().find(|(s, k)| s == suite && k == m).cloned())
        .collect()
}

fn path_view((suite, metric): &(String, String)) -> ContainerLike {
    TimeSeriesView::new(format!(
        "{suite} {metric}: every seed, by cell (x = cell #)"
    ))
    .with_origin(format!("/{}", by_cell_root(suite, metric)))
    .into()
}

fn layout(rows: &[(usize, ResultRow)]) -> Blueprint {
    let (pairs, methods) = series(rows);
    // The sweep is read along its cells: the headline paths first, on the cell timeline.
    let first: ContainerLike = Grid::new(
        std::iter::once(
            TextDocumentView::new("Sweep")
                .with_origin("/sweep/settings")
                .into(),
        )
        .chain(headline(&pairs).iter().map(path_view))
        .collect::<Vec<ContainerLike>>(),
    )
    .into();
    let bars: Vec<ContainerLike> = pairs
        .iter()
        .flat_map(|(suite, metric)| {
            methods.iter().map(move |&m| {
                let title = if suite.is_empty() {
                    format!("{metric}, {} (mean over seeds, by cell)", m.label())
                } else {
                    format!("{suite} {metric}, {} (mean over seeds, by cell)", m.label())
                };
                BarChartView::new(title)
                    .with_origin(format!("/{}", overview_entity(suite, metric, m)))
                    .into()
            })
        })
        .collect();
    let overview: ContainerLike = Grid::new(bars).into();
    let spread: ContainerLike = Grid::new(pairs.iter().map(path_view).collect::<Vec<_>>()).into();
    let curves: ContainerLike =
        TimeSeriesView::new("Training curves, every cell (on the epoch timeline)")
            .with_origin("/sweep/curves")
            .into();
    Blueprint::new(Tabs::new(vec![first, overview, spread, curves]))
        .with_time_panel(TimePanel::new().with_timeline(CELL))
}

/// Writes `OUT/NAME.csv` and `OUT/NAME.rrd` from the shards; returns both paths.
pub fn collect(sweep: &Sweep, out: &Path) -> Result<(PathBuf, PathBuf)> {
    let rows = read_shards(sweep, out)?;
    write_collected(sweep, out, &rows, &[])
}

/// As [`collect`] from the shards that exist (at least one), for a sweep still running;
/// also returns the jobs left out, which the recording's summary names.
pub fn collect_partial(sweep: &Sweep, out: &Path) -> Result<(PathBuf, PathBuf, Vec<usize>)> {
    let missing = missing_jobs(sweep, out);
    if missing.len() == sweep.jobs().len() {
        return Err(Error::Usage(format!(
            "{}: no job has a shard in {} yet (run them with --job K)",
            sweep.source.display(),
            out.join("jobs").display()
        )));
    }
    let rows = read_finished(sweep, out)?;
    let (csv, rrd) = write_collected(sweep, out, &rows, &missing)?;
    Ok((csv, rrd, missing))
}

fn write_collected(
    sweep: &Sweep,
    out: &Path,
    rows: &[(usize, ResultRow)],
    missing: &[usize],
) -> Result<(PathBuf, PathBuf)> {
    let csv = out.join(format!("{}.csv", file_name(&sweep.name)));
    std::fs::write(&csv, render_csv(sweep, rows)).map_err(|source| Error::Io {
        path: csv.clone(),
        source,
    })?;
    let rrd = out.join(format!("{}.rrd", file_name(&sweep.name)));
    let text = std::fs::read_to_string(&sweep.source).unwrap_or_default();
    let rec = Recorder::create(&rrd, &sweep.name, Some(&recording_id(sweep)), layout(rows))?;
    rec.send_name(&sweep.name)?;
    rec.markdown(
        "sweep/settings",
        &summary_markdown(sweep, rows, missing, &text),
    )?;
    let (pairs, methods) = series(rows);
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
            rec.static_bars(&overview_entity(suite, metric, m), &means, method_color(m))?;
            // The path: the mean over seeds against the cell index, the reference marked.
            let root = format!("{}/{}", by_cell_root(suite, metric), m.key());
            let (cells, finite): (Vec<i64>, Vec<f64>) = means
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(i, &v)| (i as i64, v))
                .unzip();
            rec.curve(
                &format!("{root}/mean"),
                CELL,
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
                    &format!("{root}/reference"),
                    CELL,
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
                    &format!("{}/{}/seed_{seed:02}", by_cell_root(suite, metric), m.key()),
                    CELL,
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
            let target = format!("sweep/curves/{cell}/{rest}");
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
