//! Validation of the vision section: every default filled (the paper's description;
//! the authors' code where the paper is silent), every value checked. Whether the
//! robot fits at every start and reaches the goal needs the geodesic field, so the
//! vision kind checks that before any work (`kinds::vision::preflight`).

use super::raw::*;
use super::world::{
    ActionModel, Apartment, DepthEncoding, Footprint, Furniture, Rect, Room, Texture,
};
use super::*;
use crate::error::Result;
use crate::scenario::check::Checker;

/// The yaw the authors' code starts from, as written there.
#[allow(clippy::approx_constant)]
const AUTHORS_YAW0_RAD: f64 = 3.14;

pub(super) struct Defaults;

impl Defaults {
    const HORIZON: usize = 200;
    const GOAL: [f64; 2] = [0.0, 0.0];
    const GOAL_RADIUS: f64 = 0.3;
    const ROBOT_RADIUS: f64 = 0.176;
    /// The authors' start: x0 = 2.0, y0 = 3.2, yaw0 = 3.14 rad (their rounding of pi,
    /// kept: 179.9087 deg).
    const ORIGIN: [f64; 3] = [2.0, 3.2, AUTHORS_YAW0_RAD * 180.0 / std::f64::consts::PI];
    const START_HALF_WIDTH: f64 = 2.0;
    const FIELD_CELL: f64 = 0.05;
    const RESOLUTION: [usize; 2] = [128, 128];
    const FOV_DEG: f64 = 90.0;
    const LENS_HEIGHT: f64 = 0.28;
    const LENS_BEHIND: f64 = 0.10;
    const MAX_SPEED: f64 = 0.5;
    const MAX_TURN_DEG: f64 = 90.0;
    /// 15 rad/s x 0.035 m wheel radius.
    const WHEEL_SPEED: f64 = 0.525;
    const AXLE: f64 = 0.23;
    const HOLD: f64 = 0.2;
    const SUBSTEPS: usize = 8;
    const MEAN_SCALE: f64 = 1.0;
    const MIN_VARIANCE: f64 = 0.01;
    /// The authors' clip of the squashed head's log-std.
    const LOG_STD_RANGE: [f64; 2] = [-20.0, 2.0];
    pub(super) const SUITE_EPISODES: usize = 20;
    pub(super) const SUITE_SEED: u64 = 1;
}

impl Checker<'_> {
    pub(super) fn unit_color(&self, key: &str, c: [f64; 3]) -> Result<[f32; 3]> {
        if c.iter().all(|v| (0.0..=1.0).contains(v)) {
            Ok(c.map(|v| v as f32))
        } else {
            self.fail(key, format!("colour channels must be in 0..=1, got {c:?}"))
        }
    }

    fn span(&self, key: &str, r: [f64; 2], strict: bool) -> Result<[f64; 2]> {
        let ok = r[0].is_finite() && r[1].is_finite() && (r[0] < r[1] || (!strict && r[0] == r[1]));
        if ok {
            Ok(r)
        } else {
            let rel = if strict { "<" } else { "<=" };
            self.fail(key, format!("must be [lo, hi] with lo {rel} hi, got {r:?}"))
        }
    }

    pub(in crate::scenario) fn vision(&self, v: RawVision) -> Result<VisionConfig> {
        let origin = v.origin.unwrap_or(Defaults::ORIGIN);
        if !origin.iter().all(|o| o.is_finite()) {
            return self.fail(
                "vision.origin",
                format!("must be finite [x0, y0, yaw0_deg], got {origin:?}"),
            );
        }
        let start = self.vision_start(origin, v.start)?;
        let camera = self.vision_camera(v.camera)?;
        let drive = self.vision_drive(v.drive)?;
        let reward = self.vision_reward(v.reward)?;
        let head = self.vision_head(&v.head)?;
        let apartment = match v.apartment {
            None => Apartment::proposed(),
            Some(a) => self.apartment(a)?,
        };
        if let Err(e) = apartment.check() {
            return self.fail("vision.apartment", e.to_string());
        }
        let suites = self.vision_suites(v.suites, &apartment)?;
        Ok(VisionConfig {
            apartment,
            camera,
            goal: v.goal.unwrap_or(Defaults::GOAL),
            goal_radius: self.positive(
                "vision.goal_radius",
                v.goal_radius.unwrap_or(Defaults::GOAL_RADIUS),
            )?,
            robot_radius: self.positive(
                "vision.robot_radius",
                v.robot_radius.unwrap_or(Defaults::ROBOT_RADIUS),
            )?,
            horizon: self.at_least("vision.horizon", v.horizon.unwrap_or(Defaults::HORIZON), 1)?,
            origin,
            start,
            drive,
            reward,
            head,
            field_cell: self.positive(
                "vision.field_cell",
                v.field_cell.unwrap_or(Defaults::FIELD_CELL),
            )?,
            suites,
            evaluate: self.evaluate("vision", v.evaluate)?,
            prune: self.prune("vision", v.prune)?,
        })
    }

    /// `[vision.start]`, around `origin` by default.
    fn vision_start(&self, origin: [f64; 3], raw: RawStart) -> Result<VisionStart> {
        let start = VisionStart {
            x: self.span(
                "vision.start.x",
                raw.x.unwrap_or([
                    origin[0] - Defaults::START_HALF_WIDTH,
                    origin[0] + Defaults::START_HALF_WIDTH,
                ]),
                false,
            )?,
            y: self.span("vision.start.y", raw.y.unwrap_or([origin[1]; 2]), false)?,
            yaw_deg: self.span(
                "vision.start.yaw_deg",
                raw.yaw_deg.unwrap_or([origin[2]; 2]),
                false,
            )?,
        };
        Ok(start)
    }

    /// `[vision.camera]`.
    fn vision_camera(&self, c: RawCamera) -> Result<VisionCamera> {
        let resolution = c.resolution.unwrap_or(Defaults::RESOLUTION);
        if resolution.iter().any(|&r| !(8..=1024).contains(&r)) {
            return self.fail(
                "vision.camera.resolution",
                format!("must be [width, height] with each in 8..=1024 pixels, got {resolution:?}"),
            );
        }
        let fov_deg = c.fov_deg.unwrap_or(Defaults::FOV_DEG);
        if !(fov_deg > 0.0 && fov_deg < 180.0) {
            return self.fail(
                "vision.camera.fov_deg",
                format!("must be in (0, 180) degrees, got {fov_deg}"),
            );
        }
        let depth = match c.depth.as_deref() {
            None => DepthEncoding::Authors,
            Some(name) => match DepthEncoding::from_name(name) {
                Some(d) => d,
                None => {
                    return self.fail(
                        "vision.camera.depth",
                        format!(
                            "unknown encoding {name:?}; allowed: {:?}",
                            DepthEncoding::NAMES
                        ),
                    )
                }
            },
        };
        let camera = VisionCamera {
            resolution,
            fov_deg,
            height: self.positive(
                "vision.camera.height",
                c.height.unwrap_or(Defaults::LENS_HEIGHT),
            )?,
            behind: self.non_negative(
                "vision.camera.behind",
                c.behind.unwrap_or(Defaults::LENS_BEHIND),
            )?,
            depth,
        };
        Ok(camera)
    }

    /// `[vision.drive]`.
    fn vision_drive(&self, d: RawDrive) -> Result<DriveConfig> {
        let actions = match d.actions.as_deref() {
            None => ActionModel::Unicycle,
            Some(name) => match ActionModel::from_name(name) {
                Some(a) => a,
                None => {
                    return self.fail(
                        "vision.drive.actions",
                        format!(
                            "unknown action model {name:?}; allowed: {:?}",
                            ActionModel::NAMES
                        ),
                    )
                }
            },
        };
        let drive = DriveConfig {
            actions,
            max_speed: self.positive(
                "vision.drive.max_speed",
                d.max_speed.unwrap_or(Defaults::MAX_SPEED),
            )?,
            max_turn_deg: self.positive(
                "vision.drive.max_turn_deg",
                d.max_turn_deg.unwrap_or(Defaults::MAX_TURN_DEG),
            )?,
            wheel_speed: self.positive(
                "vision.drive.wheel_speed",
                d.wheel_speed.unwrap_or(Defaults::WHEEL_SPEED),
            )?,
            axle: self.positive("vision.drive.axle", d.axle.unwrap_or(Defaults::AXLE))?,
            hold: self.positive("vision.drive.hold", d.hold.unwrap_or(Defaults::HOLD))?,
            substeps: self.at_least(
                "vision.drive.substeps",
                d.substeps.unwrap_or(Defaults::SUBSTEPS),
                1,
            )?,
        };
        Ok(drive)
    }

    /// `[vision.reward]`.
    fn vision_reward(&self, r: RawReward) -> Result<RewardConfig> {
        let finite = |key: &str, x: f64| -> Result<f64> {
            if x.is_finite() {
                Ok(x)
            } else {
                self.fail(key, format!("must be finite, got {x}"))
            }
        };
        let reward = RewardConfig {
            goal: finite("vision.reward.goal", r.goal.unwrap_or(100.0))?,
            progress: finite("vision.reward.progress", r.progress.unwrap_or(30.0))?,
            contact: finite("vision.reward.contact", r.contact.unwrap_or(0.5))?,
            heading: finite("vision.reward.heading", r.heading.unwrap_or(0.2))?,
            heading_target_deg: match r.heading_target_deg {
                Some(t) => Some(finite("vision.reward.heading_target_deg", t)?),
                None => None,
            },
        };
        Ok(reward)
    }

    /// `[vision.head]`.
    fn vision_head(&self, h: &RawHead) -> Result<VisionHead> {
        let squashed = match h.distribution.as_deref() {
            None | Some("gaussian") => {
                if h.log_std_range.is_some() {
                    return self.fail(
                        "vision.head.log_std_range",
                        "applies only to distribution = \"squashed\"",
                    );
                }
                None
            }
            Some("squashed") => {
                // The squashed head's spread is a clipped log-std and its mean is not
                // bounded before the squash: a setting that would change either means
                // nothing here. (A base file's default value is let through.)
                let unused = [
                    ("vision.head.mean", h.mean.is_some()),
                    (
                        "vision.head.min_variance",
                        h.min_variance.is_some_and(|v| v != Defaults::MIN_VARIANCE),
                    ),
                ];
                if let Some((key, _)) = unused.iter().find(|(_, set)| *set) {
                    return self.fail(
                        key,
                        "applies only to distribution = \"gaussian\" (the squashed head's mean is mean_scale x output, its spread a log-std clipped to log_std_range)",
                    );
                }
                let [low, high] = h.log_std_range.unwrap_or(Defaults::LOG_STD_RANGE);
                if !(low.is_finite() && high.is_finite() && low < high) {
                    return self.fail(
                        "vision.head.log_std_range",
                        format!("must be two finite numbers, the lower first, got [{low}, {high}]"),
                    );
                }
                Some([low, high])
            }
            Some(other) => {
                return self.fail(
                    "vision.head.distribution",
                    format!(
                        "unknown distribution {other:?}; allowed: [\"gaussian\", \"squashed\"]"
                    ),
                )
            }
        };
        let min_variance = self.positive(
            "vision.head.min_variance",
            h.min_variance.unwrap_or(Defaults::MIN_VARIANCE),
        )?;
        // The squashed head's variance has no floor.
        let floor = if squashed.is_some() {
            0.0
        } else {
            min_variance
        };
        let initial_variance = match h.initial_variance {
            Some(iv) if !(iv.is_finite() && iv > floor) => {
                return self.fail(
                    "vision.head.initial_variance",
                    if squashed.is_some() {
                        format!("must be a finite number above 0, got {iv}")
                    } else {
                        format!(
                            "must be a finite number above min_variance ({min_variance}), got {iv}"
                        )
                    },
                )
            }
            iv => iv,
        };
        let tanh_mean = match h.mean.as_deref() {
            None | Some("tanh") => true,
            Some("linear") => false,
            Some(other) => {
                return self.fail(
                    "vision.head.mean",
                    format!("unknown mean {other:?}; allowed: [\"tanh\", \"linear\"]"),
                )
            }
        };
        let head = VisionHead {
            tanh_mean,
            initial_variance,
            mean_scale: self.positive(
                "vision.head.mean_scale",
                h.mean_scale.unwrap_or(Defaults::MEAN_SCALE),
            )?,
            min_variance,
            squashed,
        };
        Ok(head)
    }

    fn apartment(&self, a: RawApartment) -> Result<Apartment> {
        let b = a.bounds;
        let bounds = Rect::new(b[0] as f32, b[1] as f32, b[2] as f32, b[3] as f32);
        let mut names: Vec<String> = vec!["floor".into(), "ceiling".into()];
        let mut unique = |key: &str, name: &str| -> Result<()> {
            if names.iter().any(|n| n == name) {
                return self.fail(
                    key,
                    format!("the name {name:?} is taken (names address colours in suites)"),
                );
            }
            names.push(name.to_owned());
            Ok(())
        };
        let mut rooms = Vec::new();
        for (i, r) in a.rooms.into_iter().enumerate() {
            let key = format!("vision.apartment.rooms[{i}]");
            unique(&format!("{key}.name"), &r.name)?;
            let x = self.span(&format!("{key}.x"), r.x, true)?;
            let y = self.span(&format!("{key}.y"), r.y, true)?;
            rooms.push(Room {
                area: Rect::new(x[0] as f32, x[1] as f32, y[0] as f32, y[1] as f32),
                wall_color: self.unit_color(&format!("{key}.wall_color"), r.wall_color)?,
                name: r.name,
            });
        }
        let mut furniture = Vec::new();
        for (i, f) in a.furniture.into_iter().enumerate() {
            let key = format!("vision.apartment.furniture[{i}]");
            unique(&format!("{key}.name"), &f.name)?;
            let footprint = match (f.x, f.y, f.center, f.radius) {
                (Some(x), Some(y), None, None) => {
                    let x = self.span(&format!("{key}.x"), x, true)?;
                    let y = self.span(&format!("{key}.y"), y, true)?;
                    Footprint::Rect(Rect::new(x[0] as f32, x[1] as f32, y[0] as f32, y[1] as f32))
                }
                (None, None, Some(c), Some(r)) => Footprint::Disc {
                    center: [c[0] as f32, c[1] as f32],
                    radius: self.positive(&format!("{key}.radius"), r)? as f32,
                },
                _ => {
                    return self.fail(
                        &key,
                        "give a box as x = [x0, x1] and y = [y0, y1], or a disc as center = [x, y] and radius",
                    )
                }
            };
            let texture = match f.texture.as_deref() {
                None => Texture::Plain,
                Some(t) => match Texture::from_name(t) {
                    Some(t) => t,
                    None => {
                        return self.fail(
                            &format!("{key}.texture"),
                            format!("unknown texture {t:?}; allowed: {:?}", Texture::NAMES),
                        )
                    }
                },
            };
            furniture.push(Furniture {
                footprint,
                height: self.positive(&format!("{key}.height"), f.height)? as f32,
                color: self.unit_color(&format!("{key}.color"), f.color)?,
                texture,
                name: f.name,
            });
        }
        let proposed = Apartment::proposed();
        Ok(Apartment {
            bounds,
            rooms,
            furniture,
            height: self.positive(
                "vision.apartment.height",
                a.height.unwrap_or(proposed.height as f64),
            )? as f32,
            floor_color: match a.floor_color {
                Some(c) => self.unit_color("vision.apartment.floor_color", c)?,
                None => proposed.floor_color,
            },
            ceiling_color: match a.ceiling_color {
                Some(c) => self.unit_color("vision.apartment.ceiling_color", c)?,
                None => proposed.ceiling_color,
            },
        })
    }
}
