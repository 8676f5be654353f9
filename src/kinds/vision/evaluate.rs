//! Evaluating a trained vision policy on a suite: one episode per start, greedy (the
//! mean command) unless `[vision.evaluate] actions = "sampled"`; the first few episodes
//! kept step by step (camera, depth, input saliency, memory) for the recording.

use super::outcome::{Episode, EpisodeDetail, SuiteRun};
use super::training::head;
use crate::env::vision::{draw_starts, offset_start, Pose, VisionBatch, VisionWorld};
use crate::env::Env;
use crate::policy::saliency::frame_gradient;
use crate::policy::{Architecture, Tape};
use crate::scenario::{EvalActions, SuiteStarts, VisionConfig, VisionSuite};
use crate::train::checkpoint;
use crate::train::{rollout, Actions, Actor, Rollouts};
use rand::rngs::StdRng;
use rand::SeedableRng;

/// The start poses of a suite: the same for every method and seed.
pub fn suite_starts(cfg: &VisionConfig, suite: &VisionSuite) -> Vec<Pose> {
    match &suite.starts {
        SuiteStarts::Training { episodes, seed } => {
            let mut rng = StdRng::seed_from_u64(*seed);
            draw_starts(&cfg.start, *episodes, &mut rng)
        }
        SuiteStarts::Offsets(o) => o.iter().map(|&d| offset_start(cfg.origin, d)).collect(),
    }
}

/// The seed of the commands sampled when seed `seed`'s policy is evaluated on a suite.
fn sampling_seed(suite: &VisionSuite, seed: u64) -> u64 {
    checkpoint::stable_hash(&format!("evaluate vision {} {seed}", suite.name))
}

/// Runs the policy of training seed `seed` once from every start of the suite.
pub fn evaluate(
    cfg: &VisionConfig,
    suite: &VisionSuite,
    world: &VisionWorld,
    arch: &Architecture,
    params: &[f32],
    detailed: usize,
    seed: u64,
) -> SuiteRun {
    let starts = suite_starts(cfg, suite);
    let n = starts.len();
    let mut env = VisionBatch::new(world, starts);
    env.trace(n);
    let mut tape = Tape::new(arch, n, cfg.horizon);
    tape.set_keep_frames(false);
    let mut out = Rollouts::new(n, cfg.horizon, env.obs_dim());
    let k = detailed.min(n);
    // The raw frame each recorded episode's policy saw at every step.
    let mut frames: Vec<Vec<Vec<f32>>> = vec![Vec::new(); k];
    let mut rng = StdRng::seed_from_u64(sampling_seed(suite, seed));
    let actions = match cfg.evaluate.actions {
        EvalActions::Greedy => Actions::<StdRng, [f64; 2]>::Greedy,
        EvalActions::Sampled => Actions::Sample(&mut rng),
    };
    rollout(
        &mut env,
        &Actor {
            head: &head(cfg),
            arch,
            params,
            initial_memory: &vec![0.0; n * arch.memory_dim],
        },
        &mut tape,
        actions,
        &mut out,
        |t, e| {
            if t < cfg.horizon {
                for (i, f) in frames.iter_mut().enumerate() {
                    f.push(e.observation(i).to_vec());
                }
            }
        },
    );
    let episodes = (0..n)
        .map(|i| {
            let log = env.log(i);
            Episode {
                path: env.traces()[i].iter().map(Pose::xy).collect(),
                ret: env.episode_return(i),
                success: out.at_goal[i],
                contact_steps: log.contact_steps,
                final_geodesic: log.geodesic,
                initial_geodesic: log.initial_geodesic,
                path_length: log.path,
                commands: (0..out.steps).map(|t| out.actions[t * n + i]).collect(),
            }
        })
        .collect();
    let d = arch.memory_dim;
    let details = frames
        .into_iter()
        .enumerate()
        .map(|(i, frames)| {
            // Steps after the episode ended repeat its last frame: keep the steps it ran.
            let steps = env.log(i).steps.max(1).min(frames.len());
            let memory: Vec<f32> = (0..cfg.horizon)
                .flat_map(|t| tape.memory_row(arch, t, i).to_vec())
                .collect();
            let mut detail = EpisodeDetail {
                poses: env.traces()[i].clone(),
                rgb: Vec::new(),
                depth: Vec::new(),
                looks: Vec::new(),
                memory,
            };
            for (t, f) in frames.iter().take(steps).enumerate() {
                detail.rgb.push(
                    f.chunks_exact(4)
                        .flat_map(|p| {
                            p[..3]
                                .iter()
                                .map(|&c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)
                        })
                        .collect(),
                );
                detail.depth.push(f.chunks_exact(4).map(|p| p[3]).collect());
                let prev = if t == 0 {
                    vec![0.0; d]
                } else {
                    detail.memory[(t - 1) * d..t * d].to_vec()
                };
                detail.looks.push(looks(arch, params, f, &prev));
            }
            detail
        })
        .collect();
    SuiteRun {
        suite: suite.name.clone(),
        episodes,
        details,
    }
}

/// Where the policy looks in one frame: `|d mean_v / d pixel| + |d mean_omega / d pixel|`
/// summed over the four channels, scaled so the frame's largest value is 1.
fn looks(arch: &Architecture, params: &[f32], frame: &[f32], prev: &[f32]) -> Vec<f32> {
    let mut map = vec![0.0f32; frame.len() / 4];
    for k in 0..2 {
        let mut w = vec![0.0f32; arch.head_dim()];
        w[k] = 1.0;
        if let Some(g) = frame_gradient(arch, params, frame, prev, &w) {
            for (m, px) in map.iter_mut().zip(g.chunks_exact(4)) {
                *m += px.iter().map(|v| v.abs()).sum::<f32>();
            }
        }
    }
    let max = map.iter().copied().fold(0.0f32, f32::max);
    if max > 0.0 {
        map.iter_mut().for_each(|m| *m /= max);
    }
    map
}
