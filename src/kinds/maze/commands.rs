//! What a trained maze policy does and reads: its turn commands on the test mazes (how
//! often a command leaves the symmetric clip, which tells whether the authors'
//! upper-only clip can matter, and where each episode ends), and how strongly its first
//! layer reads each ray's colour and depth.

use super::evaluate::evaluate;
use crate::env::maze::MazeSets;
use crate::error::{Error, Result};
use crate::scenario::{EnvConfig, EvalActions, Scenario};
use std::fmt::Write;

/// The maze section and network of `scenario`, refusing another kind of scenario or a
/// policy `params` of another network; `report` names the report in the message.
fn network(
    scenario: &Scenario,
    params: &[f32],
    report: &str,
) -> Result<(crate::scenario::MazeConfig, crate::policy::Architecture)> {
    let EnvConfig::Maze(cfg) = &scenario.env else {
        return Err(Error::Usage(format!(
            "{}: {report} is a maze report; this is a {} scenario",
            scenario.source.display(),
            scenario.env.section()
        )));
    };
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
pub fn report(scenario: &Scenario, params: &[f32], seed: u64, greedy: bool) -> Result<String> {
    let mut s = scenario.clone();
    if greedy {
        s.evaluate.actions = EvalActions::Greedy;
        s.evaluate.samples = 1;
    }
    let (cfg, arch) = network(&s, params, "the turn commands")?;
    let Some(suite) = s.suites.iter().find(|x| x.name == "testing") else {
        return Err(Error::Usage(format!(
            "{} has no `testing` suite",
            s.source.display()
        )));
    };
    let sets = MazeSets::new(&cfg);
    let run = evaluate(
        &s,
        &cfg,
        suite,
        sets.get(suite.mazes),
        &arch,
        params,
        0,
        seed,
    );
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
/// then the previous command's. One line per ray and a line with the totals.
pub fn input_report(scenario: &Scenario, params: &[f32]) -> Result<String> {
    let (cfg, arch) = network(scenario, params, "the input saliency per ray")?;
    let first = &arch.layers[0];
    let w = &params[first.weight_offset..first.weight_offset + first.weight_len()];
    let sal = crate::policy::saliency::column_saliency(w, first.inputs * first.steps, arch.obs_dim);
    let n = cfg.sensor.rays;
    let colour = |k: usize| sal[3 * k] + sal[3 * k + 1] + sal[3 * k + 2];
    let depth = |k: usize| sal[3 * n + k];
    let mut out = String::from("  input saliency of the first layer (sum |W|), ray by ray from the left: colour (r+g+b), depth\n");
    for k in 0..n {
        let _ = writeln!(
            out,
            "    ray {k:2}: colour {:7.2}  depth {:6.2}",
            colour(k),
            depth(k)
        );
    }
    let (c, d): (f64, f64) = (0..n)
        .map(|k| (colour(k), depth(k)))
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let _ = writeln!(
        out,
        "    total: colour {c:.1}, depth {d:.1}, previous command {:.2}",
        sal[4 * n..].iter().sum::<f64>()
    );
    Ok(out)
}
