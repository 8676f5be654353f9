//! The maze section of a scenario file: arena, obstacles, goal, starts, robot,
//! sensor, and what follows training: the evaluation suites, evaluation, pruning and
//! the path classifier.

mod check;
mod raw;
mod suites;

use super::{EvaluateConfig, PruneConfig};
pub(super) use raw::RawMaze;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A surface colour as written in a scenario file: RGB channels in 0..=1 (drawn as [`crate::record::Rgb`]).
pub type Color = [f64; 3];

/// A range `[lo, hi]` from which a value is drawn uniformly (`lo == hi`: fixed).
pub type Range = [f64; 2];

/// A fixed box: a wall.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct WallConfig {
    /// Name, used to address its colour in a suite (`left`, `top`, ...).
    pub name: String,
    /// Centre in metres.
    pub center: [f64; 2],
    /// Half extents in metres.
    pub half_extents: [f64; 2],
    /// Training colour.
    pub color: Color,
}

/// A box whose centre is drawn once per maze.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ObstacleConfig {
    /// Name (`obstacle1`, ...).
    pub name: String,
    /// Range of the centre's x.
    pub x: Range,
    /// Range of the centre's y.
    pub y: Range,
    /// Half extents in metres.
    pub half_extents: [f64; 2],
    /// Training colour.
    pub color: Color,
}

/// Where episodes start: pose ranges, drawn per episode (fixed when lo == hi).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StartConfig {
    /// x in metres.
    pub x: Range,
    /// y in metres.
    pub y: Range,
    /// Heading in degrees from +y, anticlockwise.
    pub theta_deg: Range,
}

impl StartConfig {
    /// Whether every episode starts from the same pose (every range has lo = hi).
    pub fn is_fixed(&self) -> bool {
        [self.x, self.y, self.theta_deg]
            .iter()
            .all(|r| r[0] == r[1])
    }
}

/// The differential-drive robot.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RobotConfig {
    /// Disc radius in metres.
    pub radius: f64,
    /// Forward speed in m/s.
    pub speed: f64,
    /// Time step in seconds.
    pub dt: f64,
    /// Heading rate per unit of turn command, rad/s.
    pub turn_gain: f64,
    /// The turn command is clipped to `[-limit, limit]` (unless `command_limits` says
    /// otherwise); the fed-back previous command is divided by it.
    pub command_limit: f64,
    /// Turn command mean = `mean_scale` x network output.
    pub mean_scale: f64,
    /// The clip `[lo, hi]` applied to the sampled command; what is clipped is what
    /// the robot executes and what it is fed back. Default `[-limit, limit]`; the
    /// authors' code applies only the upper limit (`[-inf, 20]`).
    pub command_limits: [f64; 2],
}

/// How the RGB-D observation is formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorModel {
    /// Evenly spaced rays, linear depth `clamp(d, min, max) / max`, flat colours,
    /// black where nothing is in range.
    Rays,
    /// One pixel row of a pinhole camera as pybullet's TinyRenderer draws it: pixel
    /// column angles, planar depth cut at the near and far planes, the depth-buffer
    /// value, shaded colours, the ground and the white clear colour.
    Camera,
}

/// Where a rasteriser samples a pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PixelSample {
    /// At its integer corner, `ndc = 2k / w - 1` (TinyRenderer's rasteriser).
    Corner,
    /// At its centre, `ndc = (2k + 1) / w - 1` (OpenGL's convention).
    Center,
}

/// How a camera row's columns spread over the field of view.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ColumnAngles {
    /// A pinhole image's columns: `atan(ndc tan(fov / 2))`, denser towards the edges.
    Pinhole,
    /// Evenly spaced in angle, edge to edge, as the ray fan's rays.
    Even,
}

/// What a camera row's depth channel holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraDepth {
    /// The renderer's depth-buffer value of the planar depth, cut at the far plane.
    Buffer,
    /// The ray fan's: distance along the ray, cut at `max_range`, `min(max(d, min), max) / max`.
    Ray,
}

/// The camera of `model = "camera"`: a `columns x image_rows` image with a square
/// field of view `fov_deg`, near plane `min_range`, far plane `max_range`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CameraConfig {
    /// Height of the camera above the ground, metres.
    pub height: f64,
    /// Rows of the rendered image.
    pub image_rows: usize,
    /// The image row that is observed (0 = top).
    pub row: usize,
    /// Where pixels are sampled.
    pub pixel_sample: PixelSample,
    /// Direction towards the light, world frame `[x, y, z]` (z up); normalised on use.
    pub light: [f64; 3],
    /// Ambient, diffuse and specular coefficients of the renderer's shading.
    pub shading: [f64; 3],
    /// Colour of the ground plane.
    pub ground_color: Color,
    /// How the columns spread over the field of view.
    pub angles: ColumnAngles,
    /// What the depth channel holds.
    pub depth: CameraDepth,
    /// Whether the ground plane is drawn (else the row sees past where it would be).
    pub ground: bool,
    /// Colour where nothing is drawn (depth 1 there either way).
    pub clear_color: Color,
}

/// The RGB-D ray array.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SensorConfig {
    /// Number of rays.
    pub rays: usize,
    /// Field of view in degrees, centred on the heading.
    pub fov_deg: f64,
    /// Nearest depth in metres.
    pub min_range: f64,
    /// Farthest depth in metres: beyond it a ray sees nothing.
    pub max_range: f64,
    /// Ray fan or camera row.
    pub model: SensorModel,
    /// The camera, for `model = "camera"`.
    pub camera: CameraConfig,
}

/// When contacts and the goal are tested within a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactTiming {
    /// On the pose the step reaches: the robot stops at the first touching pose.
    Ours,
    /// On the pose the step starts from (the authors' collision sphere lags one
    /// step): the robot stops one step after the first touching (or goal) pose.
    Authors,
}

/// The continuous maze (paper section 5.2).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MazeConfig {
    /// Steps per episode T.
    pub horizon: usize,
    /// Number of fixed training mazes.
    pub training_mazes: usize,
    /// Number of fixed test mazes.
    pub test_mazes: usize,
    /// Seed of the maze draws (shared by every method and training seed).
    pub maze_seed: u64,
    /// Walls.
    pub walls: Vec<WallConfig>,
    /// Obstacles.
    pub obstacles: Vec<ObstacleConfig>,
    /// Goal centre.
    pub goal: [f64; 2],
    /// Goal disc radius (seen by the sensor, passable).
    pub goal_radius: f64,
    /// Goal colour.
    pub goal_color: Color,
    /// Normalised distance under which the goal counts as reached.
    pub goal_distance: f64,
    /// Training start distribution.
    pub start: StartConfig,
    /// Robot.
    pub robot: RobotConfig,
    /// Sensor.
    pub sensor: SensorConfig,
    /// When contacts and the goal are tested.
    pub contact_timing: ContactTiming,
    // What evaluation, pruning and the recording do after training. The training key
    // serialises this struct whole; none of these shapes training, so they are skipped.
    /// The evaluation suites (`[[maze.suites]]`).
    #[serde(skip)]
    pub suites: Vec<SuiteConfig>,
    /// How trained policies are evaluated (`[maze.evaluate]`).
    #[serde(skip)]
    pub evaluate: EvaluateConfig,
    /// Hard memory reduction (`[maze.prune]`).
    #[serde(skip)]
    pub prune: PruneConfig,
    /// The path classifier (`[maze.routes]`).
    #[serde(skip)]
    pub routes: RoutesConfig,
    /// The suite whose tab the recording opens on (`maze.first_tab`); none: the overview.
    #[serde(skip)]
    pub first_tab: Option<String>,
}

/// The path classifier: which route an evaluation path took (`[maze.routes]`).
#[derive(Clone, Debug, PartialEq)]
pub struct RoutesConfig {
    /// A point is "along the wall" within this many metres of the left or top wall.
    pub wall_band: f64,
    /// A path is wall-following when at least this fraction of it runs along the wall.
    pub wall_fraction: f64,
    /// The corridor between the obstacles, `[x_lo, x_hi, y_lo, y_hi]` in metres.
    pub corridor: [f64; 4],
    /// x of the left wall's inner face.
    pub left_wall_x: f64,
    /// y of the top wall's inner face.
    pub top_wall_y: f64,
    /// Only paths ending within this normalised distance get a strategy.
    pub strategy_within: f64,
    /// Which rule gives a path its class (`wall_following`, `diagonal`, `other`).
    pub path_rule: PathRuleKind,
    /// Index (in `[[maze.obstacles]]`) of the obstacle whose side decides the route.
    pub route_obstacle: usize,
}

/// The rule behind a maze path's class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PathRuleKind {
    /// Share of the path within a band along the left and top walls, else the corridor.
    Bands,
    /// The side of the route obstacle on which the path goes north.
    Sides,
}

impl MazeConfig {
    /// Width of the observation `y_t`: RGB and depth of every ray, then the previous
    /// command divided by its limit (17 rays: 69).
    pub fn obs_dim(&self) -> usize {
        4 * self.sensor.rays + 1
    }
}

/// Which fixed maze set a suite runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MazeSet {
    /// The training mazes.
    Train,
    /// The test mazes.
    Test,
}

/// One evaluation suite: a maze set, optional colour overrides, optional other starts.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteConfig {
    /// Name used in entity paths and tables (`testing`, `swapped-colours`, ...).
    pub name: String,
    /// Maze set.
    pub mazes: MazeSet,
    /// Colour overrides by surface name.
    pub colors: BTreeMap<String, Color>,
    /// Start distribution, if not the training one.
    pub start: Option<StartConfig>,
}
