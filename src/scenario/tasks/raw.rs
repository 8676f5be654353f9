//! The tasks section as written (unknown keys rejected).

use serde::Deserialize;

/// `[tasks] task`: which task (its difficulty is a key of its own).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(in crate::scenario) enum TaskName {
    Tmaze,
    RepeatPrevious,
    RepeatFirst,
    Parity,
    Count,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawTasks {
    pub(in crate::scenario) task: TaskName,
    pub(in crate::scenario) length: Option<usize>,
    pub(in crate::scenario) delay: Option<usize>,
    pub(in crate::scenario) modulo: Option<usize>,
    #[serde(default)]
    pub(in crate::scenario) evaluate: RawTasksEvaluate,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawTasksEvaluate {
    pub(in crate::scenario) episodes: Option<usize>,
    pub(in crate::scenario) fresh_episodes: Option<usize>,
    pub(in crate::scenario) seed: Option<u64>,
    pub(in crate::scenario) threshold: Option<f32>,
    pub(in crate::scenario) budget: Option<usize>,
}
