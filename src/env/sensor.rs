//! The maze robot's sensor: the RGB-D ray fan ([`RaySensor`]) or the authors' camera
//! row ([`CameraRow`]), as `[maze.sensor] model` chooses.

use super::camera::CameraRow;
use super::physics::World;
pub use super::rays::{RayReading, RaySensor};
use super::robot::Pose;
use crate::scenario::{SensorConfig, SensorModel};

/// The maze robot's sensor, as `[maze.sensor] model` chooses.
#[derive(Clone, Debug, PartialEq)]
pub enum Sensor {
    /// An evenly spaced ray fan with linear depth.
    Rays(RaySensor),
    /// One row of a rendered camera image.
    Camera(CameraRow),
}

impl Sensor {
    /// The sensor a scenario's `[maze.sensor]` describes.
    pub fn new(s: &SensorConfig) -> Self {
        match s.model {
            SensorModel::Rays => {
                Sensor::Rays(RaySensor::new(s.rays, s.fov_deg, s.min_range, s.max_range))
            }
            SensorModel::Camera => Sensor::Camera(CameraRow::new(s)),
        }
    }

    /// Number of rays (camera columns).
    pub fn rays(&self) -> usize {
        match self {
            Sensor::Rays(r) => r.rays(),
            Sensor::Camera(c) => c.rays(),
        }
    }

    /// Observation width: RGB per ray, then one depth per ray.
    pub fn obs_dim(&self) -> usize {
        4 * self.rays()
    }

    /// Writes `[r g b]` per ray, then one depth per ray, into `out`.
    pub fn observe(&self, world: &World, palette: &[[f32; 3]], pose: Pose, out: &mut [f32]) {
        match self {
            Sensor::Rays(r) => r.observe(world, palette, pose, out),
            Sensor::Camera(c) => c.observe(world, palette, pose, out),
        }
    }

    /// The rays as segments with the colour they see, for the recording.
    pub fn readings(&self, world: &World, palette: &[[f32; 3]], pose: Pose) -> Vec<RayReading> {
        match self {
            Sensor::Rays(r) => r.readings(world, palette, pose),
            Sensor::Camera(c) => c.readings(world, palette, pose),
        }
    }
}
