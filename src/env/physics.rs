//! The 2-D world: static rapier2d colliders for walls and obstacles, a sensor-only
//! collider for the goal, and parry2d ray casts and point queries against them.
//!
//! This is the only module that sees rapier or parry types (glam vectors); the rest of
//! the crate talks to it in plain `[f32; 2]` arrays.

use parry2d::math::Vector;
use parry2d::query::Ray;
use rapier2d::geometry::{ColliderBuilder, ColliderSet};

/// An axis-aligned box in the world: centre and half extents in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxSpec {
    /// Index into the scenario's surface list (its colour is looked up by it).
    pub surface: usize,
    /// Centre.
    pub center: [f32; 2],
    /// Half extents.
    pub half_extents: [f32; 2],
}

/// What a ray hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance from the ray's origin, in metres.
    pub distance: f32,
    /// The surface hit.
    pub surface: usize,
}

/// What a ray hit, with the surface's outward normal there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceHit {
    /// Distance from the ray's origin, in metres.
    pub distance: f32,
    /// The surface hit.
    pub surface: usize,
    /// Outward unit normal of the surface at the hit.
    pub normal: [f32; 2],
}

/// One maze's static geometry.
pub struct World {
    /// Walls and obstacles as solid colliders, the goal as a sensor collider; each
    /// collider's `user_data` is its surface index.
    colliders: ColliderSet,
}

impl World {
    /// Builds the world from boxes and a goal disc `(centre, radius, surface)`.
    pub fn new(boxes: &[BoxSpec], goal: ([f32; 2], f32, usize)) -> Self {
        let mut colliders = ColliderSet::new();
        for b in boxes {
            colliders.insert(
                ColliderBuilder::cuboid(b.half_extents[0], b.half_extents[1])
                    .translation(Vector::new(b.center[0], b.center[1]))
                    .user_data(b.surface as u128),
            );
        }
        // The robot drives through the goal; the sensor still sees it.
        colliders.insert(
            ColliderBuilder::ball(goal.1)
                .translation(Vector::new(goal.0[0], goal.0[1]))
                .sensor(true)
                .user_data(goal.2 as u128),
        );
        World { colliders }
    }

    /// Number of colliders (walls, obstacles, goal).
    pub fn len(&self) -> usize {
        self.colliders.len()
    }

    /// True if the world has no colliders.
    pub fn is_empty(&self) -> bool {
        self.colliders.is_empty()
    }

    /// The nearest surface along `origin + s * dir` (`dir` of unit length) with `s <= max`.
    pub fn cast_ray(&self, origin: [f32; 2], dir: [f32; 2], max: f32) -> Option<Hit> {
        let ray = Ray::new(
            Vector::new(origin[0], origin[1]),
            Vector::new(dir[0], dir[1]),
        );
        let mut best: Option<Hit> = None;
        for (_, c) in self.colliders.iter() {
            let limit = best.map_or(max, |h| h.distance);
            if let Some(toi) = c.shape().cast_ray(c.position(), &ray, limit, true) {
                if best.is_none_or(|h| toi < h.distance) {
                    best = Some(Hit {
                        distance: toi,
                        surface: c.user_data as usize,
                    });
                }
            }
        }
        best
    }

    /// The nearest surface facing the ray along `origin + s * dir` with `near <= s <= far`,
    /// as a renderer with near-plane clipping and back-face culling sees it: the part
    /// of the ray before `near` is cut away, and a shape that contains the point at
    /// `near` shows only back faces, so the ray passes through it.
    pub fn cast_ray_front(
        &self,
        origin: [f32; 2],
        dir: [f32; 2],
        near: f32,
        far: f32,
    ) -> Option<FaceHit> {
        let start = Vector::new(origin[0] + near * dir[0], origin[1] + near * dir[1]);
        let ray = Ray::new(start, Vector::new(dir[0], dir[1]));
        let mut best: Option<FaceHit> = None;
        for (_, c) in self.colliders.iter() {
            if c.shape().contains_point(c.position(), start) {
                continue;
            }
            let limit = best.map_or(far - near, |h| h.distance - near);
            if let Some(hit) = c
                .shape()
                .cast_ray_and_get_normal(c.position(), &ray, limit, true)
            {
                let distance = near + hit.time_of_impact;
                if best.is_none_or(|h| distance < h.distance) {
                    best = Some(FaceHit {
                        distance,
                        surface: c.user_data as usize,
                        normal: [hit.normal.x, hit.normal.y],
                    });
                }
            }
        }
        best
    }

    /// True if a disc at `center` touches a wall or an obstacle (the goal does not count).
    pub fn disc_touches(&self, center: [f32; 2], radius: f32) -> bool {
        let p = Vector::new(center[0], center[1]);
        self.colliders.iter().any(|(_, c)| {
            !c.is_sensor() && c.shape().distance_to_point(c.position(), p, true) <= radius
        })
    }
}

/// Static solids a disc robot slides along (the vision apartment's walls and furniture).
pub struct Solids {
    colliders: ColliderSet,
}

/// A solid's ground shape for [`Solids::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solid {
    /// Centre and half extents.
    Box([f32; 2], [f32; 2]),
    /// Centre and radius.
    Disc([f32; 2], f32),
}

impl Solids {
    /// Static colliders for `solids`.
    pub fn new(solids: &[Solid]) -> Self {
        let mut colliders = ColliderSet::new();
        for s in solids {
            let b = match *s {
                Solid::Box(c, h) => {
                    ColliderBuilder::cuboid(h[0], h[1]).translation(Vector::new(c[0], c[1]))
                }
                Solid::Disc(c, r) => ColliderBuilder::ball(r).translation(Vector::new(c[0], c[1])),
            };
            colliders.insert(b);
        }
        Solids { colliders }
    }

    /// Moves a disc of `radius` at `to` out of every solid it overlaps, along the
    /// shortest way out (a few rounds, for corners where two solids push): the disc
    /// slides along what it meets. Returns where it ends and whether it was pushed.
    pub fn slide(&self, to: [f32; 2], radius: f32) -> ([f32; 2], bool) {
        let mut p = Vector::new(to[0], to[1]);
        let mut pushed = false;
        for _ in 0..4 {
            let mut moved = false;
            for (_, c) in self.colliders.iter() {
                let proj = c.shape().project_point(c.position(), p, false);
                let away = p - proj.point;
                let d = away.length();
                let out = if proj.is_inside {
                    // Inside: leave through the nearest boundary point.
                    if d > 0.0 {
                        -away / d
                    } else {
                        Vector::new(1.0, 0.0)
                    }
                } else if d < radius - 1e-5 {
                    // (The tolerance keeps a disc left touching from counting again.)
                    if d > 0.0 {
                        away / d
                    } else {
                        Vector::new(1.0, 0.0)
                    }
                } else {
                    continue;
                };
                p = proj.point + out * radius;
                moved = true;
            }
            if !moved {
                break;
            }
            pushed = true;
        }
        ([p.x, p.y], pushed)
    }

    /// Distance from `p` to the nearest solid (0 inside one).
    pub fn clearance(&self, p: [f32; 2]) -> f32 {
        let p = Vector::new(p[0], p[1]);
        self.colliders
            .iter()
            .map(|(_, c)| c.shape().distance_to_point(c.position(), p, true))
            .fold(f32::INFINITY, f32::min)
    }
}
