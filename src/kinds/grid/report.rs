//! The grid's tables and verdicts: printed to stdout and written into the recording's
//! summary as the same text.

use super::outcome::JobOutcome;
use crate::analysis::stats;
use crate::run::of_method;
use crate::scenario::{Method, Scenario};
use crate::train::job::learner_config;
use std::fmt::Write;
use std::time::Duration;

/// One text table per method: seed, memory states, goal, cost, effective dims, machine.
pub fn tables(scenario: &Scenario, outcomes: &[JobOutcome]) -> Vec<String> {
    scenario
        .train
        .methods
        .iter()
        .map(|&m| {
            let lambda = learner_config(&scenario.train, m).lambda;
            let mut t = String::new();
            let _ = writeln!(t, "{} (lambda = {lambda})", m.label());
            let _ = writeln!(
                t,
                "{:>5}  {:>6}  {:>4}  {:>7}  {:>8}  machine (greedy rollout)",
                "seed", "states", "goal", "cost", "eff.dims"
            );
            for r in of_method(outcomes, m) {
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
pub fn markdown(
    scenario: &Scenario,
    tables: &[String],
    verdicts: &[String],
    elapsed: Duration,
) -> String {
    let mut md = crate::run::summary::header(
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

/// One line per method, e.g. `AMR-PG: 2-state machine reaching the goal in 17/20 seeds; ...`.
pub fn verdicts(scenario: &Scenario, outcomes: &[JobOutcome]) -> Vec<String> {
    scenario
        .train
        .methods
        .iter()
        .map(|&m| verdict(m, &of_method(outcomes, m)))
        .collect()
}

fn verdict(method: Method, runs: &[&JobOutcome]) -> String {
    let states: Vec<f64> = runs
        .iter()
        .map(|r| r.greedy.machine.memory_states() as f64)
        .collect();
    let n = runs.len();
    let two = runs.iter().filter(|r| r.found_two_state_machine()).count();
    let goal = runs.iter().filter(|r| r.greedy.success).count();
    let (mean, _) = stats::mean_std(&states);
    let (_, min, max) = stats::median_min_max(&states);
    format!(
        "{}: 2-state machine reaching the goal in {two}/{n} seeds; {}-{} states, mean {mean:.2}; goal reached in {goal}/{n}",
        method.label(),
        min,
        max
    )
}
