//! The maze section as written: every key optional where a default exists, unknown
//! keys rejected by serde.

use super::{
    CameraDepth, Color, ColumnAngles, ContactTiming, MazeSet, PathRuleKind, PixelSample, Range,
    SensorModel,
};
use crate::scenario::evaluation::{RawEvaluate, RawPrune};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawWall {
    pub(super) name: String,
    pub(super) center: [f64; 2],
    pub(super) half_extents: [f64; 2],
    pub(super) color: Color,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawObstacle {
    pub(super) name: String,
    pub(super) x: Range,
    pub(super) y: Range,
    pub(super) half_extents: [f64; 2],
    pub(super) color: Color,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawStart {
    pub(super) x: Range,
    pub(super) y: Range,
    pub(super) theta_deg: Range,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawRobot {
    pub(super) radius: Option<f64>,
    pub(super) speed: Option<f64>,
    pub(super) dt: Option<f64>,
    pub(super) turn_gain: Option<f64>,
    pub(super) command_limit: Option<f64>,
    pub(super) mean_scale: Option<f64>,
    pub(super) command_limits: Option<[f64; 2]>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawSensor {
    pub(super) rays: Option<usize>,
    pub(super) fov_deg: Option<f64>,
    pub(super) min_range: Option<f64>,
    pub(super) max_range: Option<f64>,
    pub(super) model: Option<SensorModel>,
    #[serde(default)]
    pub(super) camera: RawCamera,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawCamera {
    pub(super) height: Option<f64>,
    pub(super) image_rows: Option<usize>,
    pub(super) row: Option<usize>,
    pub(super) pixel_sample: Option<PixelSample>,
    pub(super) light: Option<[f64; 3]>,
    pub(super) shading: Option<[f64; 3]>,
    pub(super) ground_color: Option<Color>,
    pub(super) angles: Option<ColumnAngles>,
    pub(super) depth: Option<CameraDepth>,
    pub(super) ground: Option<bool>,
    pub(super) clear_color: Option<Color>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawMaze {
    pub(super) horizon: Option<usize>,
    pub(super) training_mazes: Option<usize>,
    pub(super) test_mazes: Option<usize>,
    pub(super) maze_seed: Option<u64>,
    pub(super) walls: Vec<RawWall>,
    pub(super) obstacles: Vec<RawObstacle>,
    pub(super) goal: [f64; 2],
    pub(super) goal_radius: Option<f64>,
    pub(super) goal_color: Option<Color>,
    pub(super) goal_distance: Option<f64>,
    pub(super) start: RawStart,
    #[serde(default)]
    pub(super) robot: RawRobot,
    #[serde(default)]
    pub(super) sensor: RawSensor,
    pub(super) contact_timing: Option<ContactTiming>,
    #[serde(default)]
    pub(super) suites: Vec<RawSuite>,
    pub(super) evaluate: Option<RawEvaluate>,
    pub(super) prune: Option<RawPrune>,
    #[serde(default)]
    pub(super) routes: RawRoutes,
    pub(super) first_tab: Option<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawRoutes {
    pub(super) wall_band: Option<f64>,
    pub(super) wall_fraction: Option<f64>,
    pub(super) corridor: Option<[f64; 4]>,
    pub(super) left_wall_x: Option<f64>,
    pub(super) top_wall_y: Option<f64>,
    pub(super) strategy_within: Option<f64>,
    pub(super) path_rule: Option<PathRuleKind>,
    pub(super) route_obstacle: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawSuite {
    pub(super) name: String,
    pub(super) mazes: MazeSet,
    #[serde(default)]
    pub(super) colors: BTreeMap<String, Color>,
    pub(super) start: Option<RawStart>,
}
