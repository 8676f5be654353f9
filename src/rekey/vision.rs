//! The vision training key as it was before the canonical one (`crate::train::key`):
//! checkpoints saved then are named by its hash, and `amr rekey` finds them through it
//! and moves them to their canonical folder. Frozen: nothing new goes here.
//!
//! As it was described then: the vision training key: the text whose hash names a
//! vision job's checkpoint folder. It is one serialisation of every setting training
//! reads (the vision section without its suites, the network, Algorithm 1's settings
//! for the method, the snapshot and sampling settings), in the `Debug` form the typed
//! scenario had then, which the mirrors below print so the live types may change.

use crate::scenario::{
    EncoderConfig, FirstMemory, InitScheme, Method, PolicyConfig, Scenario, Towers, VisionConfig,
    VisionHead,
};
use crate::train::group_lasso::GroupWeight;
use crate::train::job::learner_config;
use crate::train::LearnerConfig;
use std::fmt::{Debug, Formatter, Result};

/// Everything that decided what a vision job's training produced for `method`.
pub fn training_key(scenario: &Scenario, cfg: &VisionConfig, method: Method) -> String {
    let t = &scenario.train;
    let r = &scenario.record;
    format!(
        "amr vision training v1\n{:#?}\n{:#?}\nepochs = {}\nrollouts = {}\nlearner = {:#?}\nsaliency_every = {}\nsaliency_cutoff = {:?}\nsample_every = {}\nsample_rollouts = {}",
        Vision(cfg),
        Policy(&scenario.policy),
        t.epochs,
        t.rollouts,
        Learner(&learner_config(t, method)),
        r.saliency_every,
        scenario.analysis.saliency_cutoff,
        r.sample_every,
        r.sample_rollouts,
    )
}

/// The vision section as it printed then: the fields of that time, suites empty
/// (they only evaluate), none of what evaluation and pruning added later.
struct Vision<'a>(&'a VisionConfig);

impl Debug for Vision<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> Result {
        let c = self.0;
        f.debug_struct("VisionConfig")
            .field("apartment", &c.apartment)
            .field("camera", &c.camera)
            .field("goal", &c.goal)
            .field("goal_radius", &c.goal_radius)
            .field("robot_radius", &c.robot_radius)
            .field("horizon", &c.horizon)
            .field("origin", &c.origin)
            .field("start", &c.start)
            .field("drive", &c.drive)
            .field("reward", &c.reward)
            .field("head", &Head(&c.head))
            .field("field_cell", &c.field_cell)
            .field("suites", &[(); 0])
            .finish()
    }
}

/// The action head as it printed then: `squashed` only where it is set.
struct Head<'a>(&'a VisionHead);

impl Debug for Head<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> Result {
        let h = self.0;
        let mut d = f.debug_struct("VisionHead");
        d.field("mean_scale", &h.mean_scale)
            .field("min_variance", &h.min_variance)
            .field("tanh_mean", &h.tanh_mean)
            .field("initial_variance", &h.initial_variance);
        if let Some(range) = &h.squashed {
            d.field("squashed", range);
        }
        d.finish()
    }
}

/// `[policy]` as it printed then: `readout` and `init` only where they differ from
/// what every network had before them.
struct Policy<'a>(&'a PolicyConfig);

impl Debug for Policy<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> Result {
        let p = self.0;
        let mut d = f.debug_struct("PolicyConfig");
        d.field("memory_dim", &p.memory_dim)
            .field("beta", &p.beta)
            .field("hidden", &p.hidden)
            .field("time_varying", &p.time_varying)
            .field("encoder", &p.encoder.as_ref().map(Encoder));
        if !p.readout.is_empty() {
            d.field("readout", &p.readout);
        }
        if p.init != InitScheme::FanIn {
            d.field("init", &p.init);
        }
        d.finish()
    }
}

/// `[policy.encoder]` as it printed then: the towers only when there are two.
struct Encoder<'a>(&'a EncoderConfig);

impl Debug for Encoder<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> Result {
        let e = self.0;
        let mut d = f.debug_struct("EncoderConfig");
        d.field("convs", &e.convs).field("features", &e.features);
        if e.towers != Towers::One {
            d.field("towers", &e.towers)
                .field("tower_features", &e.tower_features);
        }
        d.finish()
    }
}

/// Algorithm 1's settings as they printed then, under the names of that time.
struct Learner<'a>(&'a LearnerConfig);

impl Debug for Learner<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> Result {
        let l = self.0;
        let mut s = f.debug_struct("LearnerConfig");
        s.field("learning_rate", &l.learning_rate)
            .field("lambda", &l.lambda)
            .field(
                "gradient",
                &format_args!("{}", super::gradient_name(l.gradient)),
            )
            .field("logprob_after_end", &l.logprob_after_end)
            .field(
                "zero_first_memory",
                &(l.update_first_memory == FirstMemory::Zero),
            )
            .field("penalty", &l.penalty);
        if l.group_weight != GroupWeight::default() {
            s.field("group_weight", &l.group_weight);
        }
        s.field("returns", &l.returns).finish()
    }
}
