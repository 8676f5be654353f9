//! REINFORCE with the group-LASSO penalty: AMR-PG, Algorithm 1 of the paper. PG is the
//! same learner with `lambda = 0`.
//!
//! ```text
//! repeat                                                                   Reinforce::epoch
//!   roll out N trajectories with u_t ~ pi(u_t | q(y_t, m_{t-1}))          -> Reinforce::roll_out
//!   grad J ~ sum_n (sum_t grad log pi(u_t^n | ..)) (C_n normalised) / N   -> Reinforce::surrogate_gradient
//!            + lambda grad w ||W_m||_{2,1}   (w = sqrt(g) or 1)          -> GroupLasso::add_subgradient
//!   w <- Adam(w, grad J)                                                   -> Adam::step
//! until the epoch budget is spent                                          -> train::fit
//! ```
//!
//! With `penalty = "proximal"` the penalty leaves line 3 and follows line 4 as
//! `W_m <- prox_{lr lambda sqrt(g) ||.||_2,1}(W_m)` (GroupLasso::after_step), which zeroes
//! dead rows exactly; `"proximal-adam"` takes that step in Adam's metric instead
//! (group_lasso::prox_scaled), and `"proximal-adam-averaged"` lets a dead row come back
//! only when the mean of its gradients since it died agrees (group_lasso::DeadRows).

use super::group_lasso;
use super::learner::{EpochStats, Learner, NonFinite, OptimiserState, PhaseTimes};
use super::rollout::{rollout, Actions, Actor, Rollouts};
use crate::env::Env;
use crate::linalg::Real;
use crate::policy::{backward, ActionHead, Adam, Architecture, Tape, Truncation, Workspace};
use rand::Rng;
use std::time::Instant;

/// Settings of one learner (one method, one seed).
#[derive(Clone, Debug)]
pub struct LearnerConfig {
    /// Adam's step size.
    pub learning_rate: f64,
    /// Weight of the group-LASSO penalty; 0 gives plain PG.
    pub lambda: f64,
    /// How far the gradient flows back in time.
    pub gradient: Truncation,
    /// The policy keeps sampling after an episode ended and every step's
    /// log-probability counts (the authors' loss); otherwise only running steps count.
    pub logprob_after_end: bool,
    /// The update evaluates step 0 from a zero memory instead of the rollout's
    /// initial memory (the authors' grid update; meaningful with the one-step gradient).
    pub update_first_memory: crate::scenario::FirstMemory,
    /// Subgradient in the gradient, or a proximal step after Adam's.
    pub penalty: group_lasso::Penalty,
    /// The factor of each row norm in the penalty besides lambda.
    pub group_weight: group_lasso::GroupWeight,
    /// What weighs each step's log-probability.
    pub returns: Returns,
}

/// What weighs a step's log-probability in the surrogate loss.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Returns {
    /// The whole trajectory's cost `C_n`, normalised over the batch (Algorithm 1).
    Trajectory,
    /// The discounted cost from the step on, `G_t = sum_k gamma^(k-t) c_k`,
    /// normalised over every running step of the batch (the authors' vision code).
    Discounted {
        /// gamma.
        discount: f64,
    },
}

/// The baseline: `(C_n - mean) / std` over the batch (sample std, as `torch.std`).
///
/// When every rollout costs the same there is nothing to learn from the batch, and
/// the advantages are all zero rather than 0/0.
pub fn normalised_costs(costs: &[f64], out: &mut [f64]) {
    let n = costs.len() as f64;
    let mean = costs.iter().sum::<f64>() / n;
    let var = costs.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let std = var.sqrt();
    for (o, c) in out.iter_mut().zip(costs) {
        *o = if std > 1e-12 { (c - mean) / std } else { 0.0 };
    }
}

/// A policy trained by REINFORCE: parameters, optimiser state and reusable buffers.
pub struct Reinforce<R, H: ActionHead> {
    /// Network shape.
    pub arch: Architecture,
    /// Flat parameters `w`.
    pub params: Vec<R>,
    /// The action distribution.
    pub head: H,
    /// Settings.
    pub config: LearnerConfig,
    /// `m_{-1}` for one episode.
    pub initial_memory: Vec<R>,
    /// The optimiser (its state is part of a run's progress).
    pub adam: Adam<R>,
    /// The group-LASSO penalty (its dead rows are part of a run's progress too).
    pub penalty: group_lasso::GroupLasso,
    tape: Tape<R>,
    ws: Workspace<R>,
    grad: Vec<R>,
    head_grad: Vec<R>,
    /// The baseline-normalised trajectory costs `C_hat_n` of the last batch.
    advantages: Vec<f64>,
    /// Per step (`t * batch + n`) with discounted returns: the normalised `G_t`.
    step_advantages: Vec<f64>,
    rollouts: Rollouts<H::Action, R>,
    batch_memory: Vec<R>,
}

impl<R: Real, H: ActionHead> Reinforce<R, H> {
    /// A learner for batches of `batch` episodes of `horizon` steps.
    pub fn new(
        arch: Architecture,
        params: Vec<R>,
        head: H,
        config: LearnerConfig,
        initial_memory: Vec<R>,
        batch: usize,
        horizon: usize,
    ) -> Self {
        assert_eq!(params.len(), arch.num_params);
        assert_eq!(initial_memory.len(), arch.memory_dim);
        assert_eq!(head.dim(), arch.head_dim());
        let batch_memory = initial_memory.repeat(batch);
        let mut tape = Tape::new(&arch, batch, horizon);
        // Steps after an episode ended matter only when their log-probabilities count.
        tape.set_skip_finished(&arch, !config.logprob_after_end);
        let mut rollouts = Rollouts::new(batch, horizon, arch.raw_obs_dim());
        rollouts.logprob_after_end = config.logprob_after_end;
        let penalty = group_lasso::GroupLasso::new(
            config.lambda,
            config.penalty,
            config.group_weight,
            arch.memory_groups(),
        );
        Reinforce {
            adam: Adam::new(arch.num_params, config.learning_rate),
            penalty,
            tape,
            ws: Workspace::new(&arch, batch, horizon),
            grad: vec![R::ZERO; arch.num_params],
            head_grad: vec![R::ZERO; horizon * batch * arch.head_dim()],
            advantages: vec![0.0; batch],
            step_advantages: Vec::new(),
            rollouts,
            batch_memory,
            arch,
            params,
            head,
            config,
            initial_memory,
        }
    }

    /// Runs the forward and backward passes on `shards` threads, each a block of rows
    /// (see [`Tape::set_shards`]: the results do not depend on the count).
    pub fn with_shards(mut self, shards: usize) -> Self {
        self.tape.set_shards(shards);
        self
    }

    /// Computes the network for the steps after an episode has ended too, as a plain
    /// batched implementation would: the gradient is bit-identical, only slower (for
    /// the benchmark and the tests that show it).
    pub fn computing_finished_episodes(mut self) -> Self {
        self.tape.set_skip_finished(&self.arch, false);
        self
    }

    /// The gradient of the objective from the last [`Reinforce::surrogate_gradient`].
    pub fn grad(&self) -> &[R] {
        &self.grad
    }

    /// The AMR objective's sampled value: surrogate loss + `lambda w ||W_m||_{2,1}`.
    pub fn objective(&self, surrogate: f64) -> f64 {
        surrogate + self.penalty.value(&self.params)
    }

    /// Line 2 of Algorithm 1: roll out one batch of trajectories with the current
    /// policy, choosing actions with `actions`.
    pub fn roll_out<E: Env<Action = H::Action>, G: Rng>(
        &mut self,
        env: &mut E,
        actions: Actions<G, H::Action>,
    ) {
        rollout(
            env,
            &Actor {
                head: &self.head,
                arch: &self.arch,
                params: &self.params,
                initial_memory: &self.batch_memory,
            },
            &mut self.tape,
            actions,
            &mut self.rollouts,
            |_, _| {},
        );
    }

    /// Line 3 of Algorithm 1 on the last rollout: the REINFORCE gradient with the
    /// normalised-cost baseline, by BPTT, plus lambda times the gradient of the
    /// group-LASSO penalty, left in [`Reinforce::grad`]. Returns the surrogate loss.
    pub fn surrogate_gradient(&mut self) -> f64 {
        if self.config.update_first_memory == crate::scenario::FirstMemory::Zero {
            let zeros = vec![R::ZERO; self.batch_memory.len()];
            self.tape.rerecord_first_step(&self.arch, &zeros);
        }
        self.grad.iter_mut().for_each(|g| *g = R::ZERO);
        let surrogate = match self.config.returns {
            Returns::Trajectory => {
                normalised_costs(&self.rollouts.costs, &mut self.advantages);
                surrogate_head_gradient(
                    &self.arch,
                    &self.head,
                    &self.tape,
                    &self.rollouts,
                    |_, i| self.advantages[i],
                    &mut self.head_grad,
                )
            }
            Returns::Discounted { discount } => {
                normalised_returns(&self.rollouts, discount, &mut self.step_advantages);
                let b = self.rollouts.batch;
                surrogate_head_gradient(
                    &self.arch,
                    &self.head,
                    &self.tape,
                    &self.rollouts,
                    |t, i| self.step_advantages[t * b + i],
                    &mut self.head_grad,
                )
            }
        };
        let rows = self.tape.steps() * self.rollouts.batch * self.arch.head_dim();
        backward(
            &self.arch,
            &self.tape,
            &self.head_grad[..rows],
            self.config.gradient,
            &mut self.ws,
            &mut self.grad,
        );
        self.penalty.add_subgradient(&self.params, &mut self.grad);
        surrogate
    }

    /// Lines 2 and 3 together: roll out with `actions` and leave the gradient in
    /// [`Reinforce::grad`] (the gradient checks replay fixed actions through this).
    pub fn gradient<E: Env<Action = H::Action>, G: Rng>(
        &mut self,
        env: &mut E,
        actions: Actions<G, H::Action>,
    ) -> f64 {
        self.roll_out(env, actions);
        self.surrogate_gradient()
    }
}

impl<R: Real, H: ActionHead> Learner<R, H> for Reinforce<R, H> {
    /// One iteration of Algorithm 1 on `env`, whose batch must match the learner's.
    fn epoch<E: Env<Action = H::Action>>(
        &mut self,
        env: &mut E,
        rng: &mut impl Rng,
    ) -> Result<EpochStats, NonFinite> {
        let group_lasso = self.penalty.curve(&self.params);
        // Line 2: N trajectories with actions sampled from the policy.
        self.roll_out(env, Actions::Sample(rng));
        // Line 3: the gradient of the sampled objective.
        let clock = Instant::now();
        let surrogate = self.surrogate_gradient();
        let backward = clock.elapsed();
        let grad_norm = self
            .grad
            .iter()
            .map(|g| g.to_f64() * g.to_f64())
            .sum::<f64>()
            .sqrt();
        if !grad_norm.is_finite() || !surrogate.is_finite() {
            return Err(NonFinite::Gradient);
        }
        // Line 4: the Adam step.
        let clock = Instant::now();
        let before = self.penalty.before_step(&self.params);
        self.adam.step(&mut self.params, &self.grad);
        self.penalty
            .after_step(&mut self.params, &self.grad, &self.adam, before);
        if !self.params.iter().all(|p| p.is_finite()) {
            return Err(NonFinite::Parameters);
        }
        let r = &self.rollouts;
        let n = r.batch as f64;
        Ok(EpochStats {
            mean_cost: r.costs.iter().sum::<f64>() / n,
            success: r.at_goal.iter().filter(|&&g| g).count() as f64 / n,
            group_lasso,
            surrogate,
            grad_norm,
            times: PhaseTimes {
                simulate: r.simulate_time,
                forward: r.forward_time,
                backward,
                optimiser: clock.elapsed(),
            },
        })
    }

    fn arch(&self) -> &Architecture {
        &self.arch
    }

    fn params(&self) -> &[R] {
        &self.params
    }

    fn rollouts(&self) -> &Rollouts<H::Action, R> {
        &self.rollouts
    }

    fn into_params(self) -> Vec<R> {
        self.params
    }

    fn optimiser_state(&self) -> OptimiserState<R> {
        OptimiserState::of(&self.adam, &self.penalty)
    }

    fn restore(&mut self, params: &[R], state: OptimiserState<R>) -> Result<(), String> {
        self.params.copy_from_slice(params);
        state.restore_into(&mut self.adam, &mut self.penalty)
    }
}

/// The discounted costs-to-go `G_t = sum_{k >= t} gamma^(k-t) c_k` of every step whose
/// log-probability counts, normalised over all of them (mean 0, sample std 1; all
/// zero when they are all equal), into `out[t * batch + n]` (0 for the others).
pub fn normalised_returns<A, R>(rollouts: &Rollouts<A, R>, discount: f64, out: &mut Vec<f64>) {
    let (b, steps) = (rollouts.batch, rollouts.steps);
    out.clear();
    out.resize(steps * b, 0.0);
    for i in 0..b {
        let mut g = 0.0;
        for t in (0..steps).rev() {
            g = rollouts.step_costs[t * b + i] + discount * g;
            out[t * b + i] = g;
        }
    }
    let counted: Vec<usize> = (0..steps * b)
        .filter(|&k| rollouts.policy_acts(k))
        .collect();
    let n = counted.len() as f64;
    let mean = counted.iter().map(|&k| out[k]).sum::<f64>() / n.max(1.0);
    let var = counted
        .iter()
        .map(|&k| (out[k] - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0).max(1.0);
    let std = var.sqrt();
    let mut normalised = vec![0.0; steps * b];
    for &k in &counted {
        normalised[k] = if std > 1e-12 {
            (out[k] - mean) / std
        } else {
            0.0
        };
    }
    *out = normalised;
}

/// Fills the head gradient (`steps x batch x head_dim`) with `d/dz` of
/// `mean_n sum_t live * log pi(u_t^n | z_t^n) * A(t, n)` and returns that surrogate
/// loss, where `A(t, n)` is the step's advantage (`C_hat_n` for Algorithm 1).
/// Forced actions (after the goal or a collision) were not drawn from the policy and
/// contribute nothing, unless the policy kept sampling after the end
/// ([`Rollouts::logprob_after_end`]): then every step counts.
pub fn surrogate_head_gradient<R: Real, H: ActionHead>(
    arch: &Architecture,
    head: &H,
    tape: &Tape<R>,
    rollouts: &Rollouts<H::Action, R>,
    advantage: impl Fn(usize, usize) -> f64,
    head_grad: &mut [R],
) -> f64 {
    let b = rollouts.batch;
    let hd = arch.head_dim();
    let inv_n = 1.0 / b as f64;
    let mut loss = 0.0;
    for t in 0..tape.steps() {
        let z = tape.head(arch, t);
        let g = &mut head_grad[t * b * hd..(t + 1) * b * hd];
        g.iter_mut().for_each(|v| *v = R::ZERO);
        for i in 0..b {
            let idx = t * b + i;
            let a = advantage(t, i);
            if !rollouts.policy_acts(idx) || a == 0.0 {
                continue;
            }
            let zi = &z[i * hd..(i + 1) * hd];
            let u = rollouts.actions[idx];
            let w = a * inv_n;
            loss += head.log_prob(zi, u).to_f64() * w;
            head.add_grad_log_prob(zi, u, R::from_f64(w), &mut g[i * hd..(i + 1) * hd]);
        }
    }
    loss
}
