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

/// The recording's summary: settings, the tables, the verdicts, the paper's claim.
pub fn grid_markdown(
    scenario: &Scenario,
    tables: &[String],
    verdicts: &[String],
    elapsed: Duration,
) -> String {
    let tc = &scenario.train;
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n\n{}\n", scenario.name, scenario.description);
    let _ = writeln!(
        md,
        "epochs {}, rollouts {}, learning rate {}, lambda {}, memory {}, beta {}, gradient {:?}, seeds {}..{}\n",
        tc.epochs,
        tc.rollouts,
        tc.learning_rate,
        tc.lambda,
        scenario.policy.memory_dim,
        scenario.policy.beta,
        tc.gradient,
        scenario.seeds.start,
        scenario.seeds.start + scenario.seeds.count
    );
    let _ = writeln!(md, "## Verdict\n");
    for v in verdicts {
        let _ = writeln!(md, "- {v}");
    }
    let _ = writeln!(
        md,
        "- paper (20 seeds): PG always reaches the goal with 2 to 5 memory states; AMR-PG always finds the 2-state machine\n"
    );
    for t in tables {
        let _ = writeln!(md, "```\n{t}```\n");
    }
    let _ = writeln!(md, "training took {:.2} s", elapsed.as_secs_f64());
    md
}
