//! Validation of the tasks section: each task's difficulty in its supported range, the
//! keys of other tasks refused, the evaluation's defaults.

use super::raw::{RawTasks, TaskName};
use super::{Task, TasksConfig, TasksEvaluate};
use crate::error::Result;
use crate::scenario::check::{Checker, Defaults};
use std::ops::RangeInclusive;

impl Defaults {
    /// The T-maze lengths supported: a horizon of 2 L + 10 steps stays a short tape.
    const TMAZE_LENGTHS: RangeInclusive<usize> = 1..=200;
    /// Repeat-previous delays: 4^d carried states, 256 at most.
    const DELAYS: RangeInclusive<usize> = 1..=4;
    const MODULI: RangeInclusive<usize> = 2..=8;
    const TASK_EPISODES: usize = 200;
    const TASK_SEED: u64 = 1_000_000;
    const THRESHOLD: f32 = 0.5;
    const BUDGET: usize = 200_000;
}

impl Checker<'_> {
    pub(in crate::scenario) fn tasks(&self, t: RawTasks) -> Result<TasksConfig> {
        let name = match t.task {
            TaskName::Tmaze => "tmaze",
            TaskName::RepeatPrevious => "repeat-previous",
            TaskName::RepeatFirst => "repeat-first",
            TaskName::Parity => "parity",
            TaskName::Count => "count",
        };
        let wants = |key: &str| match key {
            "length" => t.task == TaskName::Tmaze,
            "delay" => t.task == TaskName::RepeatPrevious,
            _ => t.task == TaskName::Count,
        };
        for (key, given) in [
            ("length", t.length.is_some()),
            ("delay", t.delay.is_some()),
            ("modulo", t.modulo.is_some()),
        ] {
            if given && !wants(key) {
                let owner = match key {
                    "length" => "tmaze",
                    "delay" => "repeat-previous",
                    _ => "count",
                };
                return self.fail(
                    &format!("tasks.{key}"),
                    format!("is a key of task = \"{owner}\", not of task = \"{name}\""),
                );
            }
        }
        let within = |key: &str, v: Option<usize>, range: RangeInclusive<usize>| -> Result<usize> {
            let key = format!("tasks.{key}");
            match v {
                None => self.fail(
                    &key,
                    format!(
                        "task = \"{name}\" needs it: an integer in {}..={}",
                        range.start(),
                        range.end()
                    ),
                ),
                Some(v) if range.contains(&v) => Ok(v),
                Some(v) => self.fail(
                    &key,
                    format!(
                        "must be an integer in {}..={}, got {v}",
                        range.start(),
                        range.end()
                    ),
                ),
            }
        };
        let task = match t.task {
            TaskName::Tmaze => Task::TMaze {
                length: within("length", t.length, Defaults::TMAZE_LENGTHS)?,
            },
            TaskName::RepeatPrevious => Task::RepeatPrevious {
                delay: within("delay", t.delay, Defaults::DELAYS)?,
            },
            TaskName::RepeatFirst => Task::RepeatFirst,
            TaskName::Parity => Task::Parity,
            TaskName::Count => Task::Count {
                modulo: within("modulo", t.modulo, Defaults::MODULI)?,
            },
        };
        let e = t.evaluate;
        let threshold = e.threshold.unwrap_or(Defaults::THRESHOLD);
        if !(threshold > 0.0 && threshold < 1.0) {
            return self.fail(
                "tasks.evaluate.threshold",
                format!("must be in (0, 1) (a tanh unit's level), got {threshold}"),
            );
        }
        Ok(TasksConfig {
            task,
            evaluate: TasksEvaluate {
                episodes: self.at_least(
                    "tasks.evaluate.episodes",
                    e.episodes.unwrap_or(Defaults::TASK_EPISODES),
                    1,
                )?,
                fresh_episodes: self.at_least(
                    "tasks.evaluate.fresh_episodes",
                    e.fresh_episodes.unwrap_or(Defaults::TASK_EPISODES),
                    1,
                )?,
                seed: e.seed.unwrap_or(Defaults::TASK_SEED),
                threshold,
                budget: self.at_least(
                    "tasks.evaluate.budget",
                    e.budget.unwrap_or(Defaults::BUDGET),
                    1,
                )?,
            },
        })
    }
}
