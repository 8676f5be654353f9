//! The maze scenario (paper section 5.2): train PG and AMR-PG (or load them from
//! checkpoints), evaluate every suite, classify the paths, print Table 1, record.

pub mod commands;
pub mod evaluate;
mod key;
mod legacy_key;
pub mod outcome;
pub mod record;
pub mod report;
pub mod training;

pub use key::training_key;
pub use outcome::{JobOutcome, PrunedOutcome, TunedOutcome, CURVES};
pub use training::{architecture, MazeTraining};

use crate::analysis::{effective_dimension, saliency};
use crate::env::maze::MazeSets;
use crate::error::Result;
use crate::policy::Architecture;
use crate::run::{jobs, progress, reduce, run_jobs, untrained, RunOptions, RunSummary};
use crate::scenario::{EnvConfig, Mode, Scenario};
use crate::train::job::{self, Control};
use std::time::Instant;

/// The driver's controls for a job of this run.
fn control<'a>(
    options: &'a RunOptions,
    retrain: bool,
    shards: usize,
    on_epoch: &'a (dyn Fn() + Sync),
    say: &'a (dyn Fn(String) + Sync),
) -> Control<'a> {
    Control {
        retrain,
        stop: &options.stop,
        resume: &options.command,
        shards,
        on_epoch,
        say,
        live: options.live.as_deref(),
    }
}

/// Trains (or loads), evaluates, reports and records the maze scenario.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    let started = Instant::now();
    let EnvConfig::Maze(cfg) = &scenario.env else {
        unreachable!("run_scenario dispatches on the environment");
    };
    let sets = MazeSets::new(cfg);
    let arch = architecture(scenario, cfg);
    let key_of = |m| training_key(scenario, cfg, m);
    let jobs = untrained::settle(scenario, jobs(scenario), key_of, options, || {
        let kind = MazeTraining {
            scenario,
            cfg,
            worlds: &sets.train_worlds,
        };
        job::seconds_per_epoch(&kind, &kind.spec(&untrained::probe_job(scenario)))
    })?;
    let narrowed = untrained::narrowed(scenario, &jobs);
    let scenario = narrowed.as_ref().unwrap_or(scenario);
    let (workers, shards) = crate::run::thread_split(options.threads, jobs.len());
    let bar = progress((jobs.len() * scenario.train.epochs) as u64, options.quiet());
    bar.set_message(format!("{}: {} jobs", scenario.name, jobs.len()));
    let tick = || bar.inc(1);
    let say = |line: String| match (options.quiet(), bar.is_hidden()) {
        (true, _) => {}
        (false, true) => eprintln!("{line}"),
        (false, false) => bar.println(line),
    };
    let kind = MazeTraining {
        scenario,
        cfg,
        worlds: &sets.train_worlds,
    };
    let retrain = options.retrain && scenario.mode == Mode::Train;
    let outcomes = run_jobs(&jobs, workers, |job| {
        let ctl = control(options, retrain, shards, &tick, &say);
        let dir = scenario.saved_checkpoints();
        let trained = job::obtain_or_train(&kind, &kind.spec(job), dir, &ctl)?;
        let wm = &trained.checkpoint.params[arch.memory_weights()];
        let sal = saliency(wm, arch.memory_inputs());
        let evaluate_all = |arch: &Architecture, params: &[f32]| -> Vec<_> {
            cfg.suites
                .iter()
                .map(|s| {
                    evaluate::evaluate(
                        cfg,
                        s,
                        sets.get(s.mazes),
                        arch,
                        params,
                        scenario.record.episodes,
                        job.seed,
                    )
                })
                .collect()
        };
        let suites = evaluate_all(&arch, &trained.checkpoint.params);
        let pruned = reduce::reduce_and_evaluate(
            scenario,
            &kind,
            kind.spec(job),
            &arch,
            &trained.checkpoint,
            &sal,
            &suites,
            shards,
            options,
            evaluate_all,
        )?;
        Ok(JobOutcome {
            job: *job,
            effective_dims: effective_dimension(&sal, scenario.analysis.saliency_cutoff),
            saliency: sal,
            trained,
            suites,
            pruned,
        })
    })?;
    bar.finish_and_clear();
    crate::run::stopped_after_training(scenario, options)?;

    let results = outcomes.iter().map(JobOutcome::seed_result).collect();
    let verdicts = report::verdicts(scenario, &arch, &outcomes);
    let mut table = report::table(scenario, &outcomes);
    table += &report::pruned_table(scenario, &outcomes);
    let elapsed = started.elapsed();
    let summary_md = report::markdown(scenario, &table, &verdicts, &outcomes, elapsed);
    let train_seconds = outcomes
        .iter()
        .map(|o| o.trained.checkpoint.train_seconds)
        .sum();
    crate::run::summary::finish(
        started,
        train_seconds,
        results,
        verdicts,
        std::slice::from_ref(&table),
        options.quiet(),
        options.silent(),
        |r| {
            record::record(
                scenario,
                cfg,
                &sets,
                &arch,
                &outcomes,
                r,
                &summary_md,
                options.live.as_deref(),
            )
        },
    )
}

/// The maze kind (paper section 5.2).
pub struct Maze;

impl super::Kind for Maze {
    fn section(&self) -> &'static str {
        "maze"
    }

    fn about(&self) -> &'static str {
        "a unicycle in a 2-D maze seen through an RGB-D ray fan or camera row (paper 5.2)"
    }

    fn run(&self, scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
        run(scenario, options)
    }

    fn training_key(&self, scenario: &Scenario, method: crate::scenario::Method) -> String {
        let cfg = config(scenario);
        training_key(scenario, cfg, method)
    }

    fn legacy_key(&self, scenario: &Scenario, method: crate::scenario::Method) -> String {
        let cfg = config(scenario);
        legacy_key::training_key(scenario, cfg, method)
    }
}

/// The [maze] section of a scenario this kind runs.
pub fn config(scenario: &Scenario) -> &crate::scenario::MazeConfig {
    let EnvConfig::Maze(cfg) = &scenario.env else {
        unreachable!("the maze kind runs [maze] scenarios only")
    };
    cfg
}
