//! Vision-based indoor navigation (paper section 5.3): a TurtleBot-sized disc robot in
//! an apartment drives to the kitchen on a first-person RGB-D camera.
//!
//! The world is data ([`world::Apartment`]), collisions are parry2d's (the robot
//! slides along walls and furniture), the camera is our column renderer
//! ([`render`]), and progress is measured along the free space ([`geodesic`]).
//! Rewards are the paper's; the batch reports `cost = -return`, so that the trainer's
//! convention (lower is better) holds for every kind.

mod batch;
pub mod geodesic;
pub mod render;

pub use batch::{EpisodeLog, VisionBatch};

use super::physics::{Solid, Solids};
use crate::scenario::world::DepthEncoding;
use crate::scenario::world::{ActionModel, Apartment, Footprint, WorldError};
use crate::scenario::{VisionConfig, VisionStart};
use geodesic::DistanceField;
use rand::Rng;
use render::{encode_depth, Camera, Scene};
use std::collections::BTreeMap;

/// A robot pose: position in metres, yaw in radians from +x, anticlockwise.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// x in metres.
    pub x: f32,
    /// y in metres.
    pub y: f32,
    /// Yaw from +x, anticlockwise.
    pub yaw: f32,
}

impl Pose {
    /// Position as an array.
    pub fn xy(&self) -> [f32; 2] {
        [self.x, self.y]
    }
}

/// How an action becomes motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// What the actions mean.
    pub model: ActionModel,
    /// Top linear speed in m/s (unicycle).
    pub max_speed: f32,
    /// Top angular speed in rad/s (unicycle).
    pub max_turn: f32,
    /// A wheel's top rim speed in m/s (wheel speeds: 15 rad/s x 0.035 m).
    pub wheel_speed: f32,
    /// Distance between the wheels in metres.
    pub axle: f32,
    /// How long one action is held, in seconds.
    pub hold: f32,
    /// Physics sub-steps per action.
    pub substeps: usize,
    /// Whether an action becomes its command through tanh (the squashed head's
    /// samples) rather than a clip to [-1, 1].
    pub squash: bool,
}

impl Drive {
    /// The paper's drive: 0.5 m/s, pi/2 rad/s, 0.2 s in 8 sub-steps.
    pub fn paper() -> Self {
        Drive {
            model: ActionModel::Unicycle,
            max_speed: 0.5,
            max_turn: std::f32::consts::FRAC_PI_2,
            wheel_speed: 15.0 * 0.035,
            axle: 0.23,
            hold: 0.2,
            substeps: 8,
            squash: false,
        }
    }

    /// `(v, omega)` of an action.
    pub fn velocities(&self, u: [f64; 2]) -> (f32, f32) {
        let a = if self.squash {
            u.map(|v| v.tanh() as f32)
        } else {
            u.map(|v| (v as f32).clamp(-1.0, 1.0))
        };
        match self.model {
            ActionModel::Unicycle => (self.max_speed * a[0], self.max_turn * a[1]),
            ActionModel::WheelSpeeds => {
                let (l, r) = (a[0] * self.wheel_speed, a[1] * self.wheel_speed);
                (0.5 * (l + r), (r - l) / self.axle)
            }
        }
    }
}

/// Where the heading term of the reward points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeadingTarget {
    /// The straight-line direction to the goal (the paper).
    Goal,
    /// A fixed yaw in radians (the authors' code, about -135 deg).
    Fixed(f32),
}

/// The paper's reward terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reward {
    /// Reaching the goal.
    pub goal: f64,
    /// Per metre of geodesic progress.
    pub progress: f64,
    /// Subtracted for every step with a contact.
    pub contact: f64,
    /// Times |heading error| in radians, subtracted every step.
    pub heading: f64,
    /// What the heading error is measured against.
    pub heading_target: HeadingTarget,
}

impl Reward {
    /// +100 at the goal, +30 x progress, -0.5 per contact step, -0.2 x |heading error|.
    pub fn paper() -> Self {
        Reward {
            goal: 100.0,
            progress: 30.0,
            contact: 0.5,
            heading: 0.2,
            heading_target: HeadingTarget::Goal,
        }
    }
}

/// Everything the vision kind's episodes share.
pub struct VisionWorld {
    /// The apartment.
    pub apartment: Apartment,
    /// What the camera renders.
    pub scene: Scene,
    /// Walls and furniture as colliders.
    pub solids: Solids,
    /// Geodesic distance to the goal.
    pub field: DistanceField,
    /// The camera.
    pub camera: Camera,
    /// The depth channel's encoding.
    pub depth: DepthEncoding,
    /// Goal position.
    pub goal: [f32; 2],
    /// An episode succeeds within this distance of the goal.
    pub goal_radius: f32,
    /// Robot radius.
    pub radius: f32,
    /// Motion.
    pub drive: Drive,
    /// Reward terms.
    pub reward: Reward,
    /// Steps per episode at most.
    pub horizon: usize,
}

/// The settings a [`VisionWorld`] is built from.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionSetup {
    /// The apartment.
    pub apartment: Apartment,
    /// The camera.
    pub camera: Camera,
    /// The depth channel's encoding.
    pub depth: DepthEncoding,
    /// Goal position.
    pub goal: [f32; 2],
    /// Success radius.
    pub goal_radius: f32,
    /// Robot radius.
    pub radius: f32,
    /// Motion.
    pub drive: Drive,
    /// Reward terms.
    pub reward: Reward,
    /// Steps per episode at most.
    pub horizon: usize,
    /// Cell size of the geodesic field in metres.
    pub field_cell: f32,
}

impl VisionSetup {
    /// The setup a scenario's vision section describes, with a suite's colour
    /// overrides (by room, furniture, `floor` or `ceiling` name) applied.
    pub fn of(cfg: &VisionConfig, colors: &BTreeMap<String, [f64; 3]>) -> Self {
        let mut apartment = cfg.apartment.clone();
        let c = |v: &[f64; 3]| v.map(|x| x as f32);
        for r in &mut apartment.rooms {
            if let Some(v) = colors.get(&r.name) {
                r.wall_color = c(v);
            }
        }
        for f in &mut apartment.furniture {
            if let Some(v) = colors.get(&f.name) {
                f.color = c(v);
            }
        }
        if let Some(v) = colors.get("floor") {
            apartment.floor_color = c(v);
        }
        if let Some(v) = colors.get("ceiling") {
            apartment.ceiling_color = c(v);
        }
        let cam = &cfg.camera;
        let d = &cfg.drive;
        let r = &cfg.reward;
        VisionSetup {
            apartment,
            camera: Camera {
                width: cam.resolution[0],
                height: cam.resolution[1],
                fov: (cam.fov_deg as f32).to_radians(),
                lens_height: cam.height as f32,
                behind: cam.behind as f32,
            },
            depth: cam.depth,
            goal: cfg.goal.map(|v| v as f32),
            goal_radius: cfg.goal_radius as f32,
            radius: cfg.robot_radius as f32,
            drive: Drive {
                model: d.actions,
                max_speed: d.max_speed as f32,
                max_turn: (d.max_turn_deg as f32).to_radians(),
                wheel_speed: d.wheel_speed as f32,
                axle: d.axle as f32,
                hold: d.hold as f32,
                substeps: d.substeps,
                squash: cfg.head.squashed.is_some(),
            },
            reward: Reward {
                goal: r.goal,
                progress: r.progress,
                contact: r.contact,
                heading: r.heading,
                heading_target: match r.heading_target_deg {
                    None => HeadingTarget::Goal,
                    Some(deg) => HeadingTarget::Fixed((deg as f32).to_radians()),
                },
            },
            horizon: cfg.horizon,
            field_cell: cfg.field_cell as f32,
        }
    }
}

/// The start pose `origin + offset` (`[x, y, yaw_deg]` each).
pub fn offset_start(origin: [f64; 3], offset: [f64; 3]) -> Pose {
    Pose {
        x: (origin[0] + offset[0]) as f32,
        y: (origin[1] + offset[1]) as f32,
        yaw: ((origin[2] + offset[2]) as f32).to_radians(),
    }
}

/// Draws `count` training starts from the ranges of `start` (no draw where a range is
/// a single value).
pub fn draw_starts(start: &VisionStart, count: usize, rng: &mut impl Rng) -> Vec<Pose> {
    let draw = |rng: &mut dyn rand::RngCore, r: [f64; 2]| {
        if r[0] == r[1] {
            r[0]
        } else {
            rng.random_range(r[0]..=r[1])
        }
    };
    (0..count)
        .map(|_| {
            let x = draw(rng, start.x);
            let y = draw(rng, start.y);
            let yaw = draw(rng, start.yaw_deg);
            Pose {
                x: x as f32,
                y: y as f32,
                yaw: (yaw as f32).to_radians(),
            }
        })
        .collect()
}

impl VisionWorld {
    /// Checks the apartment and the goal and builds the world.
    pub fn new(s: &VisionSetup) -> Result<Self, WorldError> {
        s.apartment.check()?;
        let mut solids: Vec<Solid> = s
            .apartment
            .walls()
            .iter()
            .map(|r| Solid::Box(r.center(), r.half_extents()))
            .collect();
        solids.extend(s.apartment.furniture.iter().map(|f| match f.footprint {
            Footprint::Rect(r) => Solid::Box(r.center(), r.half_extents()),
            Footprint::Disc { center, radius } => Solid::Disc(center, radius),
        }));
        let world = VisionWorld {
            scene: Scene::new(&s.apartment),
            solids: Solids::new(&solids),
            field: DistanceField::new(&s.apartment, s.goal, s.radius, s.field_cell),
            apartment: s.apartment.clone(),
            camera: s.camera,
            depth: s.depth,
            goal: s.goal,
            goal_radius: s.goal_radius,
            radius: s.radius,
            drive: s.drive,
            reward: s.reward,
            horizon: s.horizon,
        };
        world.check_point("goal", s.goal)?;
        Ok(world)
    }

    /// Refuses a position the robot cannot stand on or from which the goal is out of reach.
    pub fn check_point(&self, object: &str, p: [f32; 2]) -> Result<(), WorldError> {
        let problem = if !self.apartment.in_rooms(p) {
            Some("lies outside every room".to_owned())
        } else if let Some(f) = self
            .apartment
            .furniture
            .iter()
            .find(|f| f.footprint.distance(p) < self.radius)
        {
            Some(format!(
                "puts the robot (radius {} m) into furniture {:?}",
                self.radius, f.name
            ))
        } else if self.apartment.clearance(p) < self.radius {
            Some(format!(
                "puts the robot (radius {} m) into a wall",
                self.radius
            ))
        } else if object != "goal" && !self.field.distance(p).is_finite() {
            Some("cannot reach the goal (no path wide enough for the robot)".to_owned())
        } else {
            None
        };
        match problem {
            Some(problem) => Err(WorldError {
                object: format!("{object} at ({}, {})", p[0], p[1]),
                problem,
            }),
            None => Ok(()),
        }
    }

    /// Width of one observation: `height x width x [r, g, b, depth]`.
    pub fn obs_dim(&self) -> usize {
        4 * self.camera.width * self.camera.height
    }

    /// Renders the observation `y_t` from `pose` into `out`.
    pub fn observe(&self, pose: Pose, out: &mut [f32]) {
        self.observe_rows(pose, 0..self.camera.height, out);
    }

    /// The image rows `rows` of [`VisionWorld::observe`] only, into `out` (those rows).
    pub fn observe_rows(&self, pose: Pose, rows: std::ops::Range<usize>, out: &mut [f32]) {
        self.scene
            .render_rows(&self.camera, [pose.x, pose.y, pose.yaw], rows, out);
        encode_depth(out, self.depth);
    }

    /// Width of one image row of an observation, in floats.
    pub fn row_len(&self) -> usize {
        4 * self.camera.width
    }

    /// The heading error at `pose` in radians, in [0, pi].
    pub fn heading_error(&self, pose: Pose) -> f32 {
        let target = match self.reward.heading_target {
            HeadingTarget::Goal => (self.goal[1] - pose.y).atan2(self.goal[0] - pose.x),
            HeadingTarget::Fixed(yaw) => yaw,
        };
        let d = (pose.yaw - target).rem_euclid(std::f32::consts::TAU);
        d.min(std::f32::consts::TAU - d)
    }

    /// Straight-line distance from `p` to the goal.
    pub fn goal_distance(&self, p: [f32; 2]) -> f32 {
        (p[0] - self.goal[0]).hypot(p[1] - self.goal[1])
    }

    /// One held action from `pose`: the pose after it, the path driven and whether any
    /// sub-step touched a wall or furniture.
    pub fn drive(&self, pose: Pose, u: [f64; 2]) -> (Pose, f32, bool) {
        let (v, w) = self.drive.velocities(u);
        let dt = self.drive.hold / self.drive.substeps as f32;
        let (mut p, mut path, mut contact) = (pose, 0.0, false);
        for _ in 0..self.drive.substeps {
            let to = [p.x + v * dt * p.yaw.cos(), p.y + v * dt * p.yaw.sin()];
            let (at, pushed) = self.solids.slide(to, self.radius);
            path += (at[0] - p.x).hypot(at[1] - p.y);
            contact |= pushed;
            p = Pose {
                x: at[0],
                y: at[1],
                yaw: p.yaw + w * dt,
            };
        }
        (p, path, contact)
    }
}
