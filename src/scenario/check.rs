//! Validation: from the file as written ([`RawScenario`]) to the typed [`Scenario`],
//! every default filled from [`Defaults`] and every value checked, with a message that
//! names the file, the key and what is allowed.

use super::raw::{RawAnalysis, RawEvaluate, RawRecord, RawScenario, RawTrain};
use super::{
    AnalysisConfig, EnvConfig, EvalActions, EvaluateConfig, FirstMemory, Method, Mode,
    PathRuleKind, PruneConfig, PruneKeep, RecordConfig, Scenario, Seeds, TrainConfig,
};
use crate::error::{Error, Result};
use crate::policy::Truncation;
use std::path::{Path, PathBuf};

/// Every default of the schema. The keys shared by both environments take the
/// paper's appendix values per environment; the rest are the same for both.
pub(super) struct Defaults {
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
    const WALL_BAND: f64 = 1.2;
    const WALL_FRACTION: f64 = 0.5;
    const CORRIDOR: [f64; 4] = [-1.2, 1.4, 1.5, 8.5];
    const LEFT_WALL_X: f64 = -4.9;
    const TOP_WALL_Y: f64 = 9.9;
    const STRATEGY_WITHIN: f64 = 0.5;
    const SAMPLE_ROLLOUTS: usize = 8;
    const EPISODES: usize = 3;
    /// The memory search's default tolerance: one notion of "as good" for a smaller memory.
    const PRUNE_COST_TOLERANCE: f64 = 0.05;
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
        let given = [raw.grid.is_some(), raw.maze.is_some(), raw.vision.is_some()];
        if given.iter().filter(|&&g| g).count() > 1 {
            let names: Vec<&str> = ["[grid]", "[maze]", "[vision]"]
                .into_iter()
                .zip(given)
                .filter_map(|(n, g)| g.then_some(n))
                .collect();
            return self.fail(
                "grid",
                format!("give one environment section, not {}", names.join(" and ")),
            );
        }
        let (env, d) = match (raw.grid, raw.maze, raw.vision) {
            (Some(g), _, _) => (EnvConfig::Grid(self.grid(g)?), Defaults::GRID),
            (_, Some(m), _) => (EnvConfig::Maze(self.maze(m)?), Defaults::MAZE),
            (_, _, Some(v)) => (EnvConfig::Vision(self.vision(v)?), Defaults::VISION),
            (None, None, None) => {
                return self.fail(
                    "grid",
                    "an environment section is required; allowed: [grid], [maze], [vision]",
                )
            }
        };
        let suites = match &env {
            EnvConfig::Maze(m) => self.suites(m, raw.suites)?,
            _ if !raw.suites.is_empty() => {
                return self.fail(
                    "suites",
                    "[[suites]] are the maze's; a [vision] scenario lists [[vision.suites]]",
                )
            }
            _ => Vec::new(),
        };
        let count = raw.seeds.unwrap_or(Defaults::SEEDS) as usize;
        let seeds = Seeds {
            start: raw.first_seed.unwrap_or(Defaults::FIRST_SEED),
            count: self.at_least("seeds", count, 1)? as u64,
        };
        let record = self.record(raw.record, &raw.name, &d)?;
        if let Some(tab) = &record.first_tab {
            let names: Vec<&str> = suites.iter().map(|s| s.name.as_str()).collect();
            if !matches!(env, EnvConfig::Maze(_)) {
                return self.fail(
                    "record.first_tab",
                    "exists only for [maze] scenarios (a suite tab to open on); a [vision] recording opens on its testing suite",
                );
            }
            if !names.contains(&tab.as_str()) {
                return self.fail(
                    "record.first_tab",
                    format!(
                        "`{tab}` is not a suite of this scenario; allowed: {}",
                        names.join(", ")
                    ),
                );
            }
        }
        let evaluate = self.evaluate(raw.evaluate, &env)?;
        let prune = match (raw.prune, &env) {
            (None, _) => PruneConfig {
                enabled: false,
                methods: vec![Method::Amr],
                fine_tune_epochs: 0,
                keep: PruneKeep::Salient,
                cutoff: None,
                cost_tolerance: Defaults::PRUNE_COST_TOLERANCE,
            },
            (Some(_), EnvConfig::Grid(_)) => {
                return self.fail(
                    "prune",
                    "exists only for [maze] and [vision] scenarios: the grid's softmax memory gives a dead dimension a nonzero share, so removing it changes the policy",
                )
            }
            (Some(p), EnvConfig::Maze(_) | EnvConfig::Vision(_)) => PruneConfig {
                enabled: p.enabled.unwrap_or(true),
                methods: p.methods.unwrap_or_else(|| vec![Method::Amr]),
                fine_tune_epochs: p.fine_tune_epochs.unwrap_or(0),
                keep: p.keep.unwrap_or(PruneKeep::Salient),
                cutoff: match (p.cutoff, p.keep) {
                    (None, _) => None,
                    (Some(_), Some(PruneKeep::Nonzero)) => {
                        return self.fail(
                            "prune.cutoff",
                            "applies only to keep = \"salient\" (keep = \"nonzero\" keeps every row that is not exactly zero)",
                        )
                    }
                    (Some(c), _) if !(c.is_finite() && c >= 1.0) => {
                        return self.fail(
                            "prune.cutoff",
                            format!("must be a finite factor >= 1 (a row is kept unless it is that many times smaller than the largest), got {c}"),
                        )
                    }
                    (Some(c), _) => Some(c),
                },
                cost_tolerance: self.non_negative(
                    "prune.cost_tolerance",
                    p.cost_tolerance
                        .unwrap_or(Defaults::PRUNE_COST_TOLERANCE),
                )?,
            },
        };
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
            analysis: self.analysis(raw.analysis, &env)?,
            record,
            evaluate,
            prune,
            name: raw.name,
            description: raw.description,
            source: self.path.to_owned(),
            seeds,
            mode,
            checkpoints: raw
                .checkpoints
                .unwrap_or_else(|| PathBuf::from(Defaults::CHECKPOINTS)),
            suites,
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
            rollouts: self.at_least("train.rollouts", t.rollouts.unwrap_or(d.rollouts), 2)?,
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

    fn evaluate(&self, e: Option<RawEvaluate>, env: &EnvConfig) -> Result<EvaluateConfig> {
        let e =
            match (e, env) {
                (None, _) => RawEvaluate::default(),
                (Some(_), EnvConfig::Grid(_)) => return self.fail(
                    "evaluate",
                    "exists only for [maze] scenarios (the grid reads its greedy Moore machine)",
                ),
                (Some(e), _) => e,
            };
        let actions = e.actions.unwrap_or(EvalActions::Greedy);
        let episodes = e.episodes_per_maze.unwrap_or(1);
        let episodes_per_maze = self.at_least("evaluate.episodes_per_maze", episodes, 1)?;
        if actions == EvalActions::Greedy && episodes_per_maze != 1 {
            return self.fail(
                "evaluate.episodes_per_maze",
                format!("greedy actions give the same episode every time: use 1, or actions = \"sampled\" (got {episodes_per_maze})"),
            );
        }
        Ok(EvaluateConfig {
            actions,
            episodes_per_maze,
        })
    }

    fn analysis(&self, a: RawAnalysis, env: &EnvConfig) -> Result<AnalysisConfig> {
        let cutoff = a.saliency_cutoff.unwrap_or(Defaults::SALIENCY_CUTOFF);
        if !(cutoff.is_finite() && cutoff > 1.0) {
            return self.fail(
                "analysis.saliency_cutoff",
                format!("must be a finite number > 1, got {cutoff}"),
            );
        }
        let wall_band = self.positive(
            "analysis.wall_band",
            a.wall_band.unwrap_or(Defaults::WALL_BAND),
        )?;
        let wall_fraction = a.wall_fraction.unwrap_or(Defaults::WALL_FRACTION);
        if !(wall_fraction > 0.0 && wall_fraction <= 1.0) {
            return self.fail(
                "analysis.wall_fraction",
                format!("must be in (0, 1], got {wall_fraction}"),
            );
        }
        let corridor = a.corridor.unwrap_or(Defaults::CORRIDOR);
        if !(corridor[0] < corridor[1] && corridor[2] < corridor[3]) {
            return self.fail(
                "analysis.corridor",
                format!("must be [x_lo, x_hi, y_lo, y_hi] with lo < hi, got {corridor:?}"),
            );
        }
        Ok(AnalysisConfig {
            saliency_cutoff: cutoff,
            wall_band,
            wall_fraction,
            corridor,
            left_wall_x: a.left_wall_x.unwrap_or(Defaults::LEFT_WALL_X),
            top_wall_y: a.top_wall_y.unwrap_or(Defaults::TOP_WALL_Y),
            strategy_within: self.positive(
                "analysis.strategy_within",
                a.strategy_within.unwrap_or(Defaults::STRATEGY_WITHIN),
            )?,
            path_rule: a.path_rule.unwrap_or(PathRuleKind::Bands),
            route_obstacle: self.route_obstacle(a.route_obstacle, env)?,
        })
    }

    /// The obstacle named by `analysis.route_obstacle` (default: the first), by index.
    fn route_obstacle(&self, name: Option<String>, env: &EnvConfig) -> Result<usize> {
        let key = "analysis.route_obstacle";
        let Some(name) = name else { return Ok(0) };
        let EnvConfig::Maze(m) = env else {
            return self.fail(key, "exists only for [maze] scenarios");
        };
        match m.obstacles.iter().position(|o| o.name == name) {
            Some(i) => Ok(i),
            None => {
                let names: Vec<&str> = m.obstacles.iter().map(|o| o.name.as_str()).collect();
                self.fail(
                    key,
                    format!("no obstacle named {name:?}; allowed: {names:?}"),
                )
            }
        }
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
            first_tab: r.first_tab,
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
