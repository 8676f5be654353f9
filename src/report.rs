//! Tables for people: stdout and the recording's markdown summary show the same text.

use crate::run::grid::TrainedRun;
use crate::scenario::{Method, Scenario};
use std::fmt::Write;
use std::time::Duration;

/// One text table per method: seed, memory states, goal, cost, effective dims, machine.
pub fn grid_tables(scenario: &Scenario, runs: &[TrainedRun]) -> Vec<String> {
    scenario
        .train
        .methods
        .iter()
        .map(|&m| {
            let lambda = match m {
                Method::Pg => 0.0,
                Method::Amr => scenario.train.lambda,
            };
            let mut t = String::new();
            let _ = writeln!(t, "{} (lambda = {lambda})", m.label());
            let _ = writeln!(
                t,
                "{:>5}  {:>6}  {:>4}  {:>7}  {:>8}  machine (greedy rollout)",
                "seed", "states", "goal", "cost", "eff.dims"
            );
            for r in runs.iter().filter(|r| r.job.method == m) {
                let g = &r.greedy;
                let _ = writeln!(
                    t,
                    "{:>5}  {:>6}  {:>4}  {:>7.3}  {:>8}  {}{}",
                    r.job.seed,
                    g.machine.memory_states(),
                    if g.success { "yes" } else { "no" },
                    g.cost,
                    r.effective_dims,
                    g.machine.sequence_string(),
                    if g.machine.inconsistent {
                        "  (a state emits two actions)"
                    } else {
                        ""
                    }
                );
            }
            t
        })
        .collect()
}

/// Title, description, the training settings, the verdicts and the paper's claim.
fn summary_header(scenario: &Scenario, extra: &str, verdicts: &[String], paper: &str) -> String {
    let tc = &scenario.train;
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n\n{}\n", scenario.name, scenario.description);
    let _ = writeln!(
        md,
        "epochs {}, rollouts {}, learning rate {}, lambda {}, memory {}, {extra}, gradient {:?}, seeds {}..{}\n",
        tc.epochs,
        tc.rollouts,
        tc.learning_rate,
        tc.lambda,
        scenario.policy.memory_dim,
        tc.gradient,
        scenario.seeds.start,
        scenario.seeds.start + scenario.seeds.count
    );
    let _ = writeln!(md, "## Verdict\n");
    for v in verdicts {
        let _ = writeln!(md, "- {v}");
    }
    let _ = writeln!(md, "- paper: {paper}\n");
    md
}

/// The recording's summary: settings, the tables, the verdicts, the paper's claim.
pub fn grid_markdown(
    scenario: &Scenario,
    tables: &[String],
    verdicts: &[String],
    elapsed: Duration,
) -> String {
    let mut md = summary_header(
        scenario,
        &format!("beta {}", scenario.policy.beta),
        verdicts,
        "(20 seeds) PG always reaches the goal with 2 to 5 memory states; AMR-PG always finds the 2-state machine",
    );
    for t in tables {
        let _ = writeln!(md, "```\n{t}```\n");
    }
    let _ = writeln!(md, "training took {:.2} s", elapsed.as_secs_f64());
    md
}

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

/// Table 1 as text: per suite and method, cost and final distance (mean ± std over
/// every episode of every seed), success rate, collisions, path classes; the paper's
/// numbers beside.
pub fn maze_table(scenario: &Scenario, outcomes: &[crate::run::maze::JobOutcome]) -> String {
    use crate::analysis::paths::PathClass;
    use crate::analysis::stats::mean_std;
    let mut t = String::new();
    let seeds = scenario.seeds.count;
    let _ = writeln!(
        t,
        "Table 1 (mean ± std over all episodes of {seeds} seed(s); greedy policy; gradient {:?})",
        scenario.train.gradient
    );
    let _ = writeln!(
        t,
        "{:<16} {:<7} {:>15} {:>13} {:>8} {:>6} {:>14}   paper cost / dist",
        "suite", "method", "cost", "final dist", "success", "coll.", "wall/diag/other"
    );
    for (si, suite) in scenario.suites.iter().enumerate() {
        for &m in &scenario.train.methods {
            let runs: Vec<_> = outcomes
                .iter()
                .filter(|o| o.job.method == m)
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
pub fn maze_markdown(
    scenario: &Scenario,
    table: &str,
    verdicts: &[String],
    outcomes: &[crate::run::maze::JobOutcome],
    elapsed: Duration,
) -> String {
    let mut md = summary_header(
        scenario,
        &format!("hidden {:?}", scenario.policy.hidden),
        verdicts,
        "(5 seeds) PG diagonal in 4/5, AMR-PG wall-following in 5/5 with at most 4 of 300 dims",
    );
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
