//! A batch of vision episodes, the trainer's view of the world: one start pose each,
//! the camera frame as observation, the paper's reward summed as it goes.

use super::{Pose, VisionWorld};
use crate::env::Env;
use crate::linalg::rows::split_rows;
use crate::linalg::split::starts;
use crate::linalg::Threads;

/// Rendering work per observation float, in the multiply-adds [`Threads::ranges`]
/// weighs (a 128 x 128 frame takes about 0.4 ms, some 20 M multiply-adds' time).
const RENDER_WORK_PER_FLOAT: usize = 300;

/// What one episode did, beyond its return.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeLog {
    /// Steps with a contact.
    pub contact_steps: usize,
    /// Metres driven.
    pub path: f64,
    /// Geodesic distance to the goal at the start.
    pub initial_geodesic: f64,
    /// Geodesic distance to the goal now.
    pub geodesic: f64,
    /// Steps taken.
    pub steps: usize,
}

/// A batch of episodes in one vision world, one start pose each.
pub struct VisionBatch<'w> {
    world: &'w VisionWorld,
    starts: Vec<Pose>,
    pose: Vec<Pose>,
    live: Vec<bool>,
    reached: Vec<bool>,
    ret: Vec<f64>,
    log: Vec<EpisodeLog>,
    obs: Vec<f32>,
    traces: Vec<Vec<Pose>>,
}

impl<'w> VisionBatch<'w> {
    /// A batch in `world` from `starts` (one per episode).
    pub fn new(world: &'w VisionWorld, starts: Vec<Pose>) -> Self {
        let n = starts.len();
        let mut b = VisionBatch {
            world,
            pose: starts.clone(),
            starts,
            live: vec![true; n],
            reached: vec![false; n],
            ret: vec![0.0; n],
            log: vec![EpisodeLog::default(); n],
            obs: vec![0.0; n * world.obs_dim()],
            traces: Vec::new(),
        };
        (0..n).for_each(|i| b.reset(i));
        b
    }

    /// Replaces the start poses for the next resets.
    pub fn set_starts(&mut self, starts: Vec<Pose>) {
        assert_eq!(starts.len(), self.starts.len(), "one start per episode");
        self.starts = starts;
    }

    /// Records the poses of the first `count` episodes from the next reset on.
    pub fn trace(&mut self, count: usize) {
        self.traces = vec![Vec::new(); count.min(self.starts.len())];
    }

    /// The traced poses.
    pub fn traces(&self) -> &[Vec<Pose>] {
        &self.traces
    }

    /// Episode `i`'s pose.
    pub fn pose(&self, i: usize) -> Pose {
        self.pose[i]
    }

    /// Episode `i`'s bookkeeping.
    pub fn log(&self, i: usize) -> EpisodeLog {
        self.log[i]
    }

    /// Episode `i`'s return so far (higher is better).
    pub fn episode_return(&self, i: usize) -> f64 {
        self.ret[i]
    }

    /// The world.
    pub fn world(&self) -> &'w VisionWorld {
        self.world
    }

    /// Episode `i`'s current observation.
    pub fn observation(&self, i: usize) -> &[f32] {
        let d = self.world.obs_dim();
        &self.obs[i * d..(i + 1) * d]
    }

    /// Moves episode `i` by `u` and adds its reward; true if it has a new frame to
    /// render (it moved and is still running).
    fn advance(&mut self, i: usize, u: [f64; 2]) -> bool {
        if !self.live[i] {
            return false;
        }
        let w = self.world;
        let (pose, path, contact) = w.drive(self.pose[i], u);
        // Pressed against a wall the centre can sit a hair inside the eroded cells;
        // the field then has no value there and the progress is taken as zero.
        let g = Some(w.field.distance(pose.xy()))
            .filter(|g| g.is_finite())
            .unwrap_or(self.log[i].geodesic);
        let log = &mut self.log[i];
        let r = &w.reward;
        let mut reward = r.progress * (log.geodesic - g) - r.heading * w.heading_error(pose) as f64;
        if contact {
            reward -= r.contact;
            log.contact_steps += 1;
        }
        log.geodesic = g;
        log.path += path as f64;
        log.steps += 1;
        self.pose[i] = pose;
        if w.goal_distance(pose.xy()) <= w.goal_radius {
            reward += r.goal;
            self.reached[i] = true;
            self.live[i] = false;
        }
        self.ret[i] += reward;
        if let Some(t) = self.traces.get_mut(i) {
            t.push(pose);
        }
        self.live[i]
    }

    fn sense(&mut self, i: usize) {
        let d = self.world.obs_dim();
        self.world
            .observe(self.pose[i], &mut self.obs[i * d..(i + 1) * d]);
    }
}

impl Env for VisionBatch<'_> {
    /// The two sampled action dimensions (before clipping).
    type Action = [f64; 2];

    fn obs_dim(&self) -> usize {
        self.world.obs_dim()
    }

    fn horizon(&self) -> usize {
        self.world.horizon
    }

    fn batch(&self) -> usize {
        self.starts.len()
    }

    fn reset(&mut self, i: usize) {
        self.pose[i] = self.starts[i];
        self.live[i] = true;
        self.reached[i] = false;
        self.ret[i] = 0.0;
        let g = self.world.field.distance(self.starts[i].xy());
        self.log[i] = EpisodeLog {
            initial_geodesic: g,
            geodesic: g,
            ..EpisodeLog::default()
        };
        self.sense(i);
        if let Some(t) = self.traces.get_mut(i) {
            t.clear();
            t.push(self.starts[i]);
        }
    }

    fn observe(&self, i: usize, out: &mut [f32]) {
        out.copy_from_slice(self.observation(i));
    }

    fn live(&self, i: usize) -> bool {
        self.live[i]
    }

    fn step(&mut self, i: usize, u: [f64; 2]) {
        if self.advance(i, u) {
            self.sense(i);
        }
    }

    /// Renders the episodes' new frames after all have moved, each frame's rows cut
    /// among `threads` (a step has only a few frames; the pixels are the same).
    fn step_all(&mut self, actions: &[[f64; 2]], threads: &Threads) {
        let moved: Vec<bool> = actions
            .iter()
            .enumerate()
            .map(|(i, &u)| self.advance(i, u))
            .collect();
        let w = self.world;
        let (d, row) = (w.obs_dim(), w.row_len());
        let height = d / row;
        let frames = moved.iter().filter(|&&m| m).count();
        let ranges = threads.ranges(height, frames * d * RENDER_WORK_PER_FLOAT);
        // Piece k: rows ranges[k] of every frame to render.
        let mut pieces: Vec<Vec<(Pose, &mut [f32])>> = ranges.iter().map(|_| Vec::new()).collect();
        let at = starts(&ranges);
        for ((obs, &pose), _) in self
            .obs
            .chunks_exact_mut(d)
            .zip(&self.pose)
            .zip(&moved)
            .filter(|(_, &m)| m)
        {
            for (piece, rows) in pieces.iter_mut().zip(split_rows(obs, &at, row)) {
                piece.push((pose, rows));
            }
        }
        let pieces: Vec<_> = ranges.into_iter().zip(pieces).collect();
        threads.run(pieces, |_, (rows, frames)| {
            for (pose, out) in frames {
                w.observe_rows(pose, rows.clone(), out);
            }
        });
    }

    fn cost(&self, i: usize) -> f64 {
        -self.ret[i]
    }

    fn at_goal(&self, i: usize) -> bool {
        self.reached[i]
    }
}
