//! What any learner is to the epoch loop ([`super::fit`]), the job driver and the
//! kinds: one update per epoch on a batch of the environment, the policy it trains,
//! and the optimiser state a run's progress keeps. REINFORCE (Algorithm 1,
//! [`super::reinforce`]) is one.

use super::rollout::Rollouts;
use crate::env::Env;
use crate::linalg::Real;
use crate::policy::{ActionHead, Architecture};
use rand::Rng;
use std::time::Duration;

/// A policy being trained by some algorithm, on actions of the head `H`.
pub trait Learner<R: Real, H: ActionHead> {
    /// One update on `env` (whose batch must match the learner's), every draw from `rng`.
    fn epoch<E: Env<Action = H::Action>>(
        &mut self,
        env: &mut E,
        rng: &mut impl Rng,
    ) -> Result<EpochStats, NonFinite>;
    /// The policy's network.
    fn arch(&self) -> &Architecture;
    /// The policy's flat parameters.
    fn params(&self) -> &[R];
    /// The last epoch's batch of rollouts.
    fn rollouts(&self) -> &Rollouts<H::Action, R>;
    /// The policy, its parameters given back.
    fn into_params(self) -> Vec<R>;
    /// What a progress file keeps besides the parameters.
    fn optimiser_state(&self) -> OptimiserState<R>;
    /// Resumes from a progress file's parameters and optimiser state, refusing a state
    /// of another shape (the message says what differs).
    fn restore(&mut self, params: &[R], state: OptimiserState<R>) -> Result<(), String>;
}

/// The optimiser state of a learner, as a progress file holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimiserState<R> {
    /// Adam's first and second moments and its step count.
    pub adam: (Vec<R>, Vec<R>, i32),
    /// The dead rows' gradient sums and epoch counts, for the penalty that keeps them.
    pub dead_rows: Option<(Vec<f64>, Vec<u64>)>,
}

impl<R: Real> OptimiserState<R> {
    /// The state of `adam` and of `penalty`'s dead rows.
    pub fn of(adam: &crate::policy::Adam<R>, penalty: &super::group_lasso::GroupLasso) -> Self {
        let (m, v, steps) = adam.state();
        OptimiserState {
            adam: (m.to_vec(), v.to_vec(), steps),
            dead_rows: penalty.dead_rows.as_ref().map(|d| {
                let (sum, count) = d.state();
                (sum.to_vec(), count.to_vec())
            }),
        }
    }

    /// Puts the state back into `adam` and `penalty`, refusing dead-row sums where the
    /// penalty keeps none (or the other way round).
    pub fn restore_into(
        self,
        adam: &mut crate::policy::Adam<R>,
        penalty: &mut super::group_lasso::GroupLasso,
    ) -> Result<(), String> {
        let (m, v, steps) = self.adam;
        adam.restore(m, v, steps);
        match (&mut penalty.dead_rows, self.dead_rows) {
            (None, None) => Ok(()),
            (Some(dead), Some((sum, count))) => dead.restore(sum, count),
            _ => Err("its dead-row sums do not match the scenario's penalty".into()),
        }
    }
}

/// The quantity that became NaN or infinite, which stops training.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NonFinite {
    /// The surrogate loss or its gradient.
    Gradient,
    /// The parameters after the Adam step.
    Parameters,
}

impl std::fmt::Display for NonFinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            NonFinite::Gradient => "gradient",
            NonFinite::Parameters => "parameters",
        })
    }
}

/// Where one epoch's time went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// Environment and sensor.
    pub simulate: Duration,
    /// Network forward pass and sampling during the rollout.
    pub forward: Duration,
    /// Baseline, head gradient, BPTT and penalty gradient.
    pub backward: Duration,
    /// Adam and the finiteness check.
    pub optimiser: Duration,
}

/// What one epoch did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpochStats {
    /// Mean trajectory cost `mean_n sum_t c_t` of the sampled rollouts.
    pub mean_cost: f64,
    /// Fraction of sampled rollouts that reached the goal.
    pub success: f64,
    /// `sqrt(g) ||W_m||_{2,1}` before the update (no lambda, so PG and AMR-PG compare).
    pub group_lasso: f64,
    /// The surrogate loss `mean_n sum_t log pi(u_t^n) C_hat_n`.
    pub surrogate: f64,
    /// Euclidean norm of the full gradient.
    pub grad_norm: f64,
    /// Where the time went.
    pub times: PhaseTimes,
}
