//! The carried memory of a trained policy on the known-answer tasks, as a machine:
//! greedy episodes, each step's carried memory `m_{t-1}` quantised over the live units
//! (+1 above `threshold` times the unit's largest magnitude on the episodes, -1 below
//! its negative, 0 between: an unsaturated unit; relative, because a penalised memory
//! shrinks its units' range and a fixed level would read them all as 0), the
//! table (state, observation) -> (action, next state) minimised with unvisited pairs as
//! don't-cares ([`super::mealy`]), and its fidelity: on fresh episodes, the share of
//! the network's steps whose action the machine, run on its own, also takes.
//!
//! Where that reading's minimised machine does not act as the network on the very
//! episodes it was read from (it merged memories the network tells apart), each unit
//! is read again on a finer grid, 5, 9 then 17 levels across its range, until one
//! does; where none does, the coarse reading stays (a finer one that only agrees on
//! more of the suite's steps has learnt the suite, and does worse on fresh episodes).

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
    /// Levels per unit of the reading the table was built on: 3 (the signs past the
    /// threshold), 5, 9 or 17.
    pub levels: usize,
    /// The quantised memories in id order, for [`fidelity`].
    keys: Vec<Vec<i8>>,
    quantiser: Quantiser,
    from_step: usize,
}

/// How finely a unit's value is read.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Grain {
    /// +1 past `threshold` times the unit's largest magnitude, -1 below its negative,
    /// 0 between: 3 levels.
    Signs,
    /// `round(k v / largest)`: `2 k + 1` levels.
    Bins(i8),
}

/// The reading of a memory vector as a key: which units, their ranges, the grain.
#[derive(Clone, Debug)]
struct Quantiser {
    units: Vec<usize>,
    largest: Vec<f32>,
    threshold: f32,
    grain: Grain,
}

impl Quantiser {
    fn key(&self, m: &[f32]) -> Vec<i8> {
        self.units
            .iter()
            .zip(&self.largest)
            .map(|(&u, &largest)| {
                let v = m[u];
                match self.grain {
                    Grain::Signs => {
                        let level = self.threshold * largest;
                        match v {
                            v if v > level => 1,
                            v if v < -level => -1,
                            _ => 0,
                        }
                    }
                    Grain::Bins(k) => {
                        let x = if largest > 0.0 { v / largest } else { 0.0 };
                        (x * f32::from(k))
                            .round()
                            .clamp(-f32::from(k), f32::from(k)) as i8
                    }
                }
            })
            .collect()
    }

    fn levels(&self) -> usize {
        match self.grain {
            Grain::Signs => 3,
            Grain::Bins(k) => 2 * k as usize + 1,
        }
    }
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

    /// The minimised machine's table: `(class, observation, action, next class)` for
    /// every pair some member visited, in class then observation order.
    pub fn transitions(&self) -> Vec<(usize, usize, usize, usize)> {
        let mut out = Vec::new();
        for class in 0..self.minimised.count {
            for o in 0..OBSERVATIONS {
                if let Some((a, next)) = self.step(class, o) {
                    out.push((class, o, a, next));
                }
            }
        }
        out
    }

    /// The class of memory `m`: its key's, or, for a key the episodes never showed,
    /// the nearest one's (fewest level steps apart; the first of equals).
    fn class_of(&self, m: &[f32]) -> usize {
        let key = self.quantiser.key(m);
        let distance = |k: &Vec<i8>| -> i32 {
            k.iter()
                .zip(&key)
                .map(|(a, b)| (i32::from(*a) - i32::from(*b)).abs())
                .sum()
        };
        let nearest = (0..self.keys.len())
            .min_by_key(|&s| distance(&self.keys[s]))
            .unwrap_or(0);
        self.minimised.class[nearest]
    }
}

/// One greedy pass over a batch of episodes: each step's observation id, action,
/// liveness and reached memory, indexed `[t * batch + i]`.
#[derive(Clone, Debug)]
pub struct GreedyPass {
    /// Episodes.
    pub batch: usize,
    /// Steps of each.
    pub horizon: usize,
    /// Memory width.
    pub memory_dim: usize,
    /// The observation's id (its hot index; +4 under the repeat-first flag).
    pub observations: Vec<usize>,
    /// The action the step rewards, where it rewards one.
    pub targets: Vec<Option<usize>>,
    /// The greedy action.
    pub actions: Vec<usize>,
    /// Whether the episode was running at the step.
    pub live: Vec<bool>,
    /// `m_t` per step and episode, `[(t * batch + i) * memory_dim ..]`.
    pub memory: Vec<f32>,
}

impl GreedyPass {
    /// `m_t` of episode `i` at step `t`.
    pub fn memory_at(&self, t: usize, i: usize) -> &[f32] {
        let (d, k) = (self.memory_dim, t * self.batch + i);
        &self.memory[k * d..(k + 1) * d]
    }
}

/// Observation ids: a hot index of at most 4, doubled by the repeat-first flag.
pub const OBSERVATIONS: usize = 8;

/// The observation's id: its hot index, plus 4 under the repeat-first flag.
fn observation_id(y: &[f32]) -> usize {
    let hot = y[..y.len().min(4)]
        .iter()
        .position(|&v| v == 1.0)
        .unwrap_or(0);
    hot + if y.len() == 5 && y[4] == 1.0 { 4 } else { 0 }
}

/// Runs the greedy policy `params` on every episode of `episodes` from a zero memory;
/// the batch keeps each episode's end (its cost, success, accuracy).
pub fn greedy_pass(arch: &Architecture, params: &[f32], episodes: &mut TaskBatch) -> GreedyPass {
    let (n, horizon, od) = (episodes.batch(), episodes.horizon(), episodes.obs_dim());
    let mut tape = Tape::new(arch, n, horizon);
    let mut out = Rollouts::new(n, horizon, od);
    let mut observations = vec![0; horizon * n];
    let mut targets = vec![None; horizon * n];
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
                    targets[t * n + i] = e.target(i);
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
    GreedyPass {
        batch: n,
        horizon,
        memory_dim: d,
        observations,
        targets,
        actions: out.actions,
        live: out.live,
        memory,
    }
}

/// How a carried memory becomes a machine.
#[derive(Clone, Copy, Debug)]
pub struct Reading<'a> {
    /// The memory units quantised (the live ones).
    pub units: &'a [usize],
    /// The share of a unit's largest magnitude past which it counts as +1 or -1.
    pub threshold: f32,
    /// Partitions the minimisation may try.
    pub budget: usize,
    /// The first step whose carried state counts (`Task::warm_up`).
    pub from_step: usize,
}

/// Reads the carried machine of the greedy `pass` as `reading` says: the states carried
/// into steps `from_step..`, quantised over `units`.
pub fn carried_machine(pass: &GreedyPass, reading: &Reading) -> Carried {
    let (n, horizon, d) = (pass.batch, pass.horizon, pass.memory_dim);
    let Reading {
        units,
        threshold,
        budget,
        from_step,
    } = *reading;
    let zero = vec![0.0f32; d];
    let mut largest = vec![0.0f32; units.len()];
    for i in 0..n {
        for t in (0..horizon).filter(|&t| pass.live[t * n + i]) {
            let m = pass.memory_at(t, i);
            for (l, &u) in largest.iter_mut().zip(units) {
                *l = l.max(m[u].abs());
            }
        }
    }
    // The share of unsaturated values, by the coarse reading's levels.
    let (mut values, mut loose) = (0usize, 0usize);
    for i in 0..n {
        for t in (from_step..horizon).filter(|&t| pass.live[t * n + i]) {
            let m_t = pass.memory_at(t, i);
            values += units.len();
            loose += units
                .iter()
                .zip(&largest)
                .filter(|&(&u, &l)| m_t[u].abs() <= threshold * l)
                .count();
        }
    }
    let grains = [Grain::Signs, Grain::Bins(2), Grain::Bins(4), Grain::Bins(8)];
    let mut coarse: Option<Carried> = None;
    for grain in grains {
        let quantiser = Quantiser {
            units: units.to_vec(),
            largest: largest.clone(),
            threshold,
            grain,
        };
        let mut keys: Vec<Vec<i8>> = Vec::new();
        let mut id = |k: Vec<i8>| match keys.iter().position(|x| *x == k) {
            Some(i) => i,
            None => {
                keys.push(k);
                keys.len() - 1
            }
        };
        let mut steps = Vec::new();
        let mut reached = Vec::new();
        for i in 0..n {
            for t in (from_step..horizon).filter(|&t| pass.live[t * n + i]) {
                let prev = match t {
                    0 => &zero[..],
                    _ => pass.memory_at(t - 1, i),
                };
                let next = id(quantiser.key(pass.memory_at(t, i)));
                reached.push(next);
                steps.push(MealyStep {
                    state: id(quantiser.key(prev)),
                    observation: pass.observations[t * n + i],
                    action: pass.actions[t * n + i],
                    next,
                });
            }
        }
        reached.sort_unstable();
        reached.dedup();
        let machine = MealyMachine::from_steps(&steps, keys.len(), OBSERVATIONS);
        let minimised = machine.minimise(budget);
        let carried = Carried {
            machine,
            minimised,
            moore_states: reached.len(),
            unsaturated: loose as f64 / values.max(1) as f64,
            levels: quantiser.levels(),
            keys,
            quantiser,
            from_step,
        };
        if agreement(&carried, pass) == 1.0 {
            return carried;
        }
        coarse.get_or_insert(carried);
    }
    coarse.expect("one reading at least")
}

/// On `fresh` episodes: the share of the network's live steps (from the reading's
/// first step on) whose action the minimised machine takes, the machine run from the
/// class of the network's state at that step on its own transitions. A step it never
/// visited counts as a miss, and at a miss it takes up the class of the network's
/// state again (a memory the suite never showed: the nearest one's).
pub fn fidelity(
    arch: &Architecture,
    params: &[f32],
    carried: &Carried,
    fresh: &mut TaskBatch,
) -> f64 {
    agreement(carried, &greedy_pass(arch, params, fresh))
}

/// [`fidelity`] on a greedy pass already made.
fn agreement(carried: &Carried, pass: &GreedyPass) -> f64 {
    let (n, horizon, d) = (pass.batch, pass.horizon, pass.memory_dim);
    let zero = vec![0.0f32; d];
    let (mut same, mut total) = (0usize, 0usize);
    let mut memo: HashMap<(usize, usize), Option<(usize, usize)>> = HashMap::new();
    for i in 0..n {
        let from = carried.from_step;
        let mut state = carried.class_of(match from {
            0 => &zero[..],
            t => pass.memory_at(t - 1, i),
        });
        for t in (from..horizon).filter(|&t| pass.live[t * n + i]) {
            let k = t * n + i;
            let o = pass.observations[k];
            let step = *memo
                .entry((state, o))
                .or_insert_with(|| carried.step(state, o));
            total += 1;
            match step {
                Some((a, next)) if a == pass.actions[k] => {
                    same += 1;
                    state = next;
                }
                _ => state = carried.class_of(pass.memory_at(t, i)),
            }
        }
    }
    same as f64 / total.max(1) as f64
}
