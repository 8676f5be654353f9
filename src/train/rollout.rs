//! Rolling a batch of episodes out with the policy, recording everything the update needs.

use crate::env::Env;
use crate::linalg::Real;
use crate::policy::ActionHead;
use crate::policy::{forward_step, Architecture, Tape};
use rand::Rng;
use std::time::{Duration, Instant};

/// How actions are chosen.
pub enum Actions<'r, G, A> {
    /// `u_t ~ pi(. | m_t)` (training).
    Sample(&'r mut G),
    /// `u_t = argmax pi(. | m_t)` (evaluation, Moore-machine recovery).
    Greedy,
    /// The given actions, `[t * batch + n]` (re-evaluating a batch under other weights).
    Replay(&'r [A]),
}

/// What a batch of episodes did: actions, which steps were the policy's own, costs.
pub struct Rollouts<A, R> {
    /// Episodes in the batch.
    pub batch: usize,
    /// Steps recorded.
    pub steps: usize,
    /// `actions[t * batch + n]`.
    pub actions: Vec<A>,
    /// `live[t * batch + n]`: whether the episode was still running at step `t`; where not, the action was forced.
    pub live: Vec<bool>,
    /// Trajectory cost `sum_t c_t` per episode.
    pub costs: Vec<f64>,
    /// The cost step `t` added, `[t * batch + n]`.
    pub step_costs: Vec<f64>,
    /// Whether each episode ended at the goal.
    pub at_goal: Vec<bool>,
    /// Whether the policy keeps drawing actions after an episode ended (the
    /// environment ignores them; the update may count their log-probabilities).
    pub logprob_after_end: bool,
    /// Time spent in the environment (reset, observe, step) during the last rollout.
    pub simulate_time: Duration,
    /// Time spent in the network's forward pass and action sampling during the last rollout.
    pub forward_time: Duration,
    obs: Vec<f32>,
    obs_r: Vec<R>,
    /// Every step's observations as the network read them (`t * batch + n` rows), kept
    /// only when asked for ([`Rollouts::keep_observations`]): what PPO replays.
    history: Option<Vec<R>>,
}

impl<A: Copy + Default, R: Real> Rollouts<A, R> {
    /// Buffers for `batch` episodes of `horizon` steps with `obs_dim` observations.
    pub fn new(batch: usize, horizon: usize, obs_dim: usize) -> Self {
        Rollouts {
            batch,
            steps: 0,
            actions: vec![A::default(); batch * horizon],
            live: vec![false; batch * horizon],
            costs: vec![0.0; batch],
            step_costs: vec![0.0; batch * horizon],
            at_goal: vec![false; batch],
            logprob_after_end: false,
            simulate_time: Duration::ZERO,
            forward_time: Duration::ZERO,
            obs: vec![0.0; batch * obs_dim],
            obs_r: vec![R::ZERO; batch * obs_dim],
            history: None,
        }
    }

    /// Keeps every step's observations from the next rollout on (`horizon` steps).
    pub fn keep_observations(&mut self, horizon: usize) {
        self.history = Some(vec![R::ZERO; horizon * self.obs_r.len()]);
    }

    /// Step `t`'s observations of every episode (`batch x obs_dim`), if kept.
    pub fn observations(&self, t: usize) -> Option<&[R]> {
        let w = self.obs_r.len();
        self.history.as_ref().map(|h| &h[t * w..(t + 1) * w])
    }
}

impl<A, R> Rollouts<A, R> {
    /// Whether the action at `k = t * batch + n` was the policy's own draw.
    pub fn policy_acts(&self, k: usize) -> bool {
        self.live[k] || self.logprob_after_end
    }
}

fn lap(clock: &mut Instant) -> Duration {
    let now = Instant::now();
    let d = now - *clock;
    *clock = now;
    d
}

/// The policy that acts: its action head, network and parameters, and every
/// episode's memory before the first step (`m_{-1}`, `batch x memory_dim`).
pub struct Actor<'a, R, H> {
    /// The action distribution.
    pub head: &'a H,
    /// The network.
    pub arch: &'a Architecture,
    /// Its flat parameters.
    pub params: &'a [R],
    /// `m_{-1}` of every episode of the batch.
    pub initial_memory: &'a [R],
}

/// Runs every episode of `env` for its horizon, recording the forward pass on `tape`
/// (whose shards run in parallel; actions are drawn afterwards, in episode order, so
/// the draws do not depend on the number of shards). Episodes that are over are
/// passed to the tape as finished, so a training tape skips them.
///
/// `after_step` sees the environment after `reset` (with `t = 0`) and after each
/// step `t + 1`, so callers can take snapshots (paths, sensor rays) without the
/// trainer knowing about them.
pub fn rollout<R: Real, E: Env, H: ActionHead<Action = E::Action>, G: Rng>(
    env: &mut E,
    actor: &Actor<'_, R, H>,
    tape: &mut Tape<R>,
    mut actions: Actions<G, E::Action>,
    out: &mut Rollouts<E::Action, R>,
    mut after_step: impl FnMut(usize, &E),
) {
    let Actor {
        head,
        arch,
        params,
        initial_memory,
    } = *actor;
    let n = env.batch();
    let od = env.obs_dim();
    assert_eq!(n, out.batch);
    let (mut sim, mut fwd) = (Duration::ZERO, Duration::ZERO);
    let mut clock = Instant::now();
    for i in 0..n {
        env.reset(i);
    }
    after_step(0, env);
    tape.reset(arch, params, initial_memory);
    for t in 0..env.horizon() {
        // In f32 the observations go straight where the network reads them (a camera
        // frame is 256 KB; the copy showed in profiles).
        if let Some(obs) = R::as_f32_mut(&mut out.obs_r) {
            for i in 0..n {
                env.observe(i, &mut obs[i * od..(i + 1) * od]);
            }
        } else {
            for i in 0..n {
                env.observe(i, &mut out.obs[i * od..(i + 1) * od]);
            }
            for (r, &v) in out.obs_r.iter_mut().zip(&out.obs) {
                *r = R::from_f64(v as f64);
            }
        }
        if let Some(h) = out.history.as_mut() {
            let w = out.obs_r.len();
            h[t * w..(t + 1) * w].copy_from_slice(&out.obs_r);
        }
        for i in 0..n {
            out.live[t * n + i] = env.live(i);
        }
        sim += lap(&mut clock);
        forward_step(arch, tape, &out.obs_r, &out.live[t * n..(t + 1) * n]);
        for i in 0..n {
            let z = tape.head_row(arch, t, i);
            let k = t * n + i;
            let u = if !out.policy_acts(k) {
                E::Action::default()
            } else {
                match &mut actions {
                    Actions::Sample(rng) => head.sample(z, *rng),
                    Actions::Greedy => head.mode(z),
                    Actions::Replay(us) => us[k],
                }
            };
            out.actions[k] = u;
        }
        fwd += lap(&mut clock);
        let costs = &mut out.step_costs[t * n..(t + 1) * n];
        for (i, c) in costs.iter_mut().enumerate() {
            *c = env.cost(i);
        }
        env.step_all(&out.actions[t * n..(t + 1) * n], &tape.threads());
        for (i, c) in costs.iter_mut().enumerate() {
            *c = env.cost(i) - *c;
        }
        after_step(t + 1, env);
        sim += lap(&mut clock);
    }
    out.simulate_time = sim;
    out.forward_time = fwd;
    out.steps = env.horizon();
    for i in 0..n {
        out.costs[i] = env.cost(i);
        out.at_goal[i] = env.at_goal(i);
    }
}
