//! Checkpoints saved before the canonical training key (format 3), read by `amr rekey`
//! alone: the key each kind's jobs had then, frozen in this folder (one file per kind
//! that existed then: [`grid`], [`maze`], [`vision`]), and the move of such files to
//! their canonical folder ([`files`]). No live type prints any of it: the frozen texts
//! are written here, on their own mirror types, so the live configuration can grow.
//! Every shipped checkpoint already holds its canonical key; a user's older local
//! checkpoints move once with `amr rekey SCENARIO`.

pub mod files;
mod grid;
mod maze;
mod vision;

pub use files::Moved;

use crate::error::Result;
use crate::scenario::{EnvConfig, Method, Scenario};

/// The key `method`'s jobs of a validated scenario had before the canonical one;
/// `None` for a kind that did not exist then (it has no older checkpoints).
pub fn legacy_key(scenario: &Scenario, method: Method) -> Option<String> {
    // Only the kinds of that time: a kind added since falls in the last arm.
    #[allow(unreachable_patterns)]
    match &scenario.env {
        EnvConfig::Grid(cfg) => Some(grid::training_key(scenario, cfg, method)),
        EnvConfig::Maze(cfg) => Some(maze::training_key(scenario, cfg, method)),
        EnvConfig::Vision(cfg) => Some(vision::training_key(scenario, cfg, method)),
        _ => None,
    }
}

/// The name the legacy keys printed for a gradient reach (`Debug` of its type's
/// former name).
fn gradient_name(gradient: crate::policy::Truncation) -> &'static str {
    match gradient {
        crate::policy::Truncation::Full => "FullBptt",
        crate::policy::Truncation::OneStep => "OneStep",
    }
}

/// The checkpoint folder (hash of the key) `method`'s jobs had under their legacy key.
pub fn legacy_folder(scenario: &Scenario, method: Method) -> Option<String> {
    legacy_key(scenario, method)
        .map(|key| format!("{:016x}", crate::train::checkpoint::stable_hash(&key)))
}

/// Moves the checkpoints of the scenario's jobs saved under their legacy key to their
/// canonical folder; what moved, one entry per file.
pub fn rekey(scenario: &Scenario) -> Result<Vec<Moved>> {
    let Some(dir) = scenario.saved_checkpoints() else {
        return Ok(Vec::new());
    };
    let mut moved = Vec::new();
    for &method in &scenario.train.methods {
        let Some(legacy) = legacy_key(scenario, method) else {
            continue;
        };
        let canonical = crate::kinds::training_key(scenario, method);
        for seed in scenario.seeds.iter() {
            moved.extend(files::rekey(dir, &legacy, &canonical, method, seed)?);
        }
    }
    Ok(moved)
}
