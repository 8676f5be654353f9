//! The maze's Table 1 and verdicts, with the paper's numbers beside: printed to
//! stdout and written into the recording's summary as the same text.

use super::outcome::{late_effective_dims, JobOutcome};
use crate::analysis::routes::PathClass;
use crate::analysis::stats::mean_std;
use crate::policy::Architecture;
use crate::run::of_method;
use crate::run::summary::header;
use crate::scenario::{ContactTiming, EvalActions, MazeConfig, Method, Scenario, SensorModel};
use std::fmt::Write;
use std::time::Duration;

/// The paper's Table 1 (PG cost, PG dist, AMR-PG cost, AMR-PG dist), by suite name.
pub const PAPER_TABLE1: [(&str, [&str; 4]); 4] = [
    (
        "training",
        ["35.09 ± 3.22", "0.11 ± 0.05", "41.95 ± 2.86", "0.17 ± 0.11"],
    ),
    (
        "testing",
        ["34.99 ± 3.25", "0.11 ± 0.04", "42.71 ± 3.36", "0.19 ± 0.13"],
    ),
    (
        "swapped-colours",
        ["52.44 ± 5.77", "0.53 ± 0.20", "43.93 ± 3.35", "0.21 ± 0.14"],
    ),
    (
        "new-colours",
        ["51.03 ± 4.24", "0.53 ± 0.12", "43.35 ± 3.38", "0.21 ± 0.14"],
    ),
];

/// The settings of the authors' code that this scenario switches on (empty for ours),
/// so a recording says what produced it.
pub fn settings_beyond_ours(scenario: &Scenario, cfg: &MazeConfig) -> Vec<String> {
    let mut out = Vec::new();
    if cfg.sensor.model == SensorModel::Camera {
        let c = &cfg.sensor.camera;
        out.push(format!(
            "camera-row sensor (row {} of {}, {} m up, pixel {:?})",
            c.row, c.image_rows, c.height, c.pixel_sample
        ));
    }
    let limit = cfg.robot.command_limit;
    if cfg.robot.command_limits != [-limit, limit] {
        out.push(format!(
            "turn commands clipped to {:?}",
            cfg.robot.command_limits
        ));
    }
    if cfg.contact_timing == ContactTiming::Authors {
        out.push("contact and goal tested on the pose a step behind".into());
    }
    if scenario.train.logprob_after_end {
        out.push("log-probabilities after the end count".into());
    }
    if cfg.evaluate.actions == EvalActions::Sampled {
        out.push(format!(
            "evaluation samples actions ({} episode(s) per maze)",
            cfg.evaluate.episodes_per_maze
        ));
    }
    out
}

/// Table 1 as text: per suite and method, cost and final distance (mean ± std over
/// every episode of every seed), success rate, collisions, path classes; the paper's
/// numbers beside.
pub fn table(scenario: &Scenario, cfg: &MazeConfig, outcomes: &[JobOutcome]) -> String {
    let mut t = String::new();
    let seeds = crate::run::untrained::seed_count(outcomes);
    let policy = match cfg.evaluate.actions {
        EvalActions::Greedy => "greedy policy".to_owned(),
        EvalActions::Sampled => format!(
            "sampled actions, {} episode(s) per maze",
            cfg.evaluate.episodes_per_maze
        ),
    };
    let _ = writeln!(
        t,
        "Table 1 (mean ± std over all episodes of {seeds} seed(s); {policy}; gradient {})",
        scenario.train.gradient
    );
    let _ = writeln!(
        t,
        "{:<16} {:<7} {:>15} {:>13} {:>8} {:>6} {:>14}   paper cost / dist",
        "suite", "method", "cost", "final dist", "success", "coll.", "wall/diag/other"
    );
    for (si, suite) in cfg.suites.iter().enumerate() {
        for &m in &scenario.train.methods {
            let runs: Vec<_> = of_method(outcomes, m)
                .into_iter()
                .map(|o| &o.suites[si])
                .collect();
            let eps: Vec<_> = runs.iter().flat_map(|r| r.episodes.iter()).collect();
            let costs: Vec<f64> = eps.iter().map(|e| e.cost).collect();
            let dists: Vec<f64> = eps.iter().map(|e| e.final_distance).collect();
            let (c, cs) = mean_std(&costs);
            let (d, ds) = mean_std(&dists);
            let success = eps.iter().filter(|e| e.success).count() as f64 / eps.len() as f64;
            let coll = eps.iter().filter(|e| e.collided).count();
            let count = |k| eps.iter().filter(|e| e.class == k).count();
            let paper = PAPER_TABLE1
                .iter()
                .find(|(n, _)| *n == suite.name)
                .map(|(_, v)| match m {
                    Method::Pg => format!("{} / {}", v[0], v[1]),
                    Method::Amr => format!("{} / {}", v[2], v[3]),
                })
                .unwrap_or_else(|| "-".into());
            let _ = writeln!(
                t,
                "{:<16} {:<7} {:>15} {:>13} {:>7.0}% {:>6} {:>14}   {paper}",
                suite.name,
                m.label(),
                format!("{c:.2} ± {cs:.2}"),
                format!("{d:.2} ± {ds:.2}"),
                100.0 * success,
                coll,
                format!(
                    "{}/{}/{}",
                    count(PathClass::WallFollowing),
                    count(PathClass::Diagonal),
                    count(PathClass::Other)
                ),
            );
        }
    }
    t
}

/// The maze recording's summary.
pub fn markdown(
    scenario: &Scenario,
    cfg: &MazeConfig,
    table: &str,
    verdicts: &[String],
    outcomes: &[JobOutcome],
    elapsed: Duration,
) -> String {
    let mut md = header(
        scenario,
        &format!("hidden {:?}", scenario.policy.hidden),
        verdicts,
        "(5 seeds) PG diagonal in 4/5, AMR-PG wall-following in 5/5 with at most 4 of 300 dims",
    );
    let choices = settings_beyond_ours(scenario, cfg);
    if !choices.is_empty() {
        let _ = writeln!(md, "Differs from our defaults: {}.\n", choices.join("; "));
    }
    let _ = writeln!(md, "```\n{table}```\n");
    for o in outcomes {
        let c = &o.trained.checkpoint;
        let _ = writeln!(
            md,
            "- {} seed {}: {} ({:.0} s of training)",
            o.job.method.label(),
            o.job.seed,
            if o.trained.fresh {
                "trained in this run"
            } else {
                "loaded from checkpoint"
            },
            c.train_seconds
        );
    }
    let _ = writeln!(md, "\nrun took {:.1} s", elapsed.as_secs_f64());
    md
}

/// The suite a verdict speaks about: `testing` if present, else the first.
pub fn verdict_suite(cfg: &MazeConfig) -> usize {
    cfg.suites
        .iter()
        .position(|s| s.name == "testing")
        .unwrap_or(0)
}

/// e.g. `AMR-PG: wall-following in 5/5 seeds (testing), 3 of 300 dims (median; per seed 3 4 3 2 3)`.
pub fn verdicts(
    scenario: &Scenario,
    cfg: &MazeConfig,
    arch: &Architecture,
    outcomes: &[JobOutcome],
) -> Vec<String> {
    let si = verdict_suite(cfg);
    scenario
        .train
        .methods
        .iter()
        .map(|&m| {
            let mine = of_method(outcomes, m);
            let count = |c: PathClass| mine.iter().filter(|o| o.suites[si].majority() == c).count();
            let mut dims: Vec<usize> = mine.iter().map(|o| o.effective_dims).collect();
            let per_seed = dims.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(" ");
            dims.sort();
            let late: Vec<String> = mine
                .iter()
                .map(|o| {
                    let (med, lo, hi) = late_effective_dims(&o.trained.checkpoint);
                    format!("{med:.0} ({lo:.0}-{hi:.0})")
                })
                .collect();
            format!(
                "{}: wall-following in {}/{n} seeds, diagonal in {}/{n} ({}), {} of {} dims (median of the final values {per_seed}; over the last 10% of epochs: median (range) {}), gradient {}",
                m.label(),
                count(PathClass::WallFollowing),
                count(PathClass::Diagonal),
                cfg.suites[si].name,
                dims[dims.len() / 2],
                arch.memory_dim,
                late.join(", "),
                scenario.train.gradient,
                n = mine.len(),
            )
        })
        .collect()
}

/// The hard reduction, when `[maze.prune]` is on: per pruned job, the memory and
/// parameter footprint before and after, and per suite the cost of both networks
/// (within `[maze.prune] cost_tolerance` or not) with the largest command and cost
/// differences. Empty when nothing was pruned.
pub fn pruned_table(cfg: &MazeConfig, outcomes: &[JobOutcome]) -> String {
    let tolerance = cfg.prune.cost_tolerance;
    let within = format!("within {}%", 100.0 * tolerance);
    let mut t = String::new();
    for o in outcomes {
        let Some(p) = &o.pruned else { continue };
        let tuned = p.tuned.as_ref();
        if t.is_empty() {
            let _ = writeln!(
                t,
                "\nHard reduction: the cut memory dimensions removed, every suite evaluated again{}\n{:<7} {:>4}  {:<16} {:>13} {:>15} {:>15} {:>9} {:>10} {:>10}{}",
                if tuned.is_some() { ", then after fine-tuning the smaller network" } else { "" },
                "method", "seed", "suite", "memory", "cost full", "cost pruned", within, "max |du|", "max |dC|",
                if tuned.is_some() { format!(" {:>15} {:>13}", "cost tuned", "success tuned") } else { String::new() }
            );
        }
        let _ = writeln!(t, "{}", p.footprint_line(&o.job));
        let (a, b) = p.footprint;
        let mut worst: (f64, &str) = (0.0, "");
        for (i, ((run, command, cost), full)) in p.suites.iter().zip(&o.suites).enumerate() {
            let (before, after_pruning) = (full.mean(|e| e.cost), run.mean(|e| e.cost));
            let change = (after_pruning - before) / before;
            if change.abs() >= worst.0.abs() {
                worst = (change, &run.suite);
            }
            let after = tuned.map_or(String::new(), |c| {
                let s = &c.suites[i];
                format!(
                    " {:>15.4} {:>13.3}",
                    s.mean(|e| e.cost),
                    s.mean(|e| e.success as u8 as f64)
                )
            });
            let _ = writeln!(
                t,
                "{:<7} {:>4}  {:<16} {:>13} {:>15.4} {:>15.4} {:>9} {:>10.2e} {:>10.2e}{after}",
                o.job.method.label(),
                o.job.seed,
                run.suite,
                format!("{} -> {}", a.memory_floats, b.memory_floats),
                before,
                after_pruning,
                if change.abs() <= tolerance {
                    "yes"
                } else {
                    "no"
                },
                command,
                cost
            );
        }
        let _ = writeln!(
            t,
            "{:<7} {:>4}  largest change of a suite's mean cost: {:+.2} % ({}); {}",
            o.job.method.label(),
            o.job.seed,
            100.0 * worst.0,
            worst.1,
            if worst.0.abs() <= tolerance {
                format!("every suite {within}")
            } else {
                format!("NOT {within} ([maze.prune] cost_tolerance)")
            }
        );
    }
    t
}
