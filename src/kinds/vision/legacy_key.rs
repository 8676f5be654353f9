//! The vision training key as it was before the canonical one (`crate::train::key`):
//! checkpoints saved then are named by its hash, and a run (or `amr rekey`) finds them
//! through it and moves them to their canonical folder. Frozen: nothing new goes here.
//!
//! As it was described then: the vision training key: the text whose hash names a
//! vision job's checkpoint folder. It is one serialisation of every setting training
//! reads (the vision section without its suites, the network, Algorithm 1's settings
//! for the method, the snapshot and sampling settings), in the `Debug` form of the
//! typed scenario.

use crate::scenario::{Method, Scenario, VisionConfig};
use crate::train::job::learner_config;

/// Everything that decides what a vision job's training produces for `method`.
pub fn training_key(scenario: &Scenario, cfg: &VisionConfig, method: Method) -> String {
    let trains = VisionConfig {
        // Suites only evaluate.
        suites: Vec::new(),
        ..cfg.clone()
    };
    let t = &scenario.train;
    let r = &scenario.record;
    format!(
        "amr vision training v1\n{trains:#?}\n{:#?}\nepochs = {}\nrollouts = {}\nlearner = {:#?}\nsaliency_every = {}\nsaliency_cutoff = {:?}\nsample_every = {}\nsample_rollouts = {}",
        scenario.policy,
        t.epochs,
        t.rollouts,
        learner_config(t, method),
        r.saliency_every,
        scenario.analysis.saliency_cutoff,
        r.sample_every,
        r.sample_rollouts,
    )
}
