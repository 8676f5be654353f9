//! What a trained maze policy does and reads: its turn commands on the test mazes (how
//! often a command leaves the symmetric clip, which tells whether the authors'
//! upper-only clip can matter, and where each episode ends), and how strongly its first
//! layer reads each ray's colour and depth.

use super::evaluate::evaluate;
use crate::env::maze::MazeSets;
use crate::error::{Error, Result};
use crate::scenario::{EvalActions, MazeConfig, Scenario};
use std::fmt::Write;

/// The maze section and network of `scenario`, refusing a policy `params` of another
/// network.
fn network(
    scenario: &Scenario,
    cfg: &MazeConfig,
    params: &[f32],
) -> Result<(MazeConfig, crate::policy::Architecture)> {
    let arch = super::architecture(scenario, cfg);
    if params.len() != arch.num_params {
        return Err(Error::Usage(format!(
            "the checkpoint holds {} parameters and {}'s network {}: it was trained on another network",
            params.len(),
            scenario.source.display(),
            arch.num_params
        )));
    }
    Ok((cfg.clone(), arch))
}

/// The report for the policy `params` (of seed `seed`) on `scenario`'s `testing`
/// suite, one line per episode and a summary line; `greedy` evaluates the mean command
/// once per maze whatever the scenario says.
pub fn report(
    scenario: &Scenario,
    cfg: &MazeConfig,
    params: &[f32],
    seed: u64,
    greedy: bool,
) -> Result<String> {
    let (mut cfg, arch) = network(scenario, cfg, params)?;
    if greedy {
        cfg.evaluate.actions = EvalActions::Greedy;
        cfg.evaluate.episodes_per_maze = 1;
    }
    let Some(suite) = cfg.suites.iter().find(|x| x.name == "testing") else {
        return Err(Error::Usage(format!(
            "{} has no `testing` suite",
            scenario.source.display()
        )));
    };
    let sets = MazeSets::new(&cfg);
    let run = evaluate(&cfg, suite, sets.get(suite.mazes), &arch, params, 0, seed);
    let limit = cfg.robot.command_limit;
    let mut out = String::new();
    for (i, e) in run.episodes.iter().enumerate() {
        let end = e.path.last().copied().unwrap_or_default();
        let _ = writeln!(
            out,
            "episode {i:2}: cost {:.2}, success {}, contact {}, ends at ({:.2}, {:.2}), lowest command {:.1}",
            e.cost,
            e.success,
            e.collided,
            end[0],
            end[1],
            e.commands.iter().copied().fold(f64::INFINITY, f64::min)
        );
    }
    let all: Vec<f64> = run
        .episodes
        .iter()
        .flat_map(|e| e.commands.iter().copied())
        .collect();
    let below = all.iter().filter(|&&u| u < -limit).count();
    let lowest = all.iter().copied().fold(f64::INFINITY, f64::min);
    let _ = writeln!(
        out,
        "{} steps: {below} with a command below -{limit}, lowest {lowest:.1}",
        all.len()
    );
    Ok(out)
}

/// The first layer's saliency of each observation column (`sum |W_0(i, c)|`), per ray
/// from the leftmost: the sum over its red, green and blue columns, its depth column;
/// then the previous command's. Beside it, what moves the action in the states the
/// policy visits: the gradient saliency `|d mean_u / d y(c)|` averaged over every
/// step of its greedy episodes on the `testing` suite (colour columns summed the same
/// way). One line per ray and a line with the totals.
pub fn input_report(scenario: &Scenario, cfg: &MazeConfig, params: &[f32]) -> Result<String> {
    let (cfg, arch) = network(scenario, cfg, params)?;
    let first = &arch.layers[0];
    let w = &params[first.weight_offset..first.weight_offset + first.weight_len()];
    let sal = crate::policy::saliency::column_saliency(w, first.inputs * first.steps, arch.obs_dim);
    let (grad, steps) = visited_gradient(scenario, &cfg, &arch, params)?;
    let n = cfg.sensor.rays;
    let colour = |v: &[f64], k: usize| v[3 * k] + v[3 * k + 1] + v[3 * k + 2];
    let depth = |v: &[f64], k: usize| v[3 * n + k];
    let mut out = format!(
        "  input saliency, ray by ray from the left: the first layer's weights (sum |W|) and the gradient |d mean_u / d y| over the {steps} steps of the greedy testing episodes; colour = r+g+b; the bar: the ray's gradient, '#' colour and '=' depth, scaled to the largest ray\n    {:>6}  {:>14} {:>12}  {:>14} {:>12}\n",
        "ray", "colour sum|W|", "depth sum|W|", "colour |du/dy|", "depth |du/dy|"
    );
    let largest = (0..n)
        .map(|k| colour(&grad, k) + depth(&grad, k))
        .fold(f64::MIN_POSITIVE, f64::max);
    let cells = |v: f64| (30.0 * v / largest).round() as usize;
    for k in 0..n {
        let _ = writeln!(
            out,
            "    ray {k:2}  {:14.2} {:12.2}  {:14.3} {:12.3}  {}{}",
            colour(&sal, k),
            depth(&sal, k),
            colour(&grad, k),
            depth(&grad, k),
            "#".repeat(cells(colour(&grad, k))),
            "=".repeat(cells(depth(&grad, k)))
        );
    }
    let total = |v: &[f64]| -> (f64, f64) {
        (0..n)
            .map(|k| (colour(v, k), depth(v, k)))
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
    };
    let ((c, d), (gc, gd)) = (total(&sal), total(&grad));
    let _ = writeln!(
        out,
        "    total: weights colour {c:.1}, depth {d:.1}, previous command {:.2}; gradient colour {gc:.3}, depth {gd:.3}, previous command {:.3}",
        sal[4 * n..].iter().sum::<f64>(),
        grad[4 * n..].iter().sum::<f64>()
    );
    // Shares, not sizes, compare across policies and sensors: the camera's shaded
    // colours are darker than the fan's, so its colour gradients are larger per unit.
    let share = |part: f64, whole: f64| 100.0 * part / whole.max(f64::MIN_POSITIVE);
    let _ = writeln!(
        out,
        "    gradient shares: depth {:.1} % of colour + depth; the leftmost ray {:.1} % of the colour",
        share(gd, gc + gd),
        share(colour(&grad, 0), gc)
    );
    Ok(out)
}

/// `|d mean_u / d y(c)|` per observation column, averaged over the steps of the
/// greedy episodes on the `testing` suite (each from the memory the episode had), and
/// how many steps that was.
fn visited_gradient(
    scenario: &Scenario,
    cfg: &crate::scenario::MazeConfig,
    arch: &crate::policy::Architecture,
    params: &[f32],
) -> Result<(Vec<f64>, usize)> {
    use crate::env::Env;
    use crate::train::{rollout, Actions, Actor, Rollouts};
    let Some(suite) = cfg.suites.iter().find(|x| x.name == "testing") else {
        return Err(Error::Usage(format!(
            "{} has no `testing` suite",
            scenario.source.display()
        )));
    };
    let sets = MazeSets::new(cfg);
    let (_, worlds) = sets.get(suite.mazes);
    let n = worlds.len();
    let mut env = crate::env::maze::MazeBatch::new(
        cfg,
        worlds,
        crate::env::maze::palette(cfg, Some(suite)),
        super::evaluate::suite_starts(cfg, suite, n),
    );
    let mut tape = crate::policy::Tape::new(arch, n, cfg.horizon);
    let mut out = Rollouts::new(n, cfg.horizon, env.obs_dim());
    // What each episode saw at each step it was still running: (step, episode, y_t).
    let mut seen: Vec<(usize, usize, Vec<f32>)> = Vec::new();
    let horizon = cfg.horizon;
    rollout(
        &mut env,
        &Actor {
            head: &crate::policy::paper::maze_head(cfg.robot.mean_scale),
            arch,
            params,
            initial_memory: &vec![0.0; n * arch.memory_dim],
        },
        &mut tape,
        Actions::<rand::rngs::StdRng, f64>::Greedy,
        &mut out,
        |t, e| {
            if t < horizon {
                for i in (0..n).filter(|&i| e.live(i)) {
                    let mut y = vec![0.0f32; e.obs_dim()];
                    e.observe(i, &mut y);
                    seen.push((t, i, y));
                }
            }
        },
    );
    let mut mean_u = vec![0.0f32; arch.head_dim()];
    // z_0 is the raw mean: the command's mean is mean_scale times it.
    mean_u[0] = cfg.robot.mean_scale as f32;
    let mut sum = vec![0.0f64; arch.obs_dim];
    for (t, i, y) in &seen {
        let prev = if *t == 0 {
            vec![0.0; arch.memory_dim]
        } else {
            tape.memory_row(arch, t - 1, *i).to_vec()
        };
        let g = crate::policy::saliency::step_input_gradient(arch, params, y, &prev, &mean_u);
        for (s, v) in sum.iter_mut().zip(&g) {
            *s += v.abs() as f64;
        }
    }
    let steps = seen.len().max(1);
    Ok((sum.iter().map(|s| s / steps as f64).collect(), seen.len()))
}
