//! Scenario files: the TOML schema (unknown keys rejected), defaults, and validation
//! into the typed [`Scenario`] the rest of the crate sees.

use crate::error::{Error, Result};
use crate::policy::GradientReach;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Which learner a run trains: the paper's two columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Plain REINFORCE: AMR-PG with `lambda = 0`.
    Pg,
    /// REINFORCE with the group-LASSO memory penalty.
    Amr,
}

impl Method {
    /// Name used in entity paths and tables (`pg`, `amr`).
    pub fn key(self) -> &'static str {
        match self {
            Method::Pg => "pg",
            Method::Amr => "amr",
        }
    }

    /// Name for people (`PG`, `AMR-PG`).
    pub fn label(self) -> &'static str {
        match self {
            Method::Pg => "PG",
            Method::Amr => "AMR-PG",
        }
    }
}

/// The seeds a run trains: `start, start + 1, ..., start + count - 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Seeds {
    /// First seed.
    pub start: u64,
    /// How many.
    pub count: u64,
}

impl Seeds {
    /// Parses `N` (seeds 0..N) or `A..B` (A inclusive, B exclusive), as given to `--seeds`.
    pub fn parse(s: &str) -> std::result::Result<Seeds, String> {
        let bad =
            || format!("--seeds `{s}`: expected a count N (seeds 0..N) or a range A..B with A < B");
        let seeds = if let Some((a, b)) = s.split_once("..") {
            let a: u64 = a.trim().parse().map_err(|_| bad())?;
            let b: u64 = b.trim().parse().map_err(|_| bad())?;
            if b <= a {
                return Err(bad());
            }
            Seeds {
                start: a,
                count: b - a,
            }
        } else {
            let n: u64 = s.trim().parse().map_err(|_| bad())?;
            if n == 0 {
                return Err(bad());
            }
            Seeds { start: 0, count: n }
        };
        Ok(seeds)
    }

    /// The seeds in order.
    pub fn iter(&self) -> impl Iterator<Item = u64> {
        self.start..self.start + self.count
    }
}

/// Discrete navigation grid (paper section 5.1). Cells are 1-based `[row, col]`, rows grow downward.
#[derive(Clone, Debug, PartialEq)]
pub struct GridConfig {
    /// Number of rows.
    pub rows: i32,
    /// Number of columns.
    pub cols: i32,
    /// Start cell `x0`.
    pub start: [i32; 2],
    /// Goal cell `g`.
    pub goal: [i32; 2],
    /// Number of actions per episode `T`.
    pub horizon: usize,
    /// Blocked cells.
    pub obstacles: Vec<[i32; 2]>,
    /// Whether leaving the drawn grid is a collision.
    pub border: Border,
}

/// What happens at the edge of the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Border {
    /// The robot may leave the drawn grid (the authors' code: an empty 20 x 20 map
    /// whose edge an 8-step episode never reaches).
    Open,
    /// Stepping off the grid is a collision: the robot stays and is stopped.
    Wall,
}

/// The environment a scenario runs in.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvConfig {
    /// Discrete navigation.
    Grid(GridConfig),
}

/// Network shape.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyConfig {
    /// Memory width D (rows of `W_m`).
    pub memory_dim: usize,
    /// beta of the memory softmax (grid).
    pub beta: f64,
}

/// Algorithm 1's settings, shared by both methods.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainConfig {
    /// Number of updates.
    pub epochs: usize,
    /// Trajectories N per update.
    pub rollouts: usize,
    /// Adam's step size alpha.
    pub learning_rate: f64,
    /// Group-LASSO weight for AMR-PG (PG uses 0).
    pub lambda: f64,
    /// How far the gradient flows back through the memory chain.
    pub gradient: GradientReach,
    /// Which methods to train.
    pub methods: Vec<Method>,
}

/// Analysis settings.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisConfig {
    /// A memory dimension is cut when its saliency is at least this many times smaller than the largest.
    pub saliency_cutoff: f64,
}

/// What goes into the recording besides the results.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordConfig {
    /// Where the `.rrd` goes.
    pub path: PathBuf,
    /// Epochs between two logged saliency bar charts.
    pub saliency_every: usize,
}

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// One line for `amr list`.
    pub description: String,
    /// The file it came from.
    pub source: PathBuf,
    /// Seeds to train.
    pub seeds: Seeds,
    /// Environment.
    pub env: EnvConfig,
    /// Network.
    pub policy: PolicyConfig,
    /// Training.
    pub train: TrainConfig,
    /// Analysis.
    pub analysis: AnalysisConfig,
    /// Recording.
    pub record: RecordConfig,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    description: String,
    #[serde(default)]
    seeds: Option<u64>,
    #[serde(default)]
    first_seed: Option<u64>,
    #[serde(default)]
    grid: Option<RawGrid>,
    #[serde(default)]
    policy: RawPolicy,
    #[serde(default)]
    train: RawTrain,
    #[serde(default)]
    analysis: RawAnalysis,
    #[serde(default)]
    record: RawRecord,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    rows: Option<i32>,
    cols: Option<i32>,
    start: Option<[i32; 2]>,
    goal: Option<[i32; 2]>,
    horizon: Option<usize>,
    #[serde(default)]
    obstacles: Vec<[i32; 2]>,
    border: Option<Border>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPolicy {
    memory_dim: Option<usize>,
    beta: Option<f64>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "kebab-case")]
enum RawGradient {
    FullBptt,
    OneStep,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawTrain {
    epochs: Option<usize>,
    rollouts: Option<usize>,
    learning_rate: Option<f64>,
    lambda: Option<f64>,
    gradient: Option<RawGradient>,
    methods: Option<Vec<Method>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawAnalysis {
    saliency_cutoff: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawRecord {
    path: Option<PathBuf>,
    saliency_every: Option<usize>,
}

/// Reads, parses and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    parse(&text, path)
}

/// Parses and validates scenario text; `path` is used in messages and to resolve nothing else.
pub fn parse(text: &str, path: &Path) -> Result<Scenario> {
    let raw: RawScenario = toml::from_str(text).map_err(|e| Error::Parse {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    Checker { path }.scenario(raw)
}

struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn fail<T>(&self, key: &str, message: impl Into<String>) -> Result<T> {
        Err(Error::Invalid {
            path: self.path.to_owned(),
            key: key.to_owned(),
            message: message.into(),
        })
    }

    fn positive(&self, key: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            self.fail(key, format!("must be a finite number > 0, got {v}"))
        }
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            self.fail(key, format!("must be a finite number >= 0, got {v}"))
        }
    }

    fn at_least(&self, key: &str, v: usize, min: usize) -> Result<usize> {
        if v >= min {
            Ok(v)
        } else {
            self.fail(key, format!("must be an integer >= {min}, got {v}"))
        }
    }

    fn scenario(&self, raw: RawScenario) -> Result<Scenario> {
        if raw.name.trim().is_empty() {
            return self.fail("name", "must not be empty");
        }
        let env = match raw.grid {
            Some(g) => EnvConfig::Grid(self.grid(g)?),
            None => {
                return self.fail(
                    "grid",
                    "an environment section is required; allowed: [grid]",
                )
            }
        };
        let count = self.at_least("seeds", raw.seeds.unwrap_or(1) as usize, 1)? as u64;
        let seeds = Seeds {
            start: raw.first_seed.unwrap_or(0),
            count,
        };
        let p = raw.policy;
        let policy = PolicyConfig {
            memory_dim: self.at_least("policy.memory_dim", p.memory_dim.unwrap_or(10), 1)?,
            beta: self.positive("policy.beta", p.beta.unwrap_or(100.0))?,
        };
        let t = raw.train;
        let methods = t.methods.unwrap_or_else(|| vec![Method::Pg, Method::Amr]);
        if methods.is_empty() {
            return self.fail("train.methods", "must name at least one of \"pg\", \"amr\"");
        }
        let mut sorted = methods.clone();
        sorted.sort();
        sorted.dedup();
        if sorted.len() != methods.len() {
            return self.fail("train.methods", "names a method twice");
        }
        let train = TrainConfig {
            epochs: self.at_least("train.epochs", t.epochs.unwrap_or(300), 1)?,
            // The baseline divides by the standard deviation over rollouts: it needs two.
            rollouts: self.at_least("train.rollouts", t.rollouts.unwrap_or(100), 2)?,
            learning_rate: self.positive("train.learning_rate", t.learning_rate.unwrap_or(0.1))?,
            lambda: self.non_negative("train.lambda", t.lambda.unwrap_or(0.1))?,
            gradient: match t.gradient.unwrap_or(RawGradient::FullBptt) {
                RawGradient::FullBptt => GradientReach::FullBptt,
                RawGradient::OneStep => GradientReach::OneStep,
            },
            methods,
        };
        let cutoff = raw.analysis.saliency_cutoff.unwrap_or(100.0);
        if !(cutoff.is_finite() && cutoff > 1.0) {
            return self.fail(
                "analysis.saliency_cutoff",
                format!("must be a finite number > 1, got {cutoff}"),
            );
        }
        let r = raw.record;
        let record = RecordConfig {
            path: r
                .path
                .unwrap_or_else(|| PathBuf::from(format!("recordings/{}.rrd", raw.name))),
            saliency_every: self.at_least(
                "record.saliency_every",
                r.saliency_every.unwrap_or(10),
                1,
            )?,
        };
        if record.path.extension().and_then(|e| e.to_str()) != Some("rrd") {
            return self.fail(
                "record.path",
                format!("must end in .rrd, got {}", record.path.display()),
            );
        }
        Ok(Scenario {
            name: raw.name,
            description: raw.description,
            source: self.path.to_owned(),
            seeds,
            env,
            policy,
            train,
            analysis: AnalysisConfig {
                saliency_cutoff: cutoff,
            },
            record,
        })
    }

    fn grid(&self, g: RawGrid) -> Result<GridConfig> {
        let rows = g.rows.unwrap_or(5);
        let cols = g.cols.unwrap_or(5);
        if rows < 1 || cols < 1 {
            return self.fail(
                "grid.rows",
                format!("rows and cols must be >= 1, got {rows} x {cols}"),
            );
        }
        let inside = |c: [i32; 2]| (1..=rows).contains(&c[0]) && (1..=cols).contains(&c[1]);
        let cell = |key: &str, c: [i32; 2]| -> Result<[i32; 2]> {
            if inside(c) {
                Ok(c)
            } else {
                self.fail(
                    key,
                    format!(
                        "cell [{}, {}] is outside the grid: rows 1..={rows}, cols 1..={cols}",
                        c[0], c[1]
                    ),
                )
            }
        };
        let start = cell("grid.start", g.start.unwrap_or([5, 1]))?;
        let goal = cell("grid.goal", g.goal.unwrap_or([1, 5]))?;
        if start == goal {
            return self.fail("grid.goal", "must differ from grid.start");
        }
        for &o in &g.obstacles {
            cell("grid.obstacles", o)?;
            if o == start || o == goal {
                return self.fail(
                    "grid.obstacles",
                    format!("[{}, {}] blocks the start or the goal", o[0], o[1]),
                );
            }
        }
        Ok(GridConfig {
            rows,
            cols,
            start,
            goal,
            horizon: self.at_least("grid.horizon", g.horizon.unwrap_or(8), 1)?,
            obstacles: g.obstacles,
            border: g.border.unwrap_or(Border::Open),
        })
    }
}
