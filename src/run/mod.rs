//! Running a scenario: one independent, deterministic job per (method, seed), spread
//! over worker threads, then reported and recorded.

pub mod grid;
pub mod maze;
mod maze_record;

use crate::error::Result;
use crate::scenario::{EnvConfig, Method, Scenario};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// How to run, beyond what the scenario says.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// No progress bar and no tables on stdout.
    pub quiet: bool,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Train even where a checkpoint exists (maze).
    pub retrain: bool,
}

/// One result row: a method, a seed, and named metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedResult {
    /// The method.
    pub method: Method,
    /// The seed.
    pub seed: u64,
    /// `(metric, value)` exactly as recorded under `results/`.
    pub metrics: Vec<(String, f64)>,
}

impl SeedResult {
    /// The value of one metric.
    pub fn get(&self, metric: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(k, _)| k == metric)
            .map(|(_, v)| *v)
    }
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Per-seed metrics.
    pub results: Vec<SeedResult>,
    /// One verdict line per method.
    pub verdicts: Vec<String>,
    /// Where the recording went.
    pub recording: PathBuf,
    /// Wall-clock time of the whole run.
    pub elapsed: Duration,
    /// Of which writing the recording.
    pub recording_time: Duration,
}

impl RunSummary {
    /// Prints the tables, the verdicts, where the recording is and how long it all took.
    pub fn print(&self, tables: &[String]) {
        for t in tables {
            println!("{t}");
        }
        for v in &self.verdicts {
            println!("{v}");
        }
        let r = self.recording.display();
        println!("recording: {r}   (open with: rerun {r})");
        println!(
            "elapsed: {:.2} s (writing the recording: {:.2} s)",
            self.elapsed.as_secs_f64(),
            self.recording_time.as_secs_f64()
        );
    }
}

/// Writes the recording with `write` (timed), assembles the summary and prints it
/// unless `quiet`: the last step of every scenario driver.
pub fn finish(
    started: std::time::Instant,
    results: Vec<SeedResult>,
    verdicts: Vec<String>,
    tables: &[String],
    quiet: bool,
    write: impl FnOnce(&[SeedResult]) -> Result<PathBuf>,
) -> Result<RunSummary> {
    let record_started = std::time::Instant::now();
    let recording = write(&results)?;
    let summary = RunSummary {
        results,
        verdicts,
        recording,
        elapsed: started.elapsed(),
        recording_time: record_started.elapsed(),
    };
    if !quiet {
        summary.print(tables);
    }
    Ok(summary)
}

/// Runs a validated scenario end to end.
pub fn run_scenario(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    match &scenario.env {
        EnvConfig::Grid(_) => grid::run(scenario, options),
        EnvConfig::Maze(_) => maze::run(scenario, options),
    }
}

/// Algorithm 1's settings for one method: PG is AMR-PG with `lambda = 0`.
pub fn learner_config(
    train: &crate::scenario::TrainConfig,
    method: Method,
) -> crate::train::LearnerConfig {
    crate::train::LearnerConfig {
        learning_rate: train.learning_rate,
        lambda: match method {
            Method::Pg => 0.0,
            Method::Amr => train.lambda,
        },
        reach: train.gradient,
    }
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
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<T>>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= jobs.len() {
                    break;
                }
                let r = work(&jobs[i]);
                let failed = r.is_err();
                slots.lock().expect("no worker panicked holding the lock")[i] = Some(r);
                if failed {
                    // Stop handing out work; the first error is reported.
                    next.store(jobs.len(), Ordering::Relaxed);
                }
            });
        }
    });
    let slots = slots.into_inner().expect("workers finished");
    let mut out = Vec::with_capacity(jobs.len());
    let mut missing = false;
    for r in slots {
        match r {
            Some(Ok(v)) => out.push(v),
            Some(Err(e)) => return Err(e),
            None => missing = true,
        }
    }
    assert!(!missing, "every job ran unless one failed");
    Ok(out)
}

/// Logs every per-seed metric of `results` at `results/{method}/{metric}` on the `seed`
/// timeline (metric names may carry a `suite/` prefix); also as static bars over seeds
/// for the metrics named in `bars`.
pub fn record_results(
    rec: &crate::record::Recorder,
    methods: &[Method],
    results: &[SeedResult],
    bars: &[&str],
) -> Result<()> {
    use crate::record::{paths, SeriesStyle};
    for &m in methods {
        let rows: Vec<&SeedResult> = results.iter().filter(|r| r.method == m).collect();
        let seeds: Vec<i64> = rows.iter().map(|r| r.seed as i64).collect();
        let color = grid::method_color(m);
        for (metric, _) in &rows[0].metrics {
            let values: Vec<f64> = rows
                .iter()
                .map(|r| r.get(metric).unwrap_or(f64::NAN))
                .collect();
            let entity = match metric.split_once('/') {
                Some((suite, name)) => paths::result(m, Some(suite), name),
                None => paths::result(m, None, metric),
            };
            let style = SeriesStyle {
                name: format!("{} {metric}", m.label()),
                color,
                width: 2.0,
            };
            rec.curve(&entity, paths::SEED, &seeds, &values, &style)?;
            if bars.contains(&metric.as_str()) {
                rec.static_bars(&paths::result_bars(metric, m), &values, color)?;
            }
        }
    }
    Ok(())
}
