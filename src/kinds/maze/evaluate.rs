//! Evaluating a trained maze policy on a suite: the greedy policy (mean command) once
//! in every maze of the suite's set, or `[maze.evaluate] episodes_per_maze` episodes per maze with
//! sampled commands; each path classified, the first few episodes kept step by step
//! for the recording.

use super::outcome::{Episode, EpisodeDetail, SuiteRun};
use crate::analysis::routes::{classify, classify_by_side, PathClass, PathRule};
use crate::env::maze::{draw_starts, palette, MazeBatch, Placement};
use crate::env::physics::World;
use crate::env::robot::Pose;
use crate::env::sensor::RayReading;
use crate::env::Env;
use crate::policy::paper::maze_head;
use crate::policy::{Architecture, Tape};
use crate::scenario::{EvalActions, MazeConfig, PathRuleKind, SuiteConfig};
use crate::train::checkpoint;
use crate::train::{rollout, Actions, Actor, Rollouts};
use rand::rngs::StdRng;
use rand::SeedableRng;

/// Start poses of a suite: the same for every method and seed.
pub(super) fn suite_starts(cfg: &MazeConfig, suite: &SuiteConfig, count: usize) -> Vec<Pose> {
    let start = suite.start.as_ref().unwrap_or(&cfg.start);
    let mut rng = StdRng::seed_from_u64(checkpoint::stable_hash(&suite.name) ^ cfg.maze_seed);
    draw_starts(start, count, &mut rng)
}

/// The seed of the commands sampled when seed `seed`'s policy is evaluated on a
/// suite: fixed by the suite, the maze seed and the training seed, so an evaluation
/// repeats exactly and does not depend on the other jobs of the run.
pub fn sampling_seed(cfg: &MazeConfig, suite: &SuiteConfig, seed: u64) -> u64 {
    checkpoint::stable_hash(&format!("evaluate {} {} {seed}", suite.name, cfg.maze_seed))
}

/// Runs the policy of training seed `seed` in every maze of the suite: greedily
/// (mean command) once, or `[maze.evaluate] episodes_per_maze` times with sampled commands.
pub fn evaluate(
    cfg: &MazeConfig,
    suite: &SuiteConfig,
    (placements, worlds): (&[Placement], &[World]),
    arch: &Architecture,
    params: &[f32],
    detailed: usize,
    seed: u64,
) -> SuiteRun {
    let n = worlds.len() * cfg.evaluate.episodes_per_maze;
    let mut env = MazeBatch::new(
        cfg,
        worlds,
        palette(cfg, Some(suite)),
        suite_starts(cfg, suite, n),
    );
    env.trace(n);
    let mut tape = Tape::new(arch, n, cfg.horizon);
    let mut out = Rollouts::new(n, cfg.horizon, env.obs_dim());
    let k = detailed.min(n);
    let mut rays: Vec<Vec<Vec<RayReading>>> = vec![Vec::new(); k];
    let mut rng = StdRng::seed_from_u64(sampling_seed(cfg, suite, seed));
    let actions = match cfg.evaluate.actions {
        EvalActions::Greedy => Actions::<StdRng, f64>::Greedy,
        EvalActions::Sampled => Actions::Sample(&mut rng),
    };
    rollout(
        &mut env,
        &Actor {
            head: &maze_head(cfg.robot.mean_scale),
            arch,
            params,
            initial_memory: &vec![0.0; n * arch.memory_dim],
        },
        &mut tape,
        actions,
        &mut out,
        |_, e| {
            for (i, r) in rays.iter_mut().enumerate() {
                r.push(e.rays(i));
            }
        },
    );
    let a = &cfg.routes;
    let rule = PathRule {
        left_x: a.left_wall_x,
        top_y: a.top_wall_y,
        band: a.wall_band,
        fraction: a.wall_fraction,
        corridor: a.corridor,
        within: a.strategy_within,
    };
    let episodes = (0..n)
        .map(|i| {
            let path: Vec<[f32; 2]> = env.traces()[i].iter().map(Pose::xy).collect();
            let final_distance = env.normalised_distance(i) as f64;
            let route = placements[i % placements.len()]
                .obstacles
                .get(a.route_obstacle)
                .map_or(PathClass::Other, |c| {
                    let centre = c.map(f64::from);
                    classify_by_side(&path, final_distance, centre, a.strategy_within)
                });
            let class = match a.path_rule {
                PathRuleKind::Bands => classify(&path, final_distance, &rule),
                PathRuleKind::Sides => route,
            };
            Episode {
                class,
                route,
                path,
                cost: out.costs[i],
                final_distance,
                success: out.at_goal[i],
                collided: env.collided(i),
                commands: (0..out.steps).map(|t| out.actions[t * n + i]).collect(),
            }
        })
        .collect();
    let details = rays
        .into_iter()
        .enumerate()
        .map(|(i, rays)| EpisodeDetail {
            poses: env.traces()[i].clone(),
            rays,
            memory: (0..cfg.horizon)
                .flat_map(|t| tape.memory_row(arch, t, i).to_vec())
                .collect(),
        })
        .collect();
    SuiteRun {
        suite: suite.name.clone(),
        episodes,
        details,
    }
}
