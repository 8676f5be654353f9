//! `[train.ppo]` as written (unknown keys rejected).

use serde::Deserialize;

/// `[train.ppo]` as written.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawPpo {
    pub(super) gamma: Option<f64>,
    pub(super) gae_lambda: Option<f64>,
    pub(super) clip: Option<f64>,
    pub(super) clip_value: Option<bool>,
    pub(super) entropy: Option<f64>,
    pub(super) value: Option<f64>,
    pub(super) max_grad_norm: Option<f64>,
    pub(super) update_epochs: Option<usize>,
    pub(super) minibatches: Option<usize>,
    pub(super) anneal_lr: Option<bool>,
    pub(super) normalise_advantages: Option<bool>,
    pub(super) adam_epsilon: Option<f64>,
}
