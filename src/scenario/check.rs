//! Validation: from the file as written ([`RawScenario`]) to the typed [`Scenario`],
//! every default filled from [`Defaults`] and every value checked, with a message that
//! names the file, the key and what is allowed.

use super::raw::{RawAnalysis, RawRecord, RawScenario, RawTrain};
use super::{
    AnalysisConfig, EnvConfig, FirstMemory, Method, Mode, RecordConfig, Scenario, Seeds,
    TrainConfig,
};
use crate::error::{Error, Result};
use crate::policy::Truncation;
use std::path::{Path, PathBuf};

/// Every default of the schema. The keys shared by both environments take the
/// paper's appendix values per environment; the rest are the same for both.
pub(in crate::scenario) struct Defaults {
    pub(super) memory_dim: usize,
    epochs: usize,
    rollouts: usize,
    learning_rate: f64,
    lambda: f64,
    saliency_every: usize,
    sample_every: usize,
    checkpoint_every: usize,
    save_checkpoints: bool,
}

impl Defaults {
    const GRID: Defaults = Defaults {
        memory_dim: 10,
        epochs: 300,
        rollouts: 100,
        learning_rate: 0.1,
        lambda: 0.1,
        saliency_every: 10,
        sample_every: 10,
        // A grid job takes a fraction of a second: nothing to resume or reload,
        // unless a scenario asks for it.
        checkpoint_every: 0,
        save_checkpoints: false,
    };
    const MAZE: Defaults = Defaults {
        memory_dim: 300,
        epochs: 3000,
        rollouts: 250,
        learning_rate: 1e-4,
        lambda: 0.5,
        saliency_every: 50,
        sample_every: 100,
        checkpoint_every: 100,
        save_checkpoints: true,
    };
    /// The paper's section 5.3 and its appendix.
    const VISION: Defaults = Defaults {
        memory_dim: 100,
        epochs: 6000,
        rollouts: 3,
        learning_rate: 1e-4,
        lambda: 0.5,
        saliency_every: 100,
        sample_every: 100,
        checkpoint_every: 100,
        save_checkpoints: true,
    };
    /// The known-answer tasks: small networks, seconds per job, saved so that a
    /// run's analysis can be read again without training.
    const TASKS: Defaults = Defaults {
        memory_dim: 16,
        epochs: 1000,
        rollouts: 64,
        learning_rate: 0.01,
        lambda: 0.01,
        saliency_every: 50,
        sample_every: 50,
        checkpoint_every: 100,
        save_checkpoints: true,
    };
    /// The paper's CNN: 32 / 64 / 64 filters, kernels 8 / 4 / 3, strides 4 / 2 / 2.
    pub(super) const CONVS: [[usize; 3]; 3] = [[32, 8, 4], [64, 4, 2], [64, 3, 2]];
    pub(super) const FEATURES: usize = 256;
    /// The authors' effective discount: 0.99 in the agent times 0.99 in the environment.
    const DISCOUNT: f64 = 0.9801;
    const MODE: Mode = Mode::Train;
    const SEEDS: u64 = 1;
    const FIRST_SEED: u64 = 0;
    const CHECKPOINTS: &'static str = "checkpoints";
    pub(super) const BETA: f64 = 100.0;
    const GRADIENT: Truncation = Truncation::Full;
    const METHODS: [Method; 2] = Method::ALL;
    const SALIENCY_CUTOFF: f64 = 100.0;
    const SAMPLE_ROLLOUTS: usize = 8;
    const EPISODES: usize = 3;
}

/// Checks one file's values; every message names `path`.
pub(super) struct Checker<'a> {
    pub(super) path: &'a Path,
}

impl Checker<'_> {
    pub(super) fn fail<T>(&self, key: &str, message: impl Into<String>) -> Result<T> {
        Err(Error::Invalid {
            path: self.path.to_owned(),
            key: key.to_owned(),
            message: message.into(),
        })
    }

    pub(super) fn positive(&self, key: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            self.fail(key, format!("must be a finite number > 0, got {v}"))
        }
    }

    pub(super) fn non_negative(&self, key: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            self.fail(key, format!("must be a finite number >= 0, got {v}"))
        }
    }

    pub(super) fn at_least(&self, key: &str, v: usize, min: usize) -> Result<usize> {
        if v >= min {
            Ok(v)
        } else {
            self.fail(key, format!("must be an integer >= {min}, got {v}"))
        }
    }

    /// The whole file: environment first (its kind picks the defaults), then the
    /// sections that depend on it.
    pub(super) fn scenario(&self, raw: RawScenario) -> Result<Scenario> {
        if raw.name.trim().is_empty() {
            return self.fail("name", "must not be empty");
        }
        let given = [
            raw.grid.is_some(),
            raw.maze.is_some(),
            raw.vision.is_some(),
            raw.tasks.is_some(),
        ];
        if given.iter().filter(|&&g| g).count() > 1 {
            let names: Vec<String> = super::SECTIONS
                .into_iter()
                .zip(given)
                .filter(|&(_, g)| g)
                .map(|(n, _)| format!("[{n}]"))
                .collect();
            return self.fail(
                "grid",
                format!("give one environment section, not {}", names.join(" and ")),
            );
        }
        let (env, d) = match (raw.grid, raw.maze, raw.vision, raw.tasks) {
            (Some(g), ..) => (EnvConfig::Grid(self.grid(g)?), Defaults::GRID),
            (_, Some(m), ..) => (EnvConfig::Maze(self.maze(m)?), Defaults::MAZE),
            (_, _, Some(v), _) => (EnvConfig::Vision(self.vision(v)?), Defaults::VISION),
            (.., Some(t)) => (EnvConfig::Tasks(self.tasks(t)?), Defaults::TASKS),
            (None, None, None, None) => return self.fail(
                "grid",
                "an environment section is required; allowed: [grid], [maze], [vision], [tasks]",
            ),
        };
        let count = raw.seeds.unwrap_or(Defaults::SEEDS) as usize;
        let seeds = Seeds {
            start: raw.first_seed.unwrap_or(Defaults::FIRST_SEED),
            count: self.at_least("seeds", count, 1)? as u64,
        };
        let record = self.record(raw.record, &raw.name, &d)?;
        let train = self.train(raw.train, &d, &env)?;
        let mode = raw.mode.unwrap_or(Defaults::MODE);
        if mode == Mode::Evaluate && !train.save_checkpoints {
            return self.fail(
                "train.save_checkpoints",
                "an evaluation-only scenario reads its policies from checkpoints: it must be true",
            );
        }
        Ok(Scenario {
            policy: self.policy(raw.policy, &env, &d)?,
            train,
            analysis: self.analysis(raw.analysis)?,
            record,
            name: raw.name,
            description: raw.description,
            source: self.path.to_owned(),
            seeds,
            mode,
            checkpoints: raw
                .checkpoints
                .unwrap_or_else(|| PathBuf::from(Defaults::CHECKPOINTS)),
            base: None,
            env,
            notices: Vec::new(),
        })
    }

    fn train(&self, t: RawTrain, d: &Defaults, env: &EnvConfig) -> Result<TrainConfig> {
        let gradient = t.gradient.unwrap_or(Defaults::GRADIENT);
        let update_first_memory = t.update_first_memory.unwrap_or(FirstMemory::Rollout);
        if update_first_memory == FirstMemory::Zero {
            if !matches!(env, EnvConfig::Grid(_)) {
                return self.fail(
                    "train.update_first_memory",
                    "the maze's and the vision rollouts already start from a zero memory; the key is for [grid]",
                );
            }
            if gradient != Truncation::OneStep {
                return self.fail(
                    "train.update_first_memory",
                    "\"zero\" needs train.gradient = \"one-step\": with full BPTT, step 1's recorded memory no longer comes from the step 0 the gradient flows into",
                );
            }
        }
        let save_checkpoints = t.save_checkpoints.unwrap_or(d.save_checkpoints);
        if t.checkpoint_every.is_some_and(|n| n > 0) && !save_checkpoints {
            return self.fail(
                "train.checkpoint_every",
                "progress is saved beside the checkpoints: it needs train.save_checkpoints = true",
            );
        }
        let methods = t.methods.unwrap_or_else(|| Defaults::METHODS.to_vec());
        if methods.is_empty() {
            return self.fail("train.methods", "must name at least one of \"pg\", \"amr\"");
        }
        let mut sorted = methods.clone();
        sorted.sort();
        sorted.dedup();
        if sorted.len() != methods.len() {
            return self.fail("train.methods", "names a method twice");
        }
        let returns = t.returns.unwrap_or(super::ReturnsKind::Trajectory);
        if t.discount.is_some() && returns != super::ReturnsKind::Discounted {
            return self.fail(
                "train.discount",
                "discounts the per-step returns: it needs train.returns = \"discounted\"",
            );
        }
        let learner = t.learner.unwrap_or_default();
        let rollouts = self.at_least("train.rollouts", t.rollouts.unwrap_or(d.rollouts), 2)?;
        let ppo = self.ppo(learner, t.ppo, rollouts)?;
        if ppo.is_some() {
            if matches!(env, EnvConfig::Vision(_)) {
                return self.fail(
                    "train.learner",
                    "\"ppo\" is not supported on [vision] yet (its value output needs a network without an encoder); allowed there: \"reinforce\"",
                );
            }
            // What only REINFORCE's update reads.
            for (key, given) in [
                ("train.returns", t.returns.is_some()),
                ("train.logprob_after_end", t.logprob_after_end.is_some()),
                ("train.update_first_memory", t.update_first_memory.is_some()),
            ] {
                if given {
                    return self.fail(key, "is a setting of train.learner = \"reinforce\"; PPO weighs each step by GAE (train.ppo.gamma, gae_lambda)");
                }
            }
        }
        let discount = t.discount.unwrap_or(Defaults::DISCOUNT);
        if !(discount > 0.0 && discount <= 1.0) {
            return self.fail(
                "train.discount",
                format!("must be in (0, 1], got {discount}"),
            );
        }
        Ok(TrainConfig {
            returns,
            discount,
            epochs: self.at_least("train.epochs", t.epochs.unwrap_or(d.epochs), 1)?,
            // The baseline divides by the standard deviation over rollouts: it needs two.
            rollouts,
            ppo,
            learning_rate: self.positive(
                "train.learning_rate",
                t.learning_rate.unwrap_or(d.learning_rate),
            )?,
            lambda: self.non_negative("train.lambda", t.lambda.unwrap_or(d.lambda))?,
            gradient,
            methods,
            checkpoint_every: if save_checkpoints {
                t.checkpoint_every.unwrap_or(d.checkpoint_every)
            } else {
                0
            },
            save_checkpoints,
            logprob_after_end: t.logprob_after_end.unwrap_or(false),
            update_first_memory,
            penalty: t.penalty.unwrap_or(super::Penalty::Subgradient),
            group_weight: t.group_weight.unwrap_or_default(),
        })
    }

    fn analysis(&self, a: RawAnalysis) -> Result<AnalysisConfig> {
        let cutoff = a.saliency_cutoff.unwrap_or(Defaults::SALIENCY_CUTOFF);
        if !(cutoff.is_finite() && cutoff > 1.0) {
            return self.fail(
                "analysis.saliency_cutoff",
                format!("must be a finite number > 1, got {cutoff}"),
            );
        }
        Ok(AnalysisConfig {
            saliency_cutoff: cutoff,
        })
    }

    fn record(&self, r: RawRecord, name: &str, d: &Defaults) -> Result<RecordConfig> {
        let record = RecordConfig {
            path: r
                .path
                .unwrap_or_else(|| PathBuf::from(format!("recordings/{name}.rrd"))),
            saliency_every: self.at_least(
                "record.saliency_every",
                r.saliency_every.unwrap_or(d.saliency_every),
                1,
            )?,
            sample_every: self.at_least(
                "record.sample_every",
                r.sample_every.unwrap_or(d.sample_every),
                1,
            )?,
            sample_rollouts: r.sample_rollouts.unwrap_or(Defaults::SAMPLE_ROLLOUTS),
            episodes: r.episodes.unwrap_or(Defaults::EPISODES),
            recording_id: None,
        };
        if record.path.extension().and_then(|e| e.to_str()) != Some("rrd") {
            return self.fail(
                "record.path",
                format!("must end in .rrd, got {}", record.path.display()),
            );
        }
        Ok(record)
    }
}
