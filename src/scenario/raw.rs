//! The scenario file as written: every key optional where a default exists, unknown
//! keys rejected by serde (its message names the key and the allowed ones).

use super::maze::RawMaze;
use super::{FirstMemory, Method, Mode, Penalty};
use crate::policy::Truncation;
use serde::Deserialize;
use std::path::PathBuf;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) name: String,
    pub(super) description: String,
    #[serde(default)]
    pub(super) mode: Option<Mode>,
    #[serde(default)]
    pub(super) checkpoints: Option<PathBuf>,
    #[serde(default)]
    pub(super) maze: Option<RawMaze>,
    #[serde(default)]
    pub(super) seeds: Option<u64>,
    #[serde(default)]
    pub(super) first_seed: Option<u64>,
    #[serde(default)]
    pub(super) grid: Option<super::grid::RawGrid>,
    #[serde(default)]
    pub(super) vision: Option<super::vision::RawVision>,
    #[serde(default)]
    pub(super) tasks: Option<super::tasks::RawTasks>,
    #[serde(default)]
    pub(super) policy: RawPolicy,
    #[serde(default)]
    pub(super) train: RawTrain,
    #[serde(default)]
    pub(super) analysis: RawAnalysis,
    #[serde(default)]
    pub(super) record: RawRecord,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPolicy {
    pub(super) memory_dim: Option<usize>,
    pub(super) beta: Option<f64>,
    pub(super) hidden: Option<Vec<usize>>,
    pub(super) time_varying: Option<bool>,
    pub(super) encoder: Option<RawEncoder>,
    pub(super) readout: Option<Vec<usize>>,
    pub(super) init: Option<super::InitScheme>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEncoder {
    pub(super) convs: Option<Vec<[usize; 3]>>,
    pub(super) features: Option<usize>,
    pub(super) towers: Option<super::Towers>,
    pub(super) tower_features: Option<usize>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTrain {
    pub(super) epochs: Option<usize>,
    pub(super) rollouts: Option<usize>,
    pub(super) learning_rate: Option<f64>,
    pub(super) lambda: Option<f64>,
    pub(super) gradient: Option<Truncation>,
    pub(super) methods: Option<Vec<Method>>,
    pub(super) checkpoint_every: Option<usize>,
    pub(super) save_checkpoints: Option<bool>,
    pub(super) logprob_after_end: Option<bool>,
    pub(super) update_first_memory: Option<FirstMemory>,
    pub(super) penalty: Option<Penalty>,
    pub(super) group_weight: Option<super::GroupWeight>,
    pub(super) returns: Option<super::ReturnsKind>,
    pub(super) discount: Option<f64>,
    pub(super) learner: Option<super::LearnerName>,
    pub(super) ppo: Option<super::ppo::RawPpo>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAnalysis {
    pub(super) saliency_cutoff: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRecord {
    pub(super) path: Option<PathBuf>,
    pub(super) saliency_every: Option<usize>,
    pub(super) sample_every: Option<usize>,
    pub(super) sample_rollouts: Option<usize>,
    pub(super) episodes: Option<usize>,
}
