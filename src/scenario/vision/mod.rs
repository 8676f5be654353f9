//! The vision section of a scenario file (paper section 5.3): the apartment, the
//! camera, the drive, the reward, the training starts and the evaluation suites.

mod check;
mod proposed;
mod raw;
mod suites;
pub mod world;

pub(super) use raw::RawVision;
use std::collections::BTreeMap;
use world::{ActionModel, Apartment, DepthEncoding};

/// Where the training episodes start: pose ranges drawn per episode.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionStart {
    /// x range in metres.
    pub x: [f64; 2],
    /// y range in metres.
    pub y: [f64; 2],
    /// Yaw range in degrees from +x, anticlockwise.
    pub yaw_deg: [f64; 2],
}

/// Which starts a suite's episodes take.
#[derive(Clone, Debug, PartialEq)]
pub enum SuiteStarts {
    /// `episodes` starts drawn from the training range with `seed` (the same for
    /// every policy).
    Training {
        /// Number of episodes.
        episodes: usize,
        /// Seed of the draw.
        seed: u64,
    },
    /// Offsets `[dx, dy, dyaw_deg]` from the start origin, one episode each.
    Offsets(Vec<[f64; 3]>),
}

/// One evaluation suite.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionSuite {
    /// Name (`training`, `testing`, `widened`, `colours`, ...).
    pub name: String,
    /// Its starts.
    pub starts: SuiteStarts,
    /// Colour overrides by object name: a room (its walls), a piece of furniture,
    /// `floor` or `ceiling`.
    pub colors: BTreeMap<String, [f64; 3]>,
}

/// The drive: what the actions command and how long each is held.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveConfig {
    /// Unicycle (v, omega) or wheel speeds.
    pub actions: ActionModel,
    /// Top linear speed in m/s (unicycle).
    pub max_speed: f64,
    /// Top angular speed in deg/s (unicycle).
    pub max_turn_deg: f64,
    /// A wheel's top rim speed in m/s (wheel speeds).
    pub wheel_speed: f64,
    /// Distance between the wheels in metres.
    pub axle: f64,
    /// Seconds each action is held.
    pub hold: f64,
    /// Physics sub-steps per action.
    pub substeps: usize,
}

/// The reward terms (the paper's weights by default).
#[derive(Clone, Debug, PartialEq)]
pub struct RewardConfig {
    /// Reaching the goal.
    pub goal: f64,
    /// Per metre of geodesic progress.
    pub progress: f64,
    /// Per step with a contact (subtracted).
    pub contact: f64,
    /// Times |heading error| in radians per step (subtracted).
    pub heading: f64,
    /// A fixed target yaw in degrees (the authors' code), or none: the direction to the goal.
    pub heading_target_deg: Option<f64>,
}

/// The camera.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionCamera {
    /// `[width, height]` in pixels.
    pub resolution: [usize; 2],
    /// Horizontal field of view in degrees.
    pub fov_deg: f64,
    /// Lens height in metres.
    pub height: f64,
    /// Lens distance behind the robot's centre in metres.
    pub behind: f64,
    /// How planar depth becomes the depth channel.
    pub depth: DepthEncoding,
}

/// The action head.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionHead {
    /// Factor from the network output to each command's mean.
    pub mean_scale: f64,
    /// Floor added to each command's variance.
    pub min_variance: f64,
    /// Whether each mean is `mean_scale * tanh(output)` (bounded) rather than linear.
    pub tanh_mean: bool,
    /// Each command's variance at the start of training (through the head's
    /// log-variance biases), or none: as drawn.
    pub initial_variance: Option<f64>,
    /// The authors' tanh-squashed Gaussian with its log-std clipped to this range
    /// (`min_variance` and `tanh_mean` then unused), or none: the paper's Gaussian.
    pub squashed: Option<[f64; 2]>,
}

/// The vision section, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionConfig {
    /// The apartment.
    pub apartment: Apartment,
    /// The camera.
    pub camera: VisionCamera,
    /// Goal position.
    pub goal: [f64; 2],
    /// Success within this distance of the goal.
    pub goal_radius: f64,
    /// Robot radius.
    pub robot_radius: f64,
    /// Steps per episode at most.
    pub horizon: usize,
    /// `[x0, y0, yaw0_deg]`: what a suite's offsets are added to.
    pub origin: [f64; 3],
    /// The training starts.
    pub start: VisionStart,
    /// The drive.
    pub drive: DriveConfig,
    /// The reward.
    pub reward: RewardConfig,
    /// The action head.
    pub head: VisionHead,
    /// Cell size of the geodesic field in metres.
    pub field_cell: f64,
    /// Evaluation suites.
    pub suites: Vec<VisionSuite>,
    /// How trained policies are evaluated (`[vision.evaluate]`).
    pub evaluate: super::EvaluateConfig,
    /// Hard memory reduction (`[vision.prune]`).
    pub prune: super::PruneConfig,
}

impl VisionConfig {
    /// Width of one observation: `height x width x [r, g, b, depth]`.
    pub fn obs_dim(&self) -> usize {
        4 * self.camera.resolution[0] * self.camera.resolution[1]
    }
}

/// The authors' 20 stored evaluation starts from the training range (`dx` only).
pub const AUTHORS_TESTING_DX: [f64; 20] = [
    0.8835, -1.0089, 0.4911, -1.4302, -1.1953, -1.6751, 1.8139, -1.7770, 0.3981, 0.8920, 1.8812,
    1.2863, 0.1102, -0.6741, -0.5841, -1.6839, 0.2237, -1.3368, -0.8190, 1.3624,
];

/// The authors' 20 stored widened starts: `[dx, dy, dyaw_rad]`.
pub const AUTHORS_WIDENED: [[f64; 3]; 20] = [
    [1.3166, 0.0116, -0.3564],
    [-1.6304, 0.0987, -0.1315],
    [-0.2378, 0.0973, 0.4621],
    [1.9910, 0.0020, 0.6115],
    [0.9464, 0.0511, 0.1104],
    [-1.0701, 0.0873, 0.4243],
    [-0.3957, 0.0404, 0.0949],
    [0.3396, -0.0135, -0.2027],
    [2.3382, -0.0756, 0.2974],
    [0.3036, 0.0261, -0.3957],
    [2.3643, 0.0535, -0.3853],
    [-1.6450, -0.0473, -0.2208],
    [-1.3205, -0.0754, -0.1872],
    [0.3315, 0.0445, -0.1365],
    [0.7666, -0.0461, -0.2300],
    [2.3194, -0.0471, -0.1018],
    [1.9274, -0.0597, 0.4987],
    [-0.6589, 0.0716, -0.6320],
    [-0.7909, 0.0126, -0.4961],
    [1.7534, -0.0462, 0.2082],
];
