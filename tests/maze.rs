//! The maze: ray casts, sensor, kinematics, collision and goal stops, checkpoints,
//! evaluation-only scenarios, and a reduced training run read back from the recording.

use crate::common::TempDir;
use amr::analysis::stats::median_min_max;
use amr::env::maze::MazeBatch;
use amr::env::physics::{BoxSpec, World};
use amr::env::robot::{DiffDrive, Pose};
use amr::env::sensor::RaySensor;
use amr::env::Env;
use amr::kinds::run_scenario;
use amr::policy::Truncation;
use amr::record::{paths, reader::read_scalars};
use amr::run::RunOptions;
use amr::scenario::{self, EnvConfig, MazeConfig, Method, Scenario, Seeds};
use amr::train::checkpoint::Checkpoint;
use amr::Error;
use std::f32::consts::FRAC_PI_2;
use std::path::Path;

fn load(name: &str) -> Scenario {
    scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .unwrap()
}

fn maze_config() -> MazeConfig {
    match load("maze.toml").env {
        EnvConfig::Maze(m) => m,
        _ => unreachable!(),
    }
}

/// One box centred at (0, 2), 2 m wide and 1 m deep (surface 0), and a goal disc of
/// radius 0.5 at (3, 0) (surface 1).
fn world() -> World {
    World::new(
        &[BoxSpec {
            surface: 0,
            center: [0.0, 2.0],
            half_extents: [1.0, 0.5],
        }],
        ([3.0, 0.0], 0.5, 1),
    )
}

#[test]
fn ray_casts_hit_the_nearest_surface_and_miss_beyond_range() {
    let w = world();
    let up = w
        .cast_ray([0.0, 0.0], [0.0, 1.0], 3.0)
        .expect("the box is 1.5 m ahead");
    assert!((up.distance - 1.5).abs() < 1e-5, "{up:?}");
    assert_eq!(up.surface, 0);
    assert!(
        w.cast_ray([0.0, 0.0], [0.0, 1.0], 1.4).is_none(),
        "beyond range"
    );
    let right = w
        .cast_ray([0.0, 0.0], [1.0, 0.0], 3.0)
        .expect("the goal disc");
    assert!((right.distance - 2.5).abs() < 1e-5, "{right:?}");
    assert_eq!(right.surface, 1);
    assert!(w.cast_ray([0.0, 0.0], [-1.0, 0.0], 3.0).is_none());
    // 30 degrees right of +y: meets the bottom face y = 1.5 at x = 0.866, inside the box.
    let (s30, c30) = (0.5f32, 3f32.sqrt() / 2.0);
    let slanted = w.cast_ray([0.0, 0.0], [s30, c30], 3.0).unwrap();
    assert!((slanted.distance - 1.5 / c30).abs() < 1e-4, "{slanted:?}");
    // 45 degrees passes the box's corner (1, 1.5) on the outside.
    let d = std::f32::consts::FRAC_1_SQRT_2;
    assert!(w.cast_ray([0.0, 0.0], [d, d], 3.0).is_none());
}

#[test]
fn the_sensor_reports_colour_and_linear_depth() {
    let w = world();
    let palette = [[0.2, 0.4, 0.6], [0.0, 1.0, 0.0]];
    // Three rays over 180 degrees: left (-x), ahead (+y), right (+x).
    let s = RaySensor::new(3, 180.0, 0.3, 3.0);
    let mut out = [0.0f32; 12];
    s.observe(&w, &palette, Pose::default(), &mut out);
    assert_eq!(&out[0..3], &[0.0, 0.0, 0.0], "left sees nothing: black");
    assert_eq!(&out[3..6], &palette[0], "ahead sees the box");
    assert_eq!(&out[6..9], &palette[1], "right sees the goal");
    assert_eq!(out[9], 1.0, "nothing in range: depth 1");
    assert!((out[10] - 0.5).abs() < 1e-5, "1.5 m of 3 m");
    assert!((out[11] - 2.5 / 3.0).abs() < 1e-5);
    // A wall closer than the minimum range reads as the minimum.
    let near = Pose {
        x: 0.0,
        y: 1.4,
        theta: 0.0,
    };
    s.observe(&w, &palette, near, &mut out);
    assert!(
        (out[10] - 0.1).abs() < 1e-5,
        "clamped to 0.3 m: {}",
        out[10]
    );
}

#[test]
fn differential_drive_kinematics() {
    let d = DiffDrive {
        speed: 2.0,
        dt: 0.1,
        turn_gain: 0.2,
        command_limit: 20.0,
        limits: [-20.0, 20.0],
    };
    let p = d.step(Pose::default(), 0.0);
    assert!(
        (p.x - 0.0).abs() < 1e-6 && (p.y - 0.2).abs() < 1e-6,
        "theta 0 faces +y: {p:?}"
    );
    let p = d.step(
        Pose {
            x: 0.0,
            y: 0.0,
            theta: FRAC_PI_2,
        },
        0.0,
    );
    assert!(
        (p.x + 0.2).abs() < 1e-6 && p.y.abs() < 1e-6,
        "theta 90 deg faces -x: {p:?}"
    );
    let p = d.step(Pose::default(), 20.0);
    assert!((p.theta - 0.4).abs() < 1e-6, "20 x 0.2 rad/s x 0.1 s");
    assert_eq!(d.clip(35.0), 20.0);
    assert_eq!(d.clip(-35.0), -20.0);
}

fn one_episode<'w>(cfg: &MazeConfig, worlds: &'w [World], start: Pose) -> MazeBatch<'w> {
    MazeBatch::new(cfg, worlds, amr::env::maze::palette(cfg, None), vec![start])
}

#[test]
fn a_collision_stops_the_robot_and_freezes_its_observation() {
    let cfg = maze_config();
    let worlds = [world()];
    // Facing the box from 1 m below its face: 0.2 m per step, radius 0.3.
    let mut env = one_episode(
        &cfg,
        &worlds,
        Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        },
    );
    let mut before = vec![0.0; env.obs_dim()];
    let mut steps = 0;
    while env.live(0) {
        env.observe(0, &mut before);
        env.step(0, 0.0);
        steps += 1;
        assert!(steps < 20, "never collided");
    }
    assert!(env.collided(0) && !env.at_goal(0));
    // Contact when the disc reaches the face: centre within 0.3 m of y = 1.5.
    let stop = env.pose(0);
    assert!(stop.y >= 1.2 - 1e-4 && stop.y <= 1.4 + 1e-4, "{stop:?}");
    let cost = env.cost(0);
    let mut after = vec![0.0; env.obs_dim()];
    env.step(0, 15.0);
    env.observe(0, &mut after);
    assert_eq!(env.pose(0), stop, "it stays where it hit");
    assert_eq!(before, after, "and keeps its last observation");
    assert!(env.cost(0) > cost, "the cost keeps accumulating");
}

#[test]
fn reaching_the_goal_stops_the_episode() {
    let cfg = maze_config();
    let worlds = [World::new(&[], ([3.0, 9.0], 0.5, 1))];
    // Straight at the goal (3, 9) from 3 m below it: normalised distance 0.12 at 0.36 m.
    let mut env = one_episode(
        &cfg,
        &worlds,
        Pose {
            x: 3.0,
            y: 6.0,
            theta: 0.0,
        },
    );
    let mut steps = 0;
    while env.live(0) {
        env.step(0, 0.0);
        steps += 1;
    }
    assert!(env.at_goal(0) && !env.collided(0));
    assert_eq!(
        steps, 14,
        "after 14 steps of 0.2 m the distance is 0.2 m < 0.36 m"
    );
    let p = env.pose(0);
    env.step(0, 0.0);
    assert_eq!(env.pose(0), p);
    assert!(env.normalised_distance(0) < 0.12);
}

#[test]
fn checkpoints_round_trip_and_refuse_other_versions() {
    let dir = TempDir::new("ckpt");
    let c = Checkpoint {
        key: "k".into(),
        method: Method::Amr,
        seed: 3,
        gradient: Truncation::Full,
        params: vec![0.5, -1.25, 3.0],
        curves: vec![("sampled_cost".into(), vec![1.0, 2.0])],
        saliency_epochs: vec![0, 9],
        saliency: vec![vec![1.0], vec![0.5]],
        training_paths: vec![(0, vec![vec![[0.0, 1.0], [2.0, 3.0]]])],
        train_seconds: 1.5,
    };
    let p = dir.path().join("a/b.ckpt");
    c.save(&p).unwrap();
    assert_eq!(Checkpoint::load(&p).unwrap(), c);
    // A checkpoint written when the sampled rollouts' curves had the evaluation's names
    // is read under today's names, values untouched.
    let old = Checkpoint {
        curves: vec![
            ("cost".into(), vec![1.0, 2.0]),
            ("success".into(), vec![0.5]),
            ("group_lasso".into(), vec![3.0]),
        ],
        ..c.clone()
    };
    old.save(&p).unwrap();
    let names: Vec<String> = Checkpoint::load(&p)
        .unwrap()
        .curves
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(names, ["sampled_cost", "sampled_success", "group_lasso"]);
    assert_eq!(
        Checkpoint::load(&p).unwrap().curve("sampled_cost"),
        Some(&[1.0, 2.0][..])
    );
    c.save(&p).unwrap();
    let mut bytes = std::fs::read(&p).unwrap();
    bytes[8] = 99;
    std::fs::write(&p, &bytes).unwrap();
    let e = Checkpoint::load(&p).unwrap_err().to_string();
    assert!(e.contains("version 99") && e.contains("--retrain"), "{e}");
    // A method this build does not know is refused, not guessed.
    let mut foreign = std::fs::read(&p).unwrap();
    foreign[8] = 1;
    let at = foreign.windows(3).position(|w| w == b"amr").unwrap();
    foreign[at..at + 3].copy_from_slice(b"xyz");
    std::fs::write(&p, &foreign).unwrap();
    let e = Checkpoint::load(&p).unwrap_err().to_string();
    assert!(e.contains("unknown method `xyz`"), "{e}");
    std::fs::write(&p, &bytes[..5]).unwrap();
    assert!(matches!(
        Checkpoint::load(&p),
        Err(Error::BadCheckpoint { .. })
    ));
}

/// Two threads for two jobs: one worker each, so the run takes the same time on any
/// machine (the numbers do not depend on the thread count).
fn quiet() -> RunOptions {
    RunOptions {
        verbosity: amr::run::Verbosity::Quiet,
        threads: 2,
        ..Default::default()
    }
}

#[test]
fn evaluation_only_scenarios_under_no_train_refuse_cleanly_without_a_checkpoint() {
    let dir = TempDir::new("eval-only");
    for name in [
        "maze-swapped-colours.toml",
        "maze-new-colours.toml",
        "maze-widened-starts.toml",
    ] {
        let mut s = load(name);
        s.checkpoints = dir.path().join("none");
        s.record.path = dir.path().join("out.rrd");
        let options = RunOptions {
            no_train: true,
            ..quiet()
        };
        let e = run_scenario(&s, &options).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::MissingCheckpoint { .. }), "{msg}");
        assert!(
            msg.contains(name)
                && msg.contains("maze.toml")
                && msg.contains("amr run")
                && msg.contains("--no-train")
                && msg.contains("PG seed 0"),
            "{msg}"
        );
        assert!(!s.record.path.exists());
        assert!(!dir.path().join(".out.rrd.partial").exists());
    }
}

/// A maze run small enough for CI: a narrower network, fewer rollouts and epochs.
fn reduced(dir: &Path) -> Scenario {
    let mut s = load("maze.toml");
    s.seeds = Seeds { start: 0, count: 1 };
    s.policy.memory_dim = 48;
    s.policy.hidden = vec![64, 64];
    s.train.epochs = 2000;
    s.train.rollouts = 48;
    s.checkpoints = dir.join("checkpoints");
    s.record.path = dir.join("reduced.rrd");
    s.record.sample_every = 50;
    if let EnvConfig::Maze(m) = &mut s.env {
        m.training_mazes = 48;
        m.test_mazes = 5;
    }
    s
}

/// What AMR-PG claims, at the paper's learning rate and lambda on a smaller network
/// and budget (48 memory dims, 48 rollouts, 2000 epochs), read back from the .rrd:
///
/// 1. the penalty drives `W_m` to zero: AMR-PG's `sqrt(g) ||W_m||_2,1` ends below 5 %
///    of its initial value, while PG's stays within 10 % of its own (one run measured
///    219 -> 3.6 against 219 -> 223);
/// 2. whole dimensions die: AMR-PG keeps at most half of PG's dimensions, at the end
///    and as the median over the last tenth of training (Adam keeps the dead rows
///    jittering around zero, so one epoch's 100x count is noisy; one run: 15 and 48);
/// 3. the smaller memory still does the task: AMR-PG's greedy policy reaches the goal
///    in at least 80 % of the test mazes (one run: 100 % for both methods).
///
/// At 900 epochs this budget shows no reduction yet (48 of 48 kept): at lr 1e-4 Adam
/// needs on the order of `|w| / lr` ~ 600 steps to bring a row to zero.
/// Then the evaluation-only path reuses the checkpoints.
#[test]
fn reduced_maze_amr_pg_shrinks_its_memory_and_still_reaches_the_goal() {
    let dir = TempDir::new("maze-reduced");
    let s = reduced(dir.path());
    run_scenario(&s, &quiet()).unwrap();
    let series = read_scalars(&s.record.path, "results", paths::SEED).unwrap();
    let result = |m: &str, metric: &str| -> f64 {
        series
            .get(&format!("/results/{m}/testing/{metric}"))
            .unwrap_or_else(|| panic!("no {m} {metric} in {:?}", series.keys()))[0]
            .1
    };
    let curve = |metric: &str, m: &str| -> Vec<f64> {
        let curves =
            read_scalars(&s.record.path, &format!("curves/{metric}"), paths::EPOCH).unwrap();
        let v: Vec<f64> = curves[&format!("/curves/{metric}/{m}/seed_00")]
            .iter()
            .map(|(_, x)| *x)
            .collect();
        assert_eq!(v.len(), 2000);
        v
    };
    let (pg_gl, amr_gl) = (curve("group_lasso", "pg"), curve("group_lasso", "amr"));
    assert!(
        amr_gl[1999] < 0.05 * amr_gl[0] && (pg_gl[1999] / pg_gl[0] - 1.0).abs() < 0.1,
        "penalty first -> last: AMR-PG {} -> {}, PG {} -> {}",
        amr_gl[0],
        amr_gl[1999],
        pg_gl[0],
        pg_gl[1999]
    );
    let (pg, amr) = (
        result("pg", "effective_dims"),
        result("amr", "effective_dims"),
    );
    assert!(
        amr * 2.0 <= pg,
        "final effective dims: AMR-PG {amr}, PG {pg}"
    );
    let late_median = |m: &str| median_min_max(&curve("effective_dims", m)[1800..]).0;
    let (pg_late, amr_late) = (late_median("pg"), late_median("amr"));
    assert!(
        amr_late * 2.0 <= pg_late,
        "median effective dims over the last 200 epochs: AMR-PG {amr_late}, PG {pg_late}"
    );
    let success = result("amr", "success");
    assert!(success >= 0.8, "AMR-PG testing success {success}");
    for suite in [
        "training",
        "testing",
        "swapped-colours",
        "new-colours",
        "widened-starts",
    ] {
        for metric in crate::common::MAZE_RESULT_METRICS {
            assert!(
                series.contains_key(&format!("/results/amr/{suite}/{metric}")),
                "missing {suite}/{metric}"
            );
        }
    }
    // Same training section: an evaluation-only scenario finds the checkpoints.
    let mut eval = reduced(dir.path());
    eval.mode = amr::scenario::Mode::Evaluate;
    let EnvConfig::Maze(m) = &mut eval.env else {
        unreachable!("a maze scenario")
    };
    m.suites.retain(|x| x.name == "swapped-colours");
    eval.record.path = dir.path().join("eval.rrd");
    let summary = run_scenario(&eval, &quiet()).unwrap();
    assert_eq!(summary.results.len(), 2);
    let again = read_scalars(&eval.record.path, "results", paths::SEED).unwrap();
    assert_eq!(
        again["/results/amr/swapped-colours/cost"], series["/results/amr/swapped-colours/cost"],
        "evaluating a loaded policy gives the numbers of the run that trained it"
    );
}

/// A small maze that trains in about a second per method, saving progress every 7 epochs.
fn resumable(dir: &Path, checkpoints: &str) -> Scenario {
    let mut s = load("maze-quick.toml");
    s.policy.memory_dim = 24;
    s.policy.hidden = vec![32, 32];
    s.train.epochs = 300;
    s.train.rollouts = 24;
    s.train.checkpoint_every = 7;
    s.checkpoints = dir.join(checkpoints);
    s.record.path = dir.join(format!("{checkpoints}.rrd"));
    if let EnvConfig::Maze(m) = &mut s.env {
        m.training_mazes = 24;
        m.test_mazes = 4;
    }
    s
}

/// Every final checkpoint under `dir`, by file name, without its last 12 bytes (the
/// training seconds, the one value that depends on the clock, and the checksum over
/// them).
fn checkpoint_bytes(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    for p in files_under(dir, "ckpt") {
        let b = std::fs::read(&p).unwrap();
        out.insert(
            p.file_name().unwrap().to_string_lossy().into_owned(),
            b[..b.len() - 12].to_vec(),
        );
    }
    out
}

#[test]
fn a_run_stopped_twice_at_random_epochs_resumes_bit_for_bit() {
    let dir = TempDir::new("resume");
    stopped_twice_and_resumed(dir.path(), |_| {}, StopAt::Clock);
}

/// The dead rows' gradient sums are part of the progress: without them a resumed run
/// would revive rows the whole run keeps at zero.
#[test]
fn a_run_with_the_averaged_proximal_step_resumes_bit_for_bit() {
    let dir = TempDir::new("resume-averaged");
    let whole = stopped_twice_and_resumed(
        dir.path(),
        |s| {
            s.train.methods = vec![amr::scenario::Method::Amr];
            s.train.penalty = amr::train::group_lasso::Penalty::ProximalAdamAveraged;
            s.train.lambda = 0.2;
        },
        StopAt::DeadRows,
    );
    let dims = read_scalars(&whole.record.path, "curves/effective_dims", paths::EPOCH).unwrap();
    let (_, last) = dims.values().next().unwrap().last().copied().unwrap();
    assert!(
        last < 24.0,
        "rows died (and had sums to save): {last} of 24"
    );
}

/// When the test asks a stopped-and-resumed run to stop.
#[derive(Clone, Copy, PartialEq)]
enum StopAt {
    /// After a delay drawn from the clock: the epoch it lands on is not chosen.
    Clock,
    /// Once a saved progress (every `checkpoint_every` epochs) holds a dead row with
    /// gradient sums, later than the previous stop: the stop lands while rows are dead.
    DeadRows,
}

/// The progress files under a checkpoints folder.
fn progress_files(dir: &Path) -> Vec<std::path::PathBuf> {
    files_under(dir, "progress")
}

/// The files ending in `.ext` one folder below a checkpoints folder. A run may be
/// writing there while this looks (the start-up write probe `.amr-write-probe-PID`,
/// progress files renamed into place), so an entry that is not a folder, or is gone by
/// the time it is read, is skipped rather than unwrapped.
fn files_under(dir: &Path, ext: &str) -> Vec<std::path::PathBuf> {
    let entries = |d: &Path| {
        std::fs::read_dir(d)
            .into_iter()
            .flatten()
            .filter_map(|e| e.ok().map(|e| e.path()))
    };
    entries(dir)
        .filter(|sub| sub.is_dir())
        .flat_map(|sub| entries(&sub).collect::<Vec<_>>())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect()
}

/// The epochs of the saved progresses under a checkpoints folder that hold a dead row
/// with gradient sums (a file being replaced is skipped).
fn dead_row_epochs(dir: &Path) -> Vec<usize> {
    progress_files(dir)
        .iter()
        .filter_map(|f| {
            let p = amr::train::checkpoint::Progress::load(f).ok()?;
            let (_, counts) = p.dead_rows?;
            counts.iter().any(|&n| n > 0).then_some(p.epoch)
        })
        .collect()
}

/// Runs the small resumable maze whole, then stopped twice (`at`) and resumed, in
/// `dir`, and checks that both give the same bytes; returns the whole run's scenario.
fn stopped_twice_and_resumed(dir: &Path, modify: impl Fn(&mut Scenario), at: StopAt) -> Scenario {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let mut whole = resumable(dir, "whole");
    modify(&mut whole);
    let reference = run_scenario(&whole, &quiet()).unwrap();
    let mut parts = resumable(dir, "parts");
    modify(&mut parts);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as u64;
    let mut stops = 0;
    let mut last_stop = 0;
    for delay_ms in [150 + nanos % 400, 100 + (nanos / 7) % 300] {
        let stop = amr::train::StopFlag::manual();
        let options = RunOptions {
            stop: stop.clone(),
            ..quiet()
        };
        let finished = Arc::new(AtomicBool::new(false));
        let stopper = {
            let finished = finished.clone();
            let checkpoints = parts.checkpoints.clone();
            std::thread::spawn(move || match at {
                StopAt::Clock => {
                    std::thread::sleep(std::time::Duration::from_millis(delay_ms));
                    stop.request();
                }
                StopAt::DeadRows => {
                    while !finished.load(Ordering::SeqCst) {
                        if dead_row_epochs(&checkpoints).iter().any(|&e| e > last_stop) {
                            stop.request();
                            return;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(2));
                    }
                }
            })
        };
        let r = run_scenario(&parts, &options);
        finished.store(true, Ordering::SeqCst);
        stopper.join().unwrap();
        match r {
            Err(Error::Interrupted { saved, .. }) => {
                stops += 1;
                assert!(
                    !saved.is_empty() && saved.iter().all(|l| l.contains("epoch")),
                    "{saved:?}"
                );
                if at == StopAt::DeadRows {
                    let epochs = dead_row_epochs(&parts.checkpoints);
                    assert!(!epochs.is_empty(), "no dead row at the stop: {saved:?}");
                    last_stop = epochs.into_iter().max().unwrap();
                }
            }
            Ok(_) => break,
            Err(e) => panic!("{e}"),
        }
        assert!(
            !parts.record.path.exists(),
            "no recording from a stopped run"
        );
    }
    let resumed = run_scenario(&parts, &quiet()).unwrap();
    assert!(stops >= 1, "the stop never landed during training");
    assert_eq!(resumed.results, reference.results);
    assert_eq!(
        checkpoint_bytes(&parts.checkpoints),
        checkpoint_bytes(&whole.checkpoints),
        "parameters, curves, saliency snapshots and sampled paths"
    );
    let series = |s: &Scenario| read_scalars(&s.record.path, "curves", paths::EPOCH).unwrap();
    assert_eq!(series(&parts), series(&whole), "recorded training curves");
    whole
}

#[test]
fn unusable_progress_files_are_refused_with_the_file_and_what_to_do() {
    use amr::train::checkpoint::Progress;
    let dir = TempDir::new("progress");
    let s = resumable(dir.path(), "ck");
    let stop = amr::train::StopFlag::manual();
    stop.request();
    let options = RunOptions { stop, ..quiet() };
    // Stopped after its first epoch, each job leaves a progress file.
    let Err(Error::Interrupted { saved, .. }) = run_scenario(&s, &options) else {
        panic!("a requested stop interrupts the run");
    };
    let progress: Vec<std::path::PathBuf> = saved
        .iter()
        .map(|l| std::path::PathBuf::from(l.rsplit(": ").next().unwrap()))
        .collect();
    assert_eq!(progress.len(), 2);
    let good = std::fs::read(&progress[0]).unwrap();
    // Read now: the other job finishes (and removes its progress) during the runs below.
    let other_job = std::fs::read(&progress[1]).unwrap();
    let p = Progress::load(&progress[0]).unwrap();
    assert_eq!(p.epoch, 1);
    // A write killed half-way leaves only its temporary file: the progress still loads.
    let partial = format!("{}.partial-99999", progress[0].display());
    std::fs::write(&partial, &good[..good.len() / 2]).unwrap();
    assert_eq!(Progress::load(&progress[0]).unwrap(), p);
    let expect_refusal = |why: &str| {
        let e = run_scenario(&s, &quiet()).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::BadCheckpoint { .. }), "{why}: {msg}");
        assert!(
            msg.contains(&progress[0].display().to_string()) && msg.contains("--retrain"),
            "{why}: {msg}"
        );
        assert!(!s.record.path.exists(), "{why}: no recording");
    };
    std::fs::write(&progress[0], &good[..good.len() - 3]).unwrap();
    expect_refusal("truncated");
    let mut other = good.clone();
    other[8] = 7;
    std::fs::write(&progress[0], &other).unwrap();
    expect_refusal("another format version");
    // The other job's progress under this job's name: another configuration.
    std::fs::write(&progress[0], &other_job).unwrap();
    expect_refusal("another configuration");
    std::fs::write(&progress[0], b"not a checkpoint at all").unwrap();
    expect_refusal("not a checkpoint");
    // --retrain starts over and replaces it.
    let retrain = RunOptions {
        retrain: true,
        ..quiet()
    };
    run_scenario(&s, &retrain).unwrap();
    assert!(
        !progress[0].exists(),
        "the finished job's progress file is gone"
    );
}

#[test]
fn sigint_and_sigterm_stop_the_binary_with_saved_progress_and_130_or_143() {
    let dir = TempDir::new("signals");
    let quick = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze-quick.toml");
    let file = dir.path().join("small.toml");
    std::fs::write(
        &file,
        format!(
            "base = {:?}\nname = \"small\"\ndescription = \"d\"\n[train]\nepochs = 2000\nrollouts = 24\ncheckpoint_every = 50\n[maze]\ntraining_mazes = 24\ntest_mazes = 4\n[policy]\nmemory_dim = 24\nhidden = [32, 32]\n",
            quick.display().to_string()
        ),
    )
    .unwrap();
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_amr"))
            .args(["run", "small.toml", "--out", "s.rrd", "--checkpoints", "ck"])
            .current_dir(dir.path())
            .stderr(std::process::Stdio::piped())
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        let sent = std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{err}");
        assert!(
            err.contains("progress saved") && err.contains("resume with: amr run small.toml"),
            "{err}"
        );
        assert!(!dir.path().join("s.rrd").exists());
        assert!(!dir.path().join(".s.rrd.partial").exists());
    }
    // `amr inspect` reads a progress file as the checkpoint it holds so far.
    let progress = progress_files(&dir.path().join("ck"));
    assert!(!progress.is_empty(), "a stopped run leaves its progress");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_amr"))
        .arg("inspect")
        .arg(&progress[0])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let epoch = amr::train::checkpoint::Progress::load(&progress[0])
        .unwrap()
        .epoch;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains(&format!("{epoch} epochs trained"))
            && text.contains(&format!("unfinished: the run resumes at epoch {epoch}")),
        "{text}"
    );
}

/// A shipped maze scenario, its maze, its checkpoint folder and its network.
fn shipped_in(
    file: &str,
) -> (
    Scenario,
    MazeConfig,
    std::path::PathBuf,
    amr::policy::Architecture,
) {
    let s = load(file);
    let EnvConfig::Maze(cfg) = s.env.clone() else {
        panic!("{file} is a maze")
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(&s.checkpoints);
    let arch = amr::kinds::maze::architecture(&s, &cfg);
    (s, cfg, dir, arch)
}

/// The trained policies of `file` that ship in `checkpoints/`, per method in the
/// order of its `[train] methods`: each one found loads and holds the file's
/// configuration key (so its run evaluates it instead of training it again), its
/// method and seed, the parameter count of its network and a full training curve.
fn shipped_seeds(file: &str) -> Vec<(Method, Vec<u64>)> {
    use amr::kinds::maze::training_key;
    use amr::train::checkpoint;
    let (s, cfg, dir, arch) = shipped_in(file);
    s.train
        .methods
        .iter()
        .map(|&m| {
            let key = training_key(&s, &cfg, m);
            let seeds = s
                .seeds
                .iter()
                .filter(|&seed| {
                    let path = checkpoint::path(&dir, &key, m, seed);
                    if !path.exists() {
                        return false;
                    }
                    let c = Checkpoint::load(&path).unwrap_or_else(|e| panic!("{e}"));
                    crate::common::assert_same_key(&c.key, &key, &path);
                    assert_eq!((c.method, c.seed), (m, seed), "{}", path.display());
                    assert_eq!(c.params.len(), arch.num_params, "{}", path.display());
                    assert_eq!(c.curves[0].1.len(), s.train.epochs, "{}", path.display());
                    true
                })
                .collect();
            (m, seeds)
        })
        .collect()
}

/// Every job of `maze.toml` and `authors/maze-authors.toml` ships, so running them from a clone never trains.
#[test]
fn shipped_paper_policies_load_and_match_their_scenarios() {
    for file in ["maze.toml", "authors/maze-authors.toml"] {
        let shipped = shipped_seeds(file);
        let methods: Vec<Method> = shipped.iter().map(|(m, _)| *m).collect();
        assert_eq!(methods, vec![Method::Pg, Method::Amr], "methods of {file}");
        for (m, seeds) in shipped {
            assert_eq!(seeds, vec![0, 1, 2, 3, 4], "{m:?} seeds shipped for {file}");
        }
    }
}

/// What shapes a maze checkpoint's stored curves and samples is in its key: the
/// saliency cutoff behind the effective-dimension curve, how often saliency is
/// snapshotted and how many rollouts are sampled, how often.
#[test]
fn the_maze_key_holds_what_shapes_the_stored_curves() {
    use amr::kinds::maze::training_key;
    let (s, cfg, _, _) = shipped_in("maze.toml");
    let base = training_key(&s, &cfg, Method::Amr);
    for line in [
        "analysis.saliency_cutoff = 100.0",
        "record.saliency_every = 50",
        "record.sample_every = 100",
        "record.sample_rollouts = 8",
    ] {
        assert!(base.contains(&format!("{line}\n")), "{line} in\n{base}");
    }
    let changed: [fn(&mut Scenario); 4] = [
        |s| s.analysis.saliency_cutoff = 10.0,
        |s| s.record.saliency_every = 25,
        |s| s.record.sample_every = 50,
        |s| s.record.sample_rollouts = 4,
    ];
    for change in changed {
        let mut t = s.clone();
        change(&mut t);
        assert_ne!(training_key(&t, &cfg, Method::Amr), base);
    }
}
