//! Sweeps: a scenario plus axes. The cartesian product of the axes' values gives the
//! cells (or `cells` lists them, for one-change-at-a-time ablations); each cell is a
//! scenario validated like any other, and every (cell, method, seed) is one
//! deterministic job whose results do not depend on how the sweep is run.
//!
//! ```toml
//! base = "maze-quick.toml"
//! name = "quick-factorial"
//! [sweep]
//! seeds = 5
//! axes = { "train.gradient" = ["full-bptt", "one-step"], "train.lambda" = [0.0, 0.5] }
//! # or: cells = [{}, { "train.gradient" = "one-step" }, { "train.lambda" = 0.5 }]
//! ```

mod collect;
mod jobs;
pub mod slurm;

pub use collect::{
    collect, collect_partial, collect_partial_to, collect_to, merge_tables, missing_jobs,
    read_shards, render_csv,
};
pub use jobs::{job_scenario, recording_id, rekey, run_job, shard_path};

use crate::error::{Error, Result};
use crate::scenario::{self, Method, Scenario, Seeds};
use std::path::{Path, PathBuf};

/// One axis: a dotted scenario key and the values it takes, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Dotted key, e.g. `train.lambda` or `maze.sensor.model`.
    pub key: String,
    /// The values, as written.
    pub values: Vec<toml::Value>,
}

/// One cell of the product: a setting per axis and the scenario it gives.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// Readable, stable name, e.g. `gradient=one-step,lambda=0.5`.
    pub name: String,
    /// `(axis key, value as text)`, in axis order.
    pub settings: Vec<(String, String)>,
    /// The validated scenario of this cell.
    pub scenario: Scenario,
}

/// One unit of work: a method on a seed in a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SweepJob {
    /// Position in the plan.
    pub index: usize,
    /// Index into [`Sweep::cells`].
    pub cell: usize,
    /// The method.
    pub method: Method,
    /// The seed.
    pub seed: u64,
}

/// A loaded sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// Short name (output folder, CSV file).
    pub name: String,
    /// One line for `amr list`.
    pub description: String,
    /// The file it came from.
    pub source: PathBuf,
    /// The axes, sorted by key (the order TOML tables keep); for listed cells, every
    /// key a cell sets, in order of first appearance.
    pub axes: Vec<Axis>,
    /// The cells, the first axis varying slowest.
    pub cells: Vec<Cell>,
    /// The cell `[sweep] reference` names (e.g. the paper's setting), marked in the
    /// recording's plots and tables.
    pub reference: Option<usize>,
    /// Old spellings of settings read in the file or its bases, one message each.
    pub notices: Vec<String>,
}

/// Whether the file at `path` is a sweep (has a `[sweep]` table) rather than a scenario.
pub fn is_sweep(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.get("sweep").is_some_and(toml::Value::is_table))
}

/// A value as a cell name shows it: strings bare, numbers and booleans as TOML writes them.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Array(a) => format!(
            "[{}]",
            a.iter().map(value_text).collect::<Vec<_>>().join(",")
        ),
        other => other.to_string(),
    }
}

/// The cell name of `settings`: `key=value` joined by commas, each key shortened to
/// its last segment unless two axes share it.
pub fn cell_name(settings: &[(String, String)]) -> String {
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_owned();
    settings
        .iter()
        .map(|(k, v)| {
            let short = last(k);
            let shared = settings.iter().filter(|(o, _)| last(o) == short).count() > 1;
            format!("{}={v}", if shared { k.clone() } else { short })
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// A name safe as a file name: anything but letters, digits and `=.,_-` becomes `_`.
pub fn file_name(cell: &str) -> String {
    cell.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "=.,_-+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The cartesian product of the axes' value indices, the first axis slowest.
pub fn product(sizes: &[usize]) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    for &n in sizes {
        out = out
            .into_iter()
            .flat_map(|prefix| {
                (0..n).map(move |i| {
                    let mut p = prefix.clone();
                    p.push(i);
                    p
                })
            })
            .collect();
    }
    out
}

fn invalid(path: &Path, key: &str, message: impl Into<String>) -> Error {
    Error::Invalid {
        path: path.to_owned(),
        key: key.to_owned(),
        message: message.into(),
    }
}

/// The name of a listed cell that sets nothing: the base scenario itself.
pub const BASE_CELL: &str = "base";

/// `[sweep] cells`: each a table of dotted keys and their values (`{}`: the base).
fn list_cells(path: &Path, list: Vec<toml::Value>) -> Result<Vec<Pick>> {
    if list.is_empty() {
        return Err(invalid(path, "sweep.cells", "has no cells"));
    }
    list.into_iter()
        .enumerate()
        .map(|(i, c)| match c {
            toml::Value::Table(t) => Ok(t.into_iter().collect()),
            other => Err(invalid(
                path,
                &format!("sweep.cells[{i}]"),
                format!("must be a table of dotted keys, e.g. {{ \"train.lambda\" = 0.5 }}, got {other}"),
            )),
        })
        .collect()
}

/// The columns of listed cells: every key any cell sets, in order of first
/// appearance, with the values it takes.
fn columns(cells: &[Pick]) -> Vec<Axis> {
    let mut axes: Vec<Axis> = Vec::new();
    for (k, v) in cells.iter().flatten() {
        match axes.iter_mut().find(|a| a.key == *k) {
            Some(a) if !a.values.contains(v) => a.values.push(v.clone()),
            Some(_) => {}
            None => axes.push(Axis {
                key: k.clone(),
                values: vec![v.clone()],
            }),
        }
    }
    axes
}

/// What a cell that does not set `key` has there: the base file's value, or the
/// scenario's default.
fn inherited(table: &toml::Table, key: &str) -> String {
    let mut at = Some(table);
    let mut value = None;
    for part in key.split('.') {
        value = at.and_then(|t| t.get(part));
        at = value.and_then(toml::Value::as_table);
    }
    value.map_or_else(|| "default".to_owned(), value_text)
}

/// Reads a sweep file: the scenario it starts from (`base`, plus anything else the
/// file sets), `[sweep] seeds` and `[sweep] axes`; every cell is validated before any
/// work, and a bad axis names the file and the axis.
pub fn load(path: &Path) -> Result<Sweep> {
    let (mut table, notices) = scenario::merged_table(path)?;
    let Some(toml::Value::Table(sweep)) = table.remove("sweep") else {
        return Err(invalid(
            path,
            "sweep",
            "a sweep file needs a [sweep] table with `axes`",
        ));
    };
    let text = |key: &str| {
        table
            .get(key)
            .and_then(toml::Value::as_str)
            .unwrap_or_default()
            .to_owned()
    };
    let (name, description) = (text("name"), text("description"));
    let section = section(path, sweep)?;
    let listed_form = section.cells.is_some();
    let (axes, picks) = picks(path, section.axes, section.cells)?;
    let mut cells: Vec<Cell> = Vec::new();
    for pick in picks {
        let c = cell(path, &table, &axes, pick, listed_form, section.seeds)?;
        if cells.iter().any(|other| other.name == c.name) {
            return Err(invalid(
                path,
                "sweep.cells",
                format!("two cells are both {}", c.name),
            ));
        }
        cells.push(c);
    }
    let reference = reference_index(path, section.reference, &cells)?;
    Ok(Sweep {
        name,
        description,
        source: path.to_owned(),
        axes,
        cells,
        reference,
        notices,
    })
}

/// One cell as the dotted keys it sets, with their values, in order.
type Pick = Vec<(String, toml::Value)>;

/// The `[sweep]` table as written: its seeds, axes, listed cells and reference.
struct Section {
    seeds: Option<u64>,
    axes: Vec<Axis>,
    cells: Option<Vec<Pick>>,
    reference: Option<String>,
}

/// Reads the `[sweep]` table, refusing an unknown key or a value of the wrong form.
fn section(path: &Path, sweep: toml::Table) -> Result<Section> {
    let mut seeds = None;
    let mut axes = Vec::new();
    let mut listed = None;
    let mut reference = None;
    for (k, v) in sweep {
        match (k.as_str(), v) {
            ("reference", toml::Value::String(name)) => reference = Some(name),
            ("reference", v) => {
                return Err(invalid(
                    path,
                    "sweep.reference",
                    format!("must be a cell name such as \"lambda=0.1\", got {v}"),
                ))
            }
            ("seeds", toml::Value::Integer(n)) if n >= 1 => seeds = Some(n as u64),
            ("seeds", v) => {
                return Err(invalid(
                    path,
                    "sweep.seeds",
                    format!("must be an integer >= 1, got {v}"),
                ))
            }
            ("axes", toml::Value::Table(a)) => {
                for (key, values) in a {
                    let toml::Value::Array(values) = values else {
                        return Err(invalid(
                            path,
                            &format!("sweep.axes.\"{key}\""),
                            "must be a list of values",
                        ));
                    };
                    if values.is_empty() {
                        return Err(invalid(
                            path,
                            &format!("sweep.axes.\"{key}\""),
                            "has no values",
                        ));
                    }
                    axes.push(Axis { key, values });
                }
            }
            ("axes", _) => {
                return Err(invalid(
                    path,
                    "sweep.axes",
                    "must be a table: { \"train.lambda\" = [0.0, 0.5], ... }",
                ))
            }
            ("cells", toml::Value::Array(list)) => listed = Some(list_cells(path, list)?),
            ("cells", _) => {
                return Err(invalid(
                    path,
                    "sweep.cells",
                    "must be a list of tables: [{}, { \"train.lambda\" = 0.5 }, ...]",
                ))
            }
            (other, _) => {
                return Err(invalid(
                    path,
                    &format!("sweep.{other}"),
                    "unknown key; allowed: seeds, axes, cells, reference",
                ))
            }
        }
    }
    Ok(Section {
        seeds,
        axes,
        cells: listed,
        reference,
    })
}

/// The axes (the columns of the CSV) and every cell as the dotted keys it sets, in
/// order: every combination of `axes`, or the `listed` cells.
fn picks(
    path: &Path,
    mut axes: Vec<Axis>,
    listed: Option<Vec<Pick>>,
) -> Result<(Vec<Axis>, Vec<Pick>)> {
    let picks = match listed {
        Some(_) if !axes.is_empty() => {
            return Err(invalid(
                path,
                "sweep.cells",
                "give either `axes` (every combination) or `cells` (a list), not both",
            ))
        }
        Some(list) => {
            axes = columns(&list);
            list
        }
        None if axes.is_empty() => {
            return Err(invalid(
                path,
                "sweep.axes",
                "needs at least one axis (or a list of `cells`)",
            ))
        }
        None => {
            let sizes: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
            product(&sizes)
                .into_iter()
                .map(|pick| {
                    axes.iter()
                        .zip(&pick)
                        .map(|(a, &i)| (a.key.clone(), a.values[i].clone()))
                        .collect()
                })
                .collect()
        }
    };
    Ok((axes, picks))
}

/// One cell: the base `table` with the keys of `pick` set, validated as a scenario,
/// with its CSV columns (what it sets, else what it inherits).
fn cell(
    path: &Path,
    table: &toml::Table,
    axes: &[Axis],
    pick: Pick,
    listed_form: bool,
    seeds: Option<u64>,
) -> Result<Cell> {
    let mut t = table.clone();
    let mut set = Vec::new();
    for (k, v) in &pick {
        let key = match listed_form {
            true => format!("sweep.cells (\"{k}\")"),
            false => format!("sweep.axes.\"{k}\""),
        };
        scenario::set_key(&mut t, k, v.clone()).map_err(|m| invalid(path, &key, m))?;
        set.push((k.clone(), value_text(v)));
    }
    let cell = if set.is_empty() {
        BASE_CELL.to_owned()
    } else {
        cell_name(&set)
    };
    // Every column of the CSV: what the cell sets, else what it inherits.
    let settings = axes
        .iter()
        .map(|a| {
            let text = pick
                .iter()
                .find(|(k, _)| *k == a.key)
                .map_or_else(|| inherited(table, &a.key), |(_, v)| value_text(v));
            (a.key.clone(), text)
        })
        .collect();
    let mut s = scenario::from_table(t, path).map_err(|e| match e {
        Error::Invalid { key, message, .. } => {
            invalid(path, &key, format!("{message} (in cell {cell})"))
        }
        Error::Parse { message, .. } => Error::Parse {
            path: path.to_owned(),
            message: format!("cell {cell}: {message}"),
        },
        other => other,
    })?;
    if let Some(n) = seeds {
        s.seeds = Seeds {
            start: s.seeds.start,
            count: n,
        };
    }
    Ok(Cell {
        name: cell,
        settings,
        scenario: s,
    })
}

/// `[sweep] reference` as the index of the cell it names.
fn reference_index(
    path: &Path,
    reference: Option<String>,
    cells: &[Cell],
) -> Result<Option<usize>> {
    Ok(match reference {
        None => None,
        Some(r) => match cells.iter().position(|c| c.name == r) {
            Some(i) => Some(i),
            None => {
                let names: Vec<&str> = cells.iter().map(|c| c.name.as_str()).collect();
                return Err(invalid(
                    path,
                    "sweep.reference",
                    format!("no cell is named \"{r}\"; the cells: {}", names.join(", ")),
                ));
            }
        },
    })
}

/// Runs every job of `sweep` on this machine whose shard does not exist yet (an
/// interrupted maze job resumes from its progress checkpoint), then collects; returns
/// the CSV's and the recording's paths. Identical, value by value, to running the
/// jobs one by one with [`run_job`] (for example on Slurm) and collecting.
pub fn run(
    sweep: &Sweep,
    out: &Path,
    options: &crate::run::RunOptions,
) -> Result<(PathBuf, PathBuf)> {
    let jobs = sweep.jobs();
    let bar = if options.quiet() {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(jobs.len() as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} jobs ({eta} left) {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let threads = crate::run::thread_split(options.threads, 1).1;
    // A kind whose jobs do not split into row shards runs its jobs side by side, one
    // thread each; the others run one job at a time over every thread.
    let side_by_side = sweep
        .cells
        .first()
        .is_some_and(|c| crate::kinds::shards(&c.scenario, threads) == 1);
    let workers = if side_by_side { threads } else { 1 };
    // The jobs report nothing themselves: the sweep's bar is the one progress report.
    let quiet = crate::run::RunOptions {
        verbosity: crate::run::Verbosity::Silent,
        threads: if side_by_side { 1 } else { options.threads },
        ..options.clone()
    };
    let todo: Vec<&SweepJob> = jobs
        .iter()
        .filter(|j| !shard_path(sweep, out, j).exists())
        .collect();
    bar.inc((jobs.len() - todo.len()) as u64);
    // Jobs that train the same policy (cells that differ in what only evaluates) write
    // the same checkpoint: they go to one worker, in plan order.
    let mut groups: Vec<Vec<&SweepJob>> = Vec::new();
    let mut group_of: std::collections::HashMap<(String, u64), usize> = Default::default();
    for j in todo {
        let s = job_scenario(sweep, out, j);
        let folder = crate::kinds::training_key(&s, j.method);
        let g = *group_of.entry((folder, j.seed)).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(j);
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failed: std::sync::Mutex<Option<crate::Error>> = std::sync::Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..workers.min(groups.len()) {
            scope.spawn(|| loop {
                let g = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if g >= groups.len() || failed.lock().is_ok_and(|f| f.is_some()) {
                    break;
                }
                for j in &groups[g] {
                    bar.set_message(format!(
                        "{}, {}, seed {}",
                        sweep.cells[j.cell].name,
                        j.method.label(),
                        j.seed
                    ));
                    if let Err(e) = run_job(sweep, j.index, out, &quiet) {
                        if let Ok(mut f) = failed.lock() {
                            f.get_or_insert(e);
                        }
                        return;
                    }
                    bar.inc(1);
                }
            });
        }
    });
    if let Some(e) = failed.into_inner().ok().flatten() {
        return Err(e);
    }
    bar.finish_and_clear();
    collect_to(sweep, out, options.live.as_deref())
}

impl Sweep {
    /// Every job, cell by cell, then method (in the scenario's order), then seed.
    pub fn jobs(&self) -> Vec<SweepJob> {
        let mut out = Vec::new();
        for (ci, c) in self.cells.iter().enumerate() {
            for j in crate::run::jobs(&c.scenario) {
                out.push(SweepJob {
                    index: out.len(),
                    cell: ci,
                    method: j.method,
                    seed: j.seed,
                });
            }
        }
        out
    }

    /// The plan as text: one line per job (index, cell, method, seed).
    pub fn plan(&self) -> String {
        let mut out = format!(
            "{}: {} cells, {} jobs\n{:>5}  {:<40} {:<7} seed\n",
            self.name,
            self.cells.len(),
            self.jobs().len(),
            "job",
            "cell",
            "method"
        );
        for j in self.jobs() {
            out += &format!(
                "{:>5}  {:<40} {:<7} {}\n",
                j.index,
                self.cells[j.cell].name,
                j.method.key(),
                j.seed
            );
        }
        out
    }
}
