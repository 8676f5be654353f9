//! Scenario files: the TOML schema (unknown keys rejected), defaults, and validation
//! into the typed [`Scenario`] the rest of the crate sees.

mod maze;

pub use maze::{
    MazeConfig, MazeSet, ObstacleConfig, Range, RobotConfig, SensorConfig, StartConfig,
    SuiteConfig, WallConfig,
};

use crate::error::{Error, Result};
use crate::policy::Gradient;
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
    /// Both methods, PG first.
    pub const ALL: [Method; 2] = [Method::Pg, Method::Amr];

    /// The method named `key` (see [`Method::key`]).
    pub fn from_key(key: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.key() == key)
    }

    /// Name used in scenario files, entity paths and checkpoints (`pg`, `amr`).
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
    /// Continuous navigation with an RGB-D ray array.
    Maze(MazeConfig),
}

/// Whether a run trains or only evaluates saved policies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Train every method and seed (then evaluate, where the scenario has suites).
    Train,
    /// Load the trained policies from checkpoints and evaluate them; never train.
    Evaluate,
}

/// Network shape.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyConfig {
    /// Memory width D (rows of `W_m`).
    pub memory_dim: usize,
    /// beta of the memory softmax (grid).
    pub beta: f64,
    /// Widths of the hidden cell layers before the memory layer (maze: ELU, then tanh).
    pub hidden: Vec<usize>,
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
    pub gradient: Gradient,
    /// Which methods to train.
    pub methods: Vec<Method>,
}

/// Analysis settings.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisConfig {
    /// A memory dimension is cut when its saliency is at least this many times smaller than the largest.
    pub saliency_cutoff: f64,
    /// Path classifier: a point is "along the wall" within this many metres of the left or top wall.
    pub wall_band: f64,
    /// Path classifier: a path is wall-following when at least this fraction of it runs along the wall.
    pub wall_fraction: f64,
    /// Path classifier: the corridor between the obstacles, `[x_lo, x_hi, y_lo, y_hi]` in metres.
    pub corridor: [f64; 4],
    /// Path classifier: x of the left wall's inner face.
    pub left_wall_x: f64,
    /// Path classifier: y of the top wall's inner face.
    pub top_wall_y: f64,
    /// Path classifier: only paths ending within this normalised distance get a strategy.
    pub strategy_within: f64,
}

/// What goes into the recording besides the results.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordConfig {
    /// Where the `.rrd` goes.
    pub path: PathBuf,
    /// Epochs between two logged saliency bar charts.
    pub saliency_every: usize,
    /// Epochs between two recorded samples of training rollouts (maze).
    pub sample_every: usize,
    /// Training rollouts recorded per sample.
    pub sample_rollouts: usize,
    /// Evaluation episodes per suite, method and seed recorded step by step (the
    /// metrics always cover every episode).
    pub episodes: usize,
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
    /// Train, or only evaluate saved policies.
    pub mode: Mode,
    /// Folder of the trained-policy checkpoints.
    pub checkpoints: PathBuf,
    /// Evaluation suites (maze).
    pub suites: Vec<SuiteConfig>,
    /// The file named by `base`, if any (it trains what this one evaluates).
    pub base: Option<PathBuf>,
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
    mode: Option<Mode>,
    #[serde(default)]
    checkpoints: Option<PathBuf>,
    #[serde(default)]
    maze: Option<maze::RawMaze>,
    #[serde(default)]
    suites: Vec<maze::RawSuite>,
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
    hidden: Option<Vec<usize>>,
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
    wall_band: Option<f64>,
    wall_fraction: Option<f64>,
    corridor: Option<[f64; 4]>,
    left_wall_x: Option<f64>,
    top_wall_y: Option<f64>,
    strategy_within: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawRecord {
    path: Option<PathBuf>,
    saliency_every: Option<usize>,
    sample_every: Option<usize>,
    sample_rollouts: Option<usize>,
    episodes: Option<usize>,
}

/// Reads, parses and validates a scenario file.
///
/// A file may start from another with `base = "other.toml"` (relative to its own
/// folder): tables merge key by key, anything else the file sets replaces the base's.
/// The evaluation-only maze scenarios use this so that their training part, and so
/// their checkpoints, are exactly those of `maze.toml`.
pub fn load(path: &Path) -> Result<Scenario> {
    let text = read(path)?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| parse_error(path, e))?;
    if !table.contains_key("base") {
        return parse(&text, path);
    }
    let base = table
        .get("base")
        .and_then(|b| b.as_str())
        .map(|b| path.parent().unwrap_or(Path::new(".")).join(b));
    let merged = with_base(path, table, 0)?;
    let raw: RawScenario = toml::Value::Table(merged)
        .try_into()
        .map_err(|e| parse_error(path, e))?;
    let mut s = Checker { path }.scenario(raw)?;
    s.base = base;
    Ok(s)
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })
}

fn parse_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Parse {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

fn with_base(path: &Path, mut table: toml::Table, depth: usize) -> Result<toml::Table> {
    let Some(base) = table.remove("base") else {
        return Ok(table);
    };
    let Some(base) = base.as_str() else {
        return Err(Error::Invalid {
            path: path.to_owned(),
            key: "base".into(),
            message: "must be the path of another scenario file, as a string".into(),
        });
    };
    if depth >= 4 {
        return Err(Error::Invalid {
            path: path.to_owned(),
            key: "base".into(),
            message: "bases nest more than 4 deep (is there a cycle?)".into(),
        });
    }
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base);
    let base_text = read(&base_path)?;
    let base_table: toml::Table =
        toml::from_str(&base_text).map_err(|e| parse_error(&base_path, e))?;
    let mut merged = with_base(&base_path, base_table, depth + 1)?;
    merge(&mut merged, table);
    Ok(merged)
}

fn merge(into: &mut toml::Table, from: toml::Table) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// Parses and validates scenario text; `path` is used in messages and to resolve nothing else.
pub fn parse(text: &str, path: &Path) -> Result<Scenario> {
    let raw: RawScenario = toml::from_str(text).map_err(|e| parse_error(path, e))?;
    Checker { path }.scenario(raw)
}

/// Per-environment defaults of the shared keys (the paper's appendix table).
struct Defaults {
    memory_dim: usize,
    epochs: usize,
    rollouts: usize,
    learning_rate: f64,
    lambda: f64,
    saliency_every: usize,
    sample_every: usize,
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
    };
    const MAZE: Defaults = Defaults {
        memory_dim: 300,
        epochs: 3000,
        rollouts: 250,
        learning_rate: 1e-4,
        lambda: 0.5,
        saliency_every: 50,
        sample_every: 100,
    };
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
        let (env, d) = match (raw.grid, raw.maze) {
            (Some(g), None) => (EnvConfig::Grid(self.grid(g)?), Defaults::GRID),
            (None, Some(m)) => (EnvConfig::Maze(self.maze(m)?), Defaults::MAZE),
            (Some(_), Some(_)) => {
                return self.fail("maze", "give one of [grid] or [maze], not both")
            }
            (None, None) => {
                return self.fail(
                    "grid",
                    "an environment section is required; allowed: [grid], [maze]",
                )
            }
        };
        let suites = match &env {
            EnvConfig::Maze(m) => self.suites(m, raw.suites)?,
            EnvConfig::Grid(_) if !raw.suites.is_empty() => {
                return self.fail(
                    "suites",
                    "evaluation suites exist only for [maze] scenarios",
                )
            }
            EnvConfig::Grid(_) => Vec::new(),
        };
        let count = self.at_least("seeds", raw.seeds.unwrap_or(1) as usize, 1)? as u64;
        let seeds = Seeds {
            start: raw.first_seed.unwrap_or(0),
            count,
        };
        let p = raw.policy;
        let memory_dim =
            self.at_least("policy.memory_dim", p.memory_dim.unwrap_or(d.memory_dim), 1)?;
        let obs_dim = match &env {
            EnvConfig::Grid(_) => 0,
            EnvConfig::Maze(m) => m.obs_dim(),
        };
        let hidden = match (&env, p.hidden) {
            (EnvConfig::Grid(_), None) => Vec::new(),
            (EnvConfig::Grid(_), Some(_)) => {
                return self.fail(
                    "policy.hidden",
                    "the grid's cell has no hidden layers (paper 5.1)",
                )
            }
            // The authors' widths: as wide as the cell input [y; m].
            (EnvConfig::Maze(_), None) => vec![obs_dim + memory_dim; 2],
            (EnvConfig::Maze(_), Some(h)) => h,
        };
        if hidden.contains(&0) {
            return self.fail(
                "policy.hidden",
                format!("layer widths must be >= 1, got {hidden:?}"),
            );
        }
        let policy = PolicyConfig {
            memory_dim,
            beta: self.positive("policy.beta", p.beta.unwrap_or(100.0))?,
            hidden,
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
            epochs: self.at_least("train.epochs", t.epochs.unwrap_or(d.epochs), 1)?,
            // The baseline divides by the standard deviation over rollouts: it needs two.
            rollouts: self.at_least("train.rollouts", t.rollouts.unwrap_or(d.rollouts), 2)?,
            learning_rate: self.positive(
                "train.learning_rate",
                t.learning_rate.unwrap_or(d.learning_rate),
            )?,
            lambda: self.non_negative("train.lambda", t.lambda.unwrap_or(d.lambda))?,
            gradient: match t.gradient.unwrap_or(RawGradient::FullBptt) {
                RawGradient::FullBptt => Gradient::FullBptt,
                RawGradient::OneStep => Gradient::OneStep,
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
        let a = raw.analysis;
        let wall_band = self.positive("analysis.wall_band", a.wall_band.unwrap_or(1.2))?;
        let wall_fraction = a.wall_fraction.unwrap_or(0.5);
        if !(wall_fraction > 0.0 && wall_fraction <= 1.0) {
            return self.fail(
                "analysis.wall_fraction",
                format!("must be in (0, 1], got {wall_fraction}"),
            );
        }
        let corridor = a.corridor.unwrap_or([-1.2, 1.4, 1.5, 8.5]);
        if !(corridor[0] < corridor[1] && corridor[2] < corridor[3]) {
            return self.fail(
                "analysis.corridor",
                format!("must be [x_lo, x_hi, y_lo, y_hi] with lo < hi, got {corridor:?}"),
            );
        }
        let r = raw.record;
        let record = RecordConfig {
            path: r
                .path
                .unwrap_or_else(|| PathBuf::from(format!("recordings/{}.rrd", raw.name))),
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
            sample_rollouts: r.sample_rollouts.unwrap_or(8),
            episodes: r.episodes.unwrap_or(3),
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
            mode: raw.mode.unwrap_or(Mode::Train),
            checkpoints: raw
                .checkpoints
                .unwrap_or_else(|| PathBuf::from("checkpoints")),
            suites,
            base: None,
            env,
            policy,
            train,
            analysis: AnalysisConfig {
                saliency_cutoff: cutoff,
                wall_band,
                wall_fraction,
                corridor,
                left_wall_x: a.left_wall_x.unwrap_or(-4.9),
                top_wall_y: a.top_wall_y.unwrap_or(9.9),
                strategy_within: self
                    .positive("analysis.strategy_within", a.strategy_within.unwrap_or(0.5))?,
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
