//! Scenario files: the TOML schema (unknown keys rejected), defaults, and validation
//! into the typed [`Scenario`] the rest of the crate sees.

pub mod catalogue;
mod check;
mod evaluation;
mod files;
mod grid;
mod maze;
mod policy;
mod ppo;
mod raw;
mod renamed;
mod table;
mod tasks;
mod vision;

pub use files::{from_table, load, load_with, merged_table, parse, set_key, Overrides};

pub use evaluation::{EvalActions, EvaluateConfig, PruneConfig, PruneKeep};
pub use ppo::{LearnerName, PpoConfig};

pub use grid::{Border, GridConfig};
pub use maze::{
    CameraConfig, CameraDepth, ColumnAngles, ContactTiming, MazeConfig, MazeSet, ObstacleConfig,
    PathRuleKind, PixelSample, Range, RobotConfig, RoutesConfig, SensorConfig, SensorModel,
    StartConfig, SuiteConfig, WallConfig,
};
pub use tasks::{Task, TasksConfig, TasksEvaluate, SYMBOL_STEPS};

pub use vision::{
    world, DriveConfig, RewardConfig, SuiteStarts, VisionCamera, VisionConfig, VisionHead,
    VisionStart, VisionSuite, AUTHORS_TESTING_DX, AUTHORS_WIDENED,
};

use crate::policy::Truncation;
use serde::Deserialize;
use std::path::PathBuf;

pub use crate::method::Method;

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

/// The sections that select a kind, in the order of [`EnvConfig`]'s variants.
pub const SECTIONS: [&str; 4] = ["grid", "maze", "vision", "tasks"];

/// The environment a scenario runs in.
// One value per scenario, read by reference: the maze variant's size costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum EnvConfig {
    /// Discrete navigation.
    Grid(GridConfig),
    /// Continuous navigation with an RGB-D ray array.
    Maze(MazeConfig),
    /// Indoor navigation on a first-person RGB-D camera.
    Vision(VisionConfig),
    /// A memory task whose minimal memory is known.
    Tasks(TasksConfig),
}

impl EnvConfig {
    /// The scenario file's section this came from: one of [`SECTIONS`].
    pub fn section(&self) -> &'static str {
        match self {
            EnvConfig::Grid(_) => "grid",
            EnvConfig::Maze(_) => "maze",
            EnvConfig::Vision(_) => "vision",
            EnvConfig::Tasks(_) => "tasks",
        }
    }

    /// How trained policies are evaluated, for the kinds that evaluate on suites.
    pub fn evaluate(&self) -> Option<&EvaluateConfig> {
        match self {
            EnvConfig::Grid(_) | EnvConfig::Tasks(_) => None,
            EnvConfig::Maze(m) => Some(&m.evaluate),
            EnvConfig::Vision(v) => Some(&v.evaluate),
        }
    }

    /// Hard memory reduction, for the kinds whose networks can be pruned.
    pub fn prune(&self) -> Option<&PruneConfig> {
        match self {
            EnvConfig::Grid(_) | EnvConfig::Tasks(_) => None,
            EnvConfig::Maze(m) => Some(&m.prune),
            EnvConfig::Vision(v) => Some(&v.prune),
        }
    }

    /// [`EnvConfig::prune`], to change.
    pub fn prune_mut(&mut self) -> Option<&mut PruneConfig> {
        match self {
            EnvConfig::Grid(_) | EnvConfig::Tasks(_) => None,
            EnvConfig::Maze(m) => Some(&mut m.prune),
            EnvConfig::Vision(v) => Some(&mut v.prune),
        }
    }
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
    /// One memory matrix `W_m_t` per step of the horizon, penalised as one stacked
    /// matrix (paper section 4), instead of one `W_m` for every step.
    pub time_varying: bool,
    /// The convolutional encoder in front of the cell (vision), if any.
    pub encoder: Option<EncoderConfig>,
    /// Widths of dense ReLU layers between the memory and the head (vision; the
    /// authors' network has one of 128); empty: the head reads the memory.
    pub readout: Vec<usize>,
    /// How the initial weights are drawn (vision).
    pub init: InitScheme,
}

/// How the initial weights are drawn (`[policy] init`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitScheme {
    /// U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weights and biases (PyTorch's default).
    #[default]
    FanIn,
    /// Glorot-uniform weights, zero biases (Keras's default; the authors' vision code).
    Glorot,
}

/// A convolutional encoder as `[policy.encoder]` describes it.
#[derive(Clone, Debug, PartialEq)]
pub struct EncoderConfig {
    /// Each convolution as `[filters, kernel, stride]`.
    pub convs: Vec<[usize; 3]>,
    /// Width of the features `y_t` (the dense layer after the convolutions).
    pub features: usize,
    /// One stack over the whole image, or RGB and depth through separate ones.
    pub towers: Towers,
    /// Width of each tower's dense ReLU layer (`towers = "rgb-depth"`).
    pub tower_features: usize,
}

/// How the encoder splits the camera's channels (`[policy.encoder] towers`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Towers {
    /// One stack of convolutions over RGB-D (the paper's description).
    #[default]
    One,
    /// RGB and depth through separate stacks (each convolutions and a dense ReLU
    /// layer), concatenated and joined by a dense layer into `y_t` (the authors' code).
    RgbDepth,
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
    pub gradient: Truncation,
    /// Which methods to train.
    pub methods: Vec<Method>,
    /// Epochs between two saves of a job's progress (0: never).
    pub checkpoint_every: usize,
    /// Whether trained policies are saved to (and loaded from) the checkpoint folder
    /// (default: yes for the maze, no for the grid, whose jobs take a fraction of a second).
    pub save_checkpoints: bool,
    /// Whether the policy keeps sampling after an episode ended (at the goal or in a
    /// contact) and those steps' log-probabilities count in the update, as in the
    /// authors' loss; by default only the steps the episode was running count.
    pub logprob_after_end: bool,
    /// The `m_{-1}` the update evaluates step 0 with (grid).
    pub update_first_memory: FirstMemory,
    /// How the group-LASSO penalty enters the update.
    pub penalty: Penalty,
    /// What multiplies each row's norm in the penalty besides lambda.
    pub group_weight: GroupWeight,
    /// What weighs each step's log-probability: the trajectory's cost, or the
    /// discounted cost-to-go.
    pub returns: ReturnsKind,
    /// gamma of `returns = "discounted"`.
    pub discount: f64,
    /// PPO's settings where `[train] learner = "ppo"`; `None`: REINFORCE.
    pub ppo: Option<PpoConfig>,
}

/// What weighs each step's log-probability in the update (`[train] returns`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReturnsKind {
    /// The whole trajectory's cost, normalised over the batch (Algorithm 1).
    Trajectory,
    /// The discounted cost from the step on, normalised over every step of the
    /// batch (the authors' vision code: gamma = 0.99 x 0.99).
    Discounted,
}

/// How the penalty enters the update.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Penalty {
    /// Its subgradient is added to the gradient before the Adam step (the paper's
    /// Algorithm 1): dead rows jitter around zero at about Adam's step size.
    Subgradient,
    /// After each Adam step on the cost gradient alone, every row of `W_m` is
    /// shrunk by the group soft-threshold, so dead rows are exactly zero.
    Proximal,
    /// The proximal step in Adam's metric (see [`crate::train::group_lasso::prox_scaled`]): a row stays zero
    /// while its first-moment cost gradient is within the penalty's reach, however
    /// small Adam's normalised step makes that gradient look.
    ProximalAdam,
    /// The step of `ProximalAdam`, but a zero row comes back only when the mean of
    /// its cost gradients since it died also exceeds the threshold (the zero test of
    /// regularised dual averaging, see [`crate::train::group_lasso::DeadRows`]): one noisy batch cannot revive it.
    ProximalAdamAveraged,
}

/// The factor of every row norm in the penalty besides lambda (`[train] group_weight`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GroupWeight {
    /// `sqrt(g)`, `g` the row length: the usual group-LASSO weighting, as the authors'
    /// grid and maze code apply it.
    #[default]
    SqrtSize,
    /// 1: `lambda sum_i ||row_i||`, the paper's formula and the authors' vision code.
    One,
}

impl GroupWeight {
    /// The factor for rows of `cols` entries.
    pub fn factor(self, cols: usize) -> f64 {
        match self {
            GroupWeight::SqrtSize => (cols as f64).sqrt(),
            GroupWeight::One => 1.0,
        }
    }
}

/// The memory before step 0 as the update sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FirstMemory {
    /// The one the rollout started from (the grid's one-hot start state).
    Rollout,
    /// Zero, as the authors' grid update (`train_Discrete.py`) evaluates it.
    Zero,
}

/// Analysis settings shared by every kind.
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
    /// Epochs between two recorded samples of training rollouts (maze).
    pub sample_every: usize,
    /// Training rollouts recorded per sample.
    pub sample_rollouts: usize,
    /// Evaluation episodes per suite, method and seed recorded step by step (the
    /// metrics always cover every episode).
    pub episodes: usize,
    /// The recording's id; none (a random one) unless a sweep sets it, so that its
    /// shards merge into one recording.
    pub recording_id: Option<String>,
}

impl Scenario {
    /// The folder trained policies are saved to and loaded from, if they are saved.
    pub fn saved_checkpoints(&self) -> Option<&std::path::Path> {
        self.train
            .save_checkpoints
            .then_some(self.checkpoints.as_path())
    }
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
    /// Old spellings of settings read in the file or its bases, one message each.
    pub notices: Vec<String>,
}
