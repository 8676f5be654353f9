//! The maze training key as it was before the canonical one (`crate::train::key`):
//! checkpoints saved then are named by its hash, and `amr rekey` finds them
//! through it and moves them to their canonical folder. Frozen: nothing new goes here.
//!
//! As it was described then: the training key: the text whose hash names a maze job's
//! checkpoint folder.
//!
//! Its first lines are frozen: they print the settings that existed when version 2
//! of the trainer was cut, in the `Debug` form of the structs of that time (mirrored
//! here, so the real configuration types may grow). A setting added since adds a
//! line only when it differs from its default, so every policy trained before it
//! existed keeps its key, and a run with the new setting trains anew.

use crate::scenario::{
    CameraConfig, CameraDepth, ColumnAngles, ContactTiming, MazeConfig, Method, ObstacleConfig,
    Scenario, SensorModel, StartConfig, WallConfig,
};
use crate::train::group_lasso::Penalty;
use crate::train::job::learner_config;

/// The configuration structs of trainer version 2, field for field; only their
/// `Debug` output matters, so the names must not change.
mod v2 {
    use super::{ObstacleConfig, StartConfig, WallConfig};

    #[allow(dead_code)]
    #[derive(Debug)]
    pub(super) struct MazeConfig<'a> {
        pub horizon: usize,
        pub training_mazes: usize,
        pub test_mazes: usize,
        pub maze_seed: u64,
        pub walls: &'a [WallConfig],
        pub obstacles: &'a [ObstacleConfig],
        pub goal: [f64; 2],
        pub goal_radius: f64,
        pub goal_color: [f64; 3],
        pub goal_distance: f64,
        pub start: &'a StartConfig,
        pub robot: RobotConfig,
        pub sensor: SensorConfig,
    }

    #[allow(dead_code)]
    #[derive(Debug)]
    pub(super) struct RobotConfig {
        pub radius: f64,
        pub speed: f64,
        pub dt: f64,
        pub turn_gain: f64,
        pub command_limit: f64,
        pub mean_scale: f64,
    }

    #[allow(dead_code)]
    #[derive(Debug)]
    pub(super) struct PolicyConfig<'a> {
        pub memory_dim: usize,
        pub beta: f64,
        pub hidden: &'a [usize],
    }

    #[allow(dead_code)]
    #[derive(Debug)]
    pub(super) struct SensorConfig {
        pub rays: usize,
        pub fov_deg: f64,
        pub min_range: f64,
        pub max_range: f64,
    }

    /// Where pixels were sampled, under the variant names of the time.
    #[derive(Debug)]
    pub(super) enum PixelSample {
        Corner,
        Centre,
    }

    /// The camera as it was when `model = "camera"` was added.
    #[allow(dead_code)]
    #[derive(Debug)]
    pub(super) struct CameraConfig {
        pub height: f64,
        pub image_rows: usize,
        pub row: usize,
        pub pixel_sample: PixelSample,
        pub light: [f64; 3],
        pub shading: [f64; 3],
        pub ground_color: [f64; 3],
    }
}

/// The camera's line of the key: its first settings frozen, each one added since
/// printed only when it differs from its default (today's camera).
fn camera_line(c: &CameraConfig) -> String {
    let mut line = format!(
        "\nsensor camera {:?}",
        v2::CameraConfig {
            height: c.height,
            image_rows: c.image_rows,
            row: c.row,
            pixel_sample: match c.pixel_sample {
                crate::scenario::PixelSample::Corner => v2::PixelSample::Corner,
                crate::scenario::PixelSample::Center => v2::PixelSample::Centre,
            },
            light: c.light,
            shading: c.shading,
            ground_color: c.ground_color,
        }
    );
    if c.angles != ColumnAngles::Pinhole {
        line += &format!("\ncamera angles {:?}", c.angles);
    }
    if c.depth != CameraDepth::Buffer {
        line += &format!("\ncamera depth {:?}", c.depth);
    }
    if !c.ground {
        line += "\ncamera without ground";
    }
    if c.clear_color != [1.0; 3] {
        line += &format!("\ncamera clear_color {:?}", c.clear_color);
    }
    line
}

fn frozen(cfg: &MazeConfig) -> v2::MazeConfig<'_> {
    let (r, s) = (&cfg.robot, &cfg.sensor);
    v2::MazeConfig {
        horizon: cfg.horizon,
        training_mazes: cfg.training_mazes,
        test_mazes: cfg.test_mazes,
        maze_seed: cfg.maze_seed,
        walls: &cfg.walls,
        obstacles: &cfg.obstacles,
        goal: cfg.goal,
        goal_radius: cfg.goal_radius,
        goal_color: cfg.goal_color,
        goal_distance: cfg.goal_distance,
        start: &cfg.start,
        robot: v2::RobotConfig {
            radius: r.radius,
            speed: r.speed,
            dt: r.dt,
            turn_gain: r.turn_gain,
            command_limit: r.command_limit,
            mean_scale: r.mean_scale,
        },
        sensor: v2::SensorConfig {
            rays: s.rays,
            fov_deg: s.fov_deg,
            min_range: s.min_range,
            max_range: s.max_range,
        },
    }
}

/// Everything that decides what training produces for one method; its hash names the
/// checkpoint folder, so any change to it trains anew. The version counts changes to
/// the trainer's numerics (v2: vectorised tanh/ELU and whole-batch weight gradients).
pub fn training_key(scenario: &Scenario, cfg: &MazeConfig, method: Method) -> String {
    let t = &scenario.train;
    let lambda = learner_config(t, method).lambda;
    let mut key = format!(
        "amr maze training v2\nmaze: {:?}\npolicy: {:?}\nepochs {} rollouts {} learning_rate {} lambda {lambda} gradient {}",
        frozen(cfg),
        v2::PolicyConfig {
            memory_dim: scenario.policy.memory_dim,
            beta: scenario.policy.beta,
            hidden: &scenario.policy.hidden,
        },
        t.epochs,
        t.rollouts,
        t.learning_rate,
        super::gradient_name(t.gradient)
    );
    let limit = cfg.robot.command_limit;
    if cfg.robot.command_limits != [-limit, limit] {
        key += &format!("\ncommand_limits {:?}", cfg.robot.command_limits);
    }
    if cfg.sensor.model == SensorModel::Camera {
        key += &camera_line(&cfg.sensor.camera);
    }
    if cfg.contact_timing != ContactTiming::Ours {
        key += &format!("\ncontact_timing {:?}", cfg.contact_timing);
    }
    if t.penalty != Penalty::Subgradient {
        key += &format!("\npenalty {:?}", t.penalty);
    }
    let group_weight = learner_config(t, method).group_weight;
    if group_weight != Default::default() {
        key += &format!("\ngroup_weight {group_weight:?}");
    }
    if t.logprob_after_end {
        key += "\nlogprob_after_end";
    }
    if scenario.policy.time_varying {
        key += "\npolicy time_varying";
    }
    if t.returns != crate::scenario::ReturnsKind::Trajectory {
        key += &format!("\nreturns {:?} discount {:?}", t.returns, t.discount);
    }
    // What shapes the stored saliency snapshots, effective-dimension curve and sampled
    // rollouts, against the values every policy before these lines was trained with.
    let (r, cutoff) = (&scenario.record, scenario.analysis.saliency_cutoff);
    for (name, value, was) in [
        ("saliency_every", r.saliency_every, 50),
        ("sample_every", r.sample_every, 100),
        ("sample_rollouts", r.sample_rollouts, 8),
    ] {
        if value != was {
            key += &format!("\nrecord.{name} {value}");
        }
    }
    if cutoff != 100.0 {
        key += &format!("\nanalysis.saliency_cutoff {cutoff:?}");
    }
    key
}
