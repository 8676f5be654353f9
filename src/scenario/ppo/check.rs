//! Validation of `[train.ppo]`: its ranges and defaults, refused under REINFORCE.

use super::raw::RawPpo;
use super::{LearnerName, PpoConfig};
use crate::error::Result;
use crate::scenario::check::Checker;

impl Checker<'_> {
    /// The PPO settings of a file whose `[train] learner` is `learner`, refusing a
    /// `[train.ppo]` table under REINFORCE and a batch the minibatches do not divide.
    pub(in crate::scenario) fn ppo(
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
