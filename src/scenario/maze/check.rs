//! Validation of the maze section: every default filled, every value checked, the
//! geometry fitted to the arena before any work (the suites and the path classifier:
//! [`super::suites`]).

use super::raw::*;
use super::*;
use crate::error::Result;
use crate::scenario::check::Checker;

/// Every default of the maze section: the paper's appendix (robot, ray fan, mazes, the
/// path classifier's arena), and for the camera row the authors' code (`Robot.py`,
/// `Husky.sensor` with `w = 17, h = 15`) and TinyRenderer's lighting.
pub(super) struct Defaults;

impl Defaults {
    const RADIUS: f64 = 0.3;
    const SPEED: f64 = 2.0;
    const DT: f64 = 0.1;
    const TURN_GAIN: f64 = 0.2;
    const COMMAND_LIMIT: f64 = 20.0;
    const MEAN_SCALE: f64 = 20.0;
    const RAYS: usize = 17;
    const FOV_DEG: f64 = 90.0;
    const MIN_RANGE: f64 = 0.3;
    const MAX_RANGE: f64 = 3.0;
    const SENSOR_MODEL: SensorModel = SensorModel::Rays;
    const GOAL_DISTANCE: f64 = 0.12;
    const HORIZON: usize = 80;
    const TRAINING_MAZES: usize = 250;
    const TEST_MAZES: usize = 20;
    const MAZE_SEED: u64 = 2020;
    const GOAL_RADIUS: f64 = 0.5;
    const GOAL_COLOR: Color = [0.0, 1.0, 0.0];
    const CONTACT_TIMING: ContactTiming = ContactTiming::Ours;
    const IMAGE_ROWS: usize = 15;
    const CAMERA_ROW: usize = 8;
    const LIGHT: [f64; 3] = [-50.0, 30.0, 100.0];
    const SHADING: [f64; 3] = [0.6, 0.35, 0.05];
    const CAMERA_HEIGHT: f64 = 0.5;
    const PIXEL_SAMPLE: PixelSample = PixelSample::Corner;
    const GROUND_COLOR: Color = [1.0, 1.0, 1.0];
    const COLUMN_ANGLES: ColumnAngles = ColumnAngles::Pinhole;
    const CAMERA_DEPTH: CameraDepth = CameraDepth::Buffer;
    const GROUND: bool = true;
    const CLEAR_COLOR: Color = [1.0, 1.0, 1.0];
    pub(super) const WALL_BAND: f64 = 1.2;
    pub(super) const WALL_FRACTION: f64 = 0.5;
    pub(super) const CORRIDOR: [f64; 4] = [-1.2, 1.4, 1.5, 8.5];
    pub(super) const LEFT_WALL_X: f64 = -4.9;
    pub(super) const TOP_WALL_Y: f64 = 9.9;
    pub(super) const STRATEGY_WITHIN: f64 = 0.5;
}

impl Checker<'_> {
    pub(super) fn color(&self, key: &str, c: Color) -> Result<Color> {
        if c.iter().all(|v| (0.0..=1.0).contains(v)) {
            Ok(c)
        } else {
            self.fail(key, format!("colour channels must be in 0..=1, got {c:?}"))
        }
    }

    pub(super) fn range(&self, key: &str, r: Range) -> Result<Range> {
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

    pub(super) fn start(&self, key: &str, s: RawStart) -> Result<StartConfig> {
        Ok(StartConfig {
            x: self.range(&format!("{key}.x"), s.x)?,
            y: self.range(&format!("{key}.y"), s.y)?,
            theta_deg: self.range(&format!("{key}.theta_deg"), s.theta_deg)?,
        })
    }

    /// A start region (its rectangle widened by the robot's radius) must lie inside the
    /// arena and clear of every fixed wall: a robot starting in a wall collides at once.
    pub(super) fn start_clear(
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

    pub(in crate::scenario) fn maze(&self, m: RawMaze) -> Result<MazeConfig> {
        let (walls, obstacles) = self.maze_surfaces(m.walls, m.obstacles)?;
        let robot = self.maze_robot(m.robot)?;
        let sensor = self.maze_sensor(m.sensor)?;
        let goal_distance = self.positive(
            "maze.goal_distance",
            m.goal_distance.unwrap_or(Defaults::GOAL_DISTANCE),
        )?;
        let start = self.start("maze.start", m.start)?;
        self.maze_layout(&walls, &obstacles, m.goal, &start, robot.radius)?;
        let routes = self.routes(m.routes, &obstacles)?;
        let mut maze = MazeConfig {
            horizon: self.at_least("maze.horizon", m.horizon.unwrap_or(Defaults::HORIZON), 1)?,
            training_mazes: self.at_least(
                "maze.training_mazes",
                m.training_mazes.unwrap_or(Defaults::TRAINING_MAZES),
                1,
            )?,
            test_mazes: self.at_least(
                "maze.test_mazes",
                m.test_mazes.unwrap_or(Defaults::TEST_MAZES),
                1,
            )?,
            maze_seed: m.maze_seed.unwrap_or(Defaults::MAZE_SEED),
            walls,
            obstacles,
            goal: m.goal,
            goal_radius: self.positive(
                "maze.goal_radius",
                m.goal_radius.unwrap_or(Defaults::GOAL_RADIUS),
            )?,
            goal_color: self.color(
                "maze.goal_color",
                m.goal_color.unwrap_or(Defaults::GOAL_COLOR),
            )?,
            goal_distance,
            start,
            robot,
            sensor,
            contact_timing: m.contact_timing.unwrap_or(Defaults::CONTACT_TIMING),
            suites: Vec::new(),
            evaluate: self.evaluate("maze", m.evaluate)?,
            prune: self.prune("maze", m.prune)?,
            routes,
            first_tab: None,
        };
        // The suites' colours and starts are checked against the walls and obstacles.
        maze.suites = self.suites(&maze, m.suites)?;
        maze.first_tab = self.first_tab(m.first_tab, &maze.suites)?;
        Ok(maze)
    }

    /// The fixed walls and the obstacles, their surface names distinct.
    fn maze_surfaces(
        &self,
        walls_raw: Vec<RawWall>,
        obstacles_raw: Vec<RawObstacle>,
    ) -> Result<(Vec<WallConfig>, Vec<ObstacleConfig>)> {
        let mut names: Vec<String> = Vec::new();
        let mut walls = Vec::new();
        for (i, w) in walls_raw.into_iter().enumerate() {
            let key = format!("maze.walls[{i}]");
            walls.push(WallConfig {
                half_extents: self.half_extents(&format!("{key}.half_extents"), w.half_extents)?,
                color: self.color(&format!("{key}.color"), w.color)?,
                center: w.center,
                name: w.name,
            });
        }
        let mut obstacles = Vec::new();
        for (i, o) in obstacles_raw.into_iter().enumerate() {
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
        Ok((walls, obstacles))
    }

    /// `[maze.robot]`.
    fn maze_robot(&self, r: RawRobot) -> Result<RobotConfig> {
        let robot = RobotConfig {
            radius: self.positive("maze.robot.radius", r.radius.unwrap_or(Defaults::RADIUS))?,
            speed: self.positive("maze.robot.speed", r.speed.unwrap_or(Defaults::SPEED))?,
            dt: self.positive("maze.robot.dt", r.dt.unwrap_or(Defaults::DT))?,
            turn_gain: self.positive(
                "maze.robot.turn_gain",
                r.turn_gain.unwrap_or(Defaults::TURN_GAIN),
            )?,
            command_limit: self.positive(
                "maze.robot.command_limit",
                r.command_limit.unwrap_or(Defaults::COMMAND_LIMIT),
            )?,
            mean_scale: self.positive(
                "maze.robot.mean_scale",
                r.mean_scale.unwrap_or(Defaults::MEAN_SCALE),
            )?,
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
        Ok(robot)
    }

    /// `[maze.sensor]`.
    fn maze_sensor(&self, s: RawSensor) -> Result<SensorConfig> {
        let sensor = SensorConfig {
            rays: self.at_least("maze.sensor.rays", s.rays.unwrap_or(Defaults::RAYS), 1)?,
            fov_deg: self.positive(
                "maze.sensor.fov_deg",
                s.fov_deg.unwrap_or(Defaults::FOV_DEG),
            )?,
            min_range: self.non_negative(
                "maze.sensor.min_range",
                s.min_range.unwrap_or(Defaults::MIN_RANGE),
            )?,
            max_range: self.positive(
                "maze.sensor.max_range",
                s.max_range.unwrap_or(Defaults::MAX_RANGE),
            )?,
            model: s.model.unwrap_or(Defaults::SENSOR_MODEL),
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
        Ok(sensor)
    }

    /// The goal and the start inside the arena the walls bound and clear of them, every
    /// obstacle's range inside it.
    fn maze_layout(
        &self,
        walls: &[WallConfig],
        obstacles: &[ObstacleConfig],
        goal: [f64; 2],
        start: &StartConfig,
        radius: f64,
    ) -> Result<()> {
        if walls.is_empty() {
            return self.fail(
                "maze.walls",
                "needs at least one fixed wall: they bound the arena",
            );
        }
        let a = arena(walls);
        let inside = |p: [f64; 2]| p[0] > a[0] && p[0] < a[1] && p[1] > a[2] && p[1] < a[3];
        if !inside(goal) {
            return self.fail(
                "maze.goal",
                format!(
                    "{:?} lies outside the arena: x in [{}, {}], y in [{}, {}] (the walls' extent)",
                    goal, a[0], a[1], a[2], a[3]
                ),
            );
        }
        if let Some(w) = walls
            .iter()
            .find(|w| overlaps(w.center, w.half_extents, goal, goal))
        {
            return self.fail(
                "maze.goal",
                format!("{:?} lies inside the wall `{}`", goal, w.name),
            );
        }
        self.start_clear("maze.start", start, walls, radius)?;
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
        Ok(())
    }

    /// The camera's settings.
    fn camera(&self, c: RawCamera) -> Result<CameraConfig> {
        let image_rows = self.at_least(
            "maze.sensor.camera.image_rows",
            c.image_rows.unwrap_or(Defaults::IMAGE_ROWS),
            1,
        )?;
        let row = c.row.unwrap_or(Defaults::CAMERA_ROW);
        if row >= image_rows {
            return self.fail(
                "maze.sensor.camera.row",
                format!("must be below image_rows = {image_rows}, got {row}"),
            );
        }
        let light = c.light.unwrap_or(Defaults::LIGHT);
        if !light.iter().all(|v| v.is_finite()) || light.iter().all(|v| *v == 0.0) {
            return self.fail(
                "maze.sensor.camera.light",
                format!("must be a finite, non-zero direction, got {light:?}"),
            );
        }
        let shading = c.shading.unwrap_or(Defaults::SHADING);
        for (i, v) in shading.iter().enumerate() {
            self.non_negative(&format!("maze.sensor.camera.shading[{i}]"), *v)?;
        }
        Ok(CameraConfig {
            height: self.positive(
                "maze.sensor.camera.height",
                c.height.unwrap_or(Defaults::CAMERA_HEIGHT),
            )?,
            image_rows,
            row,
            pixel_sample: c.pixel_sample.unwrap_or(Defaults::PIXEL_SAMPLE),
            light,
            shading,
            ground_color: self.color(
                "maze.sensor.camera.ground_color",
                c.ground_color.unwrap_or(Defaults::GROUND_COLOR),
            )?,
            angles: c.angles.unwrap_or(Defaults::COLUMN_ANGLES),
            depth: c.depth.unwrap_or(Defaults::CAMERA_DEPTH),
            ground: c.ground.unwrap_or(Defaults::GROUND),
            clear_color: self.color(
                "maze.sensor.camera.clear_color",
                c.clear_color.unwrap_or(Defaults::CLEAR_COLOR),
            )?,
        })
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
