//! The RGB-D ray array: colour and linear normalised depth along a fan of rays, and
//! what one ray reports (the camera row reports the same).

use super::physics::World;
use super::robot::Pose;

/// What one ray reports, for drawing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayReading {
    /// Where the ray ends (the hit, or the range limit).
    pub end: [f32; 2],
    /// Colour seen (black for nothing, or the camera's clear colour).
    pub color: [f32; 3],
    /// Whether anything was within range.
    pub hit: bool,
}

/// A horizontal fan of rays centred on the heading.
#[derive(Clone, Debug, PartialEq)]
pub struct RaySensor {
    /// Offsets from the heading, left to right, in radians.
    pub offsets: Vec<f32>,
    /// Nearest depth in metres.
    pub min_range: f32,
    /// Farthest depth in metres.
    pub max_range: f32,
}

/// `rays` angles evenly spaced over `fov_deg` degrees, leftmost (positive) first.
pub fn even_offsets(rays: usize, fov_deg: f64) -> Vec<f32> {
    let fov = (fov_deg as f32).to_radians();
    if rays == 1 {
        vec![0.0]
    } else {
        (0..rays)
            .map(|k| fov / 2.0 - fov * k as f32 / (rays - 1) as f32)
            .collect()
    }
}

impl RaySensor {
    /// `rays` rays evenly spaced in angle over `fov_deg` degrees, first ray leftmost.
    pub fn new(rays: usize, fov_deg: f64, min_range: f64, max_range: f64) -> Self {
        RaySensor {
            offsets: even_offsets(rays, fov_deg),
            min_range: min_range as f32,
            max_range: max_range as f32,
        }
    }

    /// Number of rays.
    pub fn rays(&self) -> usize {
        self.offsets.len()
    }

    /// Observation width: RGB per ray, then one depth per ray.
    pub fn obs_dim(&self) -> usize {
        4 * self.rays()
    }

    /// Writes `[r g b]` per ray, then the depths `min(max(d, min), max) / max` (1 when
    /// nothing is in range), into `out`. `palette` gives each surface's colour.
    pub fn observe(&self, world: &World, palette: &[[f32; 3]], pose: Pose, out: &mut [f32]) {
        let n = self.rays();
        for (k, &off) in self.offsets.iter().enumerate() {
            let dir = pose.facing(off);
            match world.cast_ray(pose.xy(), dir, self.max_range) {
                Some(h) => {
                    out[3 * k..3 * k + 3].copy_from_slice(&palette[h.surface]);
                    out[3 * n + k] =
                        h.distance.clamp(self.min_range, self.max_range) / self.max_range;
                }
                None => {
                    out[3 * k..3 * k + 3].fill(0.0);
                    out[3 * n + k] = 1.0;
                }
            }
        }
    }

    /// The rays as segments with the colour they see, for the recording.
    pub fn readings(&self, world: &World, palette: &[[f32; 3]], pose: Pose) -> Vec<RayReading> {
        self.offsets
            .iter()
            .map(|&off| {
                let dir = pose.facing(off);
                let hit = world.cast_ray(pose.xy(), dir, self.max_range);
                let d = hit.map_or(self.max_range, |h| h.distance);
                RayReading {
                    end: [pose.x + d * dir[0], pose.y + d * dir[1]],
                    color: hit.map_or([0.0; 3], |h| palette[h.surface]),
                    hit: hit.is_some(),
                }
            })
            .collect()
    }
}
