//! The grid scenario (paper section 5.1): train PG and AMR-PG on every seed, recover
//! each policy's Moore machine, print the tables and write the recording.

pub mod outcome;
pub mod record;
pub mod report;

pub use outcome::{JobOutcome, CURVES, FIDELITY_SAMPLES};

use super::{jobs, learner_config, progress, run_jobs, Job, RunOptions, RunSummary};
use crate::analysis::{
    effective_dimension, greedy_episode, machine_fidelity, saliency, MinimalMachine,
};
use crate::env::grid::{GridBatch, ACTION_NAMES, OBS_DIM};
use crate::error::{Error, Result};
use crate::policy::paper::{grid_initial_memory, grid_network_over};
use crate::policy::{Architecture, Categorical};
use crate::scenario::{EnvConfig, GridConfig, Scenario};
use crate::train::{fit, EpochStats, Fitted, Learner, Observer, StopFlag};
use rand::rngs::StdRng;
use rand::SeedableRng;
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

/// Fills a job's curves, saliency snapshots and final greedy episode as it trains.
struct GridObserver<'a> {
    grid: &'a GridConfig,
    initial: &'a [f32],
    cutoff: f64,
    saliency_every: usize,
    last_epoch: usize,
    outcome: JobOutcome,
    on_epoch: &'a (dyn Fn() + Sync),
}

impl Observer<GridBatch, f32, Categorical> for GridObserver<'_> {
    fn after_epoch(
        &mut self,
        epoch: usize,
        stats: &EpochStats,
        learner: &Learner<f32, Categorical>,
        _env: &mut GridBatch,
    ) {
        let arch = &learner.arch;
        let sal = saliency(learner.memory_weights(), arch.memory_inputs());
        let greedy = greedy_episode(self.grid, arch, &learner.params, self.initial);
        let o = &mut self.outcome;
        o.epochs.push(epoch as i64);
        o.curves[0].push(stats.mean_cost);
        o.curves[1].push(stats.group_lasso);
        o.curves[2].push(effective_dimension(&sal, self.cutoff) as f64);
        o.curves[3].push(greedy.machine.memory_states() as f64);
        if epoch.is_multiple_of(self.saliency_every) || epoch == self.last_epoch {
            o.saliency_epochs.push(epoch as i64);
            o.saliency_history.push(sal.clone());
        }
        o.greedy = greedy;
        o.saliency = sal;
        (self.on_epoch)();
    }
}

/// Trains one method on one seed.
pub fn train_one(
    scenario: &Scenario,
    job: &Job,
    stop: &StopFlag,
    on_epoch: &(dyn Fn() + Sync),
) -> Result<JobOutcome> {
    let EnvConfig::Grid(grid) = &scenario.env else {
        unreachable!("grid jobs run grid scenarios");
    };
    let arch = architecture(scenario);
    let tc = &scenario.train;
    // The one RNG of this job: it draws the initial weights, then every action.
    let mut rng = StdRng::seed_from_u64(job.seed);
    let params = arch.init_params::<f32>(&mut rng);
    let initial = grid_initial_memory(arch.memory_dim);
    let mut learner = Learner::new(
        arch.clone(),
        params,
        Categorical {
            n: ACTION_NAMES.len(),
        },
        learner_config(tc, job.method),
        initial.clone(),
        tc.rollouts,
        grid.horizon,
    );
    let mut env = GridBatch::new(grid, tc.rollouts);
    let mut observer = GridObserver {
        grid,
        initial: &initial,
        cutoff: scenario.analysis.saliency_cutoff,
        saliency_every: scenario.record.saliency_every,
        last_epoch: tc.epochs - 1,
        outcome: JobOutcome {
            job: *job,
            epochs: Vec::with_capacity(tc.epochs),
            curves: Default::default(),
            saliency_epochs: Vec::new(),
            saliency_history: Vec::new(),
            saliency: Vec::new(),
            effective_dims: 0,
            greedy: greedy_episode(grid, &arch, &learner.params, &initial),
            minimal: MinimalMachine::default(),
            fidelity: 0.0,
            train_seconds: 0.0,
        },
        on_epoch,
    };
    let started = Instant::now();
    let fitted = fit(
        &mut learner,
        &mut env,
        &mut rng,
        0..tc.epochs,
        &job.label(),
        &mut observer,
        stop,
    )?;
    if let Fitted::Stopped { signal, .. } = fitted {
        // A grid job takes well under a second: it is run again rather than resumed.
        return Err(Error::Interrupted {
            signal,
            saved: Vec::new(),
            resume: String::new(),
        });
    }
    let mut outcome = observer.outcome;
    outcome.train_seconds = started.elapsed().as_secs_f64();
    outcome.effective_dims =
        effective_dimension(&outcome.saliency, scenario.analysis.saliency_cutoff);
    outcome.minimal = outcome.greedy.machine.minimise();
    outcome.fidelity = machine_fidelity(
        grid,
        &arch,
        &learner.params,
        &initial,
        &outcome.minimal,
        FIDELITY_SAMPLES,
        job.seed,
    );
    Ok(outcome)
}

/// Trains, reports and records the grid scenario.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    let started = Instant::now();
    let EnvConfig::Grid(grid) = &scenario.env else {
        unreachable!("run_scenario dispatches on the environment");
    };
    let jobs = jobs(scenario);
    let bar = progress((jobs.len() * scenario.train.epochs) as u64, options.quiet);
    bar.set_message(format!("{}: {} jobs", scenario.name, jobs.len()));
    let tick = || bar.inc(1);
    // The grid's network is too small for row shards to pay: job workers only.
    let (workers, _) = super::thread_split(options.threads, jobs.len());
    let outcomes = run_jobs(&jobs, workers, |job| {
        train_one(scenario, job, &options.stop, &tick).map_err(|e| match e {
            Error::Interrupted { signal, saved, .. } => Error::Interrupted {
                signal,
                saved,
                resume: options.command.clone(),
            },
            e => e,
        })
    })?;
    bar.finish_and_clear();

    let results = outcomes.iter().map(JobOutcome::seed_result).collect();
    let verdicts = report::verdicts(scenario, &outcomes);
    let tables = report::tables(scenario, &outcomes);
    let summary_md = report::markdown(scenario, &tables, &verdicts, started.elapsed());
    let train_seconds = outcomes.iter().map(|o| o.train_seconds).sum();
    super::summary::finish(
        started,
        train_seconds,
        results,
        verdicts,
        &tables,
        options.quiet,
        options.silent,
        |r| record::record(scenario, grid, &outcomes, r, &summary_md),
    )
}
