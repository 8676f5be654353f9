//! The grid kind's part of the training key: the whole `[grid]` section.

use crate::scenario::{GridConfig, Method, Scenario};
use crate::train::key;

/// Everything that decides what a grid job's training produces for `method`.
pub fn training_key(scenario: &Scenario, grid: &GridConfig, method: Method) -> String {
    key::training_key(scenario, method, "grid", |k| k.section("grid", grid))
}
