//! Environments, batched over the rollouts of one epoch.
//!
//! An environment holds the state of every episode in a batch. The trainer asks it
//! for observations, feeds back one action per episode and step, and reads the
//! trajectory costs; it knows nothing about the policy.

pub mod camera;
pub mod grid;
pub mod maze;
pub mod physics;
pub mod rays;
pub mod robot;
pub mod sensor;
pub mod tasks;
pub mod vision;

pub use grid::{GridAction, GridBatch};
pub use maze::MazeBatch;

/// A batch of episodes of one environment.
pub trait Env {
    /// What the policy sends each step.
    type Action: Copy + Default;
    /// Width of one observation `y_t`.
    fn obs_dim(&self) -> usize;
    /// Number of steps `T`.
    fn horizon(&self) -> usize;
    /// Number of episodes in the batch.
    fn batch(&self) -> usize;
    /// Starts episode `i` afresh; its cost so far becomes `c(x_0)`.
    fn reset(&mut self, i: usize);
    /// Writes `y_t` of episode `i` into `out` (`obs_dim` values).
    fn observe(&self, i: usize, out: &mut [f32]);
    /// False once the episode is over (goal or collision): the action is then forced.
    fn live(&self, i: usize) -> bool;
    /// Applies `u` to episode `i` (ignored once the episode is over) and adds the next state's cost.
    fn step(&mut self, i: usize, u: Self::Action);
    /// Applies `actions[i]` to every episode `i`, exactly as [`Env::step`] on each in
    /// turn would; an environment whose observations are costly may share their work
    /// among `threads`.
    fn step_all(&mut self, actions: &[Self::Action], threads: &crate::linalg::Threads) {
        let _ = threads;
        for (i, &u) in actions.iter().enumerate() {
            self.step(i, u);
        }
    }
    /// `sum_t c_t` so far for episode `i`.
    fn cost(&self, i: usize) -> f64;
    /// True if episode `i` has reached the goal.
    fn at_goal(&self, i: usize) -> bool;
}
