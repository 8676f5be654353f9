//! The maze section of a scenario file: arena, obstacles, goal, starts, robot,
//! sensor, and the evaluation suites.

use super::check::Checker;
use crate::error::Result;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A surface colour as written in a scenario file: RGB channels in 0..=1 (drawn as [`crate::record::Rgb`]).
pub type Color = [f64; 3];

/// A range `[lo, hi]` from which a value is drawn uniformly (`lo == hi`: fixed).
pub type Range = [f64; 2];

/// A fixed box: a wall.
#[derive(Clone, Debug, PartialEq)]
pub struct WallConfig {
    /// Name, used to address its colour in a suite (`left`, `top`, ...).
    pub name: String,
    /// Centre in metres.
    pub center: [f64; 2],
    /// Half extents in metres.
    pub half_extents: [f64; 2],
    /// Training colour.
    pub color: Color,
}

/// A box whose centre is drawn once per maze.
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleConfig {
    /// Name (`obstacle1`, ...).
    pub name: String,
    /// Range of the centre's x.
    pub x: Range,
    /// Range of the centre's y.
    pub y: Range,
    /// Half extents in metres.
    pub half_extents: [f64; 2],
    /// Training colour.
    pub color: Color,
}

/// Where episodes start: pose ranges, drawn per episode (fixed when lo == hi).
#[derive(Clone, Debug, PartialEq)]
pub struct StartConfig {
    /// x in metres.
    pub x: Range,
    /// y in metres.
    pub y: Range,
    /// Heading in degrees from +y, anticlockwise.
    pub theta_deg: Range,
}

impl StartConfig {
    /// Whether every episode starts from the same pose (every range has lo = hi).
    pub fn is_fixed(&self) -> bool {
        [self.x, self.y, self.theta_deg]
            .iter()
            .all(|r| r[0] == r[1])
    }
}

/// The differential-drive robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotConfig {
    /// Disc radius in metres.
    pub radius: f64,
    /// Forward speed in m/s.
    pub speed: f64,
    /// Time step in seconds.
    pub dt: f64,
    /// Heading rate per unit of turn command, rad/s.
    pub turn_gain: f64,
    /// The turn command is clipped to `[-limit, limit]` (unless `command_limits` says
    /// otherwise); the fed-back previous command is divided by it.
    pub command_limit: f64,
    /// Turn command mean = `mean_scale` x network output.
    pub mean_scale: f64,
    /// The clip `[lo, hi]` applied to the sampled command; what is clipped is what
    /// the robot executes and what it is fed back. Default `[-limit, limit]`; the
    /// authors' code applies only the upper limit (`[-inf, 20]`).
    pub command_limits: [f64; 2],
}

/// How the RGB-D observation is formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorModel {
    /// Evenly spaced rays, linear depth `clamp(d, min, max) / max`, flat colours,
    /// black where nothing is in range.
    Rays,
    /// One pixel row of a pinhole camera as pybullet's TinyRenderer draws it: pixel
    /// column angles, planar depth cut at the near and far planes, the depth-buffer
    /// value, shaded colours, the ground and the white clear colour.
    Camera,
}

/// Where a rasteriser samples a pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PixelSample {
    /// At its integer corner, `ndc = 2k / w - 1` (TinyRenderer's rasteriser).
    Corner,
    /// At its centre, `ndc = (2k + 1) / w - 1` (OpenGL's convention).
    Centre,
}

/// The camera of `model = "camera"`: a `columns x image_rows` image with a square
/// field of view `fov_deg`, near plane `min_range`, far plane `max_range`.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraConfig {
    /// Height of the camera above the ground, metres.
    pub height: f64,
    /// Rows of the rendered image.
    pub image_rows: usize,
    /// The image row that is observed (0 = top).
    pub row: usize,
    /// Where pixels are sampled.
    pub pixel_sample: PixelSample,
    /// Direction towards the light, world frame `[x, y, z]` (z up); normalised on use.
    pub light: [f64; 3],
    /// Ambient, diffuse and specular coefficients of the renderer's shading.
    pub shading: [f64; 3],
    /// Colour of the ground plane.
    pub ground_color: Color,
}

/// The RGB-D ray array.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorConfig {
    /// Number of rays.
    pub rays: usize,
    /// Field of view in degrees, centred on the heading.
    pub fov_deg: f64,
    /// Nearest depth in metres.
    pub min_range: f64,
    /// Farthest depth in metres: beyond it a ray sees nothing.
    pub max_range: f64,
    /// Ray fan or camera row.
    pub model: SensorModel,
    /// The camera, for `model = "camera"`.
    pub camera: CameraConfig,
}

/// When contacts and the goal are tested within a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactTiming {
    /// On the pose the step reaches: the robot stops at the first touching pose.
    Ours,
    /// On the pose the step starts from (the authors' collision sphere lags one
    /// step): the robot stops one step after the first touching (or goal) pose.
    Authors,
}

/// The continuous maze (paper section 5.2).
#[derive(Clone, Debug, PartialEq)]
pub struct MazeConfig {
    /// Steps per episode T.
    pub horizon: usize,
    /// Number of fixed training mazes.
    pub training_mazes: usize,
    /// Number of fixed test mazes.
    pub test_mazes: usize,
    /// Seed of the maze draws (shared by every method and training seed).
    pub maze_seed: u64,
    /// Walls.
    pub walls: Vec<WallConfig>,
    /// Obstacles.
    pub obstacles: Vec<ObstacleConfig>,
    /// Goal centre.
    pub goal: [f64; 2],
    /// Goal disc radius (seen by the sensor, passable).
    pub goal_radius: f64,
    /// Goal colour.
    pub goal_color: Color,
    /// Normalised distance under which the goal counts as reached.
    pub goal_distance: f64,
    /// Training start distribution.
    pub start: StartConfig,
    /// Robot.
    pub robot: RobotConfig,
    /// Sensor.
    pub sensor: SensorConfig,
    /// When contacts and the goal are tested.
    pub contact_timing: ContactTiming,
}

impl MazeConfig {
    /// Width of the observation `y_t`: RGB and depth of every ray, then the previous
    /// command divided by its limit (17 rays: 69).
    pub fn obs_dim(&self) -> usize {
        4 * self.sensor.rays + 1
    }
}

/// Which fixed maze set a suite runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MazeSet {
    /// The training mazes.
    Train,
    /// The test mazes.
    Test,
}

/// One evaluation suite: a maze set, optional colour overrides, optional other starts.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteConfig {
    /// Name used in entity paths and tables (`testing`, `swapped-colours`, ...).
    pub name: String,
    /// Maze set.
    pub mazes: MazeSet,
    /// Colour overrides by surface name.
    pub colors: BTreeMap<String, Color>,
    /// Start distribution, if not the training one.
    pub start: Option<StartConfig>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWall {
    name: String,
    center: [f64; 2],
    half_extents: [f64; 2],
    color: Color,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObstacle {
    name: String,
    x: Range,
    y: Range,
    half_extents: [f64; 2],
    color: Color,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStart {
    x: Range,
    y: Range,
    theta_deg: Range,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRobot {
    radius: Option<f64>,
    speed: Option<f64>,
    dt: Option<f64>,
    turn_gain: Option<f64>,
    command_limit: Option<f64>,
    mean_scale: Option<f64>,
    command_limits: Option<[f64; 2]>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSensor {
    rays: Option<usize>,
    fov_deg: Option<f64>,
    min_range: Option<f64>,
    max_range: Option<f64>,
    model: Option<SensorModel>,
    #[serde(default)]
    camera: RawCamera,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCamera {
    height: Option<f64>,
    image_rows: Option<usize>,
    row: Option<usize>,
    pixel_sample: Option<PixelSample>,
    light: Option<[f64; 3]>,
    shading: Option<[f64; 3]>,
    ground_color: Option<Color>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMaze {
    horizon: Option<usize>,
    training_mazes: Option<usize>,
    test_mazes: Option<usize>,
    maze_seed: Option<u64>,
    walls: Vec<RawWall>,
    obstacles: Vec<RawObstacle>,
    goal: [f64; 2],
    goal_radius: Option<f64>,
    goal_color: Option<Color>,
    goal_distance: Option<f64>,
    start: RawStart,
    #[serde(default)]
    robot: RawRobot,
    #[serde(default)]
    sensor: RawSensor,
    contact_timing: Option<ContactTiming>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSuite {
    name: String,
    mazes: MazeSet,
    #[serde(default)]
    colors: BTreeMap<String, Color>,
    start: Option<RawStart>,
}

impl Checker<'_> {
    fn color(&self, key: &str, c: Color) -> Result<Color> {
        if c.iter().all(|v| (0.0..=1.0).contains(v)) {
            Ok(c)
        } else {
            self.fail(key, format!("colour channels must be in 0..=1, got {c:?}"))
        }
    }

    fn range(&self, key: &str, r: Range) -> Result<Range> {
        if r[0].is_finite() && r[1].is_finite() && r[0] <= r[1] {
            Ok(r)
        } else {
            self.fail(key, format!("must be [lo, hi] with lo <= hi, got {r:?}"))
        }
    }

    fn half_extents(&self, key: &str, h: [f64; 2]) -> Result<[f64; 2]> {
        if h.iter().all(|v| v.is_finite() && *v > 0.0) {
            Ok(h)
        } else {
            self.fail(key, format!("half extents must be > 0, got {h:?}"))
        }
    }

    fn start(&self, key: &str, s: RawStart) -> Result<StartConfig> {
        Ok(StartConfig {
            x: self.range(&format!("{key}.x"), s.x)?,
            y: self.range(&format!("{key}.y"), s.y)?,
            theta_deg: self.range(&format!("{key}.theta_deg"), s.theta_deg)?,
        })
    }

    /// A start region (its rectangle widened by the robot's radius) must lie inside the
    /// arena and clear of every fixed wall: a robot starting in a wall collides at once.
    fn start_clear(
        &self,
        key: &str,
        s: &StartConfig,
        walls: &[WallConfig],
        radius: f64,
    ) -> Result<()> {
        let lo = [s.x[0] - radius, s.y[0] - radius];
        let hi = [s.x[1] + radius, s.y[1] + radius];
        let arena = arena(walls);
        if !(lo[0] >= arena[0] && hi[0] <= arena[1] && lo[1] >= arena[2] && hi[1] <= arena[3]) {
            return self.fail(
                key,
                format!(
                    "starts x in {:?}, y in {:?} (with the robot's radius {radius}) reach outside the arena: x in [{}, {}], y in [{}, {}] (the walls' extent)",
                    s.x, s.y, arena[0], arena[1], arena[2], arena[3]
                ),
            );
        }
        if let Some(w) = walls
            .iter()
            .find(|w| overlaps(w.center, w.half_extents, lo, hi))
        {
            return self.fail(
                key,
                format!(
                    "starts x in {:?}, y in {:?} (with the robot's radius {radius}) overlap the wall `{}`",
                    s.x, s.y, w.name
                ),
            );
        }
        Ok(())
    }

    pub(super) fn maze(&self, m: RawMaze) -> Result<MazeConfig> {
        let mut names: Vec<String> = Vec::new();
        let mut walls = Vec::new();
        for (i, w) in m.walls.into_iter().enumerate() {
            let key = format!("maze.walls[{i}]");
            walls.push(WallConfig {
                half_extents: self.half_extents(&format!("{key}.half_extents"), w.half_extents)?,
                color: self.color(&format!("{key}.color"), w.color)?,
                center: w.center,
                name: w.name,
            });
        }
        let mut obstacles = Vec::new();
        for (i, o) in m.obstacles.into_iter().enumerate() {
            let key = format!("maze.obstacles[{i}]");
            obstacles.push(ObstacleConfig {
                x: self.range(&format!("{key}.x"), o.x)?,
                y: self.range(&format!("{key}.y"), o.y)?,
                half_extents: self.half_extents(&format!("{key}.half_extents"), o.half_extents)?,
                color: self.color(&format!("{key}.color"), o.color)?,
                name: o.name,
            });
        }
        for n in walls
            .iter()
            .map(|w| &w.name)
            .chain(obstacles.iter().map(|o| &o.name))
        {
            if n == "goal" || names.contains(n) {
                return self.fail(
                    "maze.walls",
                    format!("surface name `{n}` is used twice (or is the reserved `goal`)"),
                );
            }
            names.push(n.clone());
        }
        let r = m.robot;
        let robot = RobotConfig {
            radius: self.positive("maze.robot.radius", r.radius.unwrap_or(0.3))?,
            speed: self.positive("maze.robot.speed", r.speed.unwrap_or(2.0))?,
            dt: self.positive("maze.robot.dt", r.dt.unwrap_or(0.1))?,
            turn_gain: self.positive("maze.robot.turn_gain", r.turn_gain.unwrap_or(0.2))?,
            command_limit: self
                .positive("maze.robot.command_limit", r.command_limit.unwrap_or(20.0))?,
            mean_scale: self.positive("maze.robot.mean_scale", r.mean_scale.unwrap_or(20.0))?,
            command_limits: [0.0; 2],
        };
        let limits = r
            .command_limits
            .unwrap_or([-robot.command_limit, robot.command_limit]);
        if limits[0].is_nan() || limits[1].is_nan() || !(limits[0] < 0.0 && limits[1] > 0.0) {
            return self.fail(
                "maze.robot.command_limits",
                format!("must be [lo, hi] with lo < 0 < hi (-inf and inf allowed), got {limits:?}"),
            );
        }
        let robot = RobotConfig {
            command_limits: limits,
            ..robot
        };
        let s = m.sensor;
        let sensor = SensorConfig {
            rays: self.at_least("maze.sensor.rays", s.rays.unwrap_or(17), 1)?,
            fov_deg: self.positive("maze.sensor.fov_deg", s.fov_deg.unwrap_or(90.0))?,
            min_range: self.non_negative("maze.sensor.min_range", s.min_range.unwrap_or(0.3))?,
            max_range: self.positive("maze.sensor.max_range", s.max_range.unwrap_or(3.0))?,
            model: s.model.unwrap_or(SensorModel::Rays),
            camera: self.camera(s.camera)?,
        };
        if sensor.fov_deg >= 360.0 {
            return self.fail(
                "maze.sensor.fov_deg",
                format!("must be < 360, got {}", sensor.fov_deg),
            );
        }
        if sensor.min_range >= sensor.max_range {
            return self.fail(
                "maze.sensor.min_range",
                format!(
                    "must be below max_range = {}, got {}",
                    sensor.max_range, sensor.min_range
                ),
            );
        }
        let goal_distance = self.positive("maze.goal_distance", m.goal_distance.unwrap_or(0.12))?;
        let start = self.start("maze.start", m.start)?;
        if walls.is_empty() {
            return self.fail(
                "maze.walls",
                "needs at least one fixed wall: they bound the arena",
            );
        }
        let a = arena(&walls);
        let inside = |p: [f64; 2]| p[0] > a[0] && p[0] < a[1] && p[1] > a[2] && p[1] < a[3];
        if !inside(m.goal) {
            return self.fail(
                "maze.goal",
                format!(
                    "{:?} lies outside the arena: x in [{}, {}], y in [{}, {}] (the walls' extent)",
                    m.goal, a[0], a[1], a[2], a[3]
                ),
            );
        }
        if let Some(w) = walls
            .iter()
            .find(|w| overlaps(w.center, w.half_extents, m.goal, m.goal))
        {
            return self.fail(
                "maze.goal",
                format!("{:?} lies inside the wall `{}`", m.goal, w.name),
            );
        }
        self.start_clear("maze.start", &start, &walls, robot.radius)?;
        for (i, o) in obstacles.iter().enumerate() {
            let lo = [o.x[0] - o.half_extents[0], o.y[0] - o.half_extents[1]];
            let hi = [o.x[1] + o.half_extents[0], o.y[1] + o.half_extents[1]];
            if !(lo[0] >= a[0] && hi[0] <= a[1] && lo[1] >= a[2] && hi[1] <= a[3]) {
                return self.fail(
                    &format!("maze.obstacles[{i}]"),
                    format!(
                        "`{}` (centre x in {:?}, y in {:?}, half extents {:?}) reaches outside the arena: x in [{}, {}], y in [{}, {}]",
                        o.name, o.x, o.y, o.half_extents, a[0], a[1], a[2], a[3]
                    ),
                );
            }
        }
        Ok(MazeConfig {
            horizon: self.at_least("maze.horizon", m.horizon.unwrap_or(80), 1)?,
            training_mazes: self.at_least(
                "maze.training_mazes",
                m.training_mazes.unwrap_or(250),
                1,
            )?,
            test_mazes: self.at_least("maze.test_mazes", m.test_mazes.unwrap_or(20), 1)?,
            maze_seed: m.maze_seed.unwrap_or(2020),
            walls,
            obstacles,
            goal: m.goal,
            goal_radius: self.positive("maze.goal_radius", m.goal_radius.unwrap_or(0.5))?,
            goal_color: self.color("maze.goal_color", m.goal_color.unwrap_or([0.0, 1.0, 0.0]))?,
            goal_distance,
            start,
            robot,
            sensor,
            contact_timing: m.contact_timing.unwrap_or(ContactTiming::Ours),
        })
    }

    /// The camera's settings; the defaults are the authors' (`Robot.py`, `Husky.sensor`
    /// with `w = 17, h = 15`) and TinyRenderer's lighting.
    fn camera(&self, c: RawCamera) -> Result<CameraConfig> {
        let image_rows = self.at_least(
            "maze.sensor.camera.image_rows",
            c.image_rows.unwrap_or(15),
            1,
        )?;
        let row = c.row.unwrap_or(8);
        if row >= image_rows {
            return self.fail(
                "maze.sensor.camera.row",
                format!("must be below image_rows = {image_rows}, got {row}"),
            );
        }
        let light = c.light.unwrap_or([-50.0, 30.0, 100.0]);
        if !light.iter().all(|v| v.is_finite()) || light.iter().all(|v| *v == 0.0) {
            return self.fail(
                "maze.sensor.camera.light",
                format!("must be a finite, non-zero direction, got {light:?}"),
            );
        }
        let shading = c.shading.unwrap_or([0.6, 0.35, 0.05]);
        for (i, v) in shading.iter().enumerate() {
            self.non_negative(&format!("maze.sensor.camera.shading[{i}]"), *v)?;
        }
        Ok(CameraConfig {
            height: self.positive("maze.sensor.camera.height", c.height.unwrap_or(0.5))?,
            image_rows,
            row,
            pixel_sample: c.pixel_sample.unwrap_or(PixelSample::Corner),
            light,
            shading,
            ground_color: self.color(
                "maze.sensor.camera.ground_color",
                c.ground_color.unwrap_or([1.0, 1.0, 1.0]),
            )?,
        })
    }

    pub(super) fn suites(&self, maze: &MazeConfig, raw: Vec<RawSuite>) -> Result<Vec<SuiteConfig>> {
        let surfaces: Vec<&str> = maze
            .walls
            .iter()
            .map(|w| w.name.as_str())
            .chain(maze.obstacles.iter().map(|o| o.name.as_str()))
            .chain(["goal"])
            .collect();
        let mut out: Vec<SuiteConfig> = Vec::new();
        for (i, s) in raw.into_iter().enumerate() {
            let key = format!("suites[{i}]");
            let ok_name = !s.name.is_empty()
                && s.name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_');
            if !ok_name {
                return self.fail(
                    &format!("{key}.name"),
                    format!(
                        "`{}`: use lowercase letters, digits, - and _ (it becomes an entity path)",
                        s.name
                    ),
                );
            }
            if out.iter().any(|o| o.name == s.name) {
                return self.fail(
                    &format!("{key}.name"),
                    format!("suite `{}` is defined twice", s.name),
                );
            }
            for (surface, &c) in &s.colors {
                if !surfaces.contains(&surface.as_str()) {
                    return self.fail(
                        &format!("{key}.colors.{surface}"),
                        format!("no such surface; allowed: {}", surfaces.join(", ")),
                    );
                }
                self.color(&format!("{key}.colors.{surface}"), c)?;
            }
            let start = match s.start {
                Some(st) => {
                    let st = self.start(&format!("{key}.start"), st)?;
                    self.start_clear(&format!("{key}.start"), &st, &maze.walls, maze.robot.radius)?;
                    Some(st)
                }
                None => None,
            };
            out.push(SuiteConfig {
                start,
                name: s.name,
                mazes: s.mazes,
                colors: s.colors,
            });
        }
        if out.is_empty() {
            return self.fail(
                "suites",
                "a maze scenario needs at least one [[suites]] entry",
            );
        }
        Ok(out)
    }
}

/// The arena: the extent of the fixed walls, `[x_lo, x_hi, y_lo, y_hi]`.
fn arena(walls: &[WallConfig]) -> [f64; 4] {
    walls.iter().fold(
        [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ],
        |a, w| {
            let (c, h) = (w.center, w.half_extents);
            [
                a[0].min(c[0] - h[0]),
                a[1].max(c[0] + h[0]),
                a[2].min(c[1] - h[1]),
                a[3].max(c[1] + h[1]),
            ]
        },
    )
}

/// Whether the box `center ± half` meets the rectangle `[lo, hi]` (touching counts).
fn overlaps(center: [f64; 2], half: [f64; 2], lo: [f64; 2], hi: [f64; 2]) -> bool {
    (0..2).all(|k| lo[k] <= center[k] + half[k] && hi[k] >= center[k] - half[k])
}
