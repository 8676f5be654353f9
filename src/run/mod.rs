//! Running a scenario: one independent, deterministic job per (method, seed), spread
//! over worker threads, then reported and recorded.

pub mod driver;
pub mod reduce;
pub mod summary;
pub mod untrained;

pub use summary::{RunSummary, SeedResult};

use crate::error::{Error, Result};
use crate::scenario::{Method, Scenario};
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// How to run, beyond what the scenario says.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// What the run prints besides errors.
    pub verbosity: Verbosity,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Train even where a checkpoint exists.
    pub retrain: bool,
    /// Evaluation-only scenarios refuse to train the policies they miss.
    pub no_train: bool,
    /// Evaluate the policies already trained alone, train none.
    pub partial: bool,
    /// Asks the jobs to stop after their current epoch (and save their progress).
    pub stop: crate::train::StopFlag,
    /// The command that ran, for the message that says how to resume.
    pub command: String,
    /// A viewer watching the run live (`--spawn`, `--connect`), if any.
    pub live: Option<std::sync::Arc<crate::record::live::Live>>,
}

/// What a run prints besides errors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Verbosity {
    /// Progress bars, notices and the results tables.
    #[default]
    Normal,
    /// The results tables alone (`--quiet`).
    Quiet,
    /// Nothing (a run inside another command: a sweep's jobs, a benchmark).
    Silent,
}

impl Verbosity {
    /// `Quiet` when `--quiet` was given, else `Normal`.
    pub fn of_flag(quiet: bool) -> Self {
        if quiet {
            Verbosity::Quiet
        } else {
            Verbosity::Normal
        }
    }
}

impl RunOptions {
    /// No progress bar and no notices.
    pub fn quiet(&self) -> bool {
        self.verbosity != Verbosity::Normal
    }

    /// Not even the results tables.
    pub fn silent(&self) -> bool {
        self.verbosity == Verbosity::Silent
    }
}

/// Whether a recording can be written at `path`: not a directory, and its folder can
/// be created and written. The message says what is wrong with the path.
pub fn writable_file(path: &std::path::Path) -> std::result::Result<(), String> {
    if path.is_dir() {
        return Err(format!("{} is a directory, not a file", path.display()));
    }
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => writable_dir(dir),
        None => writable_dir(std::path::Path::new(".")),
    }
}

/// Whether files can be written in `dir` (created if missing): tried with a probe file.
pub fn writable_dir(dir: &std::path::Path) -> std::result::Result<(), String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create the folder {}: {e}", dir.display()))?;
    let probe = dir.join(format!(".amr-write-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| format!("cannot write in {}: {e}", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// One unit of work: train one method on one seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    /// The method.
    pub method: Method,
    /// The seed.
    pub seed: u64,
}

impl Job {
    /// `AMR-PG seed 3`.
    pub fn label(&self) -> String {
        format!("{} seed {}", self.method.label(), self.seed)
    }
}

/// Every (method, seed) pair of a scenario, methods outermost.
pub fn jobs(scenario: &Scenario) -> Vec<Job> {
    scenario
        .train
        .methods
        .iter()
        .flat_map(|&method| scenario.seeds.iter().map(move |seed| Job { method, seed }))
        .collect()
}

/// A progress bar over `total` epochs, or a hidden one.
pub fn progress(total: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} epochs ({eta} left) {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

/// Splits `threads` (0: one per core) into job workers and, when there are fewer jobs
/// than threads, row shards within each job: `(workers, shards)`.
pub fn thread_split(threads: usize, jobs: usize) -> (usize, usize) {
    let threads = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    };
    let workers = threads.min(jobs.max(1));
    (workers, (threads / workers).max(1))
}

/// Runs `work` on every job over `workers` threads; results come back in job order,
/// so the outcome does not depend on the number of workers or on scheduling.
pub fn run_jobs<T: Send>(
    jobs: &[Job],
    workers: usize,
    work: impl Fn(&Job) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    let threads = workers.clamp(1, jobs.len().max(1));
    // Worker k starts with job k, so the first `threads` jobs run side by side however
    // late a thread starts: a stop then reaches every one of them (each saves its
    // progress), not only those whose thread happened to be scheduled first.
    let next = AtomicUsize::new(threads);
    let slots: Mutex<Vec<Option<Result<T>>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for first in 0..threads {
            let (next, slots, work) = (&next, &slots, &work);
            s.spawn(move || {
                let mut i = first;
                while i < jobs.len() {
                    let r = work(&jobs[i]);
                    let failed = r.is_err();
                    slots.lock().expect("no worker panicked holding the lock")[i] = Some(r);
                    if failed {
                        // Stop handing out work; the first error is reported.
                        next.store(jobs.len(), Ordering::Relaxed);
                    }
                    i = next.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
    });
    let slots = slots.into_inner().expect("workers finished");
    let mut out = Vec::with_capacity(jobs.len());
    let (mut missing, mut interrupted): (bool, Option<Error>) = (false, None);
    for r in slots {
        match r {
            Some(Ok(v)) => out.push(v),
            // Every running job stops and saves on its own: report them all at once.
            Some(Err(Error::Interrupted {
                signal,
                saved,
                resume,
            })) => match &mut interrupted {
                Some(Error::Interrupted { saved: all, .. }) => all.extend(saved),
                _ => {
                    interrupted = Some(Error::Interrupted {
                        signal,
                        saved,
                        resume,
                    })
                }
            },
            Some(Err(e)) => return Err(e),
            None => missing = true,
        }
    }
    if let Some(e) = interrupted {
        return Err(e);
    }
    assert!(!missing, "every job ran unless one failed");
    Ok(out)
}

/// After a kind's jobs: a stop requested while they ran ends the run here. Every job
/// finished training first (a job stops only between epochs of its own), so the saved
/// policies are all there and the same command loads them.
pub fn stopped_after_training(scenario: &Scenario, options: &RunOptions) -> Result<()> {
    match options.stop.requested() {
        None => Ok(()),
        Some(signal) => Err(Error::Interrupted {
            signal,
            saved: vec![format!(
                "every job's trained policy, in {}",
                scenario.checkpoints.display()
            )],
            resume: options.command.clone(),
        }),
    }
}

/// The items of `outcomes` that belong to `method`, in job order.
pub fn of_method<T: AsRef<Job>>(outcomes: &[T], method: Method) -> Vec<&T> {
    outcomes
        .iter()
        .filter(|o| o.as_ref().method == method)
        .collect()
}
