//! The grid scenario (paper section 5.1): train PG and AMR-PG on every seed, recover
//! each policy's Moore machine, print the tables and write the recording.

mod key;
pub mod outcome;
pub mod record;
pub mod report;

pub use key::training_key;
pub use outcome::{JobOutcome, CURVES, FIDELITY_EPISODES};

use crate::analysis::{effective_dimension, greedy_episode, machine_fidelity};
use crate::env::grid::{GridBatch, ACTION_NAMES, OBS_DIM};
use crate::error::Result;
use crate::policy::paper::{grid_initial_memory, grid_network_over};
use crate::policy::{Architecture, Categorical};
use crate::run::driver::{JobRun, Report, Run, ScenarioKind};
use crate::run::{Job, SeedResult};
use crate::scenario::{GridConfig, Method, Scenario};
use crate::train::checkpoint::Checkpoint;
use crate::train::job::{EpochEnd, JobRng, JobSpec, Trainable, Trained};
use crate::train::Learner;
use std::time::Duration;

/// The grid's network for a scenario (section 5.1).
pub fn architecture(scenario: &Scenario, grid: &GridConfig) -> Architecture {
    let steps = if scenario.policy.time_varying {
        grid.horizon
    } else {
        1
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
        architecture(self.scenario, self.grid)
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
        end: &EpochEnd,
        learner: &impl Learner<f32, Categorical>,
        _env: &mut GridBatch,
        log: &mut Checkpoint,
    ) {
        let arch = learner.arch();
        let initial = grid_initial_memory(arch.memory_dim);
        let greedy = greedy_episode(self.grid, arch, learner.params(), &initial);
        let values = [
            end.stats.mean_cost,
            end.stats.group_lasso,
            end.dims as f64,
            greedy.machine.memory_states() as f64,
        ];
        for (curve, v) in log.curves.iter_mut().zip(values) {
            curve.1.push(v);
        }
    }
}

/// The grid kind (paper section 5.1).
pub struct Grid;

impl ScenarioKind for Grid {
    type Config = GridConfig;
    type World = ();
    type Training<'a> = GridTraining<'a>;
    type Outcome = JobOutcome;

    fn training_key(&self, scenario: &Scenario, cfg: &GridConfig, method: Method) -> String {
        key::training_key(scenario, cfg, method)
    }

    fn world(&self, _scenario: &Scenario, _cfg: &GridConfig) -> Result<()> {
        Ok(())
    }

    fn architecture(&self, scenario: &Scenario, cfg: &GridConfig) -> Architecture {
        architecture(scenario, cfg)
    }

    fn training<'a>(
        &'a self,
        scenario: &'a Scenario,
        grid: &'a GridConfig,
        _world: &'a (),
    ) -> GridTraining<'a> {
        GridTraining { scenario, grid }
    }

    /// The grid's network is too small for row shards to pay: job workers only.
    fn shards(&self, _available: usize) -> usize {
        1
    }

    /// Its analysis takes milliseconds: a run whose jobs all finished reports.
    fn stops_after_training(&self) -> bool {
        false
    }

    /// Reads the greedy episode and the Moore machine off the trained network.
    fn analyse(
        &self,
        run: &Run<'_, Self>,
        job: &JobRun<'_, '_, Self>,
        trained: Trained,
    ) -> Result<JobOutcome> {
        let (grid, arch) = (run.cfg, run.arch);
        let params = &trained.checkpoint.params;
        let initial = grid_initial_memory(arch.memory_dim);
        let sal = arch.memory_saliency(params);
        let greedy = greedy_episode(grid, arch, params, &initial);
        let minimal = greedy.machine.minimise();
        let fidelity = machine_fidelity(
            grid,
            arch,
            params,
            &initial,
            &minimal,
            FIDELITY_EPISODES,
            job.job.seed,
        );
        Ok(JobOutcome {
            job: *job.job,
            effective_dims: effective_dimension(&sal, run.scenario.analysis.saliency_cutoff),
            saliency: sal,
            greedy,
            minimal,
            fidelity,
            trained,
        })
    }

    fn report(&self, run: &Run<'_, Self>, outcomes: &[JobOutcome], elapsed: Duration) -> Report {
        let scenario = run.scenario;
        let verdicts = report::verdicts(scenario, outcomes);
        let tables = report::tables(scenario, outcomes);
        let markdown = report::markdown(scenario, &tables, &verdicts, elapsed);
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
