//! The training key: one canonical text of every setting that decides what training
//! produces and what a checkpoint stores, whose hash names the checkpoint folder.
//!
//! It is TOML: one `section.key = value` line per setting, named as the scenario file
//! names it, every default filled in, the lines sorted, so the same effective settings
//! always give the same text however a file spells them (`training.txt` in the folder
//! is this text). The shared sections are written here and the kind's section by the
//! kind. The shared writers and the vision kind destructure the typed configuration
//! without `..`, so a field added to any of them does not compile until it is either
//! written or named as one that does not shape training; the maze and the grid
//! serialise their sections whole, so a field added there enters the key by itself.
//! `tests/keys.rs` reads every shipped scenario's key back as a scenario file and
//! finds the same settings.

use crate::scenario::{
    AnalysisConfig, EncoderConfig, Method, PolicyConfig, RecordConfig, ReturnsKind, Scenario,
    Towers, TrainConfig,
};
use crate::train::job::learner_config;
use serde::Serialize;
use std::collections::BTreeMap;

/// The first line of every key, before the kind: what made it and its format (bumped
/// when the text changes, or when the trainer's numerics change and every policy
/// should train anew).
pub const HEADER: &str = "# amr training key, format 3";

/// A training key being written: settings by their scenario-file names.
#[derive(Default)]
pub struct KeyText {
    lines: BTreeMap<String, String>,
}

impl KeyText {
    /// Sets `name` to `value`, in TOML.
    pub fn set(&mut self, name: &str, value: impl Serialize) {
        let value = toml::Value::try_from(value).expect("settings are TOML values");
        self.lines.insert(name.to_owned(), value.to_string());
    }

    /// Sets an `f32` setting by its shortest decimal (see [`shortest`]).
    pub fn set_f32(&mut self, name: &str, value: f32) {
        self.set(name, shortest(value));
    }

    /// Sets an `f32` array setting by its entries' shortest decimals.
    pub fn set_f32s(&mut self, name: &str, values: &[f32]) {
        self.set(
            name,
            values.iter().map(|&v| shortest(v)).collect::<Vec<_>>(),
        );
    }

    /// Sets every field of `section` under `prefix`, one line per leaf (tables inside
    /// arrays stay inline), by the field names serde gives them.
    pub fn section(&mut self, prefix: &str, section: impl Serialize) {
        let value = toml::Value::try_from(section).expect("sections are TOML tables");
        self.leaves(prefix, value);
    }

    /// Drops every setting under `prefix` (those of a part the job does not use).
    pub fn remove_under(&mut self, prefix: &str) {
        self.lines.retain(|name, _| !name.starts_with(prefix));
    }

    fn leaves(&mut self, prefix: &str, value: toml::Value) {
        match value {
            toml::Value::Table(table) => {
                for (k, v) in table {
                    self.leaves(&format!("{prefix}.{k}"), v);
                }
            }
            leaf => {
                self.lines.insert(prefix.to_owned(), leaf.to_string());
            }
        }
    }

    /// The key: a header naming the kind, then the settings in name order.
    pub fn finish(self, kind: &str) -> String {
        let mut text = format!("{HEADER}: {kind}\n");
        for (name, value) in self.lines {
            text += &format!("{name} = {value}\n");
        }
        text
    }
}

/// The `f64` a scenario file writes for an `f32` setting: its shortest decimal, which
/// reads back to the same `f32` (the `f32` widened would print 17 digits).
pub fn shortest(v: f32) -> f64 {
    format!("{v}").parse().expect("a float prints as a float")
}

/// The key of `method`'s jobs in `scenario`: the shared sections and the kind's own
/// (written by `kind_section`).
pub fn training_key(
    scenario: &Scenario,
    method: Method,
    kind: &str,
    kind_section: impl FnOnce(&mut KeyText),
) -> String {
    let Scenario {
        policy: p,
        train: t,
        record,
        analysis,
        // The kind's section: `kind_section`.
        env: _,
        // What is run, from where and where its output goes: none of it shapes
        // training (what evaluation and pruning do afterwards is in the kind's section).
        name: _,
        description: _,
        source: _,
        seeds: _,
        mode: _,
        checkpoints: _,
        base: _,
        notices: _,
    } = scenario;
    let mut key = KeyText::default();
    policy(&mut key, p);
    train(&mut key, t, method);
    let RecordConfig {
        saliency_every,
        // Where the recording goes and what it shows after training.
        path: _,
        episodes: _,
        recording_id: _,
        // Kinds that sample training rollouts write these.
        sample_every: _,
        sample_rollouts: _,
    } = record;
    key.set("record.saliency_every", saliency_every);
    let AnalysisConfig { saliency_cutoff } = analysis;
    // It shapes the stored effective-dimension curve.
    key.set("analysis.saliency_cutoff", saliency_cutoff);
    kind_section(&mut key);
    key.finish(kind)
}

/// `[record]`'s sampling of training rollouts, for the kinds whose checkpoints store them.
pub fn sampling(key: &mut KeyText, record: &RecordConfig) {
    key.set("record.sample_every", record.sample_every);
    key.set("record.sample_rollouts", record.sample_rollouts);
}

fn policy(key: &mut KeyText, p: &PolicyConfig) {
    let PolicyConfig {
        memory_dim,
        beta,
        hidden,
        time_varying,
        // The vision kind's own keys (refused elsewhere): [`encoder_and_readout`].
        encoder: _,
        readout: _,
        init: _,
    } = p;
    key.set("policy.memory_dim", memory_dim);
    key.set("policy.beta", beta);
    // The grid's cell has no hidden layers, and its files refuse the key.
    if !hidden.is_empty() {
        key.set("policy.hidden", hidden);
    }
    key.set("policy.time_varying", time_varying);
}

/// `[policy]`'s encoder, readout and initialisation, for the kind that has them.
pub fn encoder_and_readout(key: &mut KeyText, p: &PolicyConfig) {
    key.set("policy.readout", &p.readout);
    key.set("policy.init", p.init);
    if let Some(EncoderConfig {
        convs,
        features,
        towers,
        tower_features,
    }) = &p.encoder
    {
        key.set("policy.encoder.convs", convs);
        key.set("policy.encoder.features", features);
        key.set("policy.encoder.towers", towers);
        // One tower has no tower layer, and files refuse its width then.
        if *towers != Towers::One {
            key.set("policy.encoder.tower_features", tower_features);
        }
    }
}

fn train(key: &mut KeyText, t: &TrainConfig, method: Method) {
    let TrainConfig {
        epochs,
        rollouts,
        learning_rate,
        gradient,
        logprob_after_end,
        update_first_memory,
        penalty,
        returns,
        discount,
        ppo,
        // The method's effective values, below.
        lambda: _,
        group_weight: _,
        // Which jobs run, and how often they save: not what they learn.
        methods: _,
        checkpoint_every: _,
        save_checkpoints: _,
    } = t;
    let learner = learner_config(t, method);
    key.set("train.epochs", epochs);
    key.set("train.rollouts", rollouts);
    key.set("train.learning_rate", learning_rate);
    key.set("train.lambda", learner.lambda);
    key.set("train.group_weight", learner.group_weight);
    key.set("train.gradient", gradient);
    key.set("train.penalty", penalty);
    // REINFORCE's keys stay as they were; another learner writes its own lines instead
    // of the ones only REINFORCE reads (its files refuse those).
    if let Some(ppo) = ppo {
        key.set("train.learner", crate::scenario::LearnerName::Ppo);
        key.section("train.ppo", ppo);
        return;
    }
    key.set("train.logprob_after_end", logprob_after_end);
    key.set("train.update_first_memory", update_first_memory);
    key.set("train.returns", returns);
    if *returns == ReturnsKind::Discounted {
        key.set("train.discount", discount);
    }
}
