//! The grid policy read as a Moore machine: one greedy rollout (argmax action), with
//! the memory state at each step taken as `argmax m_t`.

use super::moore::{MinimalMachine, MooreMachine, Node, TraceStep};
use crate::env::grid::{GridBatch, ACTION_NAMES, OBS_DIM};
use crate::env::Env;
use crate::linalg::argmax;
use crate::policy::{Architecture, Categorical, Tape};
use crate::scenario::GridConfig;
use crate::train::{rollout, Actions, Actor, Rollouts};
use rand::rngs::StdRng;

/// One greedy episode, read as a Moore machine.
#[derive(Clone, Debug)]
pub struct GreedyEpisode {
    /// Cells visited, `x_0 .. x_T`.
    pub cells: Vec<[i32; 2]>,
    /// `m_t` for every step, row-major `T x D`.
    pub memory: Vec<f32>,
    /// The recovered machine.
    pub machine: MooreMachine,
    /// Trajectory cost.
    pub cost: f64,
    /// Whether the goal was reached.
    pub success: bool,
}

/// Runs the greedy policy (argmax memory is read off, argmax action is taken) once.
pub fn greedy_episode(
    grid: &GridConfig,
    arch: &Architecture,
    params: &[f32],
    initial: &[f32],
) -> GreedyEpisode {
    let mut env = GridBatch::new(grid, 1);
    let horizon = env.horizon();
    let mut tape = Tape::new(arch, 1, horizon);
    let mut out = Rollouts::new(1, horizon, OBS_DIM);
    let mut cells = Vec::with_capacity(horizon + 1);
    let mut labels = Vec::with_capacity(horizon + 1);
    let mut y = [0.0f32; OBS_DIM];
    rollout(
        &mut env,
        &Actor {
            head: &Categorical {
                n: ACTION_NAMES.len(),
            },
            arch,
            params,
            initial_memory: initial,
        },
        &mut tape,
        Actions::<StdRng, usize>::Greedy,
        &mut out,
        |_, e| {
            cells.push(e.cell(0));
            e.observe(0, &mut y);
            labels.push(observation_label(&y));
        },
    );
    let d = arch.memory_dim;
    let mut memory = Vec::with_capacity(horizon * d);
    let mut trace = Vec::with_capacity(horizon);
    for t in 0..horizon {
        let m = tape.memory_row(arch, t, 0);
        memory.extend_from_slice(m);
        trace.push(TraceStep {
            observation: labels[t].clone(),
            memory: argmax(m),
            action: ACTION_NAMES[out.actions[t]].to_owned(),
            live: out.live[t],
        });
    }
    let success = out.at_goal[0];
    // The goal is observed in the state reached last; that observation leads to T.
    let goal_label = labels.last().cloned().unwrap_or_default();
    GreedyEpisode {
        machine: MooreMachine::from_trace(&trace, success.then_some(goal_label.as_str())),
        cells,
        memory,
        cost: out.costs[0],
        success,
    }
}

/// How often `machine`'s action equals the network's greedy action, over `samples`
/// episodes whose actions are drawn uniformly with `seed` (a sample of the observation
/// sequences the grid can produce, off the greedy path too), counting every step the
/// episode runs; where the machine has no transition for an observation it has no
/// action, which counts as a miss for the rest of that episode.
pub fn machine_fidelity(
    grid: &GridConfig,
    arch: &Architecture,
    params: &[f32],
    initial: &[f32],
    machine: &MinimalMachine,
    samples: usize,
    seed: u64,
) -> f64 {
    use rand::{Rng, SeedableRng};
    let mut env = GridBatch::new(grid, samples);
    let horizon = env.horizon();
    let mut rng = StdRng::seed_from_u64(seed);
    let actions: Vec<usize> = (0..horizon * samples)
        .map(|_| rng.random_range(0..ACTION_NAMES.len()))
        .collect();
    let mut tape = Tape::new(arch, samples, horizon);
    let mut out = Rollouts::new(samples, horizon, OBS_DIM);
    let mut labels: Vec<Vec<String>> = Vec::with_capacity(horizon + 1);
    let mut y = [0.0f32; OBS_DIM];
    rollout(
        &mut env,
        &Actor {
            head: &Categorical {
                n: ACTION_NAMES.len(),
            },
            arch,
            params,
            initial_memory: &initial.repeat(samples),
        },
        &mut tape,
        Actions::<StdRng, usize>::Replay(&actions),
        &mut out,
        |_, e| {
            labels.push(
                (0..samples)
                    .map(|i| {
                        e.observe(i, &mut y);
                        observation_label(&y)
                    })
                    .collect(),
            );
        },
    );
    let (mut hits, mut steps) = (0usize, 0usize);
    for i in 0..samples {
        let mut state = machine.class_of(Node::Start);
        for t in 0..horizon {
            if !out.live[t * samples + i] {
                break;
            }
            state = state.and_then(|s| machine.next(s, &labels[t][i]));
            let said = state.and_then(|c| machine.outputs[c].as_deref());
            let network = ACTION_NAMES[argmax(tape.head_row(arch, t, i))];
            hits += (said == Some(network)) as usize;
            steps += 1;
        }
    }
    hits as f64 / steps.max(1) as f64
}

/// `y=0` / `y=1` for the goal indicator, plus the neighbour bits when any is set.
fn observation_label(y: &[f32; OBS_DIM]) -> String {
    let goal = if y[0] > 0.5 { "y=1" } else { "y=0" };
    if y[1..].iter().all(|&v| v == 0.0) {
        goal.to_owned()
    } else {
        let bits: String = y[1..]
            .iter()
            .map(|&v| if v > 0.5 { '1' } else { '0' })
            .collect();
        format!("{goal} occ={bits}")
    }
}
