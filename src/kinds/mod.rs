//! Scenario kinds: one folder each (its driver, outcome, report and recording), all
//! behind [`Kind`] and listed once in [`KINDS`]. What every kind shares (the job
//! driver, checkpoints, resume, the training loop) is in [`crate::train::job`] and
//! [`crate::run`]; a kind brings its world, network, evaluation and recording.

pub mod grid;
pub mod maze;
pub mod vision;

use crate::error::Result;
use crate::run::{RunOptions, RunSummary};
use crate::scenario::{EnvConfig, Method, Scenario};

/// A kind of scenario: the section of a scenario file that selects it, and how it
/// runs a validated scenario end to end.
pub trait Kind: Sync {
    /// The scenario file's section that selects this kind (`grid` for `[grid]`).
    fn section(&self) -> &'static str;
    /// One line on what it is (the paper's example it reproduces).
    fn about(&self) -> &'static str;
    /// Whether `env` is this kind's section.
    fn owns(&self, env: &EnvConfig) -> bool {
        env.section() == self.section()
    }
    /// Trains (or loads), evaluates, reports and records a scenario of this kind.
    fn run(&self, scenario: &Scenario, options: &RunOptions) -> Result<RunSummary>;
    /// The text whose hash names the checkpoint folder of `method`'s jobs.
    fn training_key(&self, scenario: &Scenario, method: Method) -> String;
    /// The key the same jobs had before the canonical one, under which checkpoints
    /// saved then are found ([`crate::train::rekey`]).
    fn legacy_key(&self, scenario: &Scenario, method: Method) -> String;
}

/// Every kind, in the order `amr list` and messages name them.
pub static KINDS: [&dyn Kind; 3] = [&grid::Grid, &maze::Maze, &vision::Vision];

/// The kind of a validated scenario.
pub fn of(scenario: &Scenario) -> &'static dyn Kind {
    KINDS
        .iter()
        .copied()
        .find(|k| k.owns(&scenario.env))
        .expect("every environment section belongs to a registered kind")
}

/// The training key of `method`'s jobs in a validated scenario.
pub fn training_key(scenario: &Scenario, method: Method) -> String {
    of(scenario).training_key(scenario, method)
}

/// The legacy training key of `method`'s jobs in a validated scenario.
pub fn legacy_key(scenario: &Scenario, method: Method) -> String {
    of(scenario).legacy_key(scenario, method)
}

/// Moves the checkpoints of the scenario's jobs saved under their legacy key to their
/// canonical folder; what moved, one entry per file.
pub fn rekey(scenario: &Scenario) -> Result<Vec<crate::train::rekey::Moved>> {
    let Some(dir) = scenario.saved_checkpoints() else {
        return Ok(Vec::new());
    };
    let kind = of(scenario);
    let mut moved = Vec::new();
    for &method in &scenario.train.methods {
        let (legacy, canonical) = (
            kind.legacy_key(scenario, method),
            kind.training_key(scenario, method),
        );
        for seed in scenario.seeds.iter() {
            moved.extend(crate::train::rekey::rekey(
                dir, &legacy, &canonical, method, seed,
            )?);
        }
    }
    Ok(moved)
}

/// What a run would only find out at the end, checked before any work: where the
/// recording and the checkpoints go.
fn preflight(scenario: &Scenario) -> Result<()> {
    let invalid = |key: &str, message: String| crate::error::Error::Invalid {
        path: scenario.source.clone(),
        key: key.into(),
        message,
    };
    crate::run::writable_file(&scenario.record.path).map_err(|m| invalid("record.path", m))?;
    if let Some(dir) = scenario.saved_checkpoints() {
        crate::run::writable_dir(dir).map_err(|m| invalid("checkpoints", m))?;
    }
    Ok(())
}

/// Runs a validated scenario end to end.
pub fn run_scenario(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    preflight(scenario)?;
    if !options.quiet() {
        for n in &scenario.notices {
            eprintln!("notice: {n}");
        }
    }
    if !options.retrain {
        for m in rekey(scenario)? {
            if !options.quiet() {
                eprintln!(
                    "{}: saved under its earlier training key, moved to {}",
                    m.from.display(),
                    m.to.display()
                );
            }
        }
    }
    of(scenario).run(scenario, options)
}
