//! The vision scenario (paper section 5.3): train PG and AMR-PG on a first-person
//! RGB-D camera (or load them from checkpoints), evaluate every suite, print the
//! table, record what the robot saw, remembered and looked at.

pub mod evaluate;
mod key;
mod legacy_key;
pub mod outcome;
pub mod record;
pub mod report;
pub mod training;

pub use key::training_key;
pub use outcome::{JobOutcome, CURVES};
pub use training::{architecture, VisionTraining};

use crate::analysis::{effective_dimension, saliency};
use crate::env::vision::{VisionSetup, VisionWorld};
use crate::error::{Error, Result};
use crate::policy::cnn::Cnn;
use crate::policy::Architecture;
use crate::run::{jobs, progress, reduce, run_jobs, untrained, RunOptions, RunSummary};
use crate::scenario::{EnvConfig, Mode, Scenario, VisionConfig};
use crate::train::job::{self, Control};
use std::time::Instant;

fn invalid(scenario: &Scenario, key: &str, message: String) -> Error {
    Error::Invalid {
        path: scenario.source.clone(),
        key: key.into(),
        message,
    }
}

/// Builds the world of a suite's colours (the training world without overrides),
/// refusing a goal the robot cannot stand on.
pub fn world(
    scenario: &Scenario,
    cfg: &VisionConfig,
    colors: &std::collections::BTreeMap<String, [f64; 3]>,
) -> Result<VisionWorld> {
    VisionWorld::new(&VisionSetup::of(cfg, colors))
        .map_err(|e| invalid(scenario, "vision.goal", e.to_string()))
}

/// What a run would only find out later, checked before any work: the network fits
/// the image, every training start and every suite start has room for the robot and
/// a way to the goal.
pub fn preflight(scenario: &Scenario, cfg: &VisionConfig, world: &VisionWorld) -> Result<()> {
    let enc = scenario
        .policy
        .encoder
        .as_ref()
        .expect("vision scenarios have an encoder");
    let [w, h] = cfg.camera.resolution;
    Cnn::new([h, w, 4], &training::encoder_spec(enc), enc.features, 0).map_err(|e| {
        invalid(
            scenario,
            "policy.encoder.convs",
            format!("{} (camera {w}x{h})", e.0),
        )
    })?;
    // The training range: its corners and a line of points across it.
    let s = &cfg.start;
    for k in 0..=20 {
        let f = k as f64 / 20.0;
        for y in [s.y[0], s.y[1]] {
            let p = [(s.x[0] + f * (s.x[1] - s.x[0])) as f32, y as f32];
            world
                .check_point("start", p)
                .map_err(|e| invalid(scenario, "vision.start", e.to_string()))?;
        }
    }
    for (i, suite) in cfg.suites.iter().enumerate() {
        for p in evaluate::suite_starts(cfg, suite) {
            world
                .check_point(&format!("suite {:?} start", suite.name), p.xy())
                .map_err(|e| invalid(scenario, &format!("vision.suites[{i}]"), e.to_string()))?;
        }
    }
    Ok(())
}

/// Trains (or loads), evaluates, reports and records the vision scenario.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    let started = Instant::now();
    let EnvConfig::Vision(cfg) = &scenario.env else {
        unreachable!("run_scenario dispatches on the environment");
    };
    let train_world = world(scenario, cfg, &Default::default())?;
    preflight(scenario, cfg, &train_world)?;
    let suite_worlds: Vec<Option<VisionWorld>> = cfg
        .suites
        .iter()
        .map(|s| {
            (!s.colors.is_empty())
                .then(|| world(scenario, cfg, &s.colors))
                .transpose()
        })
        .collect::<Result<_>>()?;
    let arch = architecture(scenario, cfg);
    let key_of = |m| training_key(scenario, cfg, m);
    let jobs = untrained::settle(scenario, jobs(scenario), key_of, options, || {
        let kind = VisionTraining {
            scenario,
            cfg,
            world: &train_world,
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
    let kind = VisionTraining {
        scenario,
        cfg,
        world: &train_world,
    };
    let retrain = options.retrain && scenario.mode == Mode::Train;
    let outcomes = run_jobs(&jobs, workers, |j| {
        let ctl = Control {
            retrain,
            stop: &options.stop,
            resume: &options.command,
            shards,
            on_epoch: &tick,
            say: &say,
            live: options.live.as_deref(),
        };
        let trained =
            job::obtain_or_train(&kind, &kind.spec(j), scenario.saved_checkpoints(), &ctl)?;
        let params = &trained.checkpoint.params;
        let sal = saliency(&params[arch.memory_weights()], arch.memory_inputs());
        let evaluate_all = |arch: &Architecture, params: &[f32]| -> Vec<_> {
            cfg.suites
                .iter()
                .zip(&suite_worlds)
                .map(|(s, w)| {
                    evaluate::evaluate(
                        cfg,
                        s,
                        w.as_ref().unwrap_or(&train_world),
                        arch,
                        params,
                        scenario.record.episodes,
                        j.seed,
                    )
                })
                .collect()
        };
        let suites = evaluate_all(&arch, params);
        let pruned = reduce::reduce_and_evaluate(
            scenario,
            &kind,
            kind.spec(j),
            &arch,
            &trained.checkpoint,
            &sal,
            &suites,
            shards,
            options,
            evaluate_all,
        )?;
        Ok(JobOutcome {
            job: *j,
            effective_dims: effective_dimension(&sal, scenario.analysis.saliency_cutoff),
            saliency: sal,
            trained,
            suites,
            pruned,
        })
    })?;
    bar.finish_and_clear();
    crate::run::stopped_after_training(scenario, options)?;
    let names: Vec<String> = cfg.suites.iter().map(|s| s.name.clone()).collect();
    let results = outcomes.iter().map(JobOutcome::seed_result).collect();
    let verdicts = report::verdicts(scenario, &outcomes, &names);
    let mut table = report::table(scenario, &outcomes, &names);
    table += &report::pruned_table(scenario, &outcomes);
    let summary_md = report::markdown(scenario, &table, &verdicts, started.elapsed());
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
                &train_world,
                &outcomes,
                r,
                &summary_md,
                options.live.as_deref(),
            )
        },
    )
}

/// The vision kind (paper section 5.3).
pub struct Vision;

impl super::Kind for Vision {
    fn section(&self) -> &'static str {
        "vision"
    }

    fn about(&self) -> &'static str {
        "a TurtleBot-sized robot in an apartment on a first-person RGB-D camera and a CNN (paper 5.3)"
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

/// The [vision] section of a scenario this kind runs.
pub fn config(scenario: &Scenario) -> &crate::scenario::VisionConfig {
    let EnvConfig::Vision(cfg) = &scenario.env else {
        unreachable!("the vision kind runs [vision] scenarios only")
    };
    cfg
}
