//! The carried memory of a trained policy on the known-answer tasks, as a machine:
//! greedy episodes, each step's carried memory `m_{t-1}` quantised over the live units
//! (+1 above `threshold`, -1 below `-threshold`, 0 between: an unsaturated unit), the
//! table (state, observation) -> (action, next state) minimised with unvisited pairs as
//! don't-cares ([`super::mealy`]), and its fidelity: on fresh episodes, the share of
//! the network's steps whose action the machine, run on its own, also takes.

use super::mealy::{MealyMachine, MealyStep, Minimised};
use crate::env::tasks::TaskBatch;
use crate::env::Env;
use crate::policy::{Architecture, Categorical, Tape};
use crate::train::{rollout, Actions, Actor, Rollouts};
use rand::rngs::StdRng;
use std::collections::HashMap;

/// What the greedy policy's episodes say about its carried memory.
#[derive(Clone, Debug)]
pub struct Carried {
    /// The table over the quantised memories seen (carried in, or reached last).
    pub machine: MealyMachine,
    /// Its minimised partition: `minimised.count` carried states.
    pub minimised: Minimised,
    /// Distinct quantised memories `m_t` reached (the Moore view, which also holds the
    /// current observation).
    pub moore_states: usize,
    /// Share of the live units' values, over every step, that were not saturated.
    pub unsaturated: f64,
    /// The quantised memories in id order, for [`fidelity`].
    keys: Vec<Vec<i8>>,
    units: Vec<usize>,
    threshold: f32,
}

impl Carried {
    /// Bits the minimised machine needs: `ceil(log2 states)`.
    pub fn bits(&self) -> u32 {
        (self.minimised.count.max(1) as f64).log2().ceil() as u32
    }

    /// The minimised machine's step from class `class` under `observation`: the action
    /// and next class of any member that visited it.
    fn step(&self, class: usize, observation: usize) -> Option<(usize, usize)> {
        (0..self.machine.states())
            .filter(|&s| self.minimised.class[s] == class)
            .find_map(|s| self.machine.step(s, observation))
            .map(|(a, next)| (a, self.minimised.class[next]))
    }

    fn id(&self, key: &[i8]) -> Option<usize> {
        self.keys.iter().position(|k| k == key)
    }
}

/// One greedy pass over `episodes`: each step's observation id, action, carried and
/// reached memories.
struct Pass {
    /// `[t * batch + i]`, live steps only meaningful.
    observations: Vec<usize>,
    actions: Vec<usize>,
    live: Vec<bool>,
    /// `m_t` per step and episode, `[(t * batch + i) * d ..]`.
    memory: Vec<f32>,
}

/// The observation's id: its hot index, plus 4 under the repeat-first flag.
fn observation_id(y: &[f32]) -> usize {
    let hot = y[..y.len().min(4)]
        .iter()
        .position(|&v| v == 1.0)
        .unwrap_or(0);
    hot + if y.len() == 5 && y[4] == 1.0 { 4 } else { 0 }
}

fn greedy_pass(arch: &Architecture, params: &[f32], episodes: &mut TaskBatch) -> Pass {
    let (n, horizon, od) = (episodes.batch(), episodes.horizon(), episodes.obs_dim());
    let mut tape = Tape::new(arch, n, horizon);
    let mut out = Rollouts::new(n, horizon, od);
    let mut observations = vec![0; horizon * n];
    let mut y = vec![0.0f32; od];
    let head = Categorical {
        n: episodes.task().actions(),
    };
    let initial = vec![0.0f32; n * arch.memory_dim];
    let actor = Actor {
        head: &head,
        arch,
        params,
        initial_memory: &initial,
    };
    rollout(
        episodes,
        &actor,
        &mut tape,
        Actions::<StdRng, usize>::Greedy,
        &mut out,
        |t, e| {
            if t < horizon {
                for i in 0..n {
                    e.observe(i, &mut y);
                    observations[t * n + i] = observation_id(&y);
                }
            }
        },
    );
    let d = arch.memory_dim;
    let mut memory = Vec::with_capacity(horizon * n * d);
    for t in 0..horizon {
        for i in 0..n {
            memory.extend_from_slice(tape.memory_row(arch, t, i));
        }
    }
    Pass {
        observations,
        actions: out.actions,
        live: out.live,
        memory,
    }
}

fn quantise(m: &[f32], units: &[usize], threshold: f32) -> Vec<i8> {
    units
        .iter()
        .map(|&u| match m[u] {
            v if v > threshold => 1,
            v if v < -threshold => -1,
            _ => 0,
        })
        .collect()
}

/// Reads the carried machine of the policy `params` off its greedy episodes on
/// `episodes`, quantising the memory units `units` (the live ones) at `threshold`;
/// `budget` bounds the minimisation's search.
pub fn carried_machine(
    arch: &Architecture,
    params: &[f32],
    episodes: &mut TaskBatch,
    units: &[usize],
    threshold: f32,
    budget: usize,
) -> Carried {
    let (n, horizon, d) = (episodes.batch(), episodes.horizon(), arch.memory_dim);
    let pass = greedy_pass(arch, params, episodes);
    let mut keys: Vec<Vec<i8>> = Vec::new();
    let mut id = |k: Vec<i8>| match keys.iter().position(|x| *x == k) {
        Some(i) => i,
        None => {
            keys.push(k);
            keys.len() - 1
        }
    };
    let zero = vec![0.0f32; d];
    let mut steps = Vec::new();
    let mut reached = Vec::new();
    let (mut values, mut loose) = (0usize, 0usize);
    for i in 0..n {
        for t in (0..horizon).filter(|&t| pass.live[t * n + i]) {
            let m_t = &pass.memory[(t * n + i) * d..(t * n + i + 1) * d];
            let prev = match t {
                0 => &zero[..],
                _ => &pass.memory[((t - 1) * n + i) * d..((t - 1) * n + i + 1) * d],
            };
            let next = id(quantise(m_t, units, threshold));
            reached.push(next);
            values += units.len();
            loose += units.iter().filter(|&&u| m_t[u].abs() <= threshold).count();
            steps.push(MealyStep {
                state: id(quantise(prev, units, threshold)),
                observation: pass.observations[t * n + i],
                action: pass.actions[t * n + i],
                next,
            });
        }
    }
    reached.sort_unstable();
    reached.dedup();
    let machine = MealyMachine::from_steps(&steps, keys.len(), 8);
    let minimised = machine.minimise(budget);
    Carried {
        machine,
        minimised,
        moore_states: reached.len(),
        unsaturated: loose as f64 / values.max(1) as f64,
        keys,
        units: units.to_vec(),
        threshold,
    }
}

/// On `fresh` episodes: the share of the network's live steps whose action the
/// minimised machine takes, the machine run from the initial memory's state on its own
/// transitions (a step it never visited counts as a miss, and it takes up the
/// network's state again where that state is known).
pub fn fidelity(
    arch: &Architecture,
    params: &[f32],
    carried: &Carried,
    fresh: &mut TaskBatch,
) -> f64 {
    let (n, horizon, d) = (fresh.batch(), fresh.horizon(), arch.memory_dim);
    let pass = greedy_pass(arch, params, fresh);
    let class_of = |m: &[f32]| {
        carried
            .id(&quantise(m, &carried.units, carried.threshold))
            .map(|s| carried.minimised.class[s])
    };
    let start = class_of(&vec![0.0f32; d]);
    let (mut same, mut total) = (0usize, 0usize);
    let mut memo: HashMap<(usize, usize), Option<(usize, usize)>> = HashMap::new();
    for i in 0..n {
        let mut state = start;
        for t in (0..horizon).filter(|&t| pass.live[t * n + i]) {
            let k = t * n + i;
            let o = pass.observations[k];
            let step =
                state.and_then(|c| *memo.entry((c, o)).or_insert_with(|| carried.step(c, o)));
            total += 1;
            match step {
                Some((a, next)) if a == pass.actions[k] => {
                    same += 1;
                    state = Some(next);
                }
                _ => state = class_of(&pass.memory[k * d..(k + 1) * d]),
            }
        }
    }
    same as f64 / total.max(1) as f64
}
