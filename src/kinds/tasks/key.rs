//! The tasks kind's part of the training key: the task and its difficulty, as
//! `[tasks]` spells them (the evaluation never shapes training).

use crate::scenario::{Method, Scenario, TasksConfig};
use crate::train::key;

/// Everything that decides what a task job's training produces for `method`.
pub fn training_key(scenario: &Scenario, cfg: &TasksConfig, method: Method) -> String {
    let TasksConfig {
        task,
        // Read after training: which episodes, how the memory is quantised.
        evaluate: _,
    } = cfg;
    key::training_key(scenario, method, "tasks", |k| {
        k.set("tasks.task", task.name());
        if let Some((name, value)) = task.difficulty() {
            k.set(&format!("tasks.{name}"), value as i64);
        }
    })
}
