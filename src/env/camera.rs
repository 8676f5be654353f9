//! The authors' sensor: one pixel row of a pybullet camera image, as TinyRenderer
//! (pybullet's renderer without a display) draws it.
//!
//! What the renderer does that a plain ray fan does not, each checked in bullet3's
//! `TinyRenderer.cpp`, `our_gl.cpp` and `TinyRendererVisualShapeConverter.cpp`:
//! - pixels are sampled at integer screen coordinates, so column `k` of a `w`-wide
//!   image looks along `ndc = 2k / w - 1` (not the pixel centre), and the image is
//!   flipped vertically after drawing, so row `r` of `h` has `ndc_y = 2 (h - 1 - r) / h - 1`;
//! - depth is the planar (optical-axis) depth `z`, cut at the near and far planes,
//!   returned as the depth-buffer value `f (z - n) / (z (f - n))`;
//! - geometry nearer than the near plane is clipped away and back faces are culled,
//!   so a ray starting inside a shape passes through it;
//! - nothing drawn leaves the clear colour, white, at depth 1;
//! - colours are lit: `c8 = floor(255 c)`, then `min(floor(c8 (a + d max(0, n.l) + s)), 255)`
//!   with ambient `a` 0.6, diffuse `d` 0.35 and specular `s` 0.05 (the specular power
//!   is read from an absent texture, 0, so the specular factor is always 1), `l` the
//!   default light direction (-50, 30, 100) normalised;
//! - the row looks slightly down, so beyond some planar depth it sees the ground.
//!
//! Each of these can be swapped for the ray fan's own (`[maze.sensor.camera]`
//! `angles`, `depth`, `shading`, `ground`, `clear_color`), so that which part of the
//! camera changes what a policy learns can be asked one part at a time.

use super::physics::World;
use super::rays::RayReading;
use super::robot::Pose;
use crate::scenario::{CameraConfig, CameraDepth, ColumnAngles, PixelSample, SensorConfig};

/// One camera row: a column per ray, with the renderer's depth and shading.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraRow {
    /// Horizontal angle of each column from the optical axis, left positive, radians, leftmost first.
    pub offsets: Vec<f32>,
    cos: Vec<f32>,
    /// Near plane, metres of planar depth.
    pub near: f32,
    /// Far plane, metres of planar depth.
    pub far: f32,
    /// Planar depth at which the row meets the ground, when that is before the far plane.
    pub ground_depth: Option<f32>,
    light: [f32; 3],
    shading: [f32; 3],
    ground: [f32; 3],
    depth: CameraDepth,
    clear: [f32; 3],
}

/// Normalised device coordinate of pixel `k` of `n` along one image axis.
pub fn pixel_ndc(k: usize, n: usize, sample: PixelSample) -> f64 {
    let offset = match sample {
        PixelSample::Corner => 0.0,
        PixelSample::Center => 1.0,
    };
    (2.0 * k as f64 + offset) / n as f64 - 1.0
}

/// The depth-buffer value of planar depth `z` for near plane `n` and far plane `f`:
/// 0 at the near plane, 1 at the far plane.
pub fn depth_buffer(z: f32, n: f32, f: f32) -> f32 {
    f * (z - n) / (z * (f - n))
}

impl CameraRow {
    /// The row of `sensor` (its `rays` columns, `fov_deg`, `min_range` and `max_range`
    /// as the field of view and the near and far planes) with `sensor.camera`.
    pub fn new(sensor: &SensorConfig) -> Self {
        let c: &CameraConfig = &sensor.camera;
        let tan_half = (sensor.fov_deg.to_radians() / 2.0).tan();
        let offsets: Vec<f32> = match c.angles {
            ColumnAngles::Pinhole => (0..sensor.rays)
                .map(|k| -(pixel_ndc(k, sensor.rays, c.pixel_sample) * tan_half).atan() as f32)
                .collect(),
            ColumnAngles::Even => super::rays::even_offsets(sensor.rays, sensor.fov_deg),
        };
        // Rows count from the top of the returned image, the rasteriser's from the bottom.
        let ndc_y = match c.pixel_sample {
            PixelSample::Corner => {
                pixel_ndc(c.image_rows - 1 - c.row, c.image_rows, c.pixel_sample)
            }
            PixelSample::Center => -pixel_ndc(c.row, c.image_rows, c.pixel_sample),
        };
        let drop = -ndc_y * tan_half;
        let far = sensor.max_range as f32;
        let ground_depth = (c.ground && drop > 0.0)
            .then(|| (c.height / drop) as f32)
            .filter(|&z| z <= far);
        let norm = c.light.iter().map(|v| v * v).sum::<f64>().sqrt();
        let light = c.light.map(|v| (v / norm) as f32);
        let shading = c.shading.map(|v| v as f32);
        let ground = shade(
            c.ground_color.map(|v| v as f32),
            [0.0, 0.0, 1.0],
            light,
            shading,
        );
        CameraRow {
            cos: offsets.iter().map(|a| a.cos()).collect(),
            offsets,
            near: sensor.min_range as f32,
            far,
            ground_depth,
            light,
            shading,
            ground,
            depth: c.depth,
            clear: c.clear_color.map(|v| v as f32),
        }
    }

    /// Number of columns.
    pub fn rays(&self) -> usize {
        self.offsets.len()
    }

    /// What column `k` sees: colour, depth-buffer value and the 2-D end point of its ray.
    fn column(
        &self,
        world: &World,
        palette: &[[f32; 3]],
        pose: Pose,
        k: usize,
    ) -> ([f32; 3], f32, f32, bool) {
        let (off, cos) = (self.offsets[k], self.cos[k]);
        let dir = pose.facing(off);
        // Where the ray ends along its length: the ground, else the far plane (planar
        // for the depth buffer, along the ray for the fan's depth).
        let far = match self.depth {
            CameraDepth::Buffer => self.far / cos,
            CameraDepth::Ray => self.far,
        };
        // The ground's planar depth and its distance along the ray, when before the end.
        let ground = self
            .ground_depth
            .map(|z| (z, z / cos))
            .filter(|&(_, d)| d <= far);
        // Planar depth `z` and distance `d` of one point of the ray, as the channel holds it.
        let encode = |z: f32, d: f32| match self.depth {
            CameraDepth::Buffer => depth_buffer(z, self.near, self.far),
            CameraDepth::Ray => d.clamp(self.near, self.far) / self.far,
        };
        let end = ground.map_or(far, |(_, d)| d);
        match world.cast_ray_front(pose.xy(), dir, self.near / cos, end) {
            Some(h) => {
                let n = [h.normal[0], h.normal[1], 0.0];
                let c = shade(palette[h.surface], n, self.light, self.shading);
                (c, encode(h.distance * cos, h.distance), h.distance, true)
            }
            None => match ground {
                Some((z, d)) => (self.ground, encode(z, d), d, true),
                None => (self.clear, 1.0, far, false),
            },
        }
    }

    /// Writes `[r g b]` per column, then the depth-buffer values, into `out`.
    pub fn observe(&self, world: &World, palette: &[[f32; 3]], pose: Pose, out: &mut [f32]) {
        let n = self.rays();
        for k in 0..n {
            let (c, depth, _, _) = self.column(world, palette, pose, k);
            out[3 * k..3 * k + 3].copy_from_slice(&c);
            out[3 * n + k] = depth;
        }
    }

    /// The columns' rays as segments with the colour they see, for the recording.
    pub fn readings(&self, world: &World, palette: &[[f32; 3]], pose: Pose) -> Vec<RayReading> {
        (0..self.rays())
            .map(|k| {
                let (color, _, d, hit) = self.column(world, palette, pose, k);
                let dir = pose.facing(self.offsets[k]);
                RayReading {
                    end: [pose.x + d * dir[0], pose.y + d * dir[1]],
                    color,
                    hit,
                }
            })
            .collect()
    }
}

/// TinyRenderer's lit colour of a surface of colour `color` (0..1) with unit normal
/// `normal`, for unit light direction `light` and `[ambient, diffuse, specular]`.
pub fn shade(color: [f32; 3], normal: [f32; 3], light: [f32; 3], k: [f32; 3]) -> [f32; 3] {
    let lambert = (normal[0] * light[0] + normal[1] * light[1] + normal[2] * light[2]).max(0.0);
    let intensity = k[0] + k[1] * lambert + k[2];
    color.map(|c| {
        let c8 = (255.0 * c).floor();
        (c8 * intensity).floor().min(255.0) / 255.0
    })
}
