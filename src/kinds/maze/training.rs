//! How a maze job trains, as the one job driver ([`crate::train::job`]) asks for it:
//! the appendix's network, the training mazes with start poses drawn per epoch, and
//! the curves and sampled paths a maze checkpoint stores.

use super::outcome::CURVES;
use crate::env::maze::{draw_starts, palette, MazeBatch};
use crate::env::physics::World;
use crate::env::robot::Pose;
use crate::env::Env;
use crate::policy::paper::{maze_head, maze_network_over};
use crate::policy::{Architecture, Gaussian};
use crate::run::Job;
use crate::scenario::{MazeConfig, Scenario};
use crate::train::checkpoint::Checkpoint;
use crate::train::job::{EpochEnd, JobRng, JobSpec, Trainable};
use crate::train::Learner;
use rand::Rng;

/// The appendix's network for a maze scenario.
pub fn architecture(scenario: &Scenario, cfg: &MazeConfig) -> Architecture {
    let steps = if scenario.policy.time_varying {
        cfg.horizon
    } else {
        1
    };
    maze_network_over(
        cfg.obs_dim(),
        &scenario.policy.hidden,
        scenario.policy.memory_dim,
        steps,
    )
}

/// A maze scenario's training, over its training mazes.
pub struct MazeTraining<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Its maze section.
    pub cfg: &'a MazeConfig,
    /// The training mazes.
    pub worlds: &'a [World],
}

impl MazeTraining<'_> {
    /// Whether epoch `epoch` of `epochs` records its sampled rollouts' paths.
    fn draws_paths(&self, epoch: usize, epochs: usize) -> bool {
        epoch.is_multiple_of(self.scenario.record.sample_every) || epoch + 1 == epochs
    }

    /// The driver's view of `job`: its training key, all epochs, its own seed.
    pub fn spec(&self, job: &Job) -> JobSpec<'_> {
        let s = self.scenario;
        JobSpec::of(
            s,
            super::training_key(s, self.cfg, job.method),
            job.method,
            job.seed,
        )
    }
}

impl<'a> Trainable for MazeTraining<'a> {
    type Batch = MazeBatch<'a>;
    type Head = Gaussian;

    fn architecture(&self) -> Architecture {
        architecture(self.scenario, self.cfg)
    }

    fn head(&self) -> Gaussian {
        maze_head(self.cfg.robot.mean_scale)
    }

    fn initial_memory(&self, arch: &Architecture) -> Vec<f32> {
        vec![0.0; arch.memory_dim]
    }

    fn batch(&self, rng: &mut JobRng) -> MazeBatch<'a> {
        let starts = draw_starts(&self.cfg.start, self.scenario.train.rollouts, rng);
        MazeBatch::new(self.cfg, self.worlds, palette(self.cfg, None), starts)
    }

    fn curves(&self) -> &'static [(&'static str, &'static str)] {
        &CURVES
    }

    fn before_epoch(
        &self,
        epoch: usize,
        epochs: usize,
        env: &mut MazeBatch<'a>,
        rng: &mut impl Rng,
    ) {
        if self.draws_paths(epoch, epochs) {
            env.trace(self.scenario.record.sample_rollouts);
        }
        if !self.cfg.start.is_fixed() && epoch > 0 {
            let rollouts = self.scenario.train.rollouts;
            env.set_starts(draw_starts(&self.cfg.start, rollouts, rng));
        }
    }

    fn after_epoch(
        &self,
        end: &EpochEnd,
        _learner: &impl Learner<f32, Gaussian>,
        env: &mut MazeBatch<'a>,
        log: &mut Checkpoint,
    ) {
        let n = env.batch();
        let final_distance = (0..n)
            .map(|i| env.normalised_distance(i) as f64)
            .sum::<f64>()
            / n as f64;
        let values = [
            end.stats.mean_cost,
            final_distance,
            end.stats.success,
            end.stats.group_lasso,
            end.dims as f64,
        ];
        for (curve, v) in log.curves.iter_mut().zip(values) {
            curve.1.push(v);
        }
        if self.draws_paths(end.epoch, end.epochs) {
            let paths = env.traces().iter();
            let paths = paths.map(|p| p.iter().map(Pose::xy).collect()).collect();
            log.training_paths.push((end.epoch as i64, paths));
            env.trace(0);
        }
    }
}
