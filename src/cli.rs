//! The command line: `amr run`, `amr list`, `amr results`.

use crate::error::{Error, Result};
use crate::run::{run_scenario, RunOptions};
use crate::scenario::{self, Seeds};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

/// Active memory reduction (AMR-PG) sandbox: train PG and AMR-PG recurrent policies,
/// compare them, and write everything to a Rerun recording.
#[derive(Parser, Debug)]
#[command(name = "amr", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Train (and evaluate) PG and AMR-PG on a scenario and write a .rrd recording.
    Run {
        /// Scenario file, e.g. scenarios/grid.toml.
        scenario: PathBuf,
        /// Where to write the recording (default: the scenario's record.path).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Seeds to train: a count N (seeds 0..N) or a range A..B (A included, B excluded).
        #[arg(long, value_name = "N|A..B", value_parser = Seeds::parse)]
        seeds: Option<Seeds>,
        /// Override the scenario's train.epochs.
        #[arg(long, value_name = "N")]
        epochs: Option<usize>,
        /// Threads (0: one per core): job workers, then row shards within a job when jobs are
        /// fewer than threads (README, Determinism).
        #[arg(long, value_name = "N", default_value_t = 0)]
        threads: usize,
        /// No progress bar and no notices: print only the results tables and errors.
        #[arg(long)]
        quiet: bool,
        /// Train even where a trained policy is saved (maze; ignored by evaluation-only scenarios).
        #[arg(long)]
        retrain: bool,
        /// Evaluation-only scenarios: stop instead of training the policies they miss.
        #[arg(long)]
        no_train: bool,
        /// Folder of trained-policy checkpoints (default: the scenario's `checkpoints`).
        #[arg(long, value_name = "DIR")]
        checkpoints: Option<PathBuf>,
    },
    /// Run a sweep (a scenario plus axes): every cell x method x seed on this machine,
    /// then one CSV over all cells.
    Sweep {
        /// Sweep file, e.g. scenarios/grid-lambda.toml.
        sweep: PathBuf,
        /// Print the job list (index, cell, method, seed) and stop.
        #[arg(long)]
        plan: bool,
        /// Run job K of the plan alone and write its shard (checkpoint and recording).
        #[arg(long, value_name = "K", conflicts_with_all = ["plan", "collect", "slurm"])]
        job: Option<usize>,
        /// Merge the shards into the sweep's CSV and recording.
        #[arg(long, conflicts_with_all = ["plan", "slurm"])]
        collect: bool,
        /// With --collect: merge the shards that exist and name the jobs still missing
        /// (the CSV of a sweep that is still running).
        #[arg(long, requires = "collect")]
        partial: bool,
        /// Write Slurm scripts (a job array over the plan and a collect job after it),
        /// with limits from a job measured on this machine.
        #[arg(long, conflicts_with = "plan")]
        slurm: bool,
        /// Output folder (default: sweeps/NAME).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Threads (0: one per core), as for `amr run`.
        #[arg(long, value_name = "N", default_value_t = 0)]
        threads: usize,
        /// No progress bars and no notices.
        #[arg(long)]
        quiet: bool,
    },
    /// The binary-search baseline: PG's smallest memory size within a tolerance of the
    /// full size's cost, by bisection (each size a full PG run), beside one AMR-PG run.
    MemorySearch {
        /// Scenario file, e.g. scenarios/grid.toml.
        scenario: PathBuf,
        /// Allowed cost increase over the full size, as a fraction.
        #[arg(long, default_value_t = 0.05)]
        tolerance: f64,
        /// Seeds per size: a count N or a range A..B (default: the scenario's).
        #[arg(long, value_name = "N|A..B", value_parser = Seeds::parse)]
        seeds: Option<Seeds>,
        /// Override the scenario's train.epochs.
        #[arg(long, value_name = "N")]
        epochs: Option<usize>,
        /// Folder for the recordings of every size (default: searches/NAME).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Threads (0: one per core), as for `amr run`.
        #[arg(long, value_name = "N", default_value_t = 0)]
        threads: usize,
    },
    /// List the shipped scenarios with a one-line description each.
    List {
        /// Folder to look in.
        #[arg(long, default_value = "scenarios")]
        dir: PathBuf,
    },
    /// Time a paper-config maze epoch by phase, the GEMM peak, the full grid run and
    /// (if PyTorch is installed) the same update in PyTorch.
    Bench {
        /// Timed repetitions after one warm-up.
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// Folder with maze.toml and grid.toml.
        #[arg(long, default_value = "scenarios")]
        scenarios: PathBuf,
        /// Do not run the PyTorch reference.
        #[arg(long)]
        no_torch: bool,
        /// Python interpreter for the PyTorch reference (one with torch installed).
        #[arg(long, default_value = "python3")]
        python: PathBuf,
    },
    /// Print the per-seed results stored in a recording (read back with rerun's reader).
    Results {
        /// A .rrd written by `amr run`, or a per-seed .csv (from `--format csv` or `amr sweep`).
        recording: PathBuf,
        /// `table` or `markdown` for people; `csv` (one row per method, seed and suite) or `json` for scripts.
        #[arg(long, value_enum, default_value = "table")]
        format: crate::record::results::Format,
        /// Only these metrics, comma-separated (e.g. `cost,success`).
        #[arg(long, value_delimiter = ',')]
        metrics: Vec<String>,
        /// Only these suites, comma-separated (e.g. `testing,new-colours`).
        #[arg(long, value_delimiter = ',')]
        suites: Vec<String>,
        /// One line per method (a sweep: per cell and method) and suite, a column per
        /// metric, each the mean ± std over the seeds (with `table` or `markdown`).
        #[arg(long)]
        means: bool,
    },
}

/// Runs a parsed command line.
pub fn execute(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            scenario: path,
            out,
            seeds,
            epochs,
            threads,
            quiet,
            retrain,
            no_train,
            checkpoints,
        } => {
            if crate::sweep::is_sweep(&path) {
                return Err(Error::Usage(format!(
                    "{} is a sweep (it has a [sweep] table): run it with `amr sweep {}`",
                    path.display(),
                    path.display()
                )));
            }
            crate::train::stop::install_signal_handlers();
            let mut s = scenario::load(&path)?;
            if let Some(out) = out {
                if out.extension().and_then(|e| e.to_str()) != Some("rrd") {
                    return Err(Error::Usage(format!(
                        "--out {}: the recording file must end in .rrd",
                        out.display()
                    )));
                }
                crate::run::writable_file(&out)
                    .map_err(|m| Error::Usage(format!("--out {}: {m}", out.display())))?;
                s.record.path = out;
            }
            if let Some(seeds) = seeds {
                s.seeds = seeds;
            }
            if let Some(e) = epochs {
                if e == 0 {
                    return Err(Error::Usage("--epochs must be at least 1".into()));
                }
                s.train.epochs = e;
            }
            if let Some(dir) = checkpoints {
                crate::run::writable_dir(&dir)
                    .map_err(|m| Error::Usage(format!("--checkpoints {}: {m}", dir.display())))?;
                s.checkpoints = dir;
            }
            run_scenario(
                &s,
                &RunOptions {
                    quiet,
                    threads,
                    retrain,
                    no_train,
                    stop: crate::train::StopFlag::signals(),
                    command: resume_command(),
                    silent: false,
                },
            )?;
            Ok(())
        }
        Command::Sweep {
            sweep: path,
            plan,
            job,
            collect,
            partial,
            slurm,
            out,
            threads,
            quiet,
        } => {
            let sweep = crate::sweep::load(&path)?;
            if plan {
                print!("{}", sweep.plan());
                return Ok(());
            }
            let out = out.unwrap_or_else(|| {
                PathBuf::from("sweeps").join(crate::sweep::file_name(&sweep.name))
            });
            crate::run::writable_dir(&out)
                .map_err(|m| Error::Usage(format!("--out {}: {m}", out.display())))?;
            let options = RunOptions {
                quiet,
                threads,
                retrain: false,
                no_train: false,
                stop: crate::train::StopFlag::signals(),
                command: resume_command(),
                silent: false,
            };
            if collect && partial {
                let (csv, rrd, missing) = crate::sweep::collect_partial(&sweep, &out)?;
                println!(
                    "partial sweep table ({} of {} jobs; missing: {}): {}\nrecording: {}",
                    sweep.jobs().len() - missing.len(),
                    sweep.jobs().len(),
                    missing
                        .iter()
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join(" "),
                    csv.display(),
                    rrd.display()
                );
                return Ok(());
            }
            if collect {
                let (csv, rrd) = crate::sweep::collect(&sweep, &out)?;
                println!(
                    "sweep table: {}\nrecording: {}",
                    csv.display(),
                    rrd.display()
                );
                return Ok(());
            }
            if slurm {
                return write_slurm(&sweep, &out);
            }
            crate::train::stop::install_signal_handlers();
            if let Some(k) = job {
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
            Ok(())
        }
        Command::MemorySearch {
            scenario: path,
            tolerance,
            seeds,
            epochs,
            out,
            threads,
        } => {
            if !(tolerance.is_finite() && tolerance >= 0.0) {
                return Err(Error::Usage(format!(
                    "--tolerance {tolerance}: must be a fraction >= 0, e.g. 0.05"
                )));
            }
            let mut s = scenario::load(&path)?;
            if s.mode == scenario::Mode::Evaluate {
                return Err(Error::Usage(format!(
                    "{}: an evaluation-only scenario trains nothing to search over; use the scenario it evaluates",
                    path.display()
                )));
            }
            if let Some(seeds) = seeds {
                s.seeds = seeds;
            }
            if let Some(e) = epochs.filter(|&e| e > 0) {
                s.train.epochs = e;
            }
            let out = out.unwrap_or_else(|| PathBuf::from("searches").join(&s.name));
            crate::run::writable_dir(&out)
                .map_err(|m| Error::Usage(format!("--out {}: {m}", out.display())))?;
            crate::train::stop::install_signal_handlers();
            let options = RunOptions {
                quiet: true,
                silent: true,
                threads,
                stop: crate::train::StopFlag::signals(),
                command: resume_command(),
                ..RunOptions::default()
            };
            let found = crate::run::memory_search::search(&s, tolerance, &out, &options, |p| {
                eprintln!(
                    "memory {:>4}: PG cost {:.4} ({:.1} s of training, {:.1} s in this run){}",
                    p.memory_dim,
                    p.cost,
                    p.train_seconds,
                    p.seconds,
                    if p.within { "" } else { ", over the tolerance" }
                );
            })?;
            print!(
                "{}",
                crate::run::memory_search::render(&s, tolerance, &found)
            );
            let csv = out.join("search.csv");
            let text = crate::run::memory_search::render_csv(&s, tolerance, &found);
            std::fs::write(&csv, text).map_err(|source| Error::Io {
                path: csv.clone(),
                source,
            })?;
            println!("table: {}", csv.display());
            Ok(())
        }
        Command::List { dir } => list(&dir),
        Command::Bench {
            reps,
            scenarios,
            no_torch,
            python,
        } => crate::bench::run(&crate::bench::BenchOptions {
            reps: reps.max(1),
            scenarios,
            no_torch,
            python,
        }),
        Command::Results {
            recording,
            format,
            metrics,
            suites,
            means,
        } => {
            let rows = if recording.extension().and_then(|e| e.to_str()) == Some("csv") {
                crate::record::results::read_csv(&recording)?
            } else {
                crate::record::results::read(&recording)?
            };
            let rows = crate::record::results::select(rows, &metrics, &suites)
                .map_err(|e| Error::Usage(format!("{}: {e}", recording.display())))?;
            if means {
                use crate::record::results::{render_means, Format};
                let markdown = match format {
                    Format::Table => false,
                    Format::Markdown => true,
                    Format::Csv | Format::Json => {
                        return Err(Error::Usage(
                            "--means prints for people: use it with --format table or markdown"
                                .into(),
                        ))
                    }
                };
                print!("{}", render_means(&rows, markdown));
                return Ok(());
            }
            print!("{}", crate::record::results::render(&rows, format));
            Ok(())
        }
    }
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

fn list(dir: &Path) -> Result<()> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|source| Error::Io {
            path: dir.to_owned(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .collect();
    files.sort();
    for f in files {
        if crate::sweep::is_sweep(&f) {
            match crate::sweep::load(&f) {
                Ok(s) => println!(
                    "{:<38} {} (sweep: {} cells, {} jobs)",
                    f.display(),
                    s.description,
                    s.cells.len(),
                    s.jobs().len()
                ),
                Err(e) => println!("{:<38} (invalid: {e})", f.display()),
            }
            continue;
        }
        match scenario::load(&f) {
            Ok(s) => println!("{:<38} {}", f.display(), s.description),
            Err(e) => println!("{:<38} (invalid: {e})", f.display()),
        }
    }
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
