//! The known-answer memory tasks (T-maze, repeat-previous, repeat-first, parity,
//! counting): train PG and AMR-PG on every seed, read each greedy policy's carried
//! memory as a machine, minimise it, measure how faithfully it acts as the network, and
//! compare its states with the task's known minimum.

mod answer;
mod key;
pub mod outcome;
pub mod record;
pub mod report;

pub use key::training_key;
pub use outcome::{JobOutcome, CURVES};

use crate::analysis::carried::{carried_machine, fidelity, greedy_pass, Reading};
use crate::analysis::kept_dimensions;
use crate::env::tasks::TaskBatch;
use crate::env::Env;
use crate::error::Result;
use crate::policy::{Activation, Architecture, Categorical};
use crate::run::driver::{JobRun, Report, Run, ScenarioKind};
use crate::run::SeedResult;
use crate::scenario::{Method, Scenario, TasksConfig};
use crate::train::checkpoint::Checkpoint;
use crate::train::job::{EpochEnd, JobRng, Trainable, Trained};
use crate::train::Learner;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::time::Duration;

/// The tasks' network: the paper's cell `m_t = tanh(W_m [y_t; m_{t-1}])` (any
/// `[policy] hidden` layers, tanh, before `W_m`), and a softmax over the task's
/// actions read from `m_t`.
pub fn architecture(scenario: &Scenario, cfg: &TasksConfig) -> Architecture {
    let task = cfg.task;
    let hidden: Vec<(usize, Activation)> = scenario
        .policy
        .hidden
        .iter()
        .map(|&w| (w, Activation::Tanh))
        .collect();
    let steps = if scenario.policy.time_varying {
        task.horizon()
    } else {
        1
    };
    Architecture::with_memory_steps(
        task.obs_dim(),
        &hidden,
        scenario.policy.memory_dim,
        Activation::Tanh,
        task.actions(),
        steps,
    )
}

/// A task scenario's training, as the one job driver asks for it.
pub struct TasksTraining<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Its tasks section.
    pub cfg: &'a TasksConfig,
}

impl Trainable for TasksTraining<'_> {
    type Batch = TaskBatch;
    type Head = Categorical;

    fn architecture(&self) -> Architecture {
        architecture(self.scenario, self.cfg)
    }

    fn head(&self) -> Categorical {
        Categorical {
            n: self.cfg.task.actions(),
        }
    }

    /// Zero, as the machine's reading assumes.
    fn initial_memory(&self, arch: &Architecture) -> Vec<f32> {
        vec![0.0; arch.memory_dim]
    }

    fn batch(&self, rng: &mut JobRng) -> TaskBatch {
        TaskBatch::new(self.cfg.task, self.scenario.train.rollouts, rng)
    }

    fn curves(&self) -> &'static [(&'static str, &'static str)] {
        &CURVES
    }

    /// Every epoch after the first trains on newly drawn episodes.
    fn before_epoch(&self, epoch: usize, _epochs: usize, env: &mut TaskBatch, rng: &mut impl Rng) {
        if epoch > 0 {
            env.draw(rng);
        }
    }

    fn after_epoch(
        &self,
        end: &EpochEnd,
        _learner: &impl Learner<f32, Categorical>,
        _env: &mut TaskBatch,
        log: &mut Checkpoint,
    ) {
        let values = [
            end.stats.mean_cost,
            end.stats.success,
            end.stats.group_lasso,
            end.dims as f64,
        ];
        for (curve, v) in log.curves.iter_mut().zip(values) {
            curve.1.push(v);
        }
    }
}

/// The known-answer tasks kind.
pub struct Tasks;

impl ScenarioKind for Tasks {
    type Config = TasksConfig;
    type World = ();
    type Training<'a> = TasksTraining<'a>;
    type Outcome = JobOutcome;

    fn training_key(&self, scenario: &Scenario, cfg: &TasksConfig, method: Method) -> String {
        key::training_key(scenario, cfg, method)
    }

    fn world(&self, _scenario: &Scenario, _cfg: &TasksConfig) -> Result<()> {
        Ok(())
    }

    fn architecture(&self, scenario: &Scenario, cfg: &TasksConfig) -> Architecture {
        architecture(scenario, cfg)
    }

    fn training<'a>(
        &'a self,
        scenario: &'a Scenario,
        cfg: &'a TasksConfig,
        _world: &'a (),
    ) -> TasksTraining<'a> {
        TasksTraining { scenario, cfg }
    }

    /// The networks are far too small for row shards to pay: job workers only.
    fn shards(&self, _available: usize) -> usize {
        1
    }

    /// Its analysis takes a fraction of a second: a run whose jobs all finished reports.
    fn stops_after_training(&self) -> bool {
        false
    }

    /// memory-search bisects on the share of evaluation episodes not solved.
    fn search_metric(&self, _cfg: &TasksConfig, metric: &str) -> Option<String> {
        Some(match metric {
            "cost" => "failure".to_owned(),
            other => other.to_owned(),
        })
    }

    /// The greedy policy on the suite, its carried machine, and the machine's fidelity
    /// on fresh episodes.
    fn analyse(
        &self,
        run: &Run<'_, Self>,
        job: &JobRun<'_, '_, Self>,
        trained: Trained,
    ) -> Result<JobOutcome> {
        let (cfg, arch) = (run.cfg, run.arch);
        let (task, eval) = (cfg.task, &cfg.evaluate);
        let params = &trained.checkpoint.params;
        let saliency = arch.memory_saliency(params);
        let live_units = kept_dimensions(&saliency, run.scenario.analysis.saliency_cutoff);
        let mut episodes = suite(cfg, eval.seed, eval.episodes);
        let pass = greedy_pass(arch, params, &mut episodes);
        let n = episodes.batch() as f64;
        let mean = |f: &dyn Fn(usize) -> f64| (0..episodes.batch()).map(f).sum::<f64>() / n;
        let success = mean(&|i| f64::from(u8::from(episodes.at_goal(i))));
        let accuracy = mean(&|i| episodes.accuracy(i));
        let cost = mean(&|i| episodes.cost(i));
        let reading = Reading {
            units: &live_units,
            threshold: eval.threshold,
            budget: eval.budget,
            from_step: task.warm_up(),
        };
        let carried = carried_machine(&pass, &reading);
        let mut fresh = suite(cfg, eval.seed.wrapping_add(1), eval.fresh_episodes);
        let fidelity = fidelity(arch, params, &carried, &mut fresh);
        let shown = run.scenario.record.episodes.min(episodes.batch());
        let symbols: Vec<Vec<usize>> = (0..shown).map(|i| episodes.symbols(i).to_vec()).collect();
        Ok(JobOutcome {
            job: *job.job,
            task,
            trained,
            saliency,
            live_units,
            success,
            accuracy,
            cost,
            carried,
            fidelity,
            trace: pass,
            symbols,
        })
    }

    fn report(&self, run: &Run<'_, Self>, outcomes: &[JobOutcome], elapsed: Duration) -> Report {
        let scenario = run.scenario;
        let verdicts = report::verdicts(scenario, run.cfg, outcomes);
        let tables = report::tables(scenario, run.cfg, outcomes);
        let markdown = report::markdown(scenario, run.cfg, &tables, &verdicts, elapsed);
        Report {
            tables,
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
        let live = run.options.live.as_deref();
        record::record(run.scenario, run.cfg, outcomes, results, summary_md, live)
    }
}

/// `episodes` of the task drawn from `seed`: the evaluation suite, the same for every
/// method and training seed.
fn suite(cfg: &TasksConfig, seed: u64, episodes: usize) -> TaskBatch {
    TaskBatch::new(cfg.task, episodes, &mut StdRng::seed_from_u64(seed))
}
