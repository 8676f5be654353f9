//! `[train] learner = "ppo"` and its `[train.ppo]` settings: typed, as written, checked.
//! Every default is cleanrl's `ppo_atari_lstm.py`'s where it transfers (docs/keys.md).

use super::check::Checker;
use crate::error::Result;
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

/// `[train.ppo]` as written.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPpo {
    gamma: Option<f64>,
    gae_lambda: Option<f64>,
    clip: Option<f64>,
    clip_value: Option<bool>,
    entropy: Option<f64>,
    value: Option<f64>,
    max_grad_norm: Option<f64>,
    update_epochs: Option<usize>,
    minibatches: Option<usize>,
    anneal_lr: Option<bool>,
    normalise_advantages: Option<bool>,
    adam_epsilon: Option<f64>,
}

impl Checker<'_> {
    /// The PPO settings of a file whose `[train] learner` is `learner`, refusing a
    /// `[train.ppo]` table under REINFORCE and a batch the minibatches do not divide.
    pub(super) fn ppo(
        &self,
        learner: LearnerName,
        raw: Option<RawPpo>,
        rollouts: usize,
    ) -> Result<Option<PpoConfig>> {
        if learner == LearnerName::Reinforce {
            if raw.is_some() {
                return self.fail(
                    "train.ppo",
                    "is for train.learner = \"ppo\" (the learner is \"reinforce\")",
                );
            }
            return Ok(None);
        }
        let r = raw.unwrap_or_default();
        let d = PpoConfig::default();
        let unit = |key: &str, v: Option<f64>, default: f64| -> Result<f64> {
            let v = v.unwrap_or(default);
            if (0.0..=1.0).contains(&v) {
                Ok(v)
            } else {
                self.fail(key, format!("must be in [0, 1], got {v}"))
            }
        };
        let minibatches = self.at_least(
            "train.ppo.minibatches",
            r.minibatches.unwrap_or(d.minibatches),
            1,
        )?;
        if !rollouts.is_multiple_of(minibatches) {
            return self.fail(
                "train.ppo.minibatches",
                format!("must divide train.rollouts ({rollouts}) into whole episodes, got {minibatches}"),
            );
        }
        Ok(Some(PpoConfig {
            gamma: unit("train.ppo.gamma", r.gamma, d.gamma)?,
            gae_lambda: unit("train.ppo.gae_lambda", r.gae_lambda, d.gae_lambda)?,
            clip: self.positive("train.ppo.clip", r.clip.unwrap_or(d.clip))?,
            clip_value: r.clip_value.unwrap_or(d.clip_value),
            entropy: self.non_negative("train.ppo.entropy", r.entropy.unwrap_or(d.entropy))?,
            value: self.non_negative("train.ppo.value", r.value.unwrap_or(d.value))?,
            max_grad_norm: self.positive(
                "train.ppo.max_grad_norm",
                r.max_grad_norm.unwrap_or(d.max_grad_norm),
            )?,
            update_epochs: self.at_least(
                "train.ppo.update_epochs",
                r.update_epochs.unwrap_or(d.update_epochs),
                1,
            )?,
            minibatches,
            anneal_lr: r.anneal_lr.unwrap_or(d.anneal_lr),
            normalise_advantages: r.normalise_advantages.unwrap_or(d.normalise_advantages),
            adam_epsilon: self.positive(
                "train.ppo.adam_epsilon",
                r.adam_epsilon.unwrap_or(d.adam_epsilon),
            )?,
        }))
    }
}
