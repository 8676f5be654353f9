//! A first-person RGB-D camera by columns. Every wall is vertical and every obstacle an
//! extruded prism, so one 2-D ray per image column is exact: each prism it crosses is
//! kept with its entry and exit distance, and each pixel row takes the first surface
//! whose height interval holds the ray's height there (the top of a prism below the
//! camera included), else the floor or the ceiling.
//!
//! The casts are our own slab and disc intersections rather than parry's: a column
//! needs both the entry and the exit of every prism, which one parry cast does not give.

use crate::scenario::world::{Apartment, DepthEncoding, Footprint, Rect, Texture};

/// Where the camera sits on the robot and what it sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Horizontal field of view in radians (the vertical one follows from the aspect).
    pub fov: f32,
    /// Lens height above the floor in metres.
    pub lens_height: f32,
    /// Lens distance behind the robot's centre in metres.
    pub behind: f32,
}

impl Camera {
    /// The TurtleBot's camera: 90 deg, 0.28 m up, 0.10 m behind the centre.
    pub fn turtlebot(width: usize, height: usize) -> Self {
        Camera {
            width,
            height,
            fov: std::f32::consts::FRAC_PI_2,
            lens_height: 0.28,
            behind: 0.10,
        }
    }

    /// Tangent of column `j`'s horizontal angle (negative left of the centre).
    pub fn column_tan(&self, j: usize) -> f32 {
        ((j as f32 + 0.5) / self.width as f32 * 2.0 - 1.0) * (0.5 * self.fov).tan()
    }

    /// Tangent of row `i`'s elevation (positive above the horizon; row 0 is the top).
    pub fn row_tan(&self, i: usize) -> f32 {
        let half = (0.5 * self.fov).tan() * self.height as f32 / self.width as f32;
        (1.0 - (i as f32 + 0.5) / self.height as f32 * 2.0) * half
    }
}

/// One rendered frame: `height x width` pixels of `[r, g, b, depth]`, row 0 at the
/// top, RGB in [0, 1] and planar depth (along the optical axis) in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// `height x width x 4`, channels innermost.
    pub pixels: Vec<f32>,
}

impl Frame {
    /// A black frame.
    pub fn new(width: usize, height: usize) -> Self {
        Frame {
            width,
            height,
            pixels: vec![0.0; 4 * width * height],
        }
    }

    /// Pixel `(row, col)`'s colour.
    pub fn color(&self, row: usize, col: usize) -> [f32; 3] {
        let k = 4 * (row * self.width + col);
        [self.pixels[k], self.pixels[k + 1], self.pixels[k + 2]]
    }

    /// Pixel `(row, col)`'s planar depth in metres.
    pub fn depth(&self, row: usize, col: usize) -> f32 {
        self.pixels[4 * (row * self.width + col) + 3]
    }

    /// The colour as interleaved 8-bit RGB, for the recording.
    pub fn rgb8(&self) -> Vec<u8> {
        self.pixels
            .chunks_exact(4)
            .flat_map(|p| {
                p[..3]
                    .iter()
                    .map(|&c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)
            })
            .collect()
    }
}

/// Replaces the depth channel of `pixels` (`[r, g, b, depth]` per pixel, as
/// [`Scene::render_into`] writes it) by its encoding: the observation `y_t`.
pub fn encode_depth(pixels: &mut [f32], encoding: DepthEncoding) {
    pixels
        .chunks_exact_mut(4)
        .for_each(|p| p[3] = encoding.encode(p[3]));
}

/// A prism the renderer draws: a footprint, its height, colour and texture.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Prism {
    footprint: Footprint,
    height: f32,
    color: [f32; 3],
    texture: Texture,
    /// Walls take their colour from the room in front of them.
    wall: bool,
}

/// Where one column's ray enters and leaves a prism.
#[derive(Clone, Copy, Debug)]
struct Crossing {
    enter: f32,
    exit: f32,
    normal: [f32; 2],
    prism: usize,
}

/// The scene a camera renders: the apartment's walls and furniture as prisms.
pub struct Scene {
    prisms: Vec<Prism>,
    apartment: Apartment,
}

/// Light comes from this horizontal direction, so faces of different orientation differ.
const LIGHT: [f32; 2] = [0.6, 0.8];

fn face_light(normal: [f32; 2]) -> f32 {
    0.7 + 0.3 * (normal[0] * LIGHT[0] + normal[1] * LIGHT[1]).abs()
}

impl Scene {
    /// The scene of an apartment (walls from [`Apartment::walls`]).
    pub fn new(apartment: &Apartment) -> Self {
        let walls = apartment.walls().into_iter().map(|r| Prism {
            footprint: Footprint::Rect(r),
            height: apartment.height,
            color: [1.0; 3],
            texture: Texture::Panels,
            wall: true,
        });
        let furniture = apartment.furniture.iter().map(|f| Prism {
            footprint: f.footprint,
            height: f.height,
            color: f.color,
            texture: f.texture,
            wall: false,
        });
        Scene {
            prisms: walls.chain(furniture).collect(),
            apartment: apartment.clone(),
        }
    }

    /// Renders what the camera of a robot at `(x, y)` with yaw `yaw` (from +x,
    /// anticlockwise) sees into `frame`.
    pub fn render(&self, camera: &Camera, x: f32, y: f32, yaw: f32, frame: &mut Frame) {
        debug_assert_eq!((frame.width, frame.height), (camera.width, camera.height));
        self.render_into(camera, [x, y, yaw], &mut frame.pixels);
    }

    /// Renders from pose `[x, y, yaw]` into `pixels` (`h x w x [r, g, b, depth]`, see [`Frame`]).
    pub fn render_into(&self, camera: &Camera, pose: [f32; 3], pixels: &mut [f32]) {
        self.render_rows(camera, pose, 0..camera.height, pixels);
    }

    /// Renders the image rows `rows` only into `pixels` (those rows, `rows.len() x w
    /// x 4`): each pixel is the same as in the whole frame, so threads can share one
    /// frame by rows (each finds the columns' crossings itself).
    pub fn render_rows(
        &self,
        camera: &Camera,
        pose: [f32; 3],
        rows: std::ops::Range<usize>,
        pixels: &mut [f32],
    ) {
        let w = camera.width;
        let [x, y, yaw] = pose;
        let fwd = [yaw.cos(), yaw.sin()];
        let right = [fwd[1], -fwd[0]];
        let eye = [x - camera.behind * fwd[0], y - camera.behind * fwd[1]];
        let hc = camera.lens_height;
        debug_assert_eq!(pixels.len(), 4 * w * rows.len());
        let rows: Vec<f32> = rows.map(|i| camera.row_tan(i)).collect();
        let mut crossings: Vec<Crossing> = Vec::with_capacity(self.prisms.len());
        for j in 0..w {
            let u = camera.column_tan(j);
            // Planar depth z sits s = z * len along the unit direction.
            let d = [fwd[0] + u * right[0], fwd[1] + u * right[1]];
            let len = (1.0 + u * u).sqrt();
            let dir = [d[0] / len, d[1] / len];
            crossings.clear();
            for (k, p) in self.prisms.iter().enumerate() {
                if let Some((enter, exit, normal)) = cross(&p.footprint, eye, dir) {
                    crossings.push(Crossing {
                        enter,
                        exit,
                        normal,
                        prism: k,
                    });
                }
            }
            crossings.sort_by(|a, b| a.enter.total_cmp(&b.enter));
            // Nothing beyond the first wall can be seen.
            if let Some(first_wall) = crossings.iter().position(|c| self.prisms[c.prism].wall) {
                crossings.truncate(first_wall + 1);
            }
            for (i, &v) in rows.iter().enumerate() {
                let (z, color) = self.pixel(&crossings, eye, d, len, hc, v);
                let k = 4 * (i * w + j);
                pixels[k..k + 3].copy_from_slice(&color);
                pixels[k + 3] = z;
            }
        }
    }

    /// Planar depth and colour of the pixel whose ray has elevation tangent `v`.
    fn pixel(
        &self,
        crossings: &[Crossing],
        eye: [f32; 2],
        d: [f32; 2],
        len: f32,
        hc: f32,
        v: f32,
    ) -> (f32, [f32; 3]) {
        let top = self.apartment.height;
        for c in crossings {
            let p = &self.prisms[c.prism];
            let z_in = c.enter / len;
            let at_in = hc + z_in * v;
            if at_in < 0.0 {
                break; // the floor comes first
            }
            if at_in <= p.height {
                let hit = [eye[0] + z_in * d[0], eye[1] + z_in * d[1]];
                let u = if c.normal[0].abs() > c.normal[1].abs() {
                    hit[1]
                } else {
                    hit[0]
                };
                let base = if p.wall {
                    let before = [hit[0] - 1e-3 * d[0], hit[1] - 1e-3 * d[1]];
                    self.apartment
                        .room_at(before)
                        .map_or([0.8; 3], |r| r.wall_color)
                } else {
                    p.color
                };
                let s = face_light(c.normal) * p.texture.shade(u, at_in);
                return (z_in, base.map(|b| b * s));
            }
            // Above the prism at its near face: its top shows if the ray comes down
            // onto it before the far face.
            let at_out = hc + c.exit / len * v;
            if v < 0.0 && at_out <= p.height {
                let z = (p.height - hc) / v;
                let hit = [eye[0] + z * d[0], eye[1] + z * d[1]];
                let s = p.texture.shade(hit[0] + hit[1], p.height);
                return (z, p.color.map(|b| b * s));
            }
        }
        if v < 0.0 {
            let z = hc / -v;
            let hit = [eye[0] + z * d[0], eye[1] + z * d[1]];
            let s = Texture::tile(hit[0], hit[1]);
            (z, self.apartment.floor_color.map(|b| b * s))
        } else {
            ((top - hc) / v, self.apartment.ceiling_color)
        }
    }
}

/// Entry distance, exit distance and entry normal of the ray `eye + s dir` through a
/// footprint, if it enters it ahead of the eye.
fn cross(f: &Footprint, eye: [f32; 2], dir: [f32; 2]) -> Option<(f32, f32, [f32; 2])> {
    match *f {
        Footprint::Rect(r) => cross_rect(&r, eye, dir),
        Footprint::Disc { center, radius } => {
            let o = [eye[0] - center[0], eye[1] - center[1]];
            let b = o[0] * dir[0] + o[1] * dir[1];
            let c = o[0] * o[0] + o[1] * o[1] - radius * radius;
            let disc = b * b - c;
            if disc < 0.0 {
                return None;
            }
            let sq = disc.sqrt();
            let (enter, exit) = (-b - sq, -b + sq);
            if enter < 0.0 {
                return None;
            }
            let p = [o[0] + enter * dir[0], o[1] + enter * dir[1]];
            Some((enter, exit, [p[0] / radius, p[1] / radius]))
        }
    }
}

fn cross_rect(r: &Rect, eye: [f32; 2], dir: [f32; 2]) -> Option<(f32, f32, [f32; 2])> {
    let mut enter = f32::NEG_INFINITY;
    let mut exit = f32::INFINITY;
    let mut normal = [0.0; 2];
    for a in 0..2 {
        let (lo, hi) = if a == 0 {
            (r.x[0], r.x[1])
        } else {
            (r.y[0], r.y[1])
        };
        if dir[a] == 0.0 {
            if eye[a] < lo || eye[a] > hi {
                return None;
            }
            continue;
        }
        let (t0, t1) = ((lo - eye[a]) / dir[a], (hi - eye[a]) / dir[a]);
        let (near, far) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
        if near > enter {
            enter = near;
            normal = [0.0; 2];
            normal[a] = -dir[a].signum();
        }
        exit = exit.min(far);
    }
    (enter >= 0.0 && enter <= exit).then_some((enter, exit, normal))
}
