//! The authors' choices, each against values computed by hand: the camera row
//! (column angles, depth-buffer values, the far-plane cut, shading, the ground),
//! the upper-only turn clip and what is fed back, and the one-step-late contact
//! and goal tests.

use amr::env::camera::{depth_buffer, pixel_ndc, shade, CameraRow};
use amr::env::maze::{worlds, MazeBatch, Placement};
use amr::env::physics::{BoxSpec, World};
use amr::env::robot::{DiffDrive, Pose};
use amr::env::sensor::RaySensor;
use amr::env::Env;
use amr::scenario::{self, ContactTiming, EnvConfig, MazeConfig, PixelSample, SensorModel};
use std::path::Path;

fn close(a: f32, b: f64, tol: f64, what: &str) {
    assert!(
        ((a as f64) - b).abs() < tol,
        "{what}: got {a}, expected {b}"
    );
}

/// maze-quick's maze, with the camera sensor.
fn maze(sample: PixelSample) -> MazeConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze-quick.toml");
    let s = scenario::load(&path).unwrap();
    let EnvConfig::Maze(mut cfg) = s.env else {
        panic!("maze-quick is a maze")
    };
    cfg.sensor.model = SensorModel::Camera;
    cfg.sensor.camera.pixel_sample = sample;
    cfg
}

#[test]
fn camera_columns_look_along_the_rasteriser_pixel_positions() {
    // TinyRenderer samples integer screen coordinates: column 0 at the left edge.
    assert_eq!(pixel_ndc(0, 17, PixelSample::Corner), -1.0);
    assert!((pixel_ndc(16, 17, PixelSample::Corner) - 15.0 / 17.0).abs() < 1e-12);
    assert!((pixel_ndc(8, 17, PixelSample::Center)).abs() < 1e-12);
    let cam = CameraRow::new(&maze(PixelSample::Corner).sensor);
    close(cam.offsets[0], 45f64.to_radians(), 1e-6, "leftmost column");
    close(
        cam.offsets[16],
        -(15.0f64 / 17.0).atan(),
        1e-6,
        "rightmost column (41.42 deg)",
    );
    close(
        cam.offsets[8],
        (1.0f64 / 17.0).atan(),
        1e-6,
        "middle column, slightly left",
    );
    let cam = CameraRow::new(&maze(PixelSample::Center).sensor);
    close(
        cam.offsets[0],
        (16.0f64 / 17.0).atan(),
        1e-6,
        "leftmost pixel centre (43.26 deg)",
    );
    close(cam.offsets[8], 0.0, 1e-7, "middle pixel centre");
    close(
        cam.offsets[16],
        -(16.0f64 / 17.0).atan(),
        1e-6,
        "rightmost pixel centre",
    );
    // Not evenly spaced: the outer columns are closer together than the inner ones.
    let rays = RaySensor::new(17, 90.0, 0.3, 3.0);
    assert!((rays.offsets[0] - rays.offsets[1] - (rays.offsets[7] - rays.offsets[8])).abs() < 1e-6);
    assert!(cam.offsets[0] - cam.offsets[1] < cam.offsets[7] - cam.offsets[8]);
}

#[test]
fn depth_buffer_values_and_where_row_8_meets_the_ground() {
    close(depth_buffer(0.3, 0.3, 3.0), 0.0, 1e-7, "near plane");
    close(depth_buffer(0.5, 0.3, 3.0), 4.0 / 9.0, 1e-6, "0.5 m");
    close(depth_buffer(1.0, 0.3, 3.0), 7.0 / 9.0, 1e-6, "1 m");
    close(depth_buffer(2.0, 0.3, 3.0), 17.0 / 18.0, 1e-6, "2 m");
    close(depth_buffer(3.0, 0.3, 3.0), 1.0, 1e-7, "far plane");
    // Row 8 of 15, camera 0.5 m up: sampled at the corner it looks down along
    // ndc_y = 2 * 6 / 15 - 1 = -0.2 and meets the ground at 0.5 / 0.2 = 2.5 m; at
    // the pixel centre along -2/15, at 3.75 m, beyond the far plane.
    let corner = CameraRow::new(&maze(PixelSample::Corner).sensor);
    close(corner.ground_depth.unwrap(), 2.5, 1e-6, "ground depth");
    assert_eq!(
        CameraRow::new(&maze(PixelSample::Center).sensor).ground_depth,
        None
    );
}

#[test]
fn shading_of_two_faces_and_the_ground() {
    let l = [-50.0f32, 30.0, 100.0];
    let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
    let l = l.map(|v| v / n);
    let k = [0.6, 0.35, 0.05];
    // Grey 0.5 -> 127. A face looking along -x gets 0.65 + 0.35 * 50 / 115.758
    // = 0.80118 -> floor(101.75) = 101; one looking along +x faces away: 0.65 -> 82.
    let west = shade([0.5; 3], [-1.0, 0.0, 0.0], l, k);
    let east = shade([0.5; 3], [1.0, 0.0, 0.0], l, k);
    close(west[0], 101.0 / 255.0, 1e-7, "grey face looking west");
    close(east[0], 82.0 / 255.0, 1e-7, "grey face looking east");
    // Red looking north: 0.65 + 0.35 * 30 / 115.758 = 0.74071 -> floor(188.88) = 188.
    let north = shade([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], l, k);
    assert_eq!(north.map(|c| (c * 255.0).round()), [188.0, 0.0, 0.0]);
    // The white ground: 0.65 + 0.35 * 100 / 115.758 = 0.95235 -> 242.
    let ground = shade([1.0; 3], [0.0, 0.0, 1.0], l, k);
    close(ground[1], 242.0 / 255.0, 1e-7, "ground");
}

/// A wall across the heading at planar depth `z`, wide enough for every column.
fn wall_ahead(z: f32) -> World {
    World::new(
        &[BoxSpec {
            surface: 0,
            center: [0.0, z + 0.1],
            half_extents: [20.0, 0.1],
        }],
        ([0.0, -50.0], 0.5, 1),
    )
}

#[test]
fn the_far_plane_cuts_planar_depth_so_edge_columns_reach_4_metres() {
    let cfg = maze(PixelSample::Center);
    let cam = CameraRow::new(&cfg.sensor);
    let palette = [[0.5f32; 3], [0.0, 1.0, 0.0]];
    let pose = Pose {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };
    let mut obs = vec![0.0f32; 68];
    // At planar depth 2.9 every column sees the wall, the edge ones 2.9 / cos(43.26 deg)
    // = 3.98 m away; all with the same depth-buffer value.
    cam.observe(&wall_ahead(2.9), &palette, pose, &mut obs);
    for k in 0..17 {
        close(
            obs[51 + k],
            depth_buffer(2.9, 0.3, 3.0) as f64,
            1e-4,
            "depth at 2.9 m",
        );
    }
    let edge = cam.readings(&wall_ahead(2.9), &palette, pose)[0];
    let reach = (edge.end[0].powi(2) + edge.end[1].powi(2)).sqrt();
    close(
        reach,
        2.9 / (16.0f64 / 17.0).atan().cos(),
        1e-3,
        "edge column's ray length",
    );
    // The linear ray fan cuts the ray length at 3 m: its edge rays see nothing.
    let rays = RaySensor::new(17, 90.0, 0.3, 3.0);
    rays.observe(&wall_ahead(2.9), &palette, pose, &mut obs);
    assert_eq!(obs[51], 1.0, "ray fan edge ray: nothing within 3 m");
    // Beyond the far plane: the clear colour (white) and depth 1 in every column.
    cam.observe(&wall_ahead(3.1), &palette, pose, &mut obs);
    assert!(obs[..51].iter().all(|&c| c == 1.0) && obs[51..].iter().all(|&d| d == 1.0));
    // With the renderer's corner sampling, row 8 sees the ground from 2.5 m on.
    let cam = CameraRow::new(&maze(PixelSample::Corner).sensor);
    cam.observe(&wall_ahead(2.9), &palette, pose, &mut obs);
    close(
        obs[51 + 8],
        depth_buffer(2.5, 0.3, 3.0) as f64,
        1e-6,
        "ground depth value",
    );
    close(obs[3 * 8], 242.0 / 255.0, 1e-6, "ground colour");
    // A wall nearer than the near plane is clipped away; the ray passes through it.
    cam.observe(&wall_ahead(0.2), &palette, pose, &mut obs);
    close(
        obs[51 + 8],
        depth_buffer(2.5, 0.3, 3.0) as f64,
        1e-6,
        "through a clipped wall",
    );
}

#[test]
fn each_camera_part_swaps_for_the_ray_fans_own_and_all_together_give_the_fan() {
    use amr::scenario::{CameraDepth, ColumnAngles};
    let palette = [[0.5f32; 3], [0.0, 1.0, 0.0]];
    let pose = Pose {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };
    let observe = |cfg: &MazeConfig, z: f32| {
        let mut obs = vec![0.0f32; 68];
        CameraRow::new(&cfg.sensor).observe(&wall_ahead(z), &palette, pose, &mut obs);
        obs
    };
    let fan = RaySensor::new(17, 90.0, 0.3, 3.0);
    // Angles: evenly spaced, exactly the fan's rays.
    let mut even = maze(PixelSample::Corner);
    even.sensor.camera.angles = ColumnAngles::Even;
    assert_eq!(CameraRow::new(&even.sensor).offsets, fan.offsets);
    // Depth: the distance along the ray over 3 m, cut at 3 m along the ray. At planar
    // 2.9 m (no ground: pixel centres) the middle column reads 2.9 / 3; the edge
    // column's ray would need 3.98 m, so it sees nothing: depth 1, the clear colour.
    let mut ray = maze(PixelSample::Center);
    ray.sensor.camera.depth = CameraDepth::Ray;
    let obs = observe(&ray, 2.9);
    close(obs[51 + 8], 2.9 / 3.0, 1e-5, "middle column, ray depth");
    assert_eq!(obs[51], 1.0, "edge column beyond 3 m along its ray");
    assert_eq!(&obs[..3], &[1.0, 1.0, 1.0], "edge column: clear colour");
    // Ground: with corner sampling row 8 sees the ground from 2.5 m on; without it
    // the wall at 2.7 m shows through with its own colour and depth.
    let mut bare = maze(PixelSample::Corner);
    close(
        observe(&bare, 2.7)[3 * 8],
        242.0 / 255.0,
        1e-6,
        "ground colour",
    );
    bare.sensor.camera.ground = false;
    let obs = observe(&bare, 2.7);
    close(
        obs[51 + 8],
        depth_buffer(2.7, 0.3, 3.0) as f64,
        1e-4,
        "wall past the ground",
    );
    assert!(
        obs[3 * 8] < 0.5,
        "the grey wall, not the white ground: {}",
        obs[3 * 8]
    );
    // The clear colour: never seen while the ground is drawn (every column ends on
    // it before the far plane), black beyond the far plane without the ground.
    let mut clear = maze(PixelSample::Corner);
    clear.sensor.camera.clear_color = [0.0; 3];
    for z in [0.8, 2.7, 3.5] {
        assert_eq!(observe(&clear, z), observe(&maze(PixelSample::Corner), z));
    }
    clear.sensor.camera.ground = false;
    let obs = observe(&clear, 3.5);
    assert!(obs[..51].iter().all(|&c| c == 0.0) && obs[51..].iter().all(|&d| d == 1.0));
    // Every part swapped (flat shading too): the ray fan, up to the 8-bit colours.
    let mut all = maze(PixelSample::Corner);
    let c = &mut all.sensor.camera;
    c.angles = ColumnAngles::Even;
    c.depth = CameraDepth::Ray;
    c.shading = [1.0, 0.0, 0.0];
    c.ground = false;
    c.clear_color = [0.0; 3];
    for (z, theta) in [(0.8, 0.0), (1.7, 0.3), (2.5, -0.6), (2.9, 0.1), (3.5, 0.0)] {
        let pose = Pose { theta, ..pose };
        let mut cam = vec![0.0f32; 68];
        let mut rays = vec![0.0f32; 68];
        CameraRow::new(&all.sensor).observe(&wall_ahead(z), &palette, pose, &mut cam);
        fan.observe(&wall_ahead(z), &palette, pose, &mut rays);
        for k in 0..68 {
            let tol = if k < 51 { 1.0 / 255.0 } else { 1e-6 };
            close(
                cam[k],
                rays[k] as f64,
                tol,
                &format!("z {z} theta {theta} entry {k}"),
            );
        }
    }
}

#[test]
fn upper_only_turn_clip_is_executed_and_fed_back_unbounded_below() {
    let drive = DiffDrive {
        speed: 2.0,
        dt: 0.1,
        turn_gain: 0.2,
        command_limit: 20.0,
        limits: [f32::NEG_INFINITY, 20.0],
    };
    assert_eq!(drive.clip(-35.0), -35.0);
    assert_eq!(drive.clip(25.0), 20.0);
    let p = drive.step(Pose::default(), drive.clip(-35.0));
    close(
        p.theta,
        -0.7,
        1e-6,
        "heading after -35 for 0.1 s at 0.2 rad/s per unit",
    );
    // In the maze, the executed command divided by 20 is the last observation.
    let mut cfg = maze(PixelSample::Corner);
    cfg.robot.command_limits = [f64::NEG_INFINITY, 20.0];
    let w = worlds(
        &cfg,
        &[Placement {
            obstacles: vec![[-2.0, 6.0], [3.5, 5.0]],
        }],
    );
    let mut env = MazeBatch::new(
        &cfg,
        &w,
        vec![[0.5; 3]; 7],
        vec![Pose {
            x: -4.0,
            y: 0.0,
            theta: 0.0,
        }],
    );
    let mut obs = vec![0.0f32; cfg.obs_dim()];
    env.step(0, -35.0);
    env.observe(0, &mut obs);
    close(obs[68], -1.75, 1e-6, "fed-back command");
    env.step(0, 25.0);
    env.observe(0, &mut obs);
    close(obs[68], 1.0, 1e-6, "fed-back command, clipped above");
}

/// Drives straight up (+y) from `(x, 0.05)` with no turn until the episode ends;
/// returns the final y and how many steps it ran.
fn drive_up(cfg: &MazeConfig, x: f32, timing: ContactTiming) -> (f32, usize, bool, bool) {
    let mut cfg = cfg.clone();
    cfg.contact_timing = timing;
    cfg.obstacles.clear();
    let w = worlds(&cfg, &[Placement { obstacles: vec![] }]);
    let palette = vec![[0.5; 3]; 5];
    let mut env = MazeBatch::new(
        &cfg,
        &w,
        palette,
        vec![Pose {
            x,
            y: 0.05,
            theta: 0.0,
        }],
    );
    let mut steps = 0;
    while env.live(0) && steps < cfg.horizon {
        env.step(0, 0.0);
        steps += 1;
    }
    (env.pose(0).y, steps, env.collided(0), env.at_goal(0))
}

#[test]
fn authors_contact_and_goal_timing_stop_one_step_later() {
    let cfg = maze(PixelSample::Corner);
    // Along x = -4 the robot (radius 0.3) first touches the top wall's face (y = 9.9)
    // at y = 0.05 + 0.2 * 48 = 9.65; the authors test the pose a step behind.
    let (y, steps, hit, _) = drive_up(&cfg, -4.0, ContactTiming::Ours);
    assert!(hit && steps == 48);
    close(y, 9.65, 1e-4, "ours: stopped at the first touching pose");
    let (y, steps, hit, _) = drive_up(&cfg, -4.0, ContactTiming::Authors);
    assert!(hit && steps == 49);
    close(y, 9.85, 1e-4, "authors: one step further");
    // Along x = 3 towards the goal (3, 9): reached when the distance is below
    // 0.12 x 8.95, first at y = 0.05 + 0.2 * 40 = 8.05.
    let (y, steps, _, goal) = drive_up(&cfg, 3.0, ContactTiming::Ours);
    assert!(goal && steps == 40);
    close(y, 8.05, 1e-4, "ours: stopped where the goal counts");
    let (y, steps, _, goal) = drive_up(&cfg, 3.0, ContactTiming::Authors);
    assert!(goal && steps == 41);
    close(y, 8.25, 1e-4, "authors: one step further");
}

/// A grid learner (paper network, one-step gradient) from the one-hot start or zero.
use amr::scenario::FirstMemory;
use amr::train::Learner;

fn grid_learner(
    horizon: usize,
    start: Vec<f64>,
    update_first_memory: amr::scenario::FirstMemory,
    params: Vec<f64>,
) -> amr::train::Reinforce<f64, amr::policy::Categorical> {
    let arch = amr::policy::paper::grid_network(5, 10, 100.0, 5);
    amr::train::Reinforce::new(
        arch,
        params,
        amr::policy::Categorical { n: 5 },
        amr::train::LearnerConfig {
            learning_rate: 0.1,
            lambda: 0.1,
            gradient: amr::policy::Truncation::OneStep,
            logprob_after_end: false,
            update_first_memory,
            penalty: amr::train::group_lasso::Penalty::Subgradient,
            group_weight: Default::default(),
            returns: amr::train::Returns::Trajectory,
        },
        start,
        16,
        horizon,
    )
}

#[test]
fn authors_grid_update_evaluates_step_0_from_a_zero_memory() {
    use amr::env::GridBatch;
    use amr::train::Actions;
    use rand::rngs::StdRng;
    use rand::SeedableRng;
    let grid = amr::scenario::GridConfig {
        horizon: 1,
        ..crate::common::paper_grid()
    };
    let arch = amr::policy::paper::grid_network(5, 10, 100.0, 5);
    let mut rng = StdRng::seed_from_u64(11);
    let params = arch.init_params::<f64>(&mut rng);
    let one_hot: Vec<f64> = (0..10).map(|k| if k == 0 { 1.0 } else { 0.0 }).collect();
    let mut env = GridBatch::new(&grid, 16);
    // The authors' update: roll out from the one-hot start, evaluate step 0 from zero.
    let mut authors = grid_learner(1, one_hot.clone(), FirstMemory::Zero, params.clone());
    authors.gradient(&mut env, Actions::Sample(&mut rng));
    let actions = authors.rollouts().actions.clone();
    // With one step, that is exactly the update of a rollout that started from zero
    // and took the same actions.
    let mut from_zero = grid_learner(1, vec![0.0; 10], FirstMemory::Rollout, params.clone());
    from_zero.gradient(&mut env, Actions::<StdRng, _>::Replay(&actions));
    assert_eq!(authors.rollouts().costs, from_zero.rollouts().costs);
    assert_eq!(authors.grad(), from_zero.grad());
    // And not the update of the one-hot start.
    let mut ours = grid_learner(1, one_hot, FirstMemory::Rollout, params);
    ours.gradient(&mut env, Actions::<StdRng, _>::Replay(&actions));
    assert_ne!(authors.grad(), ours.grad());
}
