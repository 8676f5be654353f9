//! The known-answer memory tasks as a batch of episodes. Costs are negative rewards
//! (lower is better), as every kind's.
//!
//! - T-maze of length L: cells 0..=L, the cue (up or down) shown at cell 0 only, the
//!   corridor 1..L-1, the junction at L. Actions forward, up, down: in the corridor up
//!   and down do nothing; at the junction they end the episode, reward +1 when they
//!   match the cue and -1 if not; forward does nothing there. Every step costs 0.01;
//!   an episode is cut after 2L + 10 steps.
//! - The symbol tasks show one symbol a step for T = 50 steps, and each scored step
//!   whose action equals its target earns 1/T: repeat-previous (the symbol `d` steps
//!   back; steps before `d` are not scored), repeat-first (the first symbol; a flag
//!   marks step 0), parity (of every bit shown so far, this one included), counting
//!   (the ones shown so far, modulo n).
//!
//! Every episode's symbols are drawn up front ([`TaskBatch::draw`], from the caller's
//! generator), so `reset` only rewinds and a fixed evaluation suite is a fixed draw.

use super::Env;
use crate::scenario::Task;
use rand::Rng;

/// The T-maze's actions.
pub const FORWARD: usize = 0;
/// Up at the junction (the cue "up" is symbol 0).
pub const UP: usize = 1;
/// Down at the junction (the cue "down" is symbol 1).
pub const DOWN: usize = 2;
/// What every T-maze step costs.
pub const STEP_COST: f64 = 0.01;

/// One episode's state.
#[derive(Clone, Debug, Default)]
struct Episode {
    /// The T-maze's cue (one symbol), or the symbol shown at every step.
    symbols: Vec<usize>,
    /// Steps taken.
    t: usize,
    /// The T-maze's cell.
    cell: usize,
    live: bool,
    cost: f64,
    /// Scored steps, and how many of them were right.
    scored: usize,
    right: usize,
    /// The T-maze: the junction's choice matched the cue.
    chose_right: bool,
}

/// Symbols an episode draws: the T-maze's one cue, a symbol per step otherwise.
fn symbols_per_episode(task: Task) -> usize {
    match task {
        Task::TMaze { .. } => 1,
        _ => task.horizon(),
    }
}

/// `N` episodes of one task.
#[derive(Clone, Debug)]
pub struct TaskBatch {
    task: Task,
    episodes: Vec<Episode>,
}

impl TaskBatch {
    /// `n` episodes of `task`, their symbols drawn from `rng`.
    pub fn new(task: Task, n: usize, rng: &mut impl Rng) -> Self {
        let mut b = TaskBatch {
            task,
            episodes: vec![Episode::default(); n],
        };
        b.draw(rng);
        b
    }

    /// Episodes of `task` with the given symbols (a cue per T-maze episode), so that a
    /// test or a saved suite replays them.
    pub fn with_symbols(task: Task, symbols: Vec<Vec<usize>>) -> Result<Self, String> {
        let want = symbols_per_episode(task);
        let mut episodes = Vec::with_capacity(symbols.len());
        for (i, s) in symbols.into_iter().enumerate() {
            if s.len() != want || s.iter().any(|&x| x >= task.alphabet()) {
                return Err(format!(
                    "episode {i}: {} symbols below {} needed, got {s:?}",
                    want,
                    task.alphabet()
                ));
            }
            episodes.push(Episode {
                symbols: s,
                ..Episode::default()
            });
        }
        let mut b = TaskBatch { task, episodes };
        (0..b.episodes.len()).for_each(|i| b.reset(i));
        Ok(b)
    }

    /// Draws new symbols for every episode and rewinds them (an epoch's new batch).
    pub fn draw(&mut self, rng: &mut impl Rng) {
        let (task, k) = (self.task, self.task.alphabet());
        let len = symbols_per_episode(task);
        for e in &mut self.episodes {
            e.symbols = (0..len).map(|_| rng.random_range(0..k)).collect();
        }
        (0..self.episodes.len()).for_each(|i| self.reset(i));
    }

    /// The task.
    pub fn task(&self) -> Task {
        self.task
    }

    /// Episode `i`'s symbols (the T-maze's: its cue).
    pub fn symbols(&self, i: usize) -> &[usize] {
        &self.episodes[i].symbols
    }

    /// Steps episode `i` has taken.
    pub fn steps_taken(&self, i: usize) -> usize {
        self.episodes[i].t
    }

    /// The action that earns the reward at episode `i`'s current step (`None`: the
    /// step is not scored, or, in the T-maze, any action but the junction's choice).
    pub fn target(&self, i: usize) -> Option<usize> {
        let e = &self.episodes[i];
        let s = &e.symbols;
        let ones = |t: usize| s[..=t].iter().filter(|&&x| x == 1).count();
        match self.task {
            Task::TMaze { length } => (e.cell == length).then(|| UP + s[0]),
            Task::RepeatPrevious { delay } => (e.t >= delay).then(|| s[e.t - delay]),
            Task::RepeatFirst => Some(s[0]),
            Task::Parity => Some(ones(e.t) % 2),
            Task::Count { modulo } => Some(ones(e.t) % modulo),
        }
    }

    /// The share of episode `i`'s scored steps that were right (the T-maze: 1 when the
    /// junction's choice matched the cue, else 0).
    pub fn accuracy(&self, i: usize) -> f64 {
        let e = &self.episodes[i];
        match self.task {
            Task::TMaze { .. } => f64::from(u8::from(e.chose_right)),
            _ => e.right as f64 / e.scored.max(1) as f64,
        }
    }
}

impl Env for TaskBatch {
    type Action = usize;

    fn obs_dim(&self) -> usize {
        self.task.obs_dim()
    }

    fn horizon(&self) -> usize {
        self.task.horizon()
    }

    fn batch(&self) -> usize {
        self.episodes.len()
    }

    fn reset(&mut self, i: usize) {
        let e = &mut self.episodes[i];
        (e.t, e.cell, e.live, e.cost) = (0, 0, true, 0.0);
        (e.scored, e.right, e.chose_right) = (0, 0, false);
    }

    fn observe(&self, i: usize, out: &mut [f32]) {
        let e = &self.episodes[i];
        out.iter_mut().for_each(|v| *v = 0.0);
        let hot = match self.task {
            Task::TMaze { length } => match e.cell {
                0 => e.symbols[0],
                c if c == length => 3,
                _ => 2,
            },
            // Past the horizon the episode is over: it shows its last symbol.
            _ => e.symbols[e.t.min(e.symbols.len() - 1)],
        };
        out[hot] = 1.0;
        if self.task == Task::RepeatFirst && e.t == 0 {
            out[4] = 1.0;
        }
    }

    fn live(&self, i: usize) -> bool {
        self.episodes[i].live
    }

    fn step(&mut self, i: usize, u: usize) {
        if !self.episodes[i].live {
            return;
        }
        let target = self.target(i);
        let horizon = self.task.horizon();
        let e = &mut self.episodes[i];
        match self.task {
            Task::TMaze { length } => {
                e.cost += STEP_COST;
                if e.cell < length {
                    if u == FORWARD {
                        e.cell += 1;
                    }
                } else if u == UP || u == DOWN {
                    e.chose_right = Some(u) == target;
                    e.cost += if e.chose_right { -1.0 } else { 1.0 };
                    e.live = false;
                }
            }
            _ => {
                if let Some(want) = target {
                    e.scored += 1;
                    if u == want {
                        e.right += 1;
                        e.cost -= 1.0 / horizon as f64;
                    }
                }
            }
        }
        e.t += 1;
        if e.t >= horizon {
            e.live = false;
        }
    }

    fn cost(&self, i: usize) -> f64 {
        self.episodes[i].cost
    }

    /// The T-maze: the junction's choice matched the cue; the symbol tasks: the
    /// episode is over with every scored step right.
    fn at_goal(&self, i: usize) -> bool {
        let e = &self.episodes[i];
        match self.task {
            Task::TMaze { .. } => e.chose_right,
            _ => !e.live && e.right == e.scored,
        }
    }
}
