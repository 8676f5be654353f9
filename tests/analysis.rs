//! The analysis rules on hand-made inputs: the path classifier and the 100x cut-off.

use amr::analysis::routes::{classify, classify_by_side, PathClass, PathRule};
use amr::analysis::{effective_dimension, kept_dimensions};

/// The maze's default rule (`[analysis]` defaults): walls' inner faces at x = -4.9 and
/// y = 9.9, a 1.2 m band, half the path along the wall, the corridor between the
/// obstacles, strategies only for paths ending within 0.5 of the goal.
fn rule() -> PathRule {
    PathRule {
        left_x: -4.9,
        top_y: 9.9,
        band: 1.2,
        fraction: 0.5,
        corridor: [-1.2, 1.4, 1.5, 8.5],
        within: 0.5,
    }
}

/// Evenly spaced points from `a` to `b`, both included.
fn line(a: [f32; 2], b: [f32; 2], n: usize) -> Vec<[f32; 2]> {
    (0..n)
        .map(|i| {
            let s = i as f32 / (n - 1) as f32;
            [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
        })
        .collect()
}

#[test]
fn paths_along_the_walls_through_the_corridor_and_elsewhere_get_their_class() {
    // North along the left wall (x = -4.3, inside the band), then east under the top
    // wall (y = 9.2): every point is along a wall.
    let mut wall = line([-4.3, 0.0], [-4.3, 9.2], 20);
    wall.extend(line([-4.3, 9.2], [3.0, 9.2], 20));
    assert_eq!(classify(&wall, 0.05, &rule()), PathClass::WallFollowing);
    // Start to goal in a straight line: crosses the corridor, rarely near a wall.
    let diagonal = line([-4.0, 0.0], [3.0, 9.0], 40);
    assert_eq!(classify(&diagonal, 0.05, &rule()), PathClass::Diagonal);
    // East along the bottom, then north along the right: neither.
    let mut around = line([-4.0, 0.0], [4.5, 0.0], 20);
    around.extend(line([4.5, 0.0], [4.5, 9.0], 20));
    assert_eq!(classify(&around, 0.05, &rule()), PathClass::Other);
}

/// The upper-left obstacle of `maze.toml`'s mazes: centre x = -2, y in [5.2, 7.2].
const RED: [f64; 2] = [-2.0, 6.0];

#[test]
fn the_side_rule_names_the_route_the_band_rule_misses() {
    // North 1.5 m off the left wall (x = -3.4, outside the 1.2 m band), over the
    // obstacle and east 1.3 m under the top wall: the wall route, though no point is
    // in the band, so the band rule calls it diagonal (it ends through the corridor).
    let mut wide = line([-4.0, 0.0], [-3.4, 8.6], 20);
    wide.extend(line([-3.4, 8.6], [1.0, 8.4], 10));
    wide.extend(line([1.0, 8.4], [3.0, 9.0], 5));
    assert_eq!(classify(&wide, 0.05, &rule()), PathClass::Diagonal);
    assert_eq!(
        classify_by_side(&wide, 0.05, RED, 0.5),
        PathClass::WallFollowing
    );
    // Start to goal straight: it crosses y = 6 at x = -4 + 7 * 6/9 = 0.67, east of -2.
    let diagonal = line([-4.0, 0.0], [3.0, 9.0], 40);
    assert_eq!(
        classify_by_side(&diagonal, 0.05, RED, 0.5),
        PathClass::Diagonal
    );
    // The crossing is interpolated between points: from (-2.5, 5) to (-1.3, 7) it is
    // at x = -1.9, just east of the centre; shifted 0.2 m west, at -2.1.
    let east = vec![[-2.5, 5.0], [-1.3, 7.0], [3.0, 9.0]];
    assert_eq!(classify_by_side(&east, 0.05, RED, 0.5), PathClass::Diagonal);
    let west: Vec<[f32; 2]> = east.iter().map(|p| [p[0] - 0.2, p[1]]).collect();
    assert_eq!(
        classify_by_side(&west, 0.05, RED, 0.5),
        PathClass::WallFollowing
    );
    // Only the first northward crossing counts: a path that goes up west of the
    // obstacle, drops back below its centre line east of it and rises again is the
    // wall route.
    let mut back = line([-4.0, 0.0], [-4.0, 9.0], 10);
    back.extend(line([0.0, 5.0], [0.0, 9.0], 5));
    assert_eq!(
        classify_by_side(&back, 0.05, RED, 0.5),
        PathClass::WallFollowing
    );
    // A path ending far from the goal, or one that never reaches the line, has none.
    assert_eq!(classify_by_side(&wide, 0.51, RED, 0.5), PathClass::Other);
    let low = line([-4.0, 0.0], [4.0, 5.9], 20);
    assert_eq!(classify_by_side(&low, 0.05, RED, 0.5), PathClass::Other);
}

#[test]
fn the_classifier_edges_far_ends_stopped_robots_and_the_band_boundary() {
    // A wall-following shape that crashed far from the goal shows no strategy.
    let wall = line([-4.3, 0.0], [-4.3, 9.2], 20);
    assert_eq!(classify(&wall, 0.5, &rule()), PathClass::WallFollowing);
    assert_eq!(classify(&wall, 0.51, &rule()), PathClass::Other);
    // Half along the wall is enough (the fraction is inclusive) ...
    let mut half = line([-4.3, 0.0], [-4.3, 3.0], 10);
    half.extend(line([2.0, 1.0], [2.0, 0.2], 10));
    assert_eq!(classify(&half, 0.1, &rule()), PathClass::WallFollowing);
    // A robot that stopped repeats its last point; the repeats count once, so 30 of
    // them off the wall leave the share at 10 of 20 (counted, they would make it 10 of 50).
    let mut stopped = half.clone();
    stopped.extend(std::iter::repeat_n(*half.last().unwrap(), 30));
    assert_eq!(classify(&stopped, 0.1, &rule()), PathClass::WallFollowing);
    // Nor does a stop at the wall stretch the share: 10 of 22 with or without repeats.
    let mut off_then_wall = line([2.0, 1.0], [2.0, 0.2], 12);
    off_then_wall.extend(line([-4.3, 0.0], [-4.3, 3.0], 10));
    let mut parked = off_then_wall.clone();
    parked.extend(std::iter::repeat_n(*off_then_wall.last().unwrap(), 30));
    assert_eq!(classify(&off_then_wall, 0.1, &rule()), PathClass::Other);
    assert_eq!(classify(&parked, 0.1, &rule()), PathClass::Other);
    // The band edge: x = -4.9 + 1.2 = -3.7 is inside, a hair beyond is not.
    assert_eq!(
        classify(&[[-3.7, 5.0]], 0.1, &rule()),
        PathClass::WallFollowing
    );
    assert_eq!(classify(&[[-3.69, 5.0]], 0.1, &rule()), PathClass::Other);
    // The corridor's edges are inside it.
    assert_eq!(classify(&[[1.4, 8.5]], 0.1, &rule()), PathClass::Diagonal);
    assert_eq!(classify(&[[1.41, 5.0]], 0.1, &rule()), PathClass::Other);
    // No points: no strategy.
    assert_eq!(classify(&[], 0.0, &rule()), PathClass::Other);
}

#[test]
fn the_100x_rule_keeps_dimensions_strictly_above_a_hundredth_of_the_largest() {
    let s = [100.0, 1.01, 1.0, 0.99, 50.0, 0.0];
    // 1.0 * 100 = 100 is not > 100: exactly 100x smaller is cut.
    assert_eq!(kept_dimensions(&s, 100.0), vec![0, 1, 4]);
    assert_eq!(effective_dimension(&s, 100.0), 3);
    // Another ratio moves the cut-off with it.
    assert_eq!(kept_dimensions(&s, 10.0), vec![0, 4]);
    assert_eq!(kept_dimensions(&s, 1000.0), vec![0, 1, 2, 3, 4]);
    // Ties at the top are all kept; a dead memory keeps nothing.
    assert_eq!(kept_dimensions(&[0.5, 0.5, 0.001], 100.0), vec![0, 1]);
    assert_eq!(effective_dimension(&[0.0, 0.0], 100.0), 0);
    assert_eq!(effective_dimension(&[], 100.0), 0);
}

/// The maze's cell (ELU, tanh, tanh memory) with a Gaussian head, small.
fn small_maze_arch() -> amr::policy::Architecture {
    amr::policy::paper::maze_network(6, &[9, 9], 8)
}

#[test]
fn pruning_zero_rows_of_w_m_leaves_every_head_output_unchanged() {
    pruning_zero_rows(small_maze_arch(), 1);
}

/// A time-varying memory loses the same dimension at every step.
#[test]
fn pruning_a_time_varying_memory_removes_a_dimension_from_every_step() {
    pruning_zero_rows(amr::policy::paper::maze_network_over(6, &[9, 9], 8, 4), 4);
}

/// Every step's head outputs of the network `a` with parameters `w` on the batch of
/// observations (or frames) `inputs[t]`, from a zero memory.
fn head_outputs(
    a: &amr::policy::Architecture,
    w: &[f32],
    inputs: &[Vec<f32>],
    batch: usize,
) -> Vec<f32> {
    use amr::policy::{forward_step, Tape};
    let mut tape = Tape::new(a, batch, inputs.len());
    tape.reset(a, w, &vec![0.0; batch * a.memory_dim]);
    let live = vec![true; batch];
    inputs
        .iter()
        .flat_map(|x| forward_step(a, &mut tape, x, &live).to_vec())
        .collect()
}

fn largest_difference(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max)
}

fn pruning_zero_rows(arch: amr::policy::Architecture, steps: usize) {
    use amr::analysis::prune::{prune, Footprint};

    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut params = arch.init_params::<f32>(&mut rng);
    // Dimensions 1, 4 and 6 are dead: their rows of W_m are exactly zero.
    let cols = arch.memory_inputs();
    let wm = arch.memory_weights();
    for d in [1usize, 4, 6] {
        params[wm.start + d * cols..wm.start + (d + 1) * cols].fill(0.0);
    }
    let kept = vec![0, 2, 3, 5, 7];
    let p = prune(&arch, &params, &kept);
    assert_eq!(p.arch.memory_dim, 5);
    assert_eq!(p.arch.memory_steps(), steps);
    assert_eq!(p.arch.layers[0].inputs, 6 + 5);
    let (before, after) = (Footprint::of(&arch), Footprint::of(&p.arch));
    assert_eq!((before.memory_floats, after.memory_floats), (8, 5));
    // Parameters lost: 3 memory columns of layer 0 (9 rows), 3 rows of every step's
    // W_m (9 columns), 3 head columns (2 rows).
    assert_eq!(before.params - after.params, 3 * 9 + 3 * 9 * steps + 3 * 2);
    let (batch, horizon) = (4, 6);
    let obs: Vec<Vec<f32>> = (0..horizon)
        .map(|_| {
            (0..batch * 6)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect()
        })
        .collect();
    let run = |a: &amr::policy::Architecture, w: &[f32]| head_outputs(a, w, &obs, batch);
    let (full, small) = (run(&arch, &params), run(&p.arch, &p.params));
    let worst = largest_difference(&full, &small);
    assert!(worst < 1e-5, "largest head difference {worst}");
    // Cutting a live dimension does change the outputs.
    let cut_live = prune(&arch, &params, &[0, 2, 3, 5]);
    let changed = run(&cut_live.arch, &cut_live.params);
    assert!(full.iter().zip(&changed).any(|(a, b)| (a - b).abs() > 1e-3));
}

#[test]
fn a_pruned_maze_policy_with_exact_zero_rows_acts_as_the_full_one_on_every_suite() {
    use amr::kinds::run_scenario;
    use amr::run::RunOptions;
    use amr::scenario::{self, Method};
    use amr::train::group_lasso::Penalty;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze-quick.toml");
    let mut s = scenario::load(&path).unwrap();
    let dir = crate::common::TempDir::new("prune-maze");
    s.checkpoints = dir.path().join("checkpoints");
    s.record.path = dir.path().join("p.rrd");
    s.train.methods = vec![Method::Amr];
    s.train.epochs = 60;
    s.train.lambda = 5.0;
    s.train.penalty = Penalty::Proximal;
    s.env.prune_mut().unwrap().enabled = true;
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        ..Default::default()
    };
    run_scenario(&s, &options).unwrap();
    let rows = amr::results::read(&s.record.path).unwrap();
    assert_eq!(rows.len(), crate::common::maze_config(&s).suites.len());
    for r in rows {
        let m = |k: &str| r.metrics[k];
        assert!(
            m("pruned_memory_dim") < 300.0,
            "{}: nothing was cut",
            r.suite
        );
        assert_eq!(m("pruned_memory_dim"), m("effective_dims").max(1.0));
        assert!(
            m("pruned_max_command_diff") < 1e-4,
            "{}: {}",
            r.suite,
            m("pruned_max_command_diff")
        );
        assert!((m("pruned_cost") - m("cost")).abs() < 1e-3, "{}", r.suite);
        let change = (m("pruned_cost") - m("cost")) / m("cost");
        assert!(
            (m("pruned_cost_change") - change).abs() < 1e-12,
            "{}",
            r.suite
        );
    }
    // `keep = "nonzero"` keeps every row that is not exactly zero: at least the salient
    // ones, and the pruned policy acts as the full one (evaluated from the checkpoint).
    let salient = amr::results::read(&s.record.path).unwrap();
    s.env.prune_mut().unwrap().keep = amr::scenario::PruneKeep::Nonzero;
    s.record.path = dir.path().join("nonzero.rrd");
    run_scenario(&s, &options).unwrap();
    let rows = amr::results::read(&s.record.path).unwrap();
    for (r, before) in rows.iter().zip(&salient) {
        let m = |k: &str| r.metrics[k];
        assert!(m("pruned_memory_dim") >= before.metrics["pruned_memory_dim"]);
        assert!(
            m("pruned_memory_dim") < 300.0,
            "{}: nothing was cut",
            r.suite
        );
        assert!(m("pruned_max_command_diff") < 1e-4, "{}", r.suite);
        assert!(m("pruned_max_cost_diff") < 1e-4, "{}", r.suite);
    }
}

/// `[maze.prune] fine_tune_epochs`: the pruned network trains further without the penalty,
/// is saved under the trained policy's folder, recorded beside the unpruned one, and
/// a second run loads it instead of fine-tuning again.
#[test]
fn a_fine_tuned_pruned_maze_policy_is_saved_recorded_and_reloaded() {
    use amr::kinds::run_scenario;
    use amr::run::RunOptions;
    use amr::scenario::{self, Method};
    use amr::train::checkpoint::Checkpoint;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze-quick.toml");
    let mut s = scenario::load(&path).unwrap();
    let dir = crate::common::TempDir::new("tune-maze");
    s.checkpoints = dir.path().join("checkpoints");
    s.record.path = dir.path().join("first.rrd");
    s.train.methods = vec![Method::Amr];
    s.train.epochs = 20;
    s.env.prune_mut().unwrap().enabled = true;
    s.env.prune_mut().unwrap().fine_tune_epochs = 5;
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        ..Default::default()
    };
    let trained = run_scenario(&s, &options).unwrap().train_seconds;
    assert!(trained > 0.0);
    let saved: Vec<_> = std::fs::read_dir(
        s.checkpoints
            .read_dir()
            .unwrap()
            .next()
            .unwrap()
            .unwrap()
            .path()
            .join("pruned"),
    )
    .unwrap()
    .map(|e| e.unwrap().path())
    .collect();
    assert_eq!(saved.len(), 1, "one reduced policy saved: {saved:?}");
    let tuned = Checkpoint::load(&saved[0]).unwrap();
    assert_eq!(tuned.curves[0].1.len(), 5, "five fine-tuning epochs");
    assert!(tuned.key.contains("fine_tune_epochs 5"));

    let got = amr::record::reader::entities(&s.record.path).unwrap();
    for who in ["amr", "amr-pruned", "amr-tuned"] {
        for e in [
            format!("/world/testing/maze_00/{who}/seed_00/path"),
            format!("/world/testing/maze_00/{who}/seed_00/robot"),
            format!("/memory/testing/maze_00/{who}/seed_00/activation"),
        ] {
            assert!(got.contains_key(&e), "missing {e}");
        }
    }
    let curve = got.get("/curves/sampled_cost/amr-tuned/seed_00");
    assert!(curve.is_some_and(|t| t.contains("epoch")), "{curve:?}");

    let first = amr::results::read(&s.record.path).unwrap();
    for r in &first {
        for k in ["tuned_cost", "tuned_success", "pruned_cost"] {
            assert!(r.metrics.contains_key(k), "{}: no {k}", r.suite);
        }
    }
    // The second run loads the saved reduction: the same file, the same results.
    let modified = std::fs::metadata(&saved[0]).unwrap().modified().unwrap();
    s.record.path = dir.path().join("second.rrd");
    let reloaded = run_scenario(&s, &options).unwrap();
    // A reloaded job's training time is its checkpoint's, not this run's.
    assert_eq!(reloaded.train_seconds, trained);
    let again = amr::results::read(&s.record.path).unwrap();
    assert_eq!(first.len(), again.len());
    for (a, b) in first.iter().zip(&again) {
        assert_eq!(a.metrics, b.metrics, "{}", a.suite);
    }
    assert_eq!(
        std::fs::metadata(&saved[0]).unwrap().modified().unwrap(),
        modified
    );
}

/// `amr results --metrics --suites`: the shipped per-seed CSV, narrowed; a name the
/// file does not have is refused with the names it has.
#[test]
fn results_can_be_narrowed_to_some_metrics_and_suites() {
    use amr::results::{read_csv, render, select, Format};
    let csv = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("results/maze-paper-amr-seeds-0-4.csv");
    let rows = read_csv(&csv).unwrap();
    let want = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let some = select(
        rows.clone(),
        &want(&["cost", "success"]),
        &want(&["testing"]),
    )
    .unwrap();
    assert_eq!(some.len(), 5, "one row per seed");
    for r in &some {
        assert_eq!(r.suite, "testing");
        assert_eq!(r.metrics.keys().collect::<Vec<_>>(), ["cost", "success"]);
    }
    let md = render(&some, Format::Markdown);
    assert_eq!(
        md.lines().count(),
        2 + 2,
        "header, rule, cost, success:\n{md}"
    );
    let e = select(rows.clone(), &want(&["cots"]), &[]).unwrap_err();
    assert!(e.contains("`cots`") && e.contains("cost, diagonal"), "{e}");
    let e = select(rows, &[], &want(&["tesing"])).unwrap_err();
    assert!(e.contains("`tesing`") && e.contains("testing"), "{e}");
}

/// A sweep's CSV whose cell names hold commas (`command_limits=[-20.0,20.0],...`),
/// printed again by `amr results --format csv`: every line has as many fields as the
/// header, the cell is its own column, and the text reads back as the same rows.
#[test]
fn results_csv_of_a_sweep_reads_back_as_the_same_rows() {
    use amr::results::{csv, read_csv, render, Format};
    let shipped =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/maze-authors-factorial.csv");
    let rows = read_csv(&shipped).unwrap();
    assert!(
        rows.iter().any(|r| r.cell.contains(',')),
        "the test needs commas in cells"
    );
    let text = render(&rows, Format::Csv);
    let header = csv::split(text.lines().next().unwrap());
    assert_eq!(&header[..4], ["cell", "method", "seed", "suite"]);
    for line in text.lines() {
        assert_eq!(csv::split(line).len(), header.len(), "{line}");
    }
    let dir = crate::common::TempDir::new("results-csv-roundtrip");
    let again = dir.path().join("again.csv");
    std::fs::write(&again, &text).unwrap();
    assert_eq!(read_csv(&again).unwrap(), rows);
    let plain = csv::line(["plain", "a,b", "say \"hi\"", "", "x\ny"]);
    assert_eq!(plain, "plain,\"a,b\",\"say \"\"hi\"\"\",,\"x\ny\"\n");
}

/// `amr results --means`: one line per method and suite, each metric's mean ± std over
/// the seeds, computed here by hand from two rows.
#[test]
fn results_means_give_one_line_per_method_and_suite() {
    use amr::results::{render_means, ResultRow};
    let row = |label: &str, seed, cost: f64, dims: f64| ResultRow {
        cell: label.split_once('@').map_or("", |(_, c)| c).into(),
        method: label.split('@').next().unwrap().into(),
        seed,
        suite: "testing".into(),
        metrics: [
            ("cost".to_owned(), cost),
            ("effective_dims".to_owned(), dims),
        ]
        .into(),
    };
    let rows = vec![
        row("amr@lambda=0.1", 0, 30.0, 4.0),
        row("amr@lambda=0.1", 1, 34.0, 8.0),
        row("pg", 0, 40.0, 300.0),
    ];
    let md = render_means(&rows, true);
    let lines: Vec<&str> = md.lines().collect();
    assert_eq!(
        lines[0],
        "| method | suite | seeds | cost | effective_dims |"
    );
    // Mean 32, population std 2 (as every mean ± std the tool prints).
    assert_eq!(
        lines[2],
        "| amr@lambda=0.1 | testing | 2 | 32.000 ± 2.000 | 6.000 ± 2.000 |"
    );
    assert_eq!(
        lines[3],
        "| pg | testing | 1 | 40.000 ± 0.000 | 300.000 ± 0.000 |"
    );
    assert_eq!(render_means(&rows, false).lines().count(), 3);
}

/// The last tenth of a per-epoch curve, by hand: its median, range and the sum of its
/// rises (dimensions that came back), which is 0 for a count that only falls.
#[test]
fn the_last_tenth_of_a_curve_gives_its_range_and_its_rises() {
    use amr::analysis::stats::{last_tenth, late_rises, late_share_near_median};
    let mut curve = vec![300.0; 90];
    curve.extend([10.0, 8.0, 9.0, 9.0, 7.0, 12.0, 12.0, 11.0, 11.0, 13.0]);
    assert_eq!(last_tenth(&curve), (11.0, 7.0, 13.0));
    // 8 -> 9, 7 -> 12, 11 -> 13; the fall from 300 to 10 lies before the window.
    assert_eq!(late_rises(&curve), 1.0 + 5.0 + 2.0);
    let falling: Vec<f64> = (0..100).rev().map(f64::from).collect();
    assert_eq!(late_rises(&falling), 0.0);
    // Within 3 of the median 11: 8, 9, 9, 12, 12, 11, 11, 13 and 10, not 7.
    assert_eq!(late_share_near_median(&curve, 3.0), 0.9);
}

/// The blind phase on curves built by hand: the penalty falls below 1 % of its start at
/// epoch 3; the success is 1 before, 0 for epochs 3-42, then 1 again, so its 20-epoch
/// mean is below 1 % on epochs 22-42, back to 0.2 at epoch 46 (4 of 20 ones), and
/// ends at 1.
#[test]
fn the_blind_phase_of_hand_built_curves() {
    use amr::analysis::blind::{blind_phase, trailing_mean};
    let penalty: Vec<f64> = (0..80)
        .map(|e| if e < 3 { 100.0 - e as f64 } else { 0.5 })
        .collect();
    let success: Vec<f64> = (0..80)
        .map(|e| if (3..43).contains(&e) { 0.0 } else { 1.0 })
        .collect();
    let mean = trailing_mean(&success);
    assert_eq!(mean[0], 1.0);
    assert_eq!(mean[21], 1.0 / 20.0);
    let b = blind_phase(&penalty, &success).unwrap();
    assert_eq!(b.wiped_at, 3);
    assert_eq!(b.lowest, 0.0);
    assert_eq!(b.blind_span, Some((22, 42)));
    assert_eq!(b.blind_epochs, 21);
    assert_eq!(b.back_at, Some(46));
    assert_eq!(b.last, 1.0);
    assert!(b
        .to_string()
        .contains("(epochs 22-42), back to 0.2 at epoch 46, final 1.00"));
    assert_eq!(b.first_back, Some(46), "no relapse: the same epoch");
    // A relapse: success 0 again on epochs 55-74, so the last blind epoch is 74 and
    // the 20-epoch mean is back at 0.2 at epoch 78; the recovery was at 46.
    let relapse: Vec<f64> = (0..80)
        .map(|e| {
            if (3..43).contains(&e) || (55..75).contains(&e) {
                0.0
            } else {
                1.0
            }
        })
        .collect();
    let r = blind_phase(&penalty, &relapse).unwrap();
    assert_eq!((r.first_back, r.back_at), (Some(46), Some(78)));
    assert!(r
        .to_string()
        .contains("back to 0.2 at epoch 46 (and, after its last epoch below 1 %, at epoch 78)"));
    // A penalty that never falls that far: no blind phase to speak of.
    assert_eq!(blind_phase(&vec![1.0; 80], &success), None);
}

#[test]
fn column_saliency_sums_each_input_columns_magnitudes_over_the_rows() {
    use amr::policy::saliency::column_saliency;
    // Two rows of [a b c | memory]: only the first two columns are asked for.
    let w = [1.0f32, -2.0, 0.5, 9.0, -3.0, 0.25, -1.0, 9.0];
    assert_eq!(column_saliency(&w, 4, 2), vec![4.0, 2.25]);
}

/// Sets the incoming weights of these memory dimensions (their rows of `W_m`) to zero.
fn zero_memory_rows(arch: &amr::policy::Architecture, params: &mut [f32], dims: &[usize]) {
    let (cols, wm) = (arch.memory_inputs(), arch.memory_weights());
    for &d in dims {
        params[wm.start + d * cols..wm.start + (d + 1) * cols].fill(0.0);
    }
}

/// The pruned network's head outputs equal the full one's over 4 steps of 2 random
/// frame sequences.
fn acts_alike(
    arch: &amr::policy::Architecture,
    params: &[f32],
    p: &amr::analysis::prune::Pruned,
    rng: &mut rand::rngs::StdRng,
) {
    use rand::Rng;
    let (batch, horizon) = (2, 4);
    let frames: Vec<Vec<f32>> = (0..horizon)
        .map(|_| {
            (0..batch * arch.raw_obs_dim())
                .map(|_| rng.random_range(0.0..1.0))
                .collect()
        })
        .collect();
    let (full, small) = (
        head_outputs(arch, params, &frames, batch),
        head_outputs(&p.arch, &p.params, &frames, batch),
    );
    let worst = largest_difference(&full, &small);
    assert!(worst < 1e-5, "largest head difference {worst}");
}

/// A network with a CNN in front (the vision kind's): pruning keeps the encoder whole
/// and the pruned network's head outputs equal the full one's on random frames.
#[test]
fn pruning_a_network_with_an_encoder_keeps_the_encoder_and_the_actions() {
    use amr::analysis::prune::{prune, Footprint};
    use amr::policy::conv::ConvSpec;
    use amr::policy::{Activation, Architecture};
    use rand::SeedableRng;
    let arch = Architecture::with_memory_steps(8, &[], 6, Activation::Tanh, 2, 1)
        .with_cnn(
            [12, 12, 4],
            &[ConvSpec {
                filters: 4,
                kernel: 4,
                stride: 2,
            }],
            Activation::Tanh,
        )
        .unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let mut params = arch.init_params::<f32>(&mut rng);
    zero_memory_rows(&arch, &mut params, &[0, 3]);
    let p = prune(&arch, &params, &[1, 2, 4, 5]);
    assert_eq!(p.arch.memory_dim, 4);
    let (old, new) = (arch.cnn().unwrap(), p.arch.cnn().unwrap());
    assert_eq!(old.params.len(), new.params.len());
    assert_eq!(&p.params[new.params.clone()], &params[old.params.clone()]);
    // Lost: 2 rows of W_m (8 + 6 inputs), the 2 memory columns of the 4 rows kept,
    // 2 head columns (2 rows).
    let (before, after) = (Footprint::of(&arch), Footprint::of(&p.arch));
    assert_eq!(before.params - after.params, 2 * (8 + 6) + 4 * 2 + 2 * 2);
    acts_alike(&arch, &params, &p, &mut rng);
}

/// A readout between the memory and the head (the authors' vision network: dense 128
/// ReLU): pruning removes the dead dimensions' columns of the readout's first layer,
/// keeps the readout and the head whole, and the pruned network's head outputs equal
/// the full one's.
#[test]
fn pruning_a_network_with_a_readout_cuts_the_readouts_columns_and_keeps_the_actions() {
    use amr::analysis::prune::{prune, Footprint};
    use amr::policy::conv::ConvSpec;
    use amr::policy::{Activation, Architecture};
    use rand::SeedableRng;
    let arch = Architecture::with_memory_steps(8, &[], 6, Activation::Tanh, 4, 1)
        .with_readout(&[(5, Activation::Relu)])
        .with_cnn(
            [12, 12, 4],
            &[ConvSpec {
                filters: 4,
                kernel: 4,
                stride: 2,
            }],
            Activation::Tanh,
        )
        .unwrap();
    assert_eq!(arch.stages.readout, 1..2);
    assert_eq!((arch.memory_layer(), arch.head_layer()), (0, 2));
    assert_eq!(arch.layers[1].inputs, 6);
    assert_eq!(arch.head().inputs, 5);
    let mut rng = rand::rngs::StdRng::seed_from_u64(4);
    let mut params = arch.init_params::<f32>(&mut rng);
    zero_memory_rows(&arch, &mut params, &[1, 4]);
    let p = prune(&arch, &params, &[0, 2, 3, 5]);
    assert_eq!(p.arch.stages.readout, 1..2);
    // Lost: 2 rows of W_m (8 + 6 inputs), the 2 memory columns of the 4 rows kept,
    // 2 columns of the readout's 5 rows; the head (5 inputs) is whole.
    let (before, after) = (Footprint::of(&arch), Footprint::of(&p.arch));
    assert_eq!(before.params - after.params, 2 * (8 + 6) + 4 * 2 + 5 * 2);
    acts_alike(&arch, &params, &p, &mut rng);
}
