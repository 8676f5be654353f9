//! The one scenario driver: the steps every kind runs in the same order, written once.
//! Settle which jobs run (an evaluation-only file announces what it must train,
//! `--partial` keeps the trained ones), train or load them side by side, analyse each
//! trained policy, then report and record. A kind brings only what is its own through
//! [`ScenarioKind`], whose hooks receive its typed section.

pub use super::summary::Report;
use super::{jobs, progress, run_jobs, Job, RunOptions, RunSummary, SeedResult};
use super::{reduce, untrained};
use crate::error::Result;
use crate::policy::Architecture;
use crate::scenario::{Method, Mode, Scenario};
use crate::train::job::{self, Control, JobSpec, Trainable, Trained};
use std::time::{Duration, Instant};

/// What a scenario kind brings to the driver, on its own typed section.
pub trait ScenarioKind: Sync + Sized {
    /// The kind's section of a scenario (`[maze]`: `MazeConfig`).
    type Config: Sync;
    /// What a run builds once from the section before any job (the mazes, the worlds
    /// of every suite's colours).
    type World: Sync;
    /// Its training, as the job driver trains a job.
    type Training<'a>: Trainable + Sync
    where
        Self: 'a;
    /// What one job produced, as the report and the recording read it.
    type Outcome: Outcome + Send;

    /// The text whose hash names the checkpoint folder of `method`'s jobs.
    fn training_key(&self, scenario: &Scenario, cfg: &Self::Config, method: Method) -> String;
    /// The worlds of the run, refusing what a run would only find out later (a start
    /// inside a wall, a network that does not fit the image).
    fn world(&self, scenario: &Scenario, cfg: &Self::Config) -> Result<Self::World>;
    /// The network every job of the scenario trains.
    fn architecture(&self, scenario: &Scenario, cfg: &Self::Config) -> Architecture;
    /// The training of the scenario's jobs.
    fn training<'a>(
        &'a self,
        scenario: &'a Scenario,
        cfg: &'a Self::Config,
        world: &'a Self::World,
    ) -> Self::Training<'a>;
    /// Row shards a job may use when `available` are free (a small network: 1).
    fn shards(&self, available: usize) -> usize {
        available
    }
    /// Whether a stop that came while the jobs trained ends the run before the analysis
    /// (every policy is saved: the same command loads them); a kind whose analysis
    /// takes no time finishes instead.
    fn stops_after_training(&self) -> bool {
        true
    }
    /// The per-seed result `amr memory-search` compares for `metric` (`cost`), or `None`
    /// for a kind without a cost to bisect on (lower is better).
    fn search_metric(&self, _cfg: &Self::Config, metric: &str) -> Option<String> {
        Some(metric.to_owned())
    }
    /// `amr inspect --commands` or `--inputs` on a trained policy, or `None` for a kind
    /// that has no such report.
    fn inspect(
        &self,
        _scenario: &Scenario,
        _cfg: &Self::Config,
        _ask: &Inspect,
    ) -> Option<Result<String>> {
        None
    }
    /// Reads one job's trained policy: its suites, machine, reduction.
    fn analyse(
        &self,
        run: &Run<'_, Self>,
        job: &JobRun<'_, '_, Self>,
        trained: Trained,
    ) -> Result<Self::Outcome>;
    /// The tables, verdicts and the recording's summary over every job.
    fn report(&self, run: &Run<'_, Self>, outcomes: &[Self::Outcome], elapsed: Duration) -> Report;
    /// Writes the recording and moves it to its final name.
    fn record(
        &self,
        run: &Run<'_, Self>,
        outcomes: &[Self::Outcome],
        results: &[SeedResult],
        summary_md: &str,
    ) -> Result<std::path::PathBuf>;
}

/// A report `amr inspect` asks of a kind about one trained policy.
#[derive(Clone, Copy, Debug)]
pub enum Inspect<'a> {
    /// `--commands`: what its actions do on the scenario's evaluation episodes
    /// (`greedy`: the mean action, once per episode).
    Commands {
        /// Its parameters.
        params: &'a [f32],
        /// Its training seed.
        seed: u64,
        /// Evaluate the mean action whatever the scenario says.
        greedy: bool,
    },
    /// `--inputs`: how strongly it reads each part of its observation.
    Inputs {
        /// Its parameters.
        params: &'a [f32],
    },
}

impl Inspect<'_> {
    /// The flag that asks for it.
    pub fn flag(&self) -> &'static str {
        match self {
            Inspect::Commands { .. } => "--commands",
            Inspect::Inputs { .. } => "--inputs",
        }
    }
}

/// What every kind's job outcome answers.
pub trait Outcome: AsRef<Job> {
    /// Its trained policy and training history.
    fn trained(&self) -> &Trained;
    /// Its per-seed metrics, recorded under `results/{method}/`.
    fn seed_result(&self) -> SeedResult;
}

/// A run of one kind's scenario: what every hook may read.
pub struct Run<'a, K: ScenarioKind> {
    /// The scenario (narrowed to the methods that have a job under `--partial`).
    pub scenario: &'a Scenario,
    /// Its kind's section.
    pub cfg: &'a K::Config,
    /// The worlds built once.
    pub world: &'a K::World,
    /// The network of every job.
    pub arch: &'a Architecture,
    /// How the run was asked for.
    pub options: &'a RunOptions,
}

/// One job inside a run: which one, its training and its share of the threads.
pub struct JobRun<'r, 't, K: ScenarioKind + 't> {
    /// The job.
    pub job: &'r Job,
    /// The kind's training (what fine-tuning a reduced policy trains with).
    pub training: &'r K::Training<'t>,
    /// How the job driver sees it.
    pub spec: JobSpec<'r>,
    /// Row shards of its passes.
    pub shards: usize,
}

/// Trains (or loads), analyses, reports and records a validated scenario of kind `K`
/// whose section is `cfg`.
pub fn run<K: ScenarioKind>(
    kind: &K,
    scenario: &Scenario,
    cfg: &K::Config,
    options: &RunOptions,
) -> Result<RunSummary> {
    let started = Instant::now();
    let world = kind.world(scenario, cfg)?;
    let arch = job::network(&scenario.train, kind.architecture(scenario, cfg));
    fn spec_of<'s, K: ScenarioKind>(
        kind: &K,
        s: &'s Scenario,
        cfg: &K::Config,
        job: &Job,
    ) -> JobSpec<'s> {
        JobSpec::of(
            s,
            kind.training_key(s, cfg, job.method),
            job.method,
            job.seed,
        )
    }

    // Which jobs run: all, unless an evaluation-only file or --partial says otherwise.
    let key_of = |m| kind.training_key(scenario, cfg, m);
    let jobs = untrained::settle(scenario, jobs(scenario), key_of, options, || {
        let training = kind.training(scenario, cfg, &world);
        job::seconds_per_epoch(
            &training,
            &spec_of(kind, scenario, cfg, &untrained::probe_job(scenario)),
        )
    })?;
    let narrowed = untrained::narrowed(scenario, &jobs);
    let scenario = narrowed.as_ref().unwrap_or(scenario);
    let run = Run {
        scenario,
        cfg,
        world: &world,
        arch: &arch,
        options,
    };

    // Train or load every job, side by side, and read each trained policy.
    let (workers, shards) = super::thread_split(options.threads, jobs.len());
    let shards = kind.shards(shards);
    let bar = progress((jobs.len() * scenario.train.epochs) as u64, options.quiet());
    bar.set_message(format!("{}: {} jobs", scenario.name, jobs.len()));
    let tick = || bar.inc(1);
    let say = |line: String| match (options.quiet(), bar.is_hidden()) {
        (true, _) => {}
        (false, true) => eprintln!("{line}"),
        (false, false) => bar.println(line),
    };
    let training = kind.training(scenario, cfg, &world);
    let retrain = options.retrain && scenario.mode == Mode::Train;
    let outcomes = run_jobs(&jobs, workers, |job| {
        let ctl = Control {
            retrain,
            stop: &options.stop,
            resume: &options.command,
            shards,
            on_epoch: &tick,
            say: &say,
            live: options.live.as_deref(),
        };
        let spec = spec_of(kind, scenario, cfg, job);
        let trained = job::obtain_or_train(&training, &spec, scenario.saved_checkpoints(), &ctl)?;
        let this = JobRun {
            job,
            training: &training,
            spec,
            shards,
        };
        kind.analyse(&run, &this, trained)
    })?;
    bar.finish_and_clear();
    if kind.stops_after_training() {
        super::stopped_after_training(scenario, options)?;
    }

    // Report and record.
    let results = outcomes.iter().map(Outcome::seed_result).collect();
    let mut report = kind.report(&run, &outcomes, started.elapsed());
    let train_seconds = outcomes
        .iter()
        .map(|o| o.trained().checkpoint.train_seconds)
        .sum();
    let markdown = std::mem::take(&mut report.markdown);
    super::summary::finish(started, train_seconds, results, report, options, |r| {
        kind.record(&run, &outcomes, r, &markdown)
    })
}

/// What a kind with evaluation suites reads off a trained policy.
pub struct Evaluated<S> {
    /// Final saliency per memory dimension.
    pub saliency: Vec<f64>,
    /// Effective memory dimension (the 100x rule).
    pub effective_dims: usize,
    /// One evaluation per suite, in scenario order.
    pub suites: Vec<S>,
    /// The hard-reduced policy, where `[<kind>.prune]` asks for it.
    pub pruned: Option<reduce::PrunedOutcome<S>>,
}

/// The saliency of a trained policy, every suite evaluated by `evaluate_all` (a network
/// and its parameters), and the reduced network evaluated the same way where the
/// kind's `[<kind>.prune]` asks for it.
pub fn evaluate_and_reduce<K: ScenarioKind, S: reduce::Compare>(
    run: &Run<'_, K>,
    job: &JobRun<'_, '_, K>,
    trained: &Trained,
    evaluate_all: impl Fn(&Architecture, &[f32]) -> Vec<S>,
) -> Result<Evaluated<S>> {
    let (scenario, arch) = (run.scenario, run.arch);
    let params = &trained.checkpoint.params;
    let saliency = arch.memory_saliency(params);
    let suites = evaluate_all(arch, params);
    let reducing = reduce::TrainedJob {
        scenario,
        training: job.training,
        spec: job.spec.clone(),
        arch,
        trained: &trained.checkpoint,
        shards: job.shards,
        options: run.options,
    };
    let pruned = reduce::reduce_and_evaluate(&reducing, &saliency, &suites, evaluate_all)?;
    Ok(Evaluated {
        effective_dims: crate::analysis::effective_dimension(
            &saliency,
            scenario.analysis.saliency_cutoff,
        ),
        saliency,
        suites,
        pruned,
    })
}
