//! The vision kind's world: the renderer against hand-computed pixels, the geodesic
//! field against hand-computed distances, the drive, the checks that refuse bad
//! worlds, and the convolutional encoder's gradient.

use crate::common::check_gradient;
use amr::env::vision::geodesic::DistanceField;
use amr::env::vision::render::{Camera, Frame, Scene};
use amr::env::vision::{Drive, Pose, Reward, VisionSetup, VisionWorld};
use amr::policy::cnn::{Cnn, CnnSpec, TowerSplit};
use amr::policy::conv::{ConvSpec, Frames};
use amr::policy::Activation;
use amr::scenario::world::{Apartment, DepthEncoding, Footprint, Furniture, Rect, Room, Texture};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// One room `x in [x0, x1], y in [-10, 10]` (walls 2.5 m high), with `furniture`.
fn room(x0: f32, x1: f32, furniture: Vec<Furniture>) -> Apartment {
    Apartment {
        bounds: Rect::new(x0 - 1.0, x1 + 1.0, -11.0, 11.0),
        rooms: vec![Room {
            name: "room".into(),
            area: Rect::new(x0, x1, -10.0, 10.0),
            wall_color: [0.5, 0.5, 0.5],
        }],
        furniture,
        height: 2.5,
        floor_color: [0.6, 0.6, 0.6],
        ceiling_color: [0.9, 0.9, 0.9],
    }
}

fn render(apartment: &Apartment, size: usize, x: f32) -> Frame {
    let camera = Camera::turtlebot(size, size);
    let mut frame = Frame::new(size, size);
    Scene::new(apartment).render(&camera, x, 0.0, 0.0, &mut frame);
    frame
}

#[test]
fn a_wall_facing_the_camera_has_one_planar_depth_and_the_floor_below_it_the_hand_computed_one() {
    // Robot at x = 0 facing +x: the lens is at x = -0.10, 0.28 m up; the wall at x = 2.
    let f = render(&room(-10.0, 2.0, vec![]), 64, 0.0);
    // Row i looks along elevation tan = 1 - (i + 0.5) / 32. The wall (planar depth
    // 2.1 m at every column) spans heights [0, 2.5]: rows with tan >= -0.28 / 2.1.
    for col in [0, 17, 31, 32, 63] {
        for row in 0..=35 {
            assert!(
                (f.depth(row, col) - 2.1).abs() < 1e-4,
                "row {row} col {col}: {}",
                f.depth(row, col)
            );
        }
        for row in 36..64 {
            let tan = 1.0 - (row as f32 + 0.5) / 32.0;
            let floor = 0.28 / -tan;
            assert!(
                (f.depth(row, col) - floor).abs() < 1e-4,
                "row {row} col {col}: {} vs floor {floor}",
                f.depth(row, col)
            );
        }
    }
    // The depth encodings of those pixels: row 36 sees the floor 1.99111 m away;
    // row 63 sees it 0.28444 m away, inside the authors' dead zone.
    assert!((DepthEncoding::Authors.encode(f.depth(36, 5)) - 1.991111 / 5.0).abs() < 1e-5);
    assert_eq!(DepthEncoding::Authors.encode(f.depth(63, 5)), 0.0);
    assert!((DepthEncoding::Clipped.encode(f.depth(63, 5)) - 0.284444 / 5.0).abs() < 1e-5);
    // The wall is lit and coloured, not black.
    assert!(f.color(10, 10).iter().all(|&c| c > 0.2));
}

#[test]
fn a_far_wall_shows_the_ceiling_above_it_and_encodes_beyond_five_metres() {
    let f = render(&room(-10.0, 6.0, vec![]), 64, 0.0);
    // Planar depth 6.1 m: the ceiling (2.22 m above the lens) shows where tan > 2.22 / 6.1.
    for row in 0..64 {
        let tan = 1.0 - (row as f32 + 0.5) / 32.0;
        let want = if tan > 2.22 / 6.1 {
            2.22 / tan
        } else if tan >= -0.28 / 6.1 {
            6.1
        } else {
            0.28 / -tan
        };
        assert!(
            (f.depth(row, 20) - want).abs() < 1e-3,
            "row {row}: {} vs {want}",
            f.depth(row, 20)
        );
    }
    assert_eq!(DepthEncoding::Authors.encode(f.depth(30, 20)), 0.0);
    assert_eq!(DepthEncoding::Clipped.encode(f.depth(30, 20)), 1.0);
    assert!((DepthEncoding::Authors.encode(2.5) - 0.5).abs() < 1e-7);
    assert_eq!(DepthEncoding::Authors.encode(0.49), 0.0);
}

#[test]
fn the_top_of_a_low_table_shows_between_its_front_face_and_the_floor_behind() {
    // A 0.2 m high table x in [1, 1.5], below the 0.28 m lens: its front face at planar
    // depth 1.1 spans tan in [-0.2545, -0.0727]; its top (0.08 m below the lens) shows
    // for tan in (-0.0727, -0.05], at depth 0.08 / -tan.
    let table = Furniture {
        name: "table".into(),
        footprint: Footprint::Rect(Rect::new(1.0, 1.5, -3.0, 3.0)),
        height: 0.2,
        color: [0.8, 0.2, 0.2],
        texture: Texture::Plain,
    };
    let f = render(&room(-10.0, 4.0, vec![table]), 128, 0.0);
    let tan = |row: usize| 1.0 - (row as f32 + 0.5) / 64.0;
    for row in [67, 68] {
        let want = 0.08 / -tan(row);
        assert!(
            (f.depth(row, 64) - want).abs() < 1e-4,
            "row {row}: {} vs the table top at {want}",
            f.depth(row, 64)
        );
        assert!(
            f.color(row, 64)[0] > 2.0 * f.color(row, 64)[1],
            "the top is the table's red"
        );
    }
    for row in 69..=79 {
        assert!(
            (f.depth(row, 64) - 1.1).abs() < 1e-4,
            "row {row}: the front face"
        );
    }
    // Row 66 (tan -0.039) passes 0.2175 m high over the table's far edge and meets the
    // wall at x = 4 (planar depth 4.1) 0.12 m above the floor.
    assert!(
        (f.depth(66, 64) - 4.1).abs() < 1e-4,
        "row 66 sees the wall at x = 4"
    );
}

#[test]
fn geodesic_distance_is_euclidean_along_a_corridor_and_the_hand_computed_detour_around_a_block() {
    let corridor = Apartment {
        bounds: Rect::new(-1.0, 11.0, -1.0, 2.0),
        rooms: vec![Room {
            name: "corridor".into(),
            area: Rect::new(0.0, 10.0, 0.0, 1.0),
            wall_color: [0.5; 3],
        }],
        ..room(0.0, 1.0, vec![])
    };
    let field = DistanceField::new(&corridor, [1.0, 0.5], 0.2, 0.05);
    for x in [1.5, 3.0, 5.55, 8.0, 9.7] {
        let d = field.distance([x, 0.5]);
        assert!((d - (x as f64 - 1.0)).abs() < 1e-5, "x {x}: {d}");
    }
    // Slightly off the axis: still straight (any-angle), not an 8-connected path.
    let d = field.distance([9.0, 0.7]);
    assert!((d - (8.0f64.hypot(0.2))).abs() < 1e-4, "{d}");

    // A block x in [4, 6], y in [0, 4] standing on the bottom wall of a 10 x 6 room;
    // goal (2, 1), start (8, 1), robot radius 0.2. The path wraps the block's two top
    // corners on circles of radius 0.2: two tangents of sqrt(13 - 0.04) = 3.6, two
    // arcs of 0.2 x (90 deg - 30.51 deg) and the 2 m across the top.
    let block = Furniture {
        name: "block".into(),
        footprint: Footprint::Rect(Rect::new(4.0, 6.0, 0.0, 4.0)),
        height: 1.0,
        color: [0.5; 3],
        texture: Texture::Plain,
    };
    let hall = Apartment {
        bounds: Rect::new(-1.0, 11.0, -1.0, 7.0),
        rooms: vec![Room {
            name: "hall".into(),
            area: Rect::new(0.0, 10.0, 0.0, 6.0),
            wall_color: [0.5; 3],
        }],
        furniture: vec![block],
        ..room(0.0, 1.0, vec![])
    };
    let field = DistanceField::new(&hall, [2.0, 1.0], 0.2, 0.05);
    let tangent = (13.0f64 - 0.04).sqrt();
    // The tangent point on the corner circle (centre (6, 4)) seen from (8, 1).
    let touch = (-3.0f64).atan2(2.0) + (0.2 / 13.0f64.sqrt()).acos();
    let arc = 0.2 * (std::f64::consts::FRAC_PI_2 - touch);
    let want = 2.0 * (tangent + arc) + 2.0;
    assert!((want - 9.6153).abs() < 1e-3, "the hand computation: {want}");
    let d = field.distance([8.0, 1.0]);
    // The grid's resolution (0.05 m cells) is the tolerance: the arcs become chords
    // between cell centres that keep the radius.
    assert!((d - want).abs() < 0.05, "around the block: {d} vs {want}");
}

fn proposed_setup() -> VisionSetup {
    VisionSetup {
        apartment: Apartment::proposed(),
        camera: Camera::turtlebot(32, 32),
        depth: DepthEncoding::Authors,
        goal: [0.0, 0.0],
        goal_radius: 0.3,
        radius: 0.176,
        drive: Drive::paper(),
        reward: Reward::paper(),
        horizon: 200,
        field_cell: 0.05,
    }
}

#[test]
fn the_proposed_apartment_is_valid_and_its_geodesic_distances_match_the_reference_grid() {
    let world = VisionWorld::new(&proposed_setup()).expect("the proposed apartment is valid");
    // VISION.md's 8-connected Dijkstra (0.05 m, eroded 0.18 m) gives 3.90 ... 8.82 m;
    // any-angle paths are a little shorter, never longer.
    let reference = [
        (-0.5, 3.90),
        (0.0, 4.37),
        (1.0, 5.37),
        (2.0, 6.32),
        (3.0, 7.32),
        (4.0, 8.32),
        (4.5, 8.82),
    ];
    for (x, r) in reference {
        let d = world.field.distance([x, 3.2]);
        assert!(
            d <= r + 0.02 && d > r - 0.25,
            "x {x}: {d} vs the reference {r}"
        );
    }
    for x in [0.0, 1.0, 2.0, 3.0, 4.0] {
        world
            .check_point("start", [x, 3.2])
            .expect("every training start is free");
    }
}

#[test]
fn bad_worlds_are_refused_naming_the_object() {
    let mut s = proposed_setup();
    s.apartment.rooms[1].area.y[1] = 6.0; // the alcove through the outer wall
    let e = VisionWorld::new(&s).err().expect("refused");
    assert!(
        e.object == "rooms.alcove" && e.problem.contains("open"),
        "{e}"
    );

    let mut s = proposed_setup();
    s.apartment.rooms.push(Room {
        name: "cupboard".into(),
        area: Rect::new(-5.5, -5.0, 4.2, 4.8),
        wall_color: [0.5; 3],
    });
    let e = VisionWorld::new(&s).err().expect("refused");
    assert!(
        e.object == "rooms.cupboard" && e.problem.contains("walled off"),
        "{e}"
    );

    let world = VisionWorld::new(&proposed_setup()).unwrap();
    let e = world.check_point("start", [-3.7, 1.7]).unwrap_err();
    assert!(e.problem.contains("dining-table"), "{e}");
    let e = world.check_point("start", [0.0, 2.0]).unwrap_err();
    assert!(e.problem.contains("outside every room"), "{e}");
    let e = world.check_point("start", [0.0, 2.6]).unwrap_err();
    assert!(e.problem.contains("into a wall"), "{e}");

    // A goal cut off by furniture across the only doorway.
    let mut s = proposed_setup();
    s.apartment.furniture.push(Furniture {
        name: "barrier".into(),
        footprint: Footprint::Rect(Rect::new(-0.9, -0.6, -4.15, 1.55)),
        height: 1.0,
        color: [0.5; 3],
        texture: Texture::Plain,
    });
    let world = VisionWorld::new(&s).unwrap();
    let e = world.check_point("start", [2.0, 3.2]).unwrap_err();
    assert!(e.problem.contains("cannot reach the goal"), "{e}");
}

#[test]
fn the_robot_drives_the_commanded_distance_and_slides_along_a_wall_with_contact() {
    let world = VisionWorld::new(&proposed_setup()).unwrap();
    let start = Pose {
        x: 2.0,
        y: 3.2,
        yaw: std::f32::consts::PI,
    };
    let (p, path, contact) = world.drive(start, [1.0, 0.0]);
    assert!(!contact);
    assert!((path - 0.1).abs() < 1e-5 && (p.x - 1.9).abs() < 1e-5 && (p.y - 3.2).abs() < 1e-5);
    let (p, _, _) = world.drive(start, [0.0, 1.0]);
    assert!((p.yaw - (std::f32::consts::PI + 0.2 * std::f32::consts::FRAC_PI_2)).abs() < 1e-5);
    // Drive at 30 deg into the hallway's north wall (y = 3.85, east of the alcove): the robot ends pressed
    // against it, 0.176 m off, still moving west.
    let mut p = Pose {
        x: 4.8,
        y: 3.5,
        yaw: (150.0f32).to_radians(),
    };
    let mut touched = false;
    for _ in 0..10 {
        let (q, _, c) = world.drive(p, [1.0, 0.0]);
        touched |= c;
        p = q;
    }
    assert!(touched, "the wall was touched");
    assert!((p.y - (3.85 - 0.176)).abs() < 1e-3, "y {}", p.y);
    assert!(p.x < 4.8 - 0.5, "slid west: x {}", p.x);
}

/// The squashed head's samples become commands through tanh, not the clip: a large
/// sample drives at (just under) top speed, a small one at tanh of it.
#[test]
fn a_squashing_drive_turns_samples_into_commands_through_tanh() {
    let clip = Drive::paper();
    let squash = Drive {
        squash: true,
        ..clip
    };
    let (v, w) = squash.velocities([30.0, -0.5]);
    assert!((v - 0.5).abs() < 1e-6, "v {v}");
    let want = std::f32::consts::FRAC_PI_2 * (-0.5f32).tanh();
    assert!((w - want).abs() < 1e-6, "omega {w} vs {want}");
    assert_eq!(
        clip.velocities([30.0, -0.5]),
        (0.5, -0.25 * std::f32::consts::PI)
    );
}

#[test]
fn the_encoder_gradient_matches_finite_differences_for_weights_and_pixels() {
    // Two frames of 12 x 12 x 4 through conv 3@4/2 (5 x 5), conv 4@3/1 (3 x 3), FC 5
    // tanh; then the same convolutions as RGB and depth towers (FC 3 ReLU each),
    // joined by FC 5 tanh.
    let convs = vec![
        ConvSpec {
            filters: 3,
            kernel: 4,
            stride: 2,
        },
        ConvSpec {
            filters: 4,
            kernel: 3,
            stride: 1,
        },
    ];
    for split in [TowerSplit::One, TowerSplit::RgbDepth] {
        let spec = CnnSpec {
            convs: convs.clone(),
            split,
            tower_features: 3,
            activation: Activation::Tanh,
        };
        // Parameters after 7 others, as behind the cell's.
        let cnn = Cnn::new([12, 12, 4], &spec, 5, 7).unwrap();
        assert_eq!(cnn.towers[0].stack.convs[1].output, [3, 3, 4]);
        let towers: Vec<_> = cnn.towers.iter().map(|t| t.channels.clone()).collect();
        match split {
            TowerSplit::One => assert_eq!(towers, vec![0..4]),
            TowerSplit::RgbDepth => assert_eq!(towers, vec![0..3, 3..4]),
        }
        let mut rng = StdRng::seed_from_u64(3);
        let mut params = vec![0.0f64; cnn.params.end];
        cnn.init_params(&mut params, amr::policy::Init::FanIn, &mut rng);
        let n = 2;
        let frames: Vec<f64> = (0..n * cnn.input_dim())
            .map(|_| rng.random_range(0.0..1.0))
            .collect();
        let weights: Vec<f64> = (0..n * 5).map(|_| rng.random_range(-1.0..1.0)).collect();
        let loss = |p: &[f64], x: &[f64]| {
            let mut work = cnn.workspace(n);
            let mut y = vec![0.0; n * 5];
            cnn.forward(p, x, n, &mut work, &mut y);
            y.iter().zip(&weights).map(|(a, b)| a * b).sum::<f64>()
        };
        let mut work = cnn.workspace(n);
        let mut y = vec![0.0; n * 5];
        cnn.forward(&params, &frames, n, &mut work, &mut y);
        // The backward pass from activations saved and put back into a fresh
        // workspace, as training runs it over the tape's frames.
        let mut saved = vec![0.0; n * cnn.activations_len()];
        for (j, out) in saved.chunks_exact_mut(cnn.activations_len()).enumerate() {
            cnn.save_activations(&work, j, out);
        }
        let mut work = cnn.workspace(n);
        for (j, s) in saved.chunks_exact(cnn.activations_len()).enumerate() {
            cnn.load_activations(&mut work, j, s);
        }
        let mut grad = vec![0.0; params.len()];
        let mut d_frames = vec![0.0; frames.len()];
        cnn.backward(
            &params,
            Frames {
                frames: &frames,
                features: &y,
                d_features: &weights,
                n,
            },
            &mut work,
            &mut grad,
            Some(&mut d_frames),
        );
        assert!(
            grad[..7].iter().all(|&g| g == 0.0),
            "nothing outside the encoder's range"
        );
        check_gradient(
            &format!("encoder parameters ({split:?})"),
            &params[7..],
            &grad[7..],
            |p| {
                let full: Vec<f64> = params[..7].iter().chain(p).copied().collect();
                loss(&full, &frames)
            },
            1e-5,
        );
        check_gradient(
            &format!("encoder input ({split:?})"),
            &frames,
            &d_frames,
            |x| loss(&params, x),
            1e-5,
        );
    }
}

/// The paper's encoder (conv 32@8/4, 64@4/2, 64@3/2, FC 256 tanh) on twenty 64 x 64
/// frames, as one stack and as RGB and depth towers, in f32 as training runs it: the
/// features, the parameter gradient and the frames' gradient are the same bits on
/// one, two and three threads (each product's output is cut among them, no sum is),
/// and with or without the frames' gradient.
#[test]
fn the_encoder_gives_the_same_bits_on_any_number_of_threads() {
    use amr::linalg::Threads;
    let convs = [(32, 8, 4), (64, 4, 2), (64, 3, 2)].map(|(filters, kernel, stride)| ConvSpec {
        filters,
        kernel,
        stride,
    });
    for split in [TowerSplit::One, TowerSplit::RgbDepth] {
        let spec = CnnSpec {
            convs: convs.to_vec(),
            split,
            tower_features: 128,
            activation: Activation::Tanh,
        };
        let cnn = Cnn::new([64, 64, 4], &spec, 256, 0).unwrap();
        let mut rng = StdRng::seed_from_u64(11);
        let mut params = vec![0.0f32; cnn.params.end];
        cnn.init_params(&mut params, amr::policy::Init::FanIn, &mut rng);
        let n = 20;
        let frames: Vec<f32> = (0..n * cnn.input_dim())
            .map(|_| rng.random_range(0.0..1.0))
            .collect();
        let d_y: Vec<f32> = (0..n * 256).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut runs = Vec::new();
        for count in [1, 2, 3] {
            let pool = (count > 1).then(|| {
                std::sync::Arc::new(
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(count - 1)
                        .build()
                        .unwrap(),
                )
            });
            let threads = Threads::new(pool);
            assert_eq!(threads.count(), count);
            let mut work = cnn.workspace(n);
            work.set_threads(threads);
            let mut y = vec![0.0f32; n * 256];
            cnn.forward(&params, &frames, n, &mut work, &mut y);
            let mut grad = vec![0.0f32; params.len()];
            let mut d_frames = vec![0.0f32; frames.len()];
            cnn.backward(
                &params,
                Frames {
                    frames: &frames,
                    features: &y,
                    d_features: &d_y,
                    n,
                },
                &mut work,
                &mut grad,
                Some(&mut d_frames),
            );
            assert!(grad.iter().any(|&g| g != 0.0) && d_frames.iter().any(|&g| g != 0.0));
            // Without the frames' gradient (as training runs it) the first layer's
            // weight gradient is built in blocks of rows: the same bits.
            let mut alone = vec![0.0f32; params.len()];
            cnn.backward(
                &params,
                Frames {
                    frames: &frames,
                    features: &y,
                    d_features: &d_y,
                    n,
                },
                &mut work,
                &mut alone,
                None,
            );
            assert!(
                alone
                    .iter()
                    .zip(&grad)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{split:?}, {count} threads: the blocked weight gradient differs"
            );
            runs.push((y, grad, d_frames));
        }
        for (k, run) in runs.iter().enumerate().skip(1) {
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&run.0),
                bits(&runs[0].0),
                "{split:?}: features on {} threads",
                k + 1
            );
            assert_eq!(
                bits(&run.1),
                bits(&runs[0].1),
                "{split:?}: gradient on {} threads",
                k + 1
            );
            assert_eq!(
                bits(&run.2),
                bits(&runs[0].2),
                "{split:?}: frame gradient on {} threads",
                k + 1
            );
        }
    }
}

/// vision.toml cut to seconds: one seed, 64 x 64, 60 steps, three testing starts.
fn short_vision() -> amr::scenario::Scenario {
    use amr::scenario::{EnvConfig, Seeds, SuiteStarts, VisionSuite};
    let mut s = amr::scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vision.toml"),
    )
    .unwrap();
    s.seeds = Seeds { start: 0, count: 1 };
    s.train.checkpoint_every = 0;
    let EnvConfig::Vision(v) = &mut s.env else {
        panic!("vision.toml is a vision scenario")
    };
    v.camera.resolution = [64, 64];
    v.horizon = 60;
    v.suites = vec![VisionSuite {
        name: "testing".into(),
        starts: SuiteStarts::Offsets(vec![
            [0.8835, 0.0, 0.0],
            [-1.0089, 0.0, 0.0],
            [0.4911, 0.0, 0.0],
        ]),
        colors: Default::default(),
    }];
    s
}

/// `[prune]` on a vision scenario: with the proximal penalty some rows of `W_m` are
/// exactly zero after 20 epochs; the network without them (the CNN kept whole) drives
/// as the full one from every start, is smaller, is fine-tuned, saved beside the
/// trained policy, drawn on the map over the full one's path, and loaded again by a
/// second run with the same results.
#[test]
fn a_pruned_vision_policy_drives_as_the_full_one_and_is_saved_recorded_and_reloaded() {
    use amr::kinds::run_scenario;
    use amr::record::reader::entities;
    use amr::run::RunOptions;
    use amr::scenario::Method;
    use amr::train::group_lasso::Penalty;
    let dir = crate::common::TempDir::new("vision-prune");
    let mut s = short_vision();
    s.checkpoints = dir.path().join("checkpoints");
    s.record.path = dir.path().join("first.rrd");
    s.train.methods = vec![Method::Amr];
    s.train.epochs = 20;
    s.train.lambda = 15.0;
    // The row threshold this test was made with (lr 15 sqrt(356) per epoch, a few
    // rows reach zero in 20 epochs), whatever weighting vision.toml chooses.
    s.train.group_weight = amr::scenario::GroupWeight::SqrtSize;
    s.train.penalty = Penalty::Proximal;
    s.env.prune_mut().unwrap().enabled = true;
    s.env.prune_mut().unwrap().fine_tune_epochs = 2;
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        ..Default::default()
    };
    let first = run_scenario(&s, &options).unwrap().results;
    let m = |k: &str| {
        first[0]
            .metrics
            .iter()
            .find(|(n, _)| n == &format!("testing/{k}"))
            .unwrap()
            .1
    };
    let d = m("pruned_memory_dim");
    assert!(d < 100.0 && d > 1.0, "{d} of 100 dimensions kept");
    assert_eq!(d, m("effective_dims"));
    assert!(m("pruned_params") < 179_780.0, "{}", m("pruned_params"));
    assert!(
        m("pruned_max_command_diff") < 1e-4,
        "{}",
        m("pruned_max_command_diff")
    );
    assert!(
        m("pruned_max_return_diff") < 1e-3,
        "{}",
        m("pruned_max_return_diff")
    );
    assert!((m("pruned_return") - m("return")).abs() < 1e-3);
    assert_eq!(m("pruned_return_change"), m("pruned_return") - m("return"));
    for k in ["tuned_return", "tuned_success", "tuned_contact_episodes"] {
        assert!(m(k).is_finite(), "{k}");
    }
    let got = entities(&s.record.path).unwrap();
    for e in [
        "/world/testing/episode_00/amr-pruned/seed_00/path",
        "/world/testing/episode_00/amr-pruned/seed_00/robot",
        "/memory/testing/episode_00/amr-pruned/seed_00/activation",
    ] {
        assert!(got.contains_key(e), "missing {e}");
    }
    let pruned = s
        .checkpoints
        .read_dir()
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path()
        .join("pruned");
    let saved: Vec<_> = std::fs::read_dir(pruned).unwrap().collect();
    assert_eq!(saved.len(), 1, "one reduced policy saved");
    s.record.path = dir.path().join("second.rrd");
    let again = run_scenario(&s, &options).unwrap().results;
    assert_eq!(
        first[0].metrics, again[0].metrics,
        "the saved reduction reloads"
    );
}

/// A vision run small enough for CI (64 x 64 camera, 3 rollouts, 60-step episodes, 25
/// epochs at the paper's lr and lambda, one suite of 3 stored starts), read back from
/// its recording. At this budget nothing is learned yet; what AMR-PG claims here is
/// that its penalty shrinks the memory layer: from the same initial weights (same
/// seed), AMR-PG's `sqrt(g) ||W_m||_2,1` ends below PG's and below its own start,
/// while every promised metric is recorded. The run is repeated on one thread and on
/// two (the encoder splits its products' outputs, the cell its rollouts): the results
/// are bit for bit the same.
#[test]
fn a_short_vision_run_shrinks_amr_pgs_memory_layer_and_is_the_same_on_any_thread_count() {
    use amr::kinds::run_scenario;
    use amr::record::{paths, reader::read_scalars};
    use amr::run::RunOptions;
    let dir = crate::common::TempDir::new("vision-short");
    let mut s = short_vision();
    s.train.epochs = 25;
    s.train.save_checkpoints = false;
    s.record.saliency_every = 5;
    let mut runs = Vec::new();
    for threads in [1, 2] {
        s.record.path = dir.path().join(format!("short-{threads}.rrd"));
        let options = RunOptions {
            verbosity: amr::run::Verbosity::Silent,
            threads,
            ..Default::default()
        };
        let summary = run_scenario(&s, &options).unwrap();
        runs.push(summary.results);
    }
    let bits = |r: &[amr::run::SeedResult]| -> Vec<(String, u64)> {
        r.iter()
            .flat_map(|x| {
                x.metrics
                    .iter()
                    .map(move |(k, v)| (format!("{:?} {k}", x.method), v.to_bits()))
            })
            .collect()
    };
    assert_eq!(bits(&runs[0]), bits(&runs[1]), "one thread and two differ");
    let path = dir.path().join("short-2.rrd");
    let curves = read_scalars(&path, "curves/group_lasso", paths::EPOCH).unwrap();
    let last = |m: &str| {
        let c = &curves[&format!("/curves/group_lasso/{m}/seed_00")];
        (c[0].1, c[c.len() - 1].1)
    };
    let ((pg0, pg1), (amr0, amr1)) = (last("pg"), last("amr"));
    assert_eq!(pg0, amr0, "both start from the seed's weights");
    assert!(
        amr1 < pg1 && amr1 < amr0,
        "AMR-PG {amr0} -> {amr1}, PG {pg0} -> {pg1}"
    );
    let results = read_scalars(&path, "results", paths::SEED).unwrap();
    for m in ["pg", "amr"] {
        for metric in crate::common::VISION_RESULT_METRICS {
            assert!(
                results.contains_key(&format!("/results/{m}/testing/{metric}")),
                "no {m} {metric}"
            );
        }
    }
}

/// Bad vision input stops before any work with the file, the key and what is allowed,
/// and leaves no recording behind.
#[test]
fn bad_vision_scenarios_are_refused_naming_the_key() {
    use amr::kinds::run_scenario;
    use amr::run::RunOptions;
    let dir = crate::common::TempDir::new("vision-bad");
    let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vision.toml");
    let out = dir.path().join("bad.rrd");
    let write = |extra: &str| {
        let p = dir.path().join("bad.toml");
        let text = format!(
            // One epoch: should a case be accepted after all, it ends fast and fails.
            "base = {:?}\nname = \"bad\"\ndescription = \"bad\"\nseeds = 1\n[train]\nepochs = 1\nsave_checkpoints = false\ncheckpoint_every = 0\n[record]\npath = {:?}\n{extra}",
            base.display().to_string(),
            out.display().to_string()
        );
        std::fs::write(&p, text).unwrap();
        p
    };
    let refused = |extra: &str, key: &str, words: &[&str]| {
        let p = write(extra);
        let e = match amr::scenario::load(&p) {
            Err(e) => e,
            Ok(s) => run_scenario(
                &s,
                &RunOptions {
                    verbosity: amr::run::Verbosity::Silent,
                    ..Default::default()
                },
            )
            .err()
            .unwrap_or_else(|| panic!("accepted: {extra}")),
        };
        let msg = e.to_string();
        assert!(
            msg.contains("bad.toml") && msg.contains(key),
            "{extra}: {msg}"
        );
        for w in words {
            assert!(msg.contains(w), "{extra}: {msg} lacks {w}");
        }
        assert!(!out.exists(), "a recording was written");
    };
    refused(
        "[vision.camera]\ndepth = \"log\"\n",
        "vision.camera.depth",
        &["authors", "clipped"],
    );
    refused(
        "[vision.camera]\nresolution = [32, 32]\n",
        "policy.encoder.convs",
        &["does not fit"],
    );
    refused(
        "[policy.encoder]\ntower_features = 64\n",
        "policy.encoder.tower_features",
        &["rgb-depth"],
    );
    refused(
        "[policy.encoder]\ntowers = \"rgb\"\n",
        "towers",
        &["one", "rgb-depth"],
    );
    refused(
        // (3.0, 3.8): 5 cm below the hallway's north wall, east of the alcove.
        "[[vision.suites]]\nname = \"wall\"\noffsets = [[1.0, 0.6, 0.0]]\n",
        "vision.suites[0]",
        &["wall"],
    );
    refused(
        "[[vision.suites]]\nname = \"t\"\nstarts = \"nowhere\"\n",
        "vision.suites[0].starts",
        &["authors-testing"],
    );
    refused(
        "[prune]\ncost_tolerance = -1.0\n",
        "prune.cost_tolerance",
        &[">= 0"],
    );
    refused(
        "[policy]\nreadout = [128, 0]\n",
        "policy.readout",
        &[">= 1"],
    );
    refused(
        "[vision.head]\ndistribution = \"beta\"\n",
        "vision.head.distribution",
        &["squashed", "gaussian"],
    );
    refused(
        "[vision.head]\ndistribution = \"squashed\"\nmean = \"tanh\"\n",
        "vision.head.mean",
        &["distribution = \"gaussian\""],
    );
    refused(
        "[vision.head]\ndistribution = \"squashed\"\nmin_variance = 0.5\n",
        "vision.head.min_variance",
        &["distribution = \"gaussian\""],
    );
    refused(
        "[vision.head]\ndistribution = \"squashed\"\nlog_std_range = [2.0, -20.0]\n",
        "vision.head.log_std_range",
        &["the lower first"],
    );
    refused(
        "[vision.head]\nlog_std_range = [-20.0, 2.0]\n",
        "vision.head.log_std_range",
        &["distribution = \"squashed\""],
    );
    refused(
        "[vision.reward]\nbonus = 1.0\n",
        "bonus",
        &["goal", "progress"],
    );
}

/// An evaluation-only vision scenario with a policy missing: `--no-train` refuses and
/// names it, `--partial` evaluates the trained policies alone (and refuses when none
/// is trained), also for a scenario that trains; neither trains anything.
#[test]
fn evaluation_only_vision_runs_refuse_or_evaluate_the_trained_policies_alone() {
    use amr::error::Error;
    use amr::kinds::run_scenario;
    use amr::run::RunOptions;
    use amr::scenario::{EnvConfig, Method, Mode, Seeds, SuiteStarts, VisionSuite};
    let dir = crate::common::TempDir::new("vision-partial");
    let mut s = amr::scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vision.toml"),
    )
    .unwrap();
    s.seeds = Seeds { start: 0, count: 1 };
    s.train.epochs = 2;
    s.train.checkpoint_every = 0;
    s.train.methods = vec![Method::Pg];
    s.checkpoints = dir.path().join("checkpoints");
    s.record.path = dir.path().join("train.rrd");
    let EnvConfig::Vision(v) = &mut s.env else {
        panic!("vision.toml is a vision scenario")
    };
    v.camera.resolution = [64, 64];
    v.horizon = 20;
    v.suites = vec![VisionSuite {
        name: "testing".into(),
        starts: SuiteStarts::Offsets(vec![[0.8835, 0.0, 0.0]]),
        colors: Default::default(),
    }];
    let options = |no_train: bool, partial: bool| RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        threads: 1,
        no_train,
        partial,
        ..Default::default()
    };
    let mut eval = s.clone();
    eval.mode = Mode::Evaluate;
    eval.base = Some("vision-train.toml".into());
    eval.seeds = Seeds { start: 0, count: 2 };
    eval.train.methods = vec![Method::Pg, Method::Amr];
    eval.record.path = dir.path().join("eval.rrd");
    let e = run_scenario(&eval, &options(false, true)).unwrap_err();
    assert!(
        matches!(e, Error::MissingCheckpoint { .. }) && e.to_string().contains("--partial"),
        "{e}"
    );
    run_scenario(&s, &options(false, false)).unwrap();
    let e = run_scenario(&eval, &options(true, false)).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::MissingCheckpoint { .. }), "{msg}");
    for w in [
        "--no-train",
        "vision-train.toml",
        "missing: PG seed 1, AMR-PG seed 0, AMR-PG seed 1",
    ] {
        assert!(msg.contains(w), "{msg} lacks {w}");
    }
    assert!(!eval.record.path.exists());
    let summary = run_scenario(&eval, &options(false, true)).unwrap();
    let evaluated: Vec<(Method, u64)> =
        summary.results.iter().map(|r| (r.method, r.seed)).collect();
    assert_eq!(evaluated, vec![(Method::Pg, 0)]);
    // A scenario that trains its policies: --partial evaluates the trained ones alone.
    let mut study = eval.clone();
    study.mode = Mode::Train;
    study.record.path = dir.path().join("study.rrd");
    let summary = run_scenario(&study, &options(false, true)).unwrap();
    let evaluated: Vec<(Method, u64)> =
        summary.results.iter().map(|r| (r.method, r.seed)).collect();
    assert_eq!(evaluated, vec![(Method::Pg, 0)]);
    let saved = std::fs::read_dir(&s.checkpoints)
        .unwrap()
        .flat_map(|d| std::fs::read_dir(d.unwrap().path()).unwrap())
        .filter(|f| {
            let p = f.as_ref().unwrap().path();
            p.extension().is_some_and(|e| e == "ckpt")
        })
        .count();
    assert_eq!(saved, 1, "only PG seed 0 is trained");
}

/// `[train] group_weight = "one"` (the authors' vision penalty, `lambda sum ||row||`)
/// is a different AMR-PG training in every kind, so its key differs; PG trains no
/// penalty, so its key (and its shipped checkpoints) stay.
#[test]
fn the_group_weight_keys_amr_pg_alone() {
    use amr::scenario::{GroupWeight, Method};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for file in [
        "vision.toml",
        "maze-quick.toml",
        "grid.toml",
        "tasks/parity.toml",
    ] {
        let mut s = amr::scenario::load(&root.join(file)).unwrap();
        s.train.group_weight = GroupWeight::default();
        let key = amr::kinds::training_key;
        let mut one = s.clone();
        one.train.group_weight = GroupWeight::One;
        assert_eq!(key(&s, Method::Pg), key(&one, Method::Pg), "{file}");
        assert_ne!(key(&s, Method::Amr), key(&one, Method::Amr), "{file}");
        assert!(
            key(&one, Method::Amr).contains("train.group_weight = \"one\"\n"),
            "{file}"
        );
        assert!(
            key(&s, Method::Amr).contains("train.group_weight = \"sqrt-size\"\n"),
            "{file}"
        );
    }
}

/// The vision policies that ship load under the key of the scenario that names them
/// (so `amr run` evaluates them instead of training hours again): method, seed,
/// parameter count and a full training curve. PG seed 0 of `vision.toml` and the
/// sqrt(g)-weighted AMR-PG seed 0 of `experiments/vision-sqrt-weight.toml` must be there.
#[test]
fn shipped_vision_policies_load_under_their_scenarios_keys() {
    use amr::scenario::{EnvConfig, Method};
    use amr::train::checkpoint::{self, Checkpoint};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (file, must) in [
        ("vision.toml", vec![(Method::Pg, 0)]),
        (
            "experiments/vision-sqrt-weight.toml",
            vec![(Method::Amr, 0)],
        ),
    ] {
        let s = amr::scenario::load(&root.join("scenarios").join(file)).unwrap();
        let EnvConfig::Vision(cfg) = &s.env else {
            panic!("{file} is a vision scenario")
        };
        let arch = amr::kinds::vision::architecture(&s, cfg);
        let dir = root.join(&s.checkpoints);
        let mut found = Vec::new();
        for &m in &s.train.methods {
            let key = amr::kinds::vision::training_key(&s, cfg, m);
            for seed in s.seeds.iter() {
                let path = checkpoint::path(&dir, &key, m, seed);
                if !path.exists() {
                    continue;
                }
                let c = Checkpoint::load(&path).unwrap_or_else(|e| panic!("{e}"));
                crate::common::assert_same_key(&c.key, &key, &path);
                assert_eq!((c.method, c.seed), (m, seed), "{}", path.display());
                assert_eq!(c.params.len(), arch.num_params, "{}", path.display());
                assert_eq!(c.curves[0].1.len(), s.train.epochs, "{}", path.display());
                found.push((m, seed));
            }
        }
        for job in must {
            assert!(found.contains(&job), "{file}: {job:?} does not ship");
        }
    }
}

/// The authors' network as `vision-authors.toml` builds it has their parameter count
/// (about 1.51 M), counted by hand at 128 x 128: RGB tower 6 176 + 32 832 + 36 928 +
/// 590 080 (FC 256 of 6 x 6 x 64), depth tower 2 080 + 32 832 + 36 928 + 590 080,
/// join 512 -> 256: 131 328; K 356 x 100 (no bias) 35 600; readout 100 -> 128: 12 928;
/// head 128 -> 4: 516.
#[test]
fn the_authors_vision_network_has_their_parameter_count() {
    use amr::scenario::EnvConfig;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/authors/vision-authors.toml");
    let s = amr::scenario::load(&path).unwrap();
    let EnvConfig::Vision(cfg) = &s.env else {
        panic!("a vision scenario")
    };
    let arch = amr::kinds::vision::architecture(&s, cfg);
    let towers = 6_176 + 32_832 + 36_928 + 590_080 + 2_080 + 32_832 + 36_928 + 590_080;
    assert_eq!(arch.num_params, towers + 131_328 + 35_600 + 12_928 + 516);
    let cnn = arch.cnn().unwrap();
    assert_eq!(cnn.towers.len(), 2);
    assert_eq!(cnn.join.as_ref().map(|j| j.inputs), Some(512));
}

/// `[policy] init = "glorot"` (the authors' Keras default): every weight within
/// sqrt(6 / (fan_in + fan_out)) and reaching near it, every bias 0, the convolutions'
/// fans counting kernel positions; the fan-in default still draws its biases. It is
/// part of the vision key, and refused outside vision.
#[test]
fn glorot_initial_weights_have_keras_bounds_and_zero_biases() {
    use amr::policy::Init;
    use amr::scenario::EnvConfig;
    use rand::SeedableRng;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let s = amr::scenario::load(&root.join("authors/vision-authors.toml")).unwrap();
    let EnvConfig::Vision(cfg) = &s.env else {
        panic!("a vision scenario")
    };
    let arch = amr::kinds::vision::architecture(&s, cfg);
    assert_eq!(arch.init, Init::Glorot);
    let mut rng = amr::train::job::JobRng::seed_from_u64(1);
    let p: Vec<f64> = arch.init_params(&mut rng);
    let within = |w: &[f64], bound: f64, what: &str| {
        let max = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            max <= bound && max > 0.9 * bound,
            "{what}: max {max}, bound {bound}"
        );
    };
    for (i, l) in arch.layers.iter().enumerate() {
        let w = &p[l.weight_offset..l.weight_offset + l.weight_len()];
        within(
            w,
            (6.0 / (l.inputs + l.outputs) as f64).sqrt(),
            &format!("layer {i}"),
        );
        if let Some(b) = l.bias_offset {
            assert!(
                p[b..b + l.outputs].iter().all(|&v| v == 0.0),
                "layer {i} biases"
            );
        }
    }
    let memory = &arch.layers[arch.memory_layer()];
    assert_eq!((memory.inputs, memory.outputs), (356, 100));
    let cnn = arch.cnn().unwrap();
    for t in &cnn.towers {
        for c in &t.stack.convs {
            let k2 = c.spec.kernel * c.spec.kernel;
            let bound = (6.0 / (k2 * c.input[2] + k2 * c.spec.filters) as f64).sqrt();
            within(&p[c.weight_offset..c.bias_offset], bound, "convolution");
            let biases = &p[c.bias_offset..c.bias_offset + c.spec.filters];
            assert!(biases.iter().all(|&v| v == 0.0), "convolution biases");
        }
    }
    // The fan-in default draws biases too.
    let fan_in = arch.clone().with_init(Init::FanIn);
    let q: Vec<f64> = fan_in.init_params(&mut amr::train::job::JobRng::seed_from_u64(1));
    let head = arch.head();
    let b = head.bias_offset.unwrap();
    assert!(q[b..b + head.outputs].iter().any(|&v| v != 0.0));
    // In the key; refused in a maze scenario.
    let key = amr::kinds::vision::training_key(&s, cfg, amr::scenario::Method::Amr);
    assert!(key.contains("policy.init = \"glorot\"\n"), "{key}");
    let dir = crate::common::TempDir::new("init-maze");
    let f = dir.path().join("bad.toml");
    let quick = root.join("maze-quick.toml");
    std::fs::write(
        &f,
        format!(
            "base = {:?}\n[policy]\ninit = \"glorot\"\n",
            quick.display().to_string()
        ),
    )
    .unwrap();
    let e = amr::scenario::load(&f).unwrap_err().to_string();
    assert!(e.contains("policy.init") && e.contains("vision"), "{e}");
}
