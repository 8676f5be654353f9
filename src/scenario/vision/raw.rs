//! The vision section as written: every key optional where a default exists, unknown
//! keys rejected by serde.

use crate::scenario::evaluation::{RawEvaluate, RawPrune};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawVision {
    pub(super) horizon: Option<usize>,
    pub(super) goal: Option<[f64; 2]>,
    pub(super) goal_radius: Option<f64>,
    pub(super) robot_radius: Option<f64>,
    pub(super) origin: Option<[f64; 3]>,
    pub(super) field_cell: Option<f64>,
    #[serde(default)]
    pub(super) start: RawStart,
    #[serde(default)]
    pub(super) camera: RawCamera,
    #[serde(default)]
    pub(super) drive: RawDrive,
    #[serde(default)]
    pub(super) reward: RawReward,
    #[serde(default)]
    pub(super) head: RawHead,
    pub(super) apartment: Option<RawApartment>,
    #[serde(default)]
    pub(super) suites: Vec<RawSuite>,
    pub(super) evaluate: Option<RawEvaluate>,
    pub(super) prune: Option<RawPrune>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStart {
    pub(super) x: Option<[f64; 2]>,
    pub(super) y: Option<[f64; 2]>,
    pub(super) yaw_deg: Option<[f64; 2]>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCamera {
    pub(super) resolution: Option<[usize; 2]>,
    pub(super) fov_deg: Option<f64>,
    pub(super) height: Option<f64>,
    pub(super) behind: Option<f64>,
    pub(super) depth: Option<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDrive {
    pub(super) actions: Option<String>,
    pub(super) max_speed: Option<f64>,
    pub(super) max_turn_deg: Option<f64>,
    pub(super) wheel_speed: Option<f64>,
    pub(super) axle: Option<f64>,
    pub(super) hold: Option<f64>,
    pub(super) substeps: Option<usize>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawReward {
    pub(super) goal: Option<f64>,
    pub(super) progress: Option<f64>,
    pub(super) contact: Option<f64>,
    pub(super) heading: Option<f64>,
    pub(super) heading_target_deg: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawHead {
    pub(super) mean_scale: Option<f64>,
    pub(super) min_variance: Option<f64>,
    pub(super) initial_variance: Option<f64>,
    pub(super) mean: Option<String>,
    pub(super) distribution: Option<String>,
    pub(super) log_std_range: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawApartment {
    pub(super) bounds: [f64; 4],
    pub(super) height: Option<f64>,
    pub(super) floor_color: Option<[f64; 3]>,
    pub(super) ceiling_color: Option<[f64; 3]>,
    pub(super) rooms: Vec<RawRoom>,
    #[serde(default)]
    pub(super) furniture: Vec<RawFurniture>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRoom {
    pub(super) name: String,
    pub(super) x: [f64; 2],
    pub(super) y: [f64; 2],
    pub(super) wall_color: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFurniture {
    pub(super) name: String,
    pub(super) x: Option<[f64; 2]>,
    pub(super) y: Option<[f64; 2]>,
    pub(super) center: Option<[f64; 2]>,
    pub(super) radius: Option<f64>,
    pub(super) height: f64,
    pub(super) color: [f64; 3],
    pub(super) texture: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSuite {
    pub(super) name: String,
    pub(super) starts: Option<String>,
    pub(super) offsets: Option<Vec<[f64; 3]>>,
    pub(super) episodes: Option<usize>,
    pub(super) seed: Option<u64>,
    #[serde(default)]
    pub(super) colors: BTreeMap<String, [f64; 3]>,
}
