//! Continuous maze navigation (paper section 5.2): fixed maze sets drawn from the
//! scenario's seed, and a batch of episodes, each in its own maze.

use super::physics::{BoxSpec, World};
use super::robot::{DiffDrive, Pose};
use super::sensor::{RayReading, Sensor};
use super::Env;
use crate::scenario::{ContactTiming, MazeConfig, MazeSet, StartConfig, SuiteConfig};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Where one maze's obstacles are: one centre per configured obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// Obstacle centres, in the scenario's obstacle order.
    pub obstacles: Vec<[f32; 2]>,
}

/// Draws `count` placements; `stream` separates the training set (0) from the test set (1),
/// so both are fixed by the scenario's `maze_seed` alone.
pub fn draw_placements(cfg: &MazeConfig, count: usize, stream: u64) -> Vec<Placement> {
    let mut rng = StdRng::seed_from_u64(cfg.maze_seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ stream);
    (0..count)
        .map(|_| Placement {
            obstacles: cfg
                .obstacles
                .iter()
                .map(|o| [draw(&mut rng, o.x) as f32, draw(&mut rng, o.y) as f32])
                .collect(),
        })
        .collect()
}

fn draw(rng: &mut impl Rng, r: [f64; 2]) -> f64 {
    if r[0] == r[1] {
        r[0]
    } else {
        rng.random_range(r[0]..=r[1])
    }
}

/// Surface names in index order: walls, obstacles, then `goal`.
pub fn surface_names(cfg: &MazeConfig) -> Vec<String> {
    cfg.walls
        .iter()
        .map(|w| w.name.clone())
        .chain(cfg.obstacles.iter().map(|o| o.name.clone()))
        .chain(["goal".to_owned()])
        .collect()
}

/// Each surface's colour in a suite: the training colours with the suite's overrides.
pub fn palette(cfg: &MazeConfig, suite: Option<&SuiteConfig>) -> Vec<[f32; 3]> {
    let base = cfg
        .walls
        .iter()
        .map(|w| w.color)
        .chain(cfg.obstacles.iter().map(|o| o.color))
        .chain([cfg.goal_color]);
    surface_names(cfg)
        .iter()
        .zip(base)
        .map(|(name, c)| {
            let c = suite.and_then(|s| s.colors.get(name)).copied().unwrap_or(c);
            [c[0] as f32, c[1] as f32, c[2] as f32]
        })
        .collect()
}

/// The boxes of one maze: walls, then its obstacles.
pub fn boxes(cfg: &MazeConfig, placement: &Placement) -> Vec<BoxSpec> {
    let nw = cfg.walls.len();
    let walls = cfg.walls.iter().enumerate().map(|(i, w)| BoxSpec {
        surface: i,
        center: [w.center[0] as f32, w.center[1] as f32],
        half_extents: [w.half_extents[0] as f32, w.half_extents[1] as f32],
    });
    let obstacles = cfg
        .obstacles
        .iter()
        .zip(&placement.obstacles)
        .enumerate()
        .map(|(i, (o, c))| BoxSpec {
            surface: nw + i,
            center: *c,
            half_extents: [o.half_extents[0] as f32, o.half_extents[1] as f32],
        });
    walls.chain(obstacles).collect()
}

/// Builds the physics world of every placement.
pub fn worlds(cfg: &MazeConfig, placements: &[Placement]) -> Vec<World> {
    let goal_surface = cfg.walls.len() + cfg.obstacles.len();
    placements
        .iter()
        .map(|l| {
            World::new(
                &boxes(cfg, l),
                (
                    [cfg.goal[0] as f32, cfg.goal[1] as f32],
                    cfg.goal_radius as f32,
                    goal_surface,
                ),
            )
        })
        .collect()
}

/// Draws one start pose per episode (no draw at all where a range is a single value).
pub fn draw_starts(start: &StartConfig, count: usize, rng: &mut impl Rng) -> Vec<Pose> {
    (0..count)
        .map(|_| Pose {
            x: draw(rng, start.x) as f32,
            y: draw(rng, start.y) as f32,
            theta: (draw(rng, start.theta_deg) as f32).to_radians(),
        })
        .collect()
}

/// A batch of maze episodes: episode `i` runs in `worlds[i % worlds.len()]` from `starts[i]`.
pub struct MazeBatch<'w> {
    worlds: &'w [World],
    palette: Vec<[f32; 3]>,
    sensor: Sensor,
    drive: DiffDrive,
    timing: ContactTiming,
    goal: [f32; 2],
    goal_distance: f32,
    radius: f32,
    horizon: usize,
    starts: Vec<Pose>,
    pose: Vec<Pose>,
    live: Vec<bool>,
    collided: Vec<bool>,
    reached: Vec<bool>,
    cost: Vec<f64>,
    initial_distance: Vec<f32>,
    obs_dim: usize,
    obs: Vec<f32>,
    /// Poses of the first `traced` episodes, one list per episode, when tracing.
    traces: Vec<Vec<Pose>>,
}

impl<'w> MazeBatch<'w> {
    /// A batch over `worlds` with the given colours and start poses (one per episode).
    pub fn new(
        cfg: &MazeConfig,
        worlds: &'w [World],
        palette: Vec<[f32; 3]>,
        starts: Vec<Pose>,
    ) -> Self {
        let r = &cfg.robot;
        let sensor = Sensor::new(&cfg.sensor);
        let n = starts.len();
        let obs_dim = cfg.obs_dim();
        debug_assert_eq!(
            obs_dim,
            sensor.obs_dim() + 1,
            "rays, then the previous command"
        );
        let mut b = MazeBatch {
            worlds,
            palette,
            sensor,
            drive: DiffDrive {
                speed: r.speed as f32,
                dt: r.dt as f32,
                turn_gain: r.turn_gain as f32,
                command_limit: r.command_limit as f32,
                limits: r.command_limits.map(|v| v as f32),
            },
            timing: cfg.contact_timing,
            goal: [cfg.goal[0] as f32, cfg.goal[1] as f32],
            goal_distance: cfg.goal_distance as f32,
            radius: r.radius as f32,
            horizon: cfg.horizon,
            pose: starts.clone(),
            starts,
            live: vec![true; n],
            collided: vec![false; n],
            reached: vec![false; n],
            cost: vec![0.0; n],
            initial_distance: vec![1.0; n],
            obs_dim,
            obs: vec![0.0; n * obs_dim],
            traces: Vec::new(),
        };
        (0..n).for_each(|i| b.reset(i));
        b
    }

    /// Replaces the start poses (one per episode) for the next resets.
    pub fn set_starts(&mut self, starts: Vec<Pose>) {
        assert_eq!(starts.len(), self.starts.len(), "one start per episode");
        self.starts = starts;
    }

    /// Records the poses of the first `count` episodes from the next reset on.
    pub fn trace(&mut self, count: usize) {
        self.traces = vec![Vec::new(); count.min(self.starts.len())];
    }

    /// The traced poses (see [`MazeBatch::trace`]).
    pub fn traces(&self) -> &[Vec<Pose>] {
        &self.traces
    }

    /// Current pose of episode `i`.
    pub fn pose(&self, i: usize) -> Pose {
        self.pose[i]
    }

    /// True if episode `i` ended by touching a wall or an obstacle.
    pub fn collided(&self, i: usize) -> bool {
        self.collided[i]
    }

    /// Distance to the goal over the initial distance.
    pub fn normalised_distance(&self, i: usize) -> f32 {
        self.distance(self.pose[i]) / self.initial_distance[i]
    }

    /// What each ray of episode `i` sees now, for drawing.
    pub fn rays(&self, i: usize) -> Vec<RayReading> {
        self.sensor
            .readings(self.world(i), &self.palette, self.pose[i])
    }

    /// The sensor.
    pub fn sensor(&self) -> &Sensor {
        &self.sensor
    }

    fn world(&self, i: usize) -> &World {
        &self.worlds[i % self.worlds.len()]
    }

    fn distance(&self, p: Pose) -> f32 {
        ((p.x - self.goal[0]).powi(2) + (p.y - self.goal[1]).powi(2)).sqrt()
    }

    fn sense(&mut self, i: usize, previous_command: f32) {
        let d = self.obs_dim();
        let (world, palette, pose) = (
            &self.worlds[i % self.worlds.len()],
            &self.palette,
            self.pose[i],
        );
        let out = &mut self.obs[i * d..(i + 1) * d];
        self.sensor.observe(world, palette, pose, &mut out[..d - 1]);
        out[d - 1] = previous_command / self.drive.command_limit;
    }

    fn trace_pose(&mut self, i: usize) {
        if let Some(t) = self.traces.get_mut(i) {
            t.push(self.pose[i]);
        }
    }
}

impl Env for MazeBatch<'_> {
    /// The sampled turn command (before clipping).
    type Action = f64;

    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    fn horizon(&self) -> usize {
        self.horizon
    }

    fn batch(&self) -> usize {
        self.starts.len()
    }

    fn reset(&mut self, i: usize) {
        self.pose[i] = self.starts[i];
        self.live[i] = true;
        self.collided[i] = false;
        self.reached[i] = false;
        self.initial_distance[i] = self.distance(self.starts[i]).max(1e-6);
        self.cost[i] = 1.0;
        self.sense(i, 0.0);
        if let Some(t) = self.traces.get_mut(i) {
            t.clear();
        }
        self.trace_pose(i);
    }

    fn observe(&self, i: usize, out: &mut [f32]) {
        let d = self.obs_dim();
        out.copy_from_slice(&self.obs[i * d..(i + 1) * d]);
    }

    fn live(&self, i: usize) -> bool {
        self.live[i]
    }

    fn step(&mut self, i: usize, u: f64) {
        if self.live[i] {
            let u = self.drive.clip(u);
            let before = self.pose[i];
            let next = self.drive.step(before, u);
            self.pose[i] = next;
            // The pose the contact and the goal are tested on. Stopped by a contact
            // or at the goal, the robot stays where it is and keeps its last observation.
            let tested = match self.timing {
                ContactTiming::Ours => next,
                ContactTiming::Authors => before,
            };
            if self.world(i).disc_touches(tested.xy(), self.radius) {
                self.collided[i] = true;
                self.live[i] = false;
            } else if self.timing == ContactTiming::Ours {
                self.sense(i, u);
                if self.normalised_distance(i) < self.goal_distance {
                    self.reached[i] = true;
                    self.live[i] = false;
                }
            } else if self.distance(before) / self.initial_distance[i] < self.goal_distance {
                self.reached[i] = true;
                self.live[i] = false;
            } else {
                self.sense(i, u);
            }
        }
        self.cost[i] += self.normalised_distance(i) as f64;
        self.trace_pose(i);
    }

    fn cost(&self, i: usize) -> f64 {
        self.cost[i]
    }

    fn at_goal(&self, i: usize) -> bool {
        self.reached[i]
    }
}

/// The fixed maze sets of a scenario.
pub struct MazeSets {
    /// Training placements.
    pub train: Vec<Placement>,
    /// Test placements.
    pub test: Vec<Placement>,
    /// Their worlds.
    pub train_worlds: Vec<World>,
    /// Their worlds.
    pub test_worlds: Vec<World>,
}

impl MazeSets {
    /// Draws both sets from `maze_seed`.
    pub fn new(cfg: &MazeConfig) -> Self {
        let train = draw_placements(cfg, cfg.training_mazes, 0);
        let test = draw_placements(cfg, cfg.test_mazes, 1);
        MazeSets {
            train_worlds: worlds(cfg, &train),
            test_worlds: worlds(cfg, &test),
            train,
            test,
        }
    }

    /// Layouts and worlds of one set.
    pub fn get(&self, set: MazeSet) -> (&[Placement], &[World]) {
        match set {
            MazeSet::Train => (&self.train, &self.train_worlds),
            MazeSet::Test => (&self.test, &self.test_worlds),
        }
    }
}
