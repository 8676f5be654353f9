//! The grid training key as it was before the canonical one (`crate::train::key`):
//! checkpoints saved then are named by its hash, and `amr rekey` finds them
//! through it and moves them to their canonical folder. Frozen: nothing new goes here.
//!
//! As it was described then: the grid's training key: the text whose hash names a grid
//! job's checkpoint folder (when `train.save_checkpoints` keeps them). It lists every
//! setting that decides what training produces and what the checkpoint stores, under
//! the scenario keys' names, one `key = value` line each.

use crate::scenario::{GridConfig, Method, Scenario};
use crate::train::job::learner_config;

/// Everything that decides what a grid job's training produces for `method`.
pub fn training_key(scenario: &Scenario, grid: &GridConfig, method: Method) -> String {
    let (p, t) = (&scenario.policy, &scenario.train);
    let lines = [
        "amr grid training v1".to_owned(),
        format!("grid.rows = {}", grid.rows),
        format!("grid.cols = {}", grid.cols),
        format!("grid.start = {:?}", grid.start),
        format!("grid.goal = {:?}", grid.goal),
        format!("grid.horizon = {}", grid.horizon),
        format!("grid.obstacles = {:?}", grid.obstacles),
        format!("grid.border = {:?}", grid.border),
        format!("policy.memory_dim = {}", p.memory_dim),
        format!("policy.beta = {:?}", p.beta),
        format!("policy.time_varying = {}", p.time_varying),
        format!("train.epochs = {}", t.epochs),
        format!("train.rollouts = {}", t.rollouts),
        format!("train.learning_rate = {:?}", t.learning_rate),
        format!("train.lambda = {:?}", learner_config(t, method).lambda),
        format!("train.gradient = {}", t.gradient),
        format!("train.logprob_after_end = {}", t.logprob_after_end),
        format!("train.update_first_memory = {:?}", t.update_first_memory),
        format!("train.penalty = {:?}", t.penalty),
        format!("record.saliency_every = {}", scenario.record.saliency_every),
        format!(
            "analysis.saliency_cutoff = {:?}",
            scenario.analysis.saliency_cutoff
        ),
    ];
    let mut key = lines.join("\n");
    // Added after v1: a line only where it differs from the default, so older keys hold.
    if t.returns != crate::scenario::ReturnsKind::Trajectory {
        key += &format!(
            "\ntrain.returns = {:?}\ntrain.discount = {:?}",
            t.returns, t.discount
        );
    }
    let group_weight = learner_config(t, method).group_weight;
    if group_weight != Default::default() {
        key += &format!("\ntrain.group_weight = {group_weight:?}");
    }
    key
}
