//! One function per command. Each turns its raw arguments into overrides of the
//! scenario (checked here, so that a message names the flag), loads and validates
//! the scenario with them, and hands it to the library.

use super::{
    signals, BenchArgs, CompareArgs, InspectArgs, ListArgs, MemorySearchArgs, RekeyArgs,
    ResultsArgs, RunArgs, SweepArgs,
};
use crate::error::{Error, Result};
use crate::kinds::run_scenario;
use crate::run::{writable_dir, writable_file, RunOptions, Verbosity};
use crate::scenario::{self, Method, Overrides, Seeds};
use std::path::{Path, PathBuf};

/// `amr run`: one scenario, trained (or loaded), evaluated, reported and recorded.
pub fn run(a: RunArgs) -> Result<()> {
    if crate::sweep::is_sweep(&a.scenario) {
        return Err(Error::Usage(format!(
            "{} is a sweep (it has a [sweep] table): run it with `amr sweep {}`",
            a.scenario.display(),
            a.scenario.display()
        )));
    }
    let mut o = with_seeds_and_epochs(Overrides::new(), a.seeds, a.epochs)?;
    if let Some(out) = &a.out {
        rrd_flag(out)?;
        o = o
            .set_path("record.path", out)
            .map_err(|m| flag("--out", out, m))?;
    }
    if let Some(csv) = &a.csv {
        csv_flag(csv)?;
    }
    if let Some(dir) = &a.checkpoints {
        writable_dir(dir).map_err(|m| flag("--checkpoints", dir, m))?;
        o = o
            .set_path("checkpoints", dir)
            .map_err(|m| flag("--checkpoints", dir, m))?;
    }
    let s = scenario::load_with(&a.scenario, &o)?;
    if a.partial && !s.train.save_checkpoints {
        return Err(Error::Usage(format!(
            "--partial evaluates the saved policies, and {} saves none (train.save_checkpoints = false): run it without --partial",
            a.scenario.display()
        )));
    }
    signals::install_handlers();
    let options = RunOptions {
        verbosity: Verbosity::of_flag(a.quiet),
        threads: a.threads,
        retrain: a.retrain,
        no_train: a.no_train,
        partial: a.partial,
        stop: signals::stop_flag(),
        command: resume_command(),
        live: live_view(a.spawn, a.connect.as_deref(), &s.name),
    };
    run_scenario(&s, &options)?;
    if let Some(csv) = &a.csv {
        let rows = crate::results::read(&s.record.path)?;
        let text = crate::results::render(&rows, crate::results::Format::Csv);
        write_text(csv, &text)?;
        println!("per-seed results: {}", csv.display());
    }
    Ok(())
}

/// The live view `--spawn` or `--connect` ask for (none if neither, or if the viewer
/// cannot be reached: then said once).
fn live_view(
    spawn: bool,
    connect: Option<&str>,
    name: &str,
) -> Option<std::sync::Arc<crate::record::live::Live>> {
    use crate::record::live::{Live, Viewer};
    let viewer = match (spawn, connect) {
        (true, _) => Viewer::Spawn,
        (false, Some(url)) => Viewer::Connect(url.to_owned()),
        (false, None) => return None,
    };
    Live::start(&viewer, name).map(std::sync::Arc::new)
}

/// Checks a `--csv` path before any work: a `.csv` file that can be written.
/// `--out FILE.rrd`: a recording name in a folder that can be written.
fn rrd_flag(out: &Path) -> Result<()> {
    if out.extension().and_then(|e| e.to_str()) != Some("rrd") {
        return Err(Error::Usage(format!(
            "--out {}: the recording file must end in .rrd",
            out.display()
        )));
    }
    writable_file(out).map_err(|m| flag("--out", out, m))
}

fn csv_flag(csv: &Path) -> Result<()> {
    if csv.extension().and_then(|e| e.to_str()) != Some("csv") {
        return Err(Error::Usage(format!(
            "--csv {}: the results file must end in .csv",
            csv.display()
        )));
    }
    writable_file(csv).map_err(|m| flag("--csv", csv, m))
}

/// Writes `text` to `path` whole or not at all (a half-written CSV is never left behind).
fn write_text(path: &Path, text: &str) -> Result<()> {
    crate::store::write_atomically(path, text.as_bytes()).map_err(|source| Error::Write {
        path: path.to_owned(),
        source,
    })
}

/// `--csv` of a sweep: a copy of the table it wrote, or with `merge` (`--merge`) that
/// table merged into the file's rows of the other jobs.
fn copy_table(
    table: &Path,
    csv: Option<&PathBuf>,
    merge: Option<&crate::sweep::Sweep>,
) -> Result<()> {
    let Some(csv) = csv else { return Ok(()) };
    let read = |path: &Path| {
        std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })
    };
    let text = read(table)?;
    match merge.filter(|_| csv.exists()) {
        Some(sweep) => {
            let merged = crate::sweep::merge_tables(sweep, &read(csv)?, &text)
                .map_err(|why| Error::Usage(format!("--merge {}: {why}", csv.display())))?;
            write_text(csv, &merged)?;
            println!("merged into: {}", csv.display());
        }
        None => {
            write_text(csv, &text)?;
            println!("copied to: {}", csv.display());
        }
    }
    Ok(())
}

/// `amr sweep`: the plan, one job, the collection, Slurm scripts, or the whole sweep.
pub fn sweep(a: SweepArgs) -> Result<()> {
    let sweep = crate::sweep::load(&a.sweep)?;
    if !a.quiet {
        for n in &sweep.notices {
            eprintln!("notice: {n}");
        }
    }
    if a.plan {
        print!("{}", sweep.plan());
        return Ok(());
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("sweeps").join(crate::sweep::file_name(&sweep.name)));
    writable_dir(&out).map_err(|m| flag("--out", &out, m))?;
    if let Some(csv) = &a.csv {
        csv_flag(csv)?;
    }
    // The collected recording goes to a viewer too when one is asked for.
    let live = || live_view(a.spawn, a.connect.as_deref(), &sweep.name);
    if a.collect && a.partial {
        let live = live();
        let (csv, rrd, missing) = crate::sweep::collect_partial_to(&sweep, &out, live.as_deref())?;
        let missing: Vec<String> = missing.iter().map(usize::to_string).collect();
        println!(
            "partial sweep table ({} of {} jobs; missing: {}): {}\nrecording: {}",
            sweep.jobs().len() - missing.len(),
            sweep.jobs().len(),
            missing.join(" "),
            csv.display(),
            rrd.display()
        );
        return copy_table(&csv, a.csv.as_ref(), a.merge.then_some(&sweep));
    }
    if a.collect {
        let live = live();
        let (csv, rrd) = crate::sweep::collect_to(&sweep, &out, live.as_deref())?;
        println!(
            "sweep table: {}\nrecording: {}",
            csv.display(),
            rrd.display()
        );
        return copy_table(&csv, a.csv.as_ref(), a.merge.then_some(&sweep));
    }
    if a.slurm {
        return write_slurm(&sweep, &out);
    }
    signals::install_handlers();
    let options = RunOptions {
        verbosity: Verbosity::of_flag(a.quiet),
        threads: a.threads,
        stop: signals::stop_flag(),
        command: resume_command(),
        live: live(),
        ..RunOptions::default()
    };
    if let Some(k) = a.job {
        let shard = crate::sweep::run_job(&sweep, k, &out, &options)?;
        println!("shard: {}", shard.display());
        return Ok(());
    }
    let (csv, rrd) = crate::sweep::run(&sweep, &out, &options)?;
    println!(
        "sweep table: {}\nrecording: {}",
        csv.display(),
        rrd.display()
    );
    copy_table(&csv, a.csv.as_ref(), None)
}

/// `amr memory-search`: PG's smallest memory by bisection, beside one AMR-PG run.
pub fn memory_search(a: MemorySearchArgs) -> Result<()> {
    use crate::memory_search;
    let o = with_seeds_and_epochs(Overrides::new(), a.seeds, a.epochs)?;
    let s = scenario::load_with(&a.scenario, &o)?;
    if s.mode == scenario::Mode::Evaluate {
        return Err(Error::Usage(format!(
            "{}: an evaluation-only scenario trains nothing to search over; use the scenario it evaluates",
            a.scenario.display()
        )));
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("searches").join(&s.name));
    writable_dir(&out).map_err(|m| flag("--out", &out, m))?;
    signals::install_handlers();
    let options = RunOptions {
        verbosity: crate::run::Verbosity::Silent,
        threads: a.threads,
        stop: signals::stop_flag(),
        command: resume_command(),
        ..RunOptions::default()
    };
    let sizes = memory_search::Sizes {
        path: &a.scenario,
        overrides: &o,
        out: &out,
    };
    let what = memory_search::bisected(&s);
    let found = memory_search::search(&s, &sizes, a.tolerance, &options, |p| {
        eprintln!(
            "memory {:>4}: PG {what} {:.4} ({:.1} s of training, {:.1} s in this run){}",
            p.memory_dim,
            p.cost,
            p.train_seconds,
            p.seconds,
            if p.within { "" } else { ", over the tolerance" }
        );
    })?;
    print!("{}", memory_search::render(&s, a.tolerance, &found));
    let csv = out.join("search.csv");
    let text = memory_search::render_csv(&s, a.tolerance, &found);
    std::fs::write(&csv, text).map_err(|source| Error::Io {
        path: csv.clone(),
        source,
    })?;
    println!("table: {}", csv.display());
    Ok(())
}

/// `amr list`: every scenario and sweep file of a folder and its subfolders, a line
/// each, grouped by what they are for.
pub fn list(a: ListArgs) -> Result<()> {
    let dir = &a.dir;
    let groups = scenario::catalogue::catalogue(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    for (i, g) in groups.iter().enumerate() {
        if i > 0 {
            println!();
        }
        println!("{}:", g.title);
        let width = g
            .files
            .iter()
            .map(|f| f.display().to_string().len())
            .max()
            .unwrap_or(0);
        for f in &g.files {
            let name = f.display().to_string();
            let line = if crate::sweep::is_sweep(f) {
                match crate::sweep::load(f) {
                    Ok(s) => format!(
                        "{} ({} cell{}, {} jobs)",
                        s.description,
                        s.cells.len(),
                        if s.cells.len() == 1 { "" } else { "s" },
                        s.jobs().len()
                    ),
                    Err(e) => format!("(invalid: {e})"),
                }
            } else {
                match scenario::load(f) {
                    Ok(s) => s.description,
                    Err(e) => format!("(invalid: {e})"),
                }
            };
            println!("  {name:<width$}  {line}");
        }
    }
    Ok(())
}

/// `amr bench`: the performance figures.
pub fn bench(a: BenchArgs) -> Result<()> {
    crate::bench::run(&crate::bench::BenchOptions {
        reps: a.reps,
        scenarios: a.scenarios,
        no_torch: a.no_torch,
        python: a.python,
        part: a.part,
    })
}

/// `amr results`: per-seed results of a recording or CSV, narrowed and printed.
pub fn results(a: ResultsArgs) -> Result<()> {
    use crate::results::{read, read_csv, render, render_means, select, Format};
    let path = &a.recording;
    let rows = if path.extension().and_then(|e| e.to_str()) == Some("csv") {
        read_csv(path)?
    } else {
        read(path)?
    };
    let rows = select(rows, &a.metrics, &a.suites)
        .map_err(|e| Error::Usage(format!("{}: {e}", path.display())))?;
    if a.means {
        let markdown = match a.format {
            Format::Table => false,
            Format::Markdown => true,
            Format::Csv | Format::Json => {
                return Err(Error::Usage(
                    "--means prints for people: use it with --format table or markdown".into(),
                ))
            }
        };
        print!("{}", render_means(&rows, markdown));
        return Ok(());
    }
    print!("{}", render(&rows, a.format));
    Ok(())
}

/// `--seeds` and `--epochs` as overrides; `--epochs 0` is refused.
fn with_seeds_and_epochs(
    mut o: Overrides,
    seeds: Option<Seeds>,
    epochs: Option<usize>,
) -> Result<Overrides> {
    if let Some(seeds) = seeds {
        o = o
            .set("seeds", seeds.count as i64)
            .set("first_seed", seeds.start as i64);
    }
    if let Some(e) = epochs {
        o = o.set("train.epochs", e as i64);
    }
    Ok(o)
}

/// A message about a flag's path.
fn flag(name: &str, path: &Path, message: String) -> Error {
    Error::Usage(format!("{name} {}: {message}", path.display()))
}

/// Measures a job, writes the Slurm scripts and says how to submit them.
fn write_slurm(sweep: &crate::sweep::Sweep, out: &Path) -> Result<()> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| Error::Io { path, source }
    };
    let cwd = std::env::current_dir().map_err(io(Path::new(".")))?;
    let out = if out.is_absolute() {
        out.to_owned()
    } else {
        cwd.join(out)
    };
    let mut sweep = sweep.clone();
    if sweep.source.is_relative() {
        sweep.source = cwd.join(&sweep.source);
    }
    let amr = std::env::current_exe().map_err(io(Path::new("amr")))?;
    let scratch = out.join("slurm").join("probe");
    eprintln!("measuring one job per cell (1 and 3 epochs) ...");
    let cost = crate::sweep::slurm::measure(&sweep, &scratch)?;
    let _ = std::fs::remove_dir_all(&scratch);
    let scripts = crate::sweep::slurm::write_scripts(&sweep, &out, &cwd, &amr, &cost)?;
    let (time, mem) = crate::sweep::slurm::limits(&cost);
    println!(
        "{} jobs; one job takes about {:.0} s here: each task asks for --time={time} --mem={mem}M\n\
         wrote {}, {} and {}\n\
         submit with:  sh {}",
        sweep.jobs().len(),
        cost.seconds,
        scripts.array.display(),
        scripts.collect.display(),
        scripts.submit.display(),
        scripts.submit.display()
    );
    Ok(())
}

/// The command line that ran, minus `--retrain` (which would start over): running it
/// again resumes an interrupted run.
fn resume_command() -> String {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--retrain")
        .collect();
    format!("amr {}", args.join(" "))
}

/// `amr inspect`: a paragraph per checkpoint.
pub fn inspect(a: InspectArgs) -> Result<()> {
    use crate::analysis::blind::blind_phase;
    use crate::run::driver::Inspect;
    use crate::train::checkpoint::{Checkpoint, Progress};
    let scenario = a.commands.as_deref().map(scenario::load).transpose()?;
    let inputs = a.inputs.as_deref().map(scenario::load).transpose()?;
    for path in &a.checkpoints {
        // Not "unusable, delete it": there is nothing to delete (a finished run's
        // progress file is gone, its .ckpt is beside it).
        if !path.exists() {
            return Err(Error::Usage(format!(
                "{}: no such file (a finished run leaves a .ckpt, not a .progress)",
                path.display()
            )));
        }
        // A run's progress file holds the checkpoint it has made so far.
        let (c, resumes_at) = if path.extension().is_some_and(|e| e == "progress") {
            let p = Progress::load(path)?;
            (p.checkpoint, Some(p.epoch))
        } else {
            (Checkpoint::load(path)?, None)
        };
        let curve = |name: &str| {
            c.curves
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| v.as_slice())
        };
        let epochs = c.curves.first().map_or(0, |(_, v)| v.len());
        let first = c.key.lines().next().unwrap_or_default();
        // The canonical key's header ends in the kind; a legacy key's first line names it.
        let kind = first
            .strip_prefix(crate::train::key::HEADER)
            .map_or(first, |k| k.trim_start_matches(':').trim());
        println!(
            "{}: {} seed {} ({kind}), gradient {}, {epochs} epochs trained in {:.0} s",
            path.display(),
            c.method.label(),
            c.seed,
            c.gradient,
            c.train_seconds
        );
        if let Some(epoch) = resumes_at {
            println!("  unfinished: the run resumes at epoch {epoch}");
        }
        if let Some((sal, epoch)) = c.saliency.last().zip(c.saliency_epochs.last()) {
            println!(
                "  memory: {} of {} dimensions kept by the 100x rule at epoch {epoch}",
                crate::analysis::effective_dimension(sal, 100.0),
                sal.len()
            );
            // Stricter cut-offs: how many rows stand out where every row shrank alike.
            let counts: Vec<String> = [2.0, 3.0, 5.0, 10.0]
                .iter()
                .map(|&f| {
                    format!(
                        "{} within {f}x",
                        crate::analysis::effective_dimension(sal, f)
                    )
                })
                .collect();
            println!("          of the largest row: {}", counts.join(", "));
        }
        let blind = match (curve("group_lasso"), curve("sampled_success")) {
            _ if c.method == Method::Pg => "no penalty (PG), no blind phase".to_owned(),
            (Some(g), Some(s)) => blind_phase(g, s).map_or_else(
                || "the penalty term never falls below 1 % of its start".to_owned(),
                |b| b.to_string(),
            ),
            _ => "no group_lasso or sampled_success curve".to_owned(),
        };
        println!("  blind phase: {blind}");
        if let Some(rows) = a.curves {
            print!("{}", crate::analysis::curves::curve_table(&c.curves, rows));
        }
        if let Some(s) = &scenario {
            print!(
                "{}",
                crate::kinds::inspect(
                    s,
                    &Inspect::Commands {
                        params: &c.params,
                        seed: c.seed,
                        greedy: a.greedy
                    }
                )?
            );
        }
        if let Some(s) = &inputs {
            print!(
                "{}",
                crate::kinds::inspect(s, &Inspect::Inputs { params: &c.params })?
            );
        }
    }
    Ok(())
}

/// `amr rekey`: moves each scenario's (or sweep's) checkpoints saved under the
/// earlier training key to their canonical folder, or shows the keys.
pub fn rekey(a: RekeyArgs) -> Result<()> {
    let mut o = Overrides::new();
    if let Some(dir) = &a.checkpoints {
        o = o
            .set_path("checkpoints", dir)
            .map_err(|m| flag("--checkpoints", dir, m))?;
    }
    for file in &a.scenarios {
        let scenarios = if crate::sweep::is_sweep(file) {
            let sweep = crate::sweep::load(file)?;
            let out = PathBuf::from("sweeps").join(crate::sweep::file_name(&sweep.name));
            if !a.show {
                report_moves(file, crate::sweep::rekey(&sweep, &out)?);
                continue;
            }
            let jobs = sweep.jobs();
            jobs.iter()
                .map(|j| crate::sweep::job_scenario(&sweep, &out, j))
                .collect()
        } else {
            vec![scenario::load_with(file, &o)?]
        };
        for s in &scenarios {
            if a.show {
                show_keys(s);
            } else {
                report_moves(file, crate::rekey::rekey(s)?);
            }
        }
    }
    Ok(())
}

fn report_moves(file: &Path, moved: Vec<crate::rekey::Moved>) {
    if moved.is_empty() {
        println!("{}: nothing saved under an earlier key", file.display());
    }
    for m in moved {
        println!("{} -> {}", m.from.display(), m.to.display());
    }
}

fn show_keys(s: &scenario::Scenario) {
    for &method in &s.train.methods {
        let key = crate::kinds::training_key(s, method);
        let folder = crate::train::checkpoint::path(&s.checkpoints, &key, method, 0);
        println!(
            "{} {}: {}",
            s.source.display(),
            method.label(),
            folder.parent().unwrap_or(&s.checkpoints).display()
        );
        print!("{key}");
    }
}

/// `amr compare`: recorded runs side by side in one recording, their results printed.
pub fn compare(a: CompareArgs) -> Result<()> {
    rrd_flag(&a.out)?;
    let (path, table) = crate::compare::compare(&crate::compare::CompareSpec {
        recordings: a.recordings,
        labels: a.labels,
        suite: a.suite,
        episode: a.episode,
        policies: a.policies,
        seed: a.seed,
        out: a.out,
    })?;
    print!("{table}");
    eprintln!("recording: {}", path.display());
    Ok(())
}
