//! The command line: flags parsed into raw arguments ([`Cli`]), merged into the
//! scenario before it is validated ([`scenario::Overrides`]), then one function per
//! command (`run`, `sweep`, `memory-search`, `list`, `bench`, `results`, `inspect`,
//! `rekey`).

mod commands;
pub mod signals;

use crate::error::Error;
use crate::scenario::Seeds;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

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
    Run(RunArgs),
    /// Run a sweep (a scenario plus axes): every cell x method x seed on this machine,
    /// then one CSV over all cells.
    Sweep(SweepArgs),
    /// The binary-search baseline: PG's smallest memory size within a tolerance of the
    /// full size's cost, by bisection (each size a full PG run), beside one AMR-PG run.
    MemorySearch(MemorySearchArgs),
    /// List the shipped scenarios with a one-line description each.
    List(ListArgs),
    /// Time a paper-config maze epoch by phase, the GEMM peak, the full grid run and
    /// (if PyTorch is installed) the same update in PyTorch.
    Bench(BenchArgs),
    /// Print the per-seed results stored in a recording (read back with rerun's reader).
    Results(ResultsArgs),
    /// What trained policies' checkpoints hold: method, seed, training time, memory
    /// kept, the blind phase of AMR-PG's curves, and (maze) the turn commands.
    Inspect(InspectArgs),
    /// Move the checkpoints of scenarios' (or sweeps') jobs saved under their earlier
    /// training key to the folder of their canonical key, parameters untouched (a run
    /// does this for its own jobs); with --show, print each method's key instead.
    Rekey(RekeyArgs),
    /// Put recorded runs side by side in one recording: the same suite's episode of
    /// each (path, camera, memory), their training curves and their results.
    Compare(CompareArgs),
}

/// `amr compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Two or more recordings written by `amr run` or sweep jobs (`sweeps/NAME/jobs/*.rrd`).
    #[arg(required = true, num_args = 2.., value_name = "RECORDING")]
    pub recordings: Vec<PathBuf>,
    /// A name per recording, in order (default: each file's stem); repeat the flag.
    #[arg(long = "label", value_name = "TEXT")]
    pub labels: Vec<String>,
    /// The suite whose episode is drawn (default: `testing`, else the first recorded).
    #[arg(long, value_name = "NAME")]
    pub suite: Option<String>,
    /// Which of the suite's recorded episodes (`[record] episodes` of them), from 0.
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub episode: usize,
    /// Only these policies, comma-separated (`pg`, `amr`, `amr-pruned`; default: all drawn).
    #[arg(long, value_delimiter = ',', value_name = "KEYS")]
    pub policies: Vec<String>,
    /// The seed shown (default: each policy's first recorded seed).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Where to write the comparison.
    #[arg(long, value_name = "FILE", default_value = "recordings/compare.rrd")]
    pub out: PathBuf,
}

/// `amr run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file, e.g. scenarios/grid.toml.
    pub scenario: PathBuf,
    /// Where to write the recording (default: the scenario's record.path).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Seeds to train: a count N (seeds 0..N) or a range A..B (A included, B excluded).
    #[arg(long, value_name = "N|A..B", value_parser = Seeds::parse)]
    pub seeds: Option<Seeds>,
    /// Override the scenario's train.epochs.
    #[arg(long, value_name = "N", value_parser = at_least_one)]
    pub epochs: Option<usize>,
    /// Threads (0: one per core): job workers, then row shards within a job when jobs are
    /// fewer than threads (README, Determinism).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub threads: usize,
    /// No progress bar and no notices: print only the results tables and errors.
    #[arg(long)]
    pub quiet: bool,
    /// Train even where a trained policy is saved (ignored by evaluation-only scenarios).
    #[arg(long)]
    pub retrain: bool,
    /// Evaluation-only scenarios: stop instead of training the policies they miss.
    #[arg(long)]
    pub no_train: bool,
    /// Evaluate the policies already trained and name the ones still missing, training
    /// none (the results of a study in progress).
    #[arg(long, conflicts_with_all = ["no_train", "retrain"])]
    pub partial: bool,
    /// Folder of trained-policy checkpoints (default: the scenario's `checkpoints`).
    #[arg(long, value_name = "DIR")]
    pub checkpoints: Option<PathBuf>,
    /// Start a Rerun viewer and stream the run to it as it trains (the .rrd file is
    /// written as without it).
    #[arg(long, conflicts_with = "connect")]
    pub spawn: bool,
    /// Stream the run to a viewer or gRPC server already running (default address:
    /// rerun+http://127.0.0.1:9876/proxy, where a bare `rerun` listens).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = crate::record::live::DEFAULT_URL)]
    pub connect: Option<String>,
    /// Also write the per-seed results as a CSV file (what `amr results FILE.rrd
    /// --format csv` prints), e.g. results/NAME.csv.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// `amr sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Sweep file, e.g. scenarios/sweeps/grid-lambda.toml.
    pub sweep: PathBuf,
    /// Print the job list (index, cell, method, seed) and stop.
    #[arg(long)]
    pub plan: bool,
    /// Run job K of the plan alone and write its shard (checkpoint and recording).
    #[arg(long, value_name = "K", conflicts_with_all = ["plan", "collect", "slurm"])]
    pub job: Option<usize>,
    /// Merge the shards into the sweep's CSV and recording.
    #[arg(long, conflicts_with_all = ["plan", "slurm"])]
    pub collect: bool,
    /// With --collect: merge the shards that exist and name the jobs still missing
    /// (the CSV of a sweep that is still running).
    #[arg(long, requires = "collect")]
    pub partial: bool,
    /// Write Slurm scripts (a job array over the plan and a collect job after it),
    /// with limits from a job measured on this machine.
    #[arg(long, conflicts_with = "plan")]
    pub slurm: bool,
    /// Output folder (default: sweeps/NAME).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Start a Rerun viewer and stream the sweep's jobs to it as it trains, or with
    /// --collect the collected recording (the .rrd file is written as without it).
    #[arg(long, conflicts_with_all = ["connect", "plan", "slurm"])]
    pub spawn: bool,
    /// Stream the sweep's jobs (or with --collect the collected recording) to a viewer or
    /// gRPC server already running (default address: rerun+http://127.0.0.1:9876/proxy,
    /// where a bare `rerun` listens).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = crate::record::live::DEFAULT_URL)]
    pub connect: Option<String>,
    /// Also copy the sweep's table to this CSV file (the whole sweep or --collect).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["plan", "job", "slurm"])]
    pub csv: Option<PathBuf>,
    /// With --collect --csv FILE: keep FILE's rows of the jobs not collected here (jobs
    /// that ran on other machines); the collected jobs' rows replace theirs.
    #[arg(long, requires_all = ["collect", "csv"])]
    pub merge: bool,
    /// Threads (0: one per core), as for `amr run`.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub threads: usize,
    /// No progress bars and no notices.
    #[arg(long)]
    pub quiet: bool,
}

/// `amr memory-search`.
#[derive(Args, Debug)]
pub struct MemorySearchArgs {
    /// Scenario file, e.g. scenarios/grid.toml.
    pub scenario: PathBuf,
    /// Allowed cost increase over the full size, as a fraction.
    #[arg(long, default_value_t = 0.05, value_parser = fraction)]
    pub tolerance: f64,
    /// Seeds per size: a count N or a range A..B (default: the scenario's).
    #[arg(long, value_name = "N|A..B", value_parser = Seeds::parse)]
    pub seeds: Option<Seeds>,
    /// Override the scenario's train.epochs.
    #[arg(long, value_name = "N", value_parser = at_least_one)]
    pub epochs: Option<usize>,
    /// Folder for the recordings of every size (default: searches/NAME).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Threads (0: one per core), as for `amr run`.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub threads: usize,
}

/// `amr rekey`.
#[derive(Args, Debug)]
pub struct RekeyArgs {
    /// Scenario or sweep files whose jobs' checkpoints to move.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Folder of trained-policy checkpoints of the scenario files (default: each
    /// scenario's `checkpoints`; a sweep's jobs use their own).
    #[arg(long, value_name = "DIR")]
    pub checkpoints: Option<PathBuf>,
    /// Move nothing: print each method's training key, the text `training.txt` holds,
    /// and the folder it names.
    #[arg(long)]
    pub show: bool,
}

/// `amr list`.
#[derive(Args, Debug)]
pub struct ListArgs {
    /// Folder to look in.
    #[arg(long, default_value = "scenarios")]
    pub dir: PathBuf,
}

/// `amr bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Timed repetitions after one warm-up (at least 1).
    #[arg(long, default_value_t = 5, value_parser = at_least_one)]
    pub reps: usize,
    /// Folder with maze.toml and grid.toml.
    #[arg(long, default_value = "scenarios")]
    pub scenarios: PathBuf,
    /// Do not run the PyTorch reference.
    #[arg(long)]
    pub no_torch: bool,
    /// Python interpreter for the PyTorch reference (one with torch installed).
    #[arg(long, default_value = "python3")]
    pub python: PathBuf,
    /// Which figures: all, maze (maze epoch, grid run, maze PyTorch reference) or
    /// vision (encoder rate, vision epochs, vision PyTorch reference).
    #[arg(long, value_enum, default_value = "all")]
    pub part: crate::bench::Part,
}

/// `amr results`.
#[derive(Args, Debug)]
pub struct ResultsArgs {
    /// A .rrd written by `amr run`, or a per-seed .csv (from `--format csv` or `amr sweep`).
    pub recording: PathBuf,
    /// `table` or `markdown` for people; `csv` (one row per method, seed and suite) or `json` for scripts.
    #[arg(long, value_enum, default_value = "table")]
    pub format: crate::results::Format,
    /// Only these metrics, comma-separated (e.g. `cost,success`).
    #[arg(long, value_delimiter = ',')]
    pub metrics: Vec<String>,
    /// Only these suites, comma-separated (e.g. `testing,new-colours`).
    #[arg(long, value_delimiter = ',')]
    pub suites: Vec<String>,
    /// One line per method (a sweep: per cell and method) and suite, a column per
    /// metric, each the mean ± std over the seeds (with `table` or `markdown`).
    #[arg(long)]
    pub means: bool,
}

/// `amr inspect`.
#[derive(Args, Debug)]
pub struct InspectArgs {
    /// Checkpoint files (`.ckpt`, e.g. checkpoints/f57b3b9408b231ac/amr-seed0.ckpt), or
    /// an unfinished run's `.progress` (what it has trained so far).
    #[arg(required = true)]
    pub checkpoints: Vec<PathBuf>,
    /// Also drive each policy through this maze scenario's test mazes and print its
    /// turn commands per episode (how often they leave the symmetric clip).
    #[arg(long, value_name = "SCENARIO")]
    pub commands: Option<PathBuf>,
    /// With --commands: the mean command once per maze, whatever the scenario's
    /// evaluation says.
    #[arg(long, requires = "commands")]
    pub greedy: bool,
    /// Also print how strongly each policy's first layer reads each ray's colour and
    /// depth (`sum |W|` over its columns), on this maze scenario's network.
    #[arg(long, value_name = "SCENARIO")]
    pub inputs: Option<PathBuf>,
    /// Also print every training curve the checkpoint stores (return, success,
    /// penalty, dimensions, ...) as the mean over each of N equal stretches of epochs.
    #[arg(long, value_name = "N", value_parser = at_least_one)]
    pub curves: Option<usize>,
}

/// Runs a parsed command line.
pub fn execute(cli: Cli) -> crate::Result<()> {
    match cli.command {
        Command::Run(a) => commands::run(a),
        Command::Sweep(a) => commands::sweep(a),
        Command::MemorySearch(a) => commands::memory_search(a),
        Command::List(a) => commands::list(a),
        Command::Bench(a) => commands::bench(a),
        Command::Results(a) => commands::results(a),
        Command::Inspect(a) => commands::inspect(a),
        Command::Rekey(a) => commands::rekey(a),
        Command::Compare(a) => commands::compare(a),
    }
}

/// The process's exit code for an error: 1 when the work itself failed (training
/// diverged, a file or the recording could not be written), 128 + signal when a
/// signal stopped it, 2 for bad input.
pub fn exit_code(e: &Error) -> u8 {
    match e {
        Error::NonFinite { .. } | Error::Recording(_) | Error::Write { .. } => 1,
        Error::Interrupted { signal, .. } => signals::exit_code(*signal),
        _ => 2,
    }
}

/// A count that must be at least 1 (`--epochs`, `--reps`, `--curves`): refused by clap,
/// with the flag named, before any command runs.
fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(0) => Err("must be at least 1, got 0".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("{e}")),
    }
}

/// A fraction >= 0 (`--tolerance`).
fn fraction(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(x) => Err(format!("must be a fraction >= 0, e.g. 0.05, got {x}")),
        Err(e) => Err(format!("{e}")),
    }
}
