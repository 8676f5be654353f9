//! The maze scenario (paper section 5.2): train PG and AMR-PG (or load them from
//! checkpoints), evaluate every suite, classify the paths, print Table 1, record.

pub mod commands;
pub mod evaluate;
mod key;
pub mod outcome;
pub mod record;
pub mod report;
pub mod training;

pub use key::training_key;
pub use outcome::{JobOutcome, PrunedOutcome, TunedOutcome, CURVES};
pub use training::{architecture, MazeTraining};

use crate::env::maze::MazeSets;
use crate::error::Result;
use crate::policy::Architecture;
use crate::run::driver::{self, Inspect, JobRun, Report, Run, ScenarioKind};
use crate::run::SeedResult;
use crate::scenario::{MazeConfig, Method, Scenario};
use crate::train::job::Trained;
use std::time::Duration;

/// The maze kind (paper section 5.2).
pub struct Maze;

impl ScenarioKind for Maze {
    type Config = MazeConfig;
    type World = MazeSets;
    type Training<'a> = MazeTraining<'a>;
    type Outcome = JobOutcome;

    fn training_key(&self, scenario: &Scenario, cfg: &MazeConfig, method: Method) -> String {
        training_key(scenario, cfg, method)
    }

    fn world(&self, _scenario: &Scenario, cfg: &MazeConfig) -> Result<MazeSets> {
        Ok(MazeSets::new(cfg))
    }

    fn architecture(&self, scenario: &Scenario, cfg: &MazeConfig) -> Architecture {
        architecture(scenario, cfg)
    }

    fn training<'a>(
        &'a self,
        scenario: &'a Scenario,
        cfg: &'a MazeConfig,
        sets: &'a MazeSets,
    ) -> MazeTraining<'a> {
        MazeTraining {
            scenario,
            cfg,
            worlds: &sets.train_worlds,
        }
    }

    /// The `testing` suite's, else the first suite's.
    fn search_metric(&self, cfg: &MazeConfig, metric: &str) -> Option<String> {
        let suite = cfg
            .suites
            .iter()
            .find(|s| s.name == "testing")
            .unwrap_or(&cfg.suites[0]);
        Some(format!("{}/{metric}", suite.name))
    }

    /// The turn commands on the test mazes, and the input saliency per ray.
    fn inspect(
        &self,
        scenario: &Scenario,
        cfg: &MazeConfig,
        ask: &Inspect,
    ) -> Option<Result<String>> {
        Some(match *ask {
            Inspect::Commands {
                params,
                seed,
                greedy,
            } => commands::report(scenario, cfg, params, seed, greedy),
            Inspect::Inputs { params } => commands::input_report(scenario, cfg, params),
        })
    }

    /// Evaluates every suite, reduces the memory where `[maze.prune]` asks for it.
    fn analyse(
        &self,
        run: &Run<'_, Self>,
        job: &JobRun<'_, '_, Self>,
        trained: Trained,
    ) -> Result<JobOutcome> {
        let (cfg, sets) = (run.cfg, run.world);
        let e = driver::evaluate_and_reduce(run, job, &trained, |arch, params| {
            cfg.suites
                .iter()
                .map(|s| {
                    evaluate::evaluate(
                        cfg,
                        s,
                        sets.get(s.mazes),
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
        let scenario = run.scenario;
        let verdicts = report::verdicts(scenario, run.cfg, run.arch, outcomes);
        let mut table = report::table(scenario, run.cfg, outcomes);
        table += &report::pruned_table(run.cfg, outcomes);
        let markdown = report::markdown(scenario, run.cfg, &table, &verdicts, outcomes, elapsed);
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
        record::record(run, outcomes, results, summary_md)
    }
}
