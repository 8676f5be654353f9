//! PPO (Schulman et al. 2017) on the recurrent policy, as cleanrl's `ppo_atari_lstm.py`
//! trains its LSTM policy, with the group-LASSO penalty: AMR-PPO. PPO is the same
//! learner with `lambda = 0`. The value is one more output of the head, read from the
//! memory `m_t` the actions are read from (cleanrl's shared critic).
//!
//! ```text
//! repeat                                                                   Ppo::epoch
//!   anneal the step size: alpha (1 - epoch / epochs)
//!   roll out N episodes, u_t ~ pi, keeping log pi_old(u_t) and v_old      -> Ppo::roll_out
//!   advantages A_t and returns R_t by GAE(gamma, lambda), r_t = -c_t       -> train::gae
//!   for each of update_epochs passes over the N episodes, shuffled:
//!     for each minibatch of whole episodes:
//!       replay its observations from m_{-1}                                -> Ppo::replay
//!       loss = clipped surrogate(A normalised) - c_H entropy + c_V value   -> Ppo::minibatch_gradient
//!       grad = BPTT(loss), cut to max_grad_norm, + lambda grad ||W_m||     -> GroupLasso::add_subgradient
//!       w <- Adam(w, grad)   (the proximal penalties: their step after it)
//! until the epoch budget is spent                                          -> train::fit
//! ```
//!
//! Minibatches are whole episodes replayed from their initial memory, so the memory a
//! step sees is the one the current parameters give (cleanrl stores the LSTM state at
//! the start of the rollout for the same reason). The gradient is cut before the
//! penalty's subgradient is added: the cut bounds the loss's step, the penalty is a
//! component of its own, as it is after the step in its proximal variants.

use super::gae::gae;
use super::group_lasso;
use super::learner::{EpochStats, Learner, NonFinite, OptimiserState, PhaseTimes};
use super::ppo_loss::{clipped_surrogate, value_loss, SurrogateStats};
use super::reinforce::LearnerConfig;
use super::rollout::{rollout, Actions, Actor, Rollouts};
use crate::env::Env;
use crate::linalg::Real;
use crate::policy::{backward, forward_step, ActionHead, Adam, Architecture, Tape, Workspace};
use crate::scenario::PpoConfig;
use rand::Rng;
use std::time::Instant;

/// What the last epoch's updates measured (cleanrl's diagnostics), averaged over its
/// minibatches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PpoStats {
    /// The clipped surrogate loss.
    pub policy_loss: f64,
    /// The value loss `1/2 (v - R)^2` (clipped where asked).
    pub value_loss: f64,
    /// Mean entropy of the policy over counted steps.
    pub entropy: f64,
    /// Share of steps whose probability ratio left the clip range.
    pub clip_fraction: f64,
    /// The `(r - 1) - log r` estimate of KL(old || new).
    pub approx_kl: f64,
    /// `1 - Var(R - v_old) / Var(R)` over the epoch's steps.
    pub explained_variance: f64,
}

/// A policy trained by PPO: parameters (the actor's, then the value's row and bias),
/// optimiser state and reusable buffers.
pub struct Ppo<R, H: ActionHead> {
    /// The network, its head one wider than the action head (the value last).
    pub arch: Architecture,
    /// Flat parameters.
    pub params: Vec<R>,
    /// The action distribution (it reads the head's first `dim()` outputs).
    pub head: H,
    /// The settings PPO shares with REINFORCE: step size, penalty, gradient reach.
    pub config: LearnerConfig,
    /// PPO's own settings.
    pub ppo: PpoConfig,
    /// Epochs of the job (the step size anneals over them) and epochs done.
    pub epochs: (usize, usize),
    /// The optimiser.
    pub adam: Adam<R>,
    /// The group-LASSO penalty.
    pub penalty: group_lasso::GroupLasso,
    /// The last epoch's diagnostics.
    pub stats: PpoStats,
    initial_memory: Vec<R>,
    tape: Tape<R>,
    replay: Tape<R>,
    ws: Workspace<R>,
    grad: Vec<R>,
    head_grad: Vec<R>,
    rollouts: Rollouts<H::Action, R>,
    /// Per step `t * batch + n` of the last rollout: `log pi_old(u)`, `v_old`, GAE's
    /// advantage and return.
    old_log_prob: Vec<f64>,
    old_values: Vec<f64>,
    advantages: Vec<f64>,
    returns: Vec<f64>,
}

impl<R: Real, H: ActionHead> Ppo<R, H> {
    /// A learner for batches of `batch` episodes of `horizon` steps over `epochs`
    /// epochs; `arch` has the value output ([`Architecture::with_value_output`]).
    // One constructor of plain settings, each named at its one caller.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        arch: Architecture,
        params: Vec<R>,
        head: H,
        (config, ppo): (LearnerConfig, PpoConfig),
        initial_memory: Vec<R>,
        batch: usize,
        horizon: usize,
        epochs: usize,
    ) -> Self {
        assert_eq!(params.len(), arch.num_params);
        assert_eq!(
            head.dim() + 1,
            arch.head_dim(),
            "the head's outputs and the value"
        );
        assert!(
            batch.is_multiple_of(ppo.minibatches),
            "whole episodes per minibatch"
        );
        let mini = batch / ppo.minibatches;
        let mut tape = Tape::new(&arch, batch, horizon);
        tape.set_skip_finished(&arch, true);
        let mut replay = Tape::new(&arch, mini, horizon);
        replay.set_skip_finished(&arch, true);
        let mut rollouts = Rollouts::new(batch, horizon, arch.raw_obs_dim());
        rollouts.keep_observations(horizon);
        let penalty = group_lasso::GroupLasso::new(
            config.lambda,
            config.penalty,
            config.group_weight,
            arch.memory_groups(),
        );
        let mut adam = Adam::new(arch.num_params, config.learning_rate);
        adam.epsilon = ppo.adam_epsilon;
        let steps = batch * horizon;
        Ppo {
            adam,
            penalty,
            tape,
            replay,
            ws: Workspace::new(&arch, mini, horizon),
            grad: vec![R::ZERO; arch.num_params],
            head_grad: vec![R::ZERO; horizon * mini * arch.head_dim()],
            rollouts,
            old_log_prob: vec![0.0; steps],
            old_values: vec![0.0; steps],
            advantages: vec![0.0; steps],
            returns: vec![0.0; steps],
            initial_memory,
            stats: PpoStats::default(),
            epochs: (epochs, 0),
            arch,
            params,
            head,
            config,
            ppo,
        }
    }

    /// Runs the forward and backward passes on `shards` threads (the results do not
    /// depend on the count).
    pub fn with_shards(mut self, shards: usize) -> Self {
        self.tape.set_shards(shards);
        self.replay.set_shards(shards);
        self
    }

    /// The gradient of the last minibatch.
    pub fn grad(&self) -> &[R] {
        &self.grad
    }

    /// Rolls a batch out with the current policy, keeping each step's observation,
    /// `log pi_old(u_t)` and `v_old`.
    pub fn roll_out<E: Env<Action = H::Action>, G: Rng>(
        &mut self,
        env: &mut E,
        actions: Actions<G, H::Action>,
    ) {
        let initial = self.initial_memory.repeat(self.rollouts.batch);
        rollout(
            env,
            &Actor {
                head: &self.head,
                arch: &self.arch,
                params: &self.params,
                initial_memory: &initial,
            },
            &mut self.tape,
            actions,
            &mut self.rollouts,
            |_, _| {},
        );
        let (b, hd, d) = (self.rollouts.batch, self.arch.head_dim(), self.head.dim());
        for t in 0..self.rollouts.steps {
            let z = self.tape.head(&self.arch, t);
            for i in 0..b {
                let k = t * b + i;
                let zi = &z[i * hd..(i + 1) * hd];
                (self.old_log_prob[k], self.old_values[k]) = if self.rollouts.live[k] {
                    let u = self.rollouts.actions[k];
                    (self.head.log_prob(zi, u).to_f64(), zi[d].to_f64())
                } else {
                    (0.0, 0.0)
                };
            }
        }
    }

    /// GAE on the last rollout: rewards are negative step costs; every episode ends
    /// within the horizon (a cut one ends there), so nothing is bootstrapped after it.
    pub fn estimate_advantages(&mut self) {
        let r = &self.rollouts;
        let rewards: Vec<f64> = r.step_costs.iter().map(|c| -c).collect();
        let a = gae(
            r.batch,
            r.steps,
            (
                &rewards[..r.batch * r.steps],
                &self.old_values[..r.batch * r.steps],
                &r.live[..r.batch * r.steps],
            ),
            &vec![0.0; r.batch],
            (self.ppo.gamma, self.ppo.gae_lambda),
        );
        self.advantages[..a.advantages.len()].copy_from_slice(&a.advantages);
        self.returns[..a.returns.len()].copy_from_slice(&a.returns);
    }

    /// The forward pass of episodes `episodes` of the last rollout on the replay tape,
    /// from their initial memory, on the current parameters.
    fn replay(&mut self, episodes: &[usize]) {
        let (b, steps, od) = (
            self.rollouts.batch,
            self.rollouts.steps,
            self.arch.raw_obs_dim(),
        );
        let initial = self.initial_memory.repeat(episodes.len());
        self.replay.reset(&self.arch, &self.params, &initial);
        let mut obs = vec![R::ZERO; episodes.len() * od];
        let mut live = vec![false; episodes.len()];
        for t in 0..steps {
            let all = self
                .rollouts
                .observations(t)
                .expect("a PPO rollout keeps its observations");
            for (j, &i) in episodes.iter().enumerate() {
                obs[j * od..(j + 1) * od].copy_from_slice(&all[i * od..(i + 1) * od]);
                live[j] = self.rollouts.live[t * b + i];
            }
            forward_step(&self.arch, &mut self.replay, &obs, &live);
        }
    }

    /// The PPO loss of minibatch `episodes` on the current parameters and its gradient
    /// (BPTT, cut to `max_grad_norm`, the penalty's subgradient added), left in
    /// [`Ppo::grad`]. Returns the loss's terms.
    pub fn minibatch_gradient(&mut self, episodes: &[usize]) -> PpoStats {
        self.replay(episodes);
        let (b, steps, m) = (self.rollouts.batch, self.rollouts.steps, episodes.len());
        let (hd, d) = (self.arch.head_dim(), self.head.dim());
        // The minibatch's steps in replay order `t * m + j`.
        let rows = steps * m;
        let at = |t: usize, j: usize| t * b + episodes[j];
        let mut z = vec![R::ZERO; rows * d];
        let mut values = vec![0.0; rows];
        let mut actions = Vec::with_capacity(rows);
        let (mut old_lp, mut old_v) = (vec![0.0; rows], vec![0.0; rows]);
        let (mut adv, mut ret, mut counted) = (vec![0.0; rows], vec![0.0; rows], vec![false; rows]);
        for t in 0..steps {
            let zt = self.replay.head(&self.arch, t);
            for j in 0..m {
                let (k, q) = (at(t, j), t * m + j);
                z[q * d..(q + 1) * d].copy_from_slice(&zt[j * hd..j * hd + d]);
                values[q] = zt[j * hd + d].to_f64();
                actions.push(self.rollouts.actions[k]);
                (old_lp[q], old_v[q]) = (self.old_log_prob[k], self.old_values[k]);
                (adv[q], ret[q]) = (self.advantages[k], self.returns[k]);
                counted[q] = self.rollouts.live[k];
            }
        }
        if self.ppo.normalise_advantages {
            normalise(&mut adv, &counted);
        }
        let n = counted.iter().filter(|&&c| c).count().max(1) as f64;
        // d loss / d z for the action outputs, and d loss / d v.
        let mut dz = vec![R::ZERO; rows * d];
        let SurrogateStats {
            loss: policy_loss,
            clip_fraction,
            approx_kl,
        } = clipped_surrogate(
            &self.head,
            &z,
            &actions,
            (&old_lp, &adv, &counted),
            self.ppo.clip,
            1.0,
            &mut dz,
        );
        let mut entropy = 0.0;
        let bonus = R::from_f64(-self.ppo.entropy / n);
        for q in (0..rows).filter(|&q| counted[q]) {
            let zq = &z[q * d..(q + 1) * d];
            entropy += self.head.entropy(zq) / n;
            self.head
                .add_grad_entropy(zq, bonus, &mut dz[q * d..(q + 1) * d]);
        }
        let mut dv = vec![0.0; rows];
        let clip = self.ppo.clip_value.then_some(self.ppo.clip);
        let v_loss = value_loss(
            &values,
            (&old_v, &ret, &counted),
            clip,
            self.ppo.value,
            &mut dv,
        );
        let g = &mut self.head_grad[..rows * hd];
        for q in 0..rows {
            g[q * hd..q * hd + d].copy_from_slice(&dz[q * d..(q + 1) * d]);
            g[q * hd + d] = R::from_f64(dv[q]);
        }
        self.grad.iter_mut().for_each(|x| *x = R::ZERO);
        backward(
            &self.arch,
            &self.replay,
            &self.head_grad[..rows * hd],
            self.config.gradient,
            &mut self.ws,
            &mut self.grad,
        );
        let norm = self
            .grad
            .iter()
            .map(|g| g.to_f64() * g.to_f64())
            .sum::<f64>()
            .sqrt();
        if norm > self.ppo.max_grad_norm {
            let s = R::from_f64(self.ppo.max_grad_norm / (norm + 1e-6));
            self.grad.iter_mut().for_each(|x| *x *= s);
        }
        self.penalty.add_subgradient(&self.params, &mut self.grad);
        PpoStats {
            policy_loss,
            value_loss: v_loss,
            entropy,
            clip_fraction,
            approx_kl,
            explained_variance: 0.0,
        }
    }

    /// The share of the returns' variance the old values explain, over the last
    /// rollout's running steps.
    fn explained_variance(&self) -> f64 {
        let r = &self.rollouts;
        let ks: Vec<usize> = (0..r.batch * r.steps).filter(|&k| r.live[k]).collect();
        let var = |f: &dyn Fn(usize) -> f64| {
            let n = ks.len().max(1) as f64;
            let mean = ks.iter().map(|&k| f(k)).sum::<f64>() / n;
            ks.iter().map(|&k| (f(k) - mean).powi(2)).sum::<f64>() / n
        };
        let total = var(&|k| self.returns[k]);
        if total == 0.0 {
            return f64::NAN;
        }
        1.0 - var(&|k| self.returns[k] - self.old_values[k]) / total
    }
}

/// `(a - mean) / (std + 1e-8)` over the counted entries (sample std, as torch's), as
/// cleanrl normalises a minibatch's advantages.
fn normalise(a: &mut [f64], counted: &[bool]) {
    let n = counted.iter().filter(|&&c| c).count() as f64;
    if n < 2.0 {
        return;
    }
    let picked = || a.iter().zip(counted).filter(|(_, &c)| c).map(|(v, _)| *v);
    let mean = picked().sum::<f64>() / n;
    let std = (picked().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    for (v, &c) in a.iter_mut().zip(counted) {
        if c {
            *v = (*v - mean) / (std + 1e-8);
        }
    }
}

impl<R: Real, H: ActionHead> Learner<R, H> for Ppo<R, H> {
    /// One PPO iteration on `env`: a rollout, GAE, then `update_epochs` passes of
    /// minibatch steps; every shuffle is drawn from `rng` after the rollout's actions.
    fn epoch<E: Env<Action = H::Action>>(
        &mut self,
        env: &mut E,
        rng: &mut impl Rng,
    ) -> Result<EpochStats, NonFinite> {
        let (total, done) = self.epochs;
        if self.ppo.anneal_lr {
            let frac = 1.0 - done as f64 / total.max(1) as f64;
            self.adam.learning_rate = self.config.learning_rate * frac;
        }
        let group_lasso = self.penalty.curve(&self.params);
        self.roll_out(env, Actions::Sample(&mut *rng));
        let clock = Instant::now();
        self.estimate_advantages();
        let b = self.rollouts.batch;
        let mini = b / self.ppo.minibatches;
        let mut order: Vec<usize> = (0..b).collect();
        let (mut sum, mut count) = (PpoStats::default(), 0.0);
        let (mut backward, mut optimiser) = (clock.elapsed(), std::time::Duration::ZERO);
        let mut grad_norm = 0.0;
        for _ in 0..self.ppo.update_epochs {
            // Fisher-Yates, from the job's generator.
            for i in (1..b).rev() {
                order.swap(i, rng.random_range(0..=i));
            }
            for chunk in order.chunks(mini) {
                let clock = Instant::now();
                let s = self.minibatch_gradient(chunk);
                grad_norm = self
                    .grad
                    .iter()
                    .map(|g| g.to_f64() * g.to_f64())
                    .sum::<f64>()
                    .sqrt();
                if !grad_norm.is_finite() || !s.policy_loss.is_finite() {
                    return Err(NonFinite::Gradient);
                }
                backward += clock.elapsed();
                let clock = Instant::now();
                let before = self.penalty.before_step(&self.params);
                self.adam.step(&mut self.params, &self.grad);
                self.penalty
                    .after_step(&mut self.params, &self.grad, &self.adam, before);
                if !self.params.iter().all(|p| p.is_finite()) {
                    return Err(NonFinite::Parameters);
                }
                optimiser += clock.elapsed();
                sum.policy_loss += s.policy_loss;
                sum.value_loss += s.value_loss;
                sum.entropy += s.entropy;
                sum.clip_fraction += s.clip_fraction;
                sum.approx_kl += s.approx_kl;
                count += 1.0;
            }
        }
        self.stats = PpoStats {
            policy_loss: sum.policy_loss / count,
            value_loss: sum.value_loss / count,
            entropy: sum.entropy / count,
            clip_fraction: sum.clip_fraction / count,
            approx_kl: sum.approx_kl / count,
            explained_variance: self.explained_variance(),
        };
        self.epochs.1 += 1;
        let r = &self.rollouts;
        let n = r.batch as f64;
        Ok(EpochStats {
            mean_cost: r.costs.iter().sum::<f64>() / n,
            success: r.at_goal.iter().filter(|&&g| g).count() as f64 / n,
            group_lasso,
            surrogate: self.stats.policy_loss,
            grad_norm,
            times: PhaseTimes {
                simulate: r.simulate_time,
                forward: r.forward_time,
                backward,
                optimiser,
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
        let per_epoch = (self.ppo.update_epochs * self.ppo.minibatches) as i32;
        self.epochs.1 = (state.adam.2 / per_epoch.max(1)) as usize;
        state.restore_into(&mut self.adam, &mut self.penalty)
    }
}
