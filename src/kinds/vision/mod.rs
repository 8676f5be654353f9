//! The vision scenario (paper section 5.3): train PG and AMR-PG on a first-person
//! RGB-D camera (or load them from checkpoints), evaluate every suite, print the
//! table, record what the robot saw, remembered and looked at.

pub mod evaluate;
mod key;
pub mod outcome;
pub mod record;
pub mod report;
pub mod training;

pub use key::training_key;
pub use outcome::{JobOutcome, CURVES};
pub use training::{architecture, VisionTraining};

use crate::env::vision::{VisionSetup, VisionWorld};
use crate::error::{Error, Result};
use crate::policy::cnn::Cnn;
use crate::policy::Architecture;
use crate::run::driver::{self, JobRun, Report, Run, ScenarioKind};
use crate::run::SeedResult;
use crate::scenario::{Method, Scenario, VisionConfig};
use crate::train::job::Trained;
use std::time::Duration;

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

/// The training world and each suite's own (`None`: the suite drives in the training
/// colours), built once per run.
pub struct Worlds {
    /// The training colours' world.
    pub train: VisionWorld,
    /// Per suite, the world of its own colours.
    pub suites: Vec<Option<VisionWorld>>,
}

/// The vision kind (paper section 5.3).
pub struct Vision;

impl ScenarioKind for Vision {
    type Config = VisionConfig;
    type World = Worlds;
    type Training<'a> = VisionTraining<'a>;
    type Outcome = JobOutcome;

    fn training_key(&self, scenario: &Scenario, cfg: &VisionConfig, method: Method) -> String {
        training_key(scenario, cfg, method)
    }

    fn world(&self, scenario: &Scenario, cfg: &VisionConfig) -> Result<Worlds> {
        let train = world(scenario, cfg, &Default::default())?;
        preflight(scenario, cfg, &train)?;
        let suites = cfg
            .suites
            .iter()
            .map(|s| {
                (!s.colors.is_empty())
                    .then(|| world(scenario, cfg, &s.colors))
                    .transpose()
            })
            .collect::<Result<_>>()?;
        Ok(Worlds { train, suites })
    }

    fn architecture(&self, scenario: &Scenario, cfg: &VisionConfig) -> Architecture {
        architecture(scenario, cfg)
    }

    fn training<'a>(
        &'a self,
        scenario: &'a Scenario,
        cfg: &'a VisionConfig,
        worlds: &'a Worlds,
    ) -> VisionTraining<'a> {
        VisionTraining {
            scenario,
            cfg,
            world: &worlds.train,
        }
    }

    /// A vision run reports a return (higher is better): nothing to bisect on.
    fn search_metric(&self, _cfg: &VisionConfig, _metric: &str) -> Option<String> {
        None
    }

    /// Evaluates every suite, reduces the memory where `[vision.prune]` asks for it.
    fn analyse(
        &self,
        run: &Run<'_, Self>,
        job: &JobRun<'_, '_, Self>,
        trained: Trained,
    ) -> Result<JobOutcome> {
        let (cfg, worlds) = (run.cfg, run.world);
        let e = driver::evaluate_and_reduce(run, job, &trained, |arch, params| {
            cfg.suites
                .iter()
                .zip(&worlds.suites)
                .map(|(s, w)| {
                    evaluate::evaluate(
                        cfg,
                        s,
                        w.as_ref().unwrap_or(&worlds.train),
                        arch,
                        params,
                        run.scenario.record.episodes,
                        job.job.seed,
                    )
                })
                .collect()
        })?;
        Ok(JobOutcome {
            job: *job.job,
            trained,
            saliency: e.saliency,
            effective_dims: e.effective_dims,
            suites: e.suites,
            pruned: e.pruned,
        })
    }

    fn report(&self, run: &Run<'_, Self>, outcomes: &[JobOutcome], elapsed: Duration) -> Report {
        let (scenario, cfg) = (run.scenario, run.cfg);
        let names: Vec<String> = cfg.suites.iter().map(|s| s.name.clone()).collect();
        let verdicts = report::verdicts(scenario, outcomes, &names);
        let mut table = report::table(scenario, cfg, outcomes, &names);
        table += &report::pruned_table(cfg, outcomes);
        let markdown = report::markdown(scenario, cfg, &table, &verdicts, elapsed);
        Report {
            tables: vec![table],
            verdicts,
            markdown,
        }
    }

    fn record(
        &self,
        run: &Run<'_, Self>,
        outcomes: &[JobOutcome],
        results: &[SeedResult],
        summary_md: &str,
    ) -> Result<std::path::PathBuf> {
        record::record(
            run.scenario,
            run.cfg,
            &run.world.train,
            outcomes,
            results,
            summary_md,
            run.options.live.as_deref(),
        )
    }
}
