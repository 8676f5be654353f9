//! The tasks' tables and verdicts: printed to stdout and written into the recording's
//! summary as the same text.

use super::outcome::JobOutcome;
use crate::run::of_method;
use crate::scenario::{Method, Scenario, TasksConfig};
use crate::train::job::learner_config;
use std::fmt::Write;
use std::time::Duration;

/// One text table per method: per seed the suite's success and accuracy, the effective
/// dimension, the carried machine (states, whether proven minimal, Moore states, bits)
/// and its fidelity.
pub fn tables(scenario: &Scenario, cfg: &TasksConfig, outcomes: &[JobOutcome]) -> Vec<String> {
    let minimum = cfg.task.minimal_states();
    scenario
        .train
        .methods
        .iter()
        .map(|&m| {
            let lambda = learner_config(&scenario.train, m).lambda;
            let mut t = String::new();
            let _ = writeln!(
                t,
                "{} (lambda = {lambda}) on {}: known minimum {minimum} carried states",
                m.label(),
                cfg.task.label()
            );
            let _ = writeln!(
                t,
                "{:>5}  {:>7}  {:>8}  {:>8}  {:>7}  {:>5}  {:>4}  {:>6}  {:>8}  {:>7}",
                "seed",
                "success",
                "accuracy",
                "eff.dims",
                "carried",
                "moore",
                "bits",
                "levels",
                "fidelity",
                "minimum"
            );
            for r in of_method(outcomes, m) {
                let c = &r.carried;
                let _ = writeln!(
                    t,
                    "{:>5}  {:>7.3}  {:>8.3}  {:>8}  {:>7}  {:>5}  {:>4}  {:>6}  {:>8.3}  {:>7}",
                    r.job.seed,
                    r.success,
                    r.accuracy,
                    r.live_units.len(),
                    format!(
                        "{}{}",
                        c.minimised.count,
                        if c.minimised.proven { "" } else { "?" }
                    ),
                    c.moore_states,
                    c.bits(),
                    c.levels,
                    r.fidelity,
                    if r.found_minimum() { "found" } else { "no" },
                );
            }
            t
        })
        .collect()
}

/// The recording's summary: settings, the tables, the verdicts, how to read them.
pub fn markdown(
    scenario: &Scenario,
    cfg: &TasksConfig,
    tables: &[String],
    verdicts: &[String],
    elapsed: Duration,
) -> String {
    let mut md = crate::run::summary::header(
        scenario,
        &format!("task {}", cfg.task.label()),
        verdicts,
        "(no figure) the penalty should leave a memory just large enough for the task",
    );
    let _ = writeln!(
        md,
        "`carried`: states of the minimised machine over the quantised memory carried into a step (a Mealy machine; `?`: the search hit its budget, not proven minimal); `moore`: distinct quantised memories reached (they also hold the current observation); `levels`: per unit, of the reading the machine was built on (3: the signs past the threshold; 5, 9, 17: finer, where the coarser one's machine did not act as the network on every step of the suite and this one does); `minimum`: solved on >= 99 % of the suite, the known number of carried states, fidelity >= 0.99.\n"
    );
    for t in tables {
        let _ = writeln!(md, "```\n{t}```\n");
    }
    let _ = writeln!(md, "training took {:.2} s", elapsed.as_secs_f64());
    md
}

/// One line per method, e.g. `AMR-PG on tmaze-10: known minimum (2 carried states) found
/// in 7/10 seeds; solved in 9/10; ...`.
pub fn verdicts(scenario: &Scenario, cfg: &TasksConfig, outcomes: &[JobOutcome]) -> Vec<String> {
    scenario
        .train
        .methods
        .iter()
        .map(|&m| verdict(m, cfg, &of_method(outcomes, m)))
        .collect()
}

fn verdict(method: Method, cfg: &TasksConfig, runs: &[&JobOutcome]) -> String {
    let n = runs.len();
    let found = runs.iter().filter(|r| r.found_minimum()).count();
    let solved = runs.iter().filter(|r| r.success >= 0.99).count();
    let states: Vec<usize> = runs.iter().map(|r| r.carried.minimised.count).collect();
    let dims: f64 = runs.iter().map(|r| r.live_units.len() as f64).sum::<f64>() / n.max(1) as f64;
    format!(
        "{} on {}: known minimum ({} carried states) found in {found}/{n} seeds; solved in {solved}/{n}; carried states {}-{}; mean effective dimension {dims:.1}",
        method.label(),
        cfg.task.label(),
        cfg.task.minimal_states(),
        states.iter().min().unwrap_or(&0),
        states.iter().max().unwrap_or(&0),
    )
}
