//! Discrete navigation on a grid (paper section 5.1, after O'Kane and Shell).

use super::Env;
use crate::scenario::{Border, GridConfig};

/// Index of an action: `up, right, down, left, stop`.
pub type GridAction = usize;

/// Names of the five actions, in head-output order.
pub const ACTION_NAMES: [&str; 5] = ["up", "right", "down", "left", "stop"];
/// Row/column displacement of each action.
pub const ACTION_MOVES: [[i32; 2]; 5] = [[-1, 0], [0, 1], [1, 0], [0, -1], [0, 0]];
/// The forced action once an episode is over.
pub const STOP: GridAction = 4;
/// Observation width: goal indicator, then occupancy of the up/right/down/left neighbours.
pub const OBS_DIM: usize = 5;

/// `N` grid episodes.
#[derive(Clone, Debug)]
pub struct GridBatch {
    config: GridConfig,
    cells: Vec<[i32; 2]>,
    live: Vec<bool>,
    collided: Vec<bool>,
    cost: Vec<f64>,
}

impl GridBatch {
    /// A batch of `n` episodes, all at the start cell.
    pub fn new(config: &GridConfig, n: usize) -> Self {
        let mut b = GridBatch {
            config: config.clone(),
            cells: vec![config.start; n],
            live: vec![true; n],
            collided: vec![false; n],
            cost: vec![0.0; n],
        };
        (0..n).for_each(|i| b.reset(i));
        b
    }

    /// The grid.
    pub fn config(&self) -> &GridConfig {
        &self.config
    }

    /// Current cell of episode `i` (1-based row, col).
    pub fn cell(&self, i: usize) -> [i32; 2] {
        self.cells[i]
    }

    /// True if episode `i` ended by leaving the grid or hitting an obstacle.
    pub fn collided(&self, i: usize) -> bool {
        self.collided[i]
    }

    fn blocked(&self, c: [i32; 2]) -> bool {
        let g = &self.config;
        let outside = !((1..=g.rows).contains(&c[0]) && (1..=g.cols).contains(&c[1]));
        (outside && g.border == Border::Wall) || g.obstacles.contains(&c)
    }

    fn occupied(&self, c: [i32; 2]) -> bool {
        // Only obstacles are sensed, never the border, as in the authors' empty map:
        // the policy cannot use the edge as a landmark and must count in memory.
        self.config.obstacles.contains(&c)
    }

    /// `||x - g||_1 / ||x0 - g||_1`.
    pub fn step_cost(&self, c: [i32; 2]) -> f64 {
        let g = &self.config;
        let l1 = |a: [i32; 2]| ((a[0] - g.goal[0]).abs() + (a[1] - g.goal[1]).abs()) as f64;
        l1(c) / l1(g.start)
    }
}

impl Env for GridBatch {
    type Action = GridAction;

    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn horizon(&self) -> usize {
        self.config.horizon
    }

    fn batch(&self) -> usize {
        self.cells.len()
    }

    fn reset(&mut self, i: usize) {
        self.cells[i] = self.config.start;
        self.live[i] = true;
        self.collided[i] = false;
        self.cost[i] = self.step_cost(self.config.start);
    }

    fn observe(&self, i: usize, out: &mut [f32]) {
        let c = self.cells[i];
        out[0] = if c == self.config.goal { 1.0 } else { 0.0 };
        for (k, m) in ACTION_MOVES[..4].iter().enumerate() {
            out[1 + k] = if self.occupied([c[0] + m[0], c[1] + m[1]]) {
                1.0
            } else {
                0.0
            };
        }
    }

    fn live(&self, i: usize) -> bool {
        self.live[i]
    }

    fn step(&mut self, i: usize, u: GridAction) {
        let u = if self.live[i] { u } else { STOP };
        let c = self.cells[i];
        let next = [c[0] + ACTION_MOVES[u][0], c[1] + ACTION_MOVES[u][1]];
        if self.blocked(next) {
            self.collided[i] = true;
            self.live[i] = false;
        } else {
            self.cells[i] = next;
        }
        if self.cells[i] == self.config.goal {
            self.live[i] = false;
        }
        self.cost[i] += self.step_cost(self.cells[i]);
    }

    fn cost(&self, i: usize) -> f64 {
        self.cost[i]
    }

    fn at_goal(&self, i: usize) -> bool {
        self.cells[i] == self.config.goal
    }
}
