//! The grid scenario (paper section 5.1): train PG and AMR-PG on every seed, recover
//! each policy's Moore machine, print the tables and write the recording.

mod key;
mod legacy_key;
pub mod outcome;
pub mod record;
pub mod report;

pub use key::training_key;
pub use outcome::{JobOutcome, CURVES, FIDELITY_EPISODES};

use crate::analysis::{effective_dimension, greedy_episode, machine_fidelity, saliency};
use crate::env::grid::{GridBatch, ACTION_NAMES, OBS_DIM};
use crate::error::Result;
use crate::policy::paper::{grid_initial_memory, grid_network_over};
use crate::policy::{Architecture, Categorical};
use crate::run::{jobs, progress, run_jobs, Job, RunOptions, RunSummary};
use crate::scenario::{EnvConfig, GridConfig, Scenario};
use crate::train::checkpoint::Checkpoint;
use crate::train::job::{self, Control, JobRng, JobSpec, Trainable};
use crate::train::{EpochStats, Learner};
use std::time::Instant;

/// The grid's network for a scenario (section 5.1).
pub fn architecture(scenario: &Scenario) -> Architecture {
    let steps = match (&scenario.env, scenario.policy.time_varying) {
        (EnvConfig::Grid(g), true) => g.horizon,
        _ => 1,
    };
    grid_network_over(
        OBS_DIM,
        scenario.policy.memory_dim,
        scenario.policy.beta,
        ACTION_NAMES.len(),
        steps,
    )
}

/// A grid scenario's training, as the one job driver asks for it.
pub struct GridTraining<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Its grid section.
    pub grid: &'a GridConfig,
}

impl GridTraining<'_> {
    /// The driver's view of `job`: its training key, all epochs, its own seed.
    pub fn spec(&self, job: &Job) -> JobSpec<'_> {
        let s = self.scenario;
        JobSpec::of(
            s,
            key::training_key(s, self.grid, job.method),
            job.method,
            job.seed,
        )
    }
}

impl Trainable for GridTraining<'_> {
    type Batch = GridBatch;
    type Head = Categorical;

    fn architecture(&self) -> Architecture {
        architecture(self.scenario)
    }

    fn head(&self) -> Categorical {
        Categorical {
            n: ACTION_NAMES.len(),
        }
    }

    fn initial_memory(&self, arch: &Architecture) -> Vec<f32> {
        grid_initial_memory(arch.memory_dim)
    }

    fn batch(&self, _rng: &mut JobRng) -> GridBatch {
        GridBatch::new(self.grid, self.scenario.train.rollouts)
    }

    fn curves(&self) -> &'static [(&'static str, &'static str)] {
        &CURVES
    }

    fn after_epoch(
        &self,
        _epoch: usize,
        _epochs: usize,
        stats: &EpochStats,
        learner: &Learner<f32, Categorical>,
        _env: &mut GridBatch,
        dims: usize,
        log: &mut Checkpoint,
    ) {
        let arch = &learner.arch;
        let initial = grid_initial_memory(arch.memory_dim);
        let greedy = greedy_episode(self.grid, arch, &learner.params, &initial);
        let values = [
            stats.mean_cost,
            stats.group_lasso,
            dims as f64,
            greedy.machine.memory_states() as f64,
        ];
        for (curve, v) in log.curves.iter_mut().zip(values) {
            curve.1.push(v);
        }
    }
}

/// Trains (or, with `train.save_checkpoints`, loads) one method on one seed, then
/// reads its greedy episode and Moore machine off the trained network.
pub fn train_one(
    scenario: &Scenario,
    job: &Job,
    options: &RunOptions,
    on_epoch: &(dyn Fn() + Sync),
) -> Result<JobOutcome> {
    let EnvConfig::Grid(grid) = &scenario.env else {
        unreachable!("grid jobs run grid scenarios");
    };
    let kind = GridTraining { scenario, grid };
    let spec = kind.spec(job);
    let ctl = Control {
        retrain: options.retrain,
        stop: &options.stop,
        resume: &options.command,
        // The grid's network is too small for row shards to pay: job workers only.
        shards: 1,
        on_epoch,
        say: &|line| {
            if !options.quiet() {
                eprintln!("{line}")
            }
        },
        live: options.live.as_deref(),
    };
    let dir = scenario.saved_checkpoints();
    let trained = job::obtain_or_train(&kind, &spec, dir, &ctl)?;
    let arch = kind.architecture();
    let params = &trained.checkpoint.params;
    let initial = grid_initial_memory(arch.memory_dim);
    let sal = saliency(&params[arch.memory_weights()], arch.memory_inputs());
    let greedy = greedy_episode(grid, &arch, params, &initial);
    let minimal = greedy.machine.minimise();
    let fidelity = machine_fidelity(
        grid,
        &arch,
        params,
        &initial,
        &minimal,
        FIDELITY_EPISODES,
        job.seed,
    );
    Ok(JobOutcome {
        job: *job,
        effective_dims: effective_dimension(&sal, scenario.analysis.saliency_cutoff),
        saliency: sal,
        greedy,
        minimal,
        fidelity,
        trained,
    })
}

/// Trains, reports and records the grid scenario.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    let started = Instant::now();
    let EnvConfig::Grid(grid) = &scenario.env else {
        unreachable!("run_scenario dispatches on the environment");
    };
    let jobs = jobs(scenario);
    let bar = progress((jobs.len() * scenario.train.epochs) as u64, options.quiet());
    bar.set_message(format!("{}: {} jobs", scenario.name, jobs.len()));
    let tick = || bar.inc(1);
    let (workers, _) = crate::run::thread_split(options.threads, jobs.len());
    let outcomes = run_jobs(&jobs, workers, |job| {
        train_one(scenario, job, options, &tick)
    })?;
    bar.finish_and_clear();

    let results = outcomes.iter().map(JobOutcome::seed_result).collect();
    let verdicts = report::verdicts(scenario, &outcomes);
    let tables = report::tables(scenario, &outcomes);
    let summary_md = report::markdown(scenario, &tables, &verdicts, started.elapsed());
    let train_seconds = outcomes
        .iter()
        .map(|o| o.trained.checkpoint.train_seconds)
        .sum();
    crate::run::summary::finish(
        started,
        train_seconds,
        results,
        verdicts,
        &tables,
        options.quiet(),
        options.silent(),
        |r| {
            record::record(
                scenario,
                grid,
                &outcomes,
                r,
                &summary_md,
                options.live.as_deref(),
            )
        },
    )
}

/// The grid kind (paper section 5.1).
pub struct Grid;

impl super::Kind for Grid {
    fn section(&self) -> &'static str {
        "grid"
    }

    fn about(&self) -> &'static str {
        "discrete navigation on a grid, the memory a softmax over states (paper 5.1)"
    }

    fn run(&self, scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
        run(scenario, options)
    }

    fn training_key(&self, scenario: &Scenario, method: crate::scenario::Method) -> String {
        let crate::scenario::EnvConfig::Grid(cfg) = &scenario.env else {
            unreachable!("the grid kind runs [grid] scenarios only")
        };
        key::training_key(scenario, cfg, method)
    }

    fn legacy_key(&self, scenario: &Scenario, method: crate::scenario::Method) -> String {
        let crate::scenario::EnvConfig::Grid(cfg) = &scenario.env else {
            unreachable!("the grid kind runs [grid] scenarios only")
        };
        legacy_key::training_key(scenario, cfg, method)
    }
}
