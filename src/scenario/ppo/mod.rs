//! `[train] learner = "ppo"` and its `[train.ppo]` settings: typed here, as written in
//! raw.rs, checked in check.rs. Every default is cleanrl's `ppo_atari_lstm.py`'s where it
//! transfers (docs/keys.md).

mod check;
mod raw;

pub(super) use raw::RawPpo;
use serde::Deserialize;

/// Which algorithm trains the policy (`[train] learner`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LearnerName {
    /// REINFORCE with the penalty: the paper's Algorithm 1.
    #[default]
    Reinforce,
    /// PPO with a value output read from the memory, and the penalty.
    Ppo,
}

/// PPO's settings (`[train.ppo]`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PpoConfig {
    /// Discount gamma of the rewards (negative step costs).
    pub gamma: f64,
    /// GAE's lambda.
    pub gae_lambda: f64,
    /// The surrogate's clip epsilon.
    pub clip: f64,
    /// Whether the value loss is clipped around the old values by `clip`.
    pub clip_value: bool,
    /// Weight of the entropy bonus.
    pub entropy: f64,
    /// Weight of the value loss.
    pub value: f64,
    /// The gradient's Euclidean norm is cut to this before Adam's step.
    pub max_grad_norm: f64,
    /// Passes over the batch per epoch.
    pub update_epochs: usize,
    /// Minibatches of whole episodes per pass.
    pub minibatches: usize,
    /// The learning rate falls linearly to 0 over the job's epochs.
    pub anneal_lr: bool,
    /// Advantages normalised within each minibatch.
    pub normalise_advantages: bool,
    /// Adam's epsilon.
    pub adam_epsilon: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            gamma: 0.99,
            gae_lambda: 0.95,
            clip: 0.1,
            clip_value: true,
            entropy: 0.01,
            value: 0.5,
            max_grad_norm: 0.5,
            update_epochs: 4,
            minibatches: 4,
            anneal_lr: true,
            normalise_advantages: true,
            adam_epsilon: 1e-5,
        }
    }
}
