//! Every shipped scenario runs from a clean state (no checkpoints: evaluation-only
//! scenarios train what they miss) at a tiny budget, and its recording holds every
//! entity README's recording layout promises, on the timeline it promises.

use crate::common::TempDir;
use amr::kinds::run_scenario;
use amr::record::reader::entities;
use amr::run::RunOptions;
use amr::scenario::{self, EnvConfig, Scenario};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every scenario file under `scenarios/` (top level and subfolders), as a path
/// relative to it.
const SHIPPED: &[&str] = &[
    "authors/grid-authors.toml",
    "authors/grid-one-step.toml",
    "authors/maze-authors-quick.toml",
    "authors/maze-authors.toml",
    "authors/vision-authors-widened-starts.toml",
    "authors/vision-authors.toml",
    "experiments/grid-time-varying.toml",
    "experiments/maze-proximal-averaged.toml",
    "experiments/maze-proximal.toml",
    "experiments/maze-quick-proximal.toml",
    "experiments/maze-time-varying-quick.toml",
    "experiments/vision-proximal-averaged.toml",
    "experiments/vision-sqrt-weight.toml",
    "grid.toml",
    "maze-new-colours.toml",
    "maze-quick.toml",
    "maze-swapped-colours.toml",
    "maze-widened-starts.toml",
    "maze.toml",
    "paper/maze-amr-seeds.toml",
    "paper/maze-authors-amr-greedy.toml",
    "paper/maze-authors-seeds.toml",
    "paper/maze-pg-seeds.toml",
    "paper/vision-amr-pruned-3x.toml",
    "paper/vision-amr-pruned.toml",
    "sweeps/grid-lambda.toml",
    "sweeps/maze-authors-factorial.toml",
    "sweeps/maze-authors-sensor.toml",
    "sweeps/maze-camera-parts-added.toml",
    "sweeps/maze-camera-parts.toml",
    "sweeps/maze-quick-lambda.toml",
    "sweeps/maze-quick-proximal-averaged-lambda.toml",
    "sweeps/maze-quick-proximal-lambda.toml",
    "sweeps/maze-sensor.toml",
    "sweeps/tasks-count.toml",
    "sweeps/tasks-penalty.toml",
    "sweeps/tasks-repeat-previous.toml",
    "sweeps/tasks-tmaze-ppo.toml",
    "sweeps/tasks-tmaze.toml",
    "sweeps/vision-authors-penalty.toml",
    "sweeps/vision-authors-seeds.toml",
    "sweeps/vision-quick-lambda.toml",
    "sweeps/vision-seeds.toml",
    "tasks/count.toml",
    "tasks/parity.toml",
    "tasks/repeat-first.toml",
    "tasks/repeat-previous-2.toml",
    "tasks/repeat-previous.toml",
    "tasks/tmaze-ppo.toml",
    "tasks/tmaze.toml",
    "vision-quick.toml",
    "vision-widened-starts.toml",
    "vision.toml",
];

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

/// Adding, moving or removing a shipped file is deliberate: the list is pinned here,
/// and every file in it is run by the test below or by tests/sweeps.rs.
#[test]
fn the_shipped_scenario_files_are_the_pinned_list() {
    let dir = scenarios_dir();
    let found: Vec<String> = amr::scenario::catalogue::all_files(&dir)
        .unwrap()
        .iter()
        .map(|p| {
            p.strip_prefix(&dir)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/")
        })
        .collect();
    assert_eq!(found, SHIPPED, "scenarios/ differs from the pinned list");
    let top: Vec<&str> = SHIPPED
        .iter()
        .copied()
        .filter(|f| !f.contains('/'))
        .collect();
    for f in top {
        assert!(
            !amr::sweep::is_sweep(&dir.join(f)),
            "{f}: sweeps live in scenarios/sweeps/"
        );
    }
    for f in SHIPPED.iter().filter(|f| f.starts_with("sweeps/")) {
        assert!(
            amr::sweep::is_sweep(&dir.join(f)),
            "{f} has no [sweep] table"
        );
    }
}

/// Every file's first comment says what it is for; the research files also name what
/// they produced or how to run them.
#[test]
fn every_shipped_file_starts_with_a_comment() {
    let dir = scenarios_dir();
    for f in SHIPPED {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(text.starts_with("# "), "{f} does not start with a comment");
    }
}

fn shipped() -> Vec<(PathBuf, Scenario)> {
    amr::scenario::catalogue::all_files(&scenarios_dir())
        .unwrap()
        .into_iter()
        // Sweeps have their own test (tests/sweeps.rs).
        .filter(|p| !amr::sweep::is_sweep(p))
        .map(|p| {
            let s = scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
            (p, s)
        })
        .collect()
}

/// `(entity, timeline)` pairs the README promises for one run of the scenario (seed 0).
fn promised(s: &Scenario) -> Vec<(String, &'static str)> {
    let mut out = vec![("/summary".to_owned(), "static")];
    let methods: Vec<&str> = s.train.methods.iter().map(|m| m.key()).collect();
    match &s.env {
        EnvConfig::Grid(_) => {
            out.push(("/world/map/cells".into(), "static"));
            out.push(("/world/map/markers".into(), "static"));
            for &m in &methods {
                let run = format!("{m}/seed_00");
                out.push((format!("/world/{run}/path"), "static"));
                out.push((format!("/world/{run}/robot"), "step"));
                out.push((format!("/memory/{run}/activation"), "static"));
                out.push((format!("/memory/{run}/saliency"), "static"));
                out.push((format!("/memory/{run}/saliency_over_epochs"), "epoch"));
                out.push((format!("/machine/{run}"), "static"));
                out.push((format!("/machine_minimal/{run}"), "static"));
                out.push((format!("/charts/memory_states/{m}"), "static"));
                for c in [
                    "sampled_cost",
                    "group_lasso",
                    "effective_dims",
                    "memory_states",
                ] {
                    out.push((format!("/curves/{c}/{run}"), "epoch"));
                    out.push((format!("/curves/{c}/{m}/mean"), "epoch"));
                }
                for r in [
                    "memory_states",
                    "cost",
                    "success",
                    "effective_dims",
                    "minimal_states",
                    "machine_fidelity",
                    "two_state_goal",
                ] {
                    out.push((format!("/results/{m}/{r}"), "seed"));
                }
            }
        }
        EnvConfig::Maze(maze) => {
            out.push(("/training/map/boxes".into(), "static"));
            let p = &maze.prune;
            for m in p
                .methods
                .iter()
                .filter(|m| p.enabled && s.train.methods.contains(m))
            {
                let mut reduced = vec![format!("{}-pruned", m.key())];
                if p.fine_tune_epochs > 0 {
                    reduced.push(format!("{}-tuned", m.key()));
                    out.push((
                        format!("/curves/sampled_cost/{}-tuned/seed_00", m.key()),
                        "epoch",
                    ));
                }
                for who in reduced {
                    for suite in &maze.suites {
                        let at = format!("{}/maze_00/{who}/seed_00", suite.name);
                        out.push((format!("/world/{at}/path"), "static"));
                        out.push((format!("/world/{at}/robot"), "step"));
                        out.push((format!("/memory/{at}/activation"), "static"));
                    }
                }
                for suite in &maze.suites {
                    for metric in [
                        "pruned_cost",
                        "pruned_memory_dim",
                        "pruned_max_command_diff",
                    ] {
                        out.push((
                            format!("/results/{}/{}/{metric}", m.key(), suite.name),
                            "seed",
                        ));
                    }
                }
            }
            for &m in &methods {
                let run = format!("{m}/seed_00");
                out.push((format!("/training/{run}/paths"), "epoch"));
                out.push((format!("/memory/{run}/saliency"), "static"));
                out.push((format!("/memory/{run}/saliency_over_epochs"), "epoch"));
                for c in [
                    "sampled_cost",
                    "sampled_final_distance",
                    "sampled_success",
                    "group_lasso",
                    "effective_dims",
                ] {
                    out.push((format!("/curves/{c}/{run}"), "epoch"));
                }
                for suite in &maze.suites {
                    let maze = format!("{}/maze_00", suite.name);
                    out.push((format!("/world/{maze}/map/boxes"), "static"));
                    out.push((format!("/world/{maze}/map/goal"), "static"));
                    out.push((format!("/world/{maze}/{run}/path"), "static"));
                    out.push((format!("/world/{maze}/{run}/robot"), "step"));
                    out.push((format!("/world/{maze}/{run}/rays"), "step"));
                    out.push((format!("/memory/{maze}/{run}/activation"), "static"));
                    for metric in crate::common::MAZE_RESULT_METRICS {
                        out.push((format!("/results/{m}/{}/{metric}", suite.name), "seed"));
                    }
                }
            }
        }
        EnvConfig::Tasks(t) => {
            out.push(("/machine_known".into(), "static"));
            let parts: &[&str] = match t.task {
                amr::scenario::Task::TMaze { .. } => &["corridor", "markers"],
                _ => &["symbols", "rewarded"],
            };
            for p in parts {
                out.push((format!("/world/map/{p}"), "static"));
            }
            for &m in &methods {
                let run = format!("{m}/seed_00");
                out.push((format!("/world/{run}/path"), "static"));
                out.push((format!("/world/{run}/robot"), "step"));
                out.push((format!("/memory/{run}/activation"), "static"));
                out.push((format!("/memory/{run}/saliency"), "static"));
                out.push((format!("/memory/{run}/saliency_over_epochs"), "epoch"));
                out.push((format!("/machine/{run}"), "static"));
                out.push((format!("/machine_minimal/{run}"), "static"));
                out.push((format!("/charts/carried_states/{m}"), "static"));
                for c in [
                    "sampled_cost",
                    "sampled_success",
                    "group_lasso",
                    "effective_dims",
                ] {
                    out.push((format!("/curves/{c}/{run}"), "epoch"));
                    out.push((format!("/curves/{c}/{m}/mean"), "epoch"));
                }
                for r in [
                    "success",
                    "failure",
                    "accuracy",
                    "cost",
                    "effective_dims",
                    "carried_states",
                    "moore_states",
                    "bits",
                    "reading_levels",
                    "machine_fidelity",
                    "minimal_states",
                    "found_minimum",
                ] {
                    out.push((format!("/results/{m}/{r}"), "seed"));
                }
            }
        }
        EnvConfig::Vision(v) => {
            out.push(("/training/map/walls".into(), "static"));
            let p = &v.prune;
            for m in p
                .methods
                .iter()
                .filter(|m| p.enabled && s.train.methods.contains(m))
            {
                for suite in &v.suites {
                    let at = format!("{}/episode_00/{}-pruned/seed_00", suite.name, m.key());
                    out.push((format!("/world/{at}/path"), "static"));
                    out.push((format!("/world/{at}/robot"), "step"));
                    out.push((format!("/memory/{at}/activation"), "static"));
                    for metric in [
                        "pruned_return",
                        "pruned_memory_dim",
                        "pruned_params",
                        "pruned_max_command_diff",
                    ] {
                        out.push((
                            format!("/results/{}/{}/{metric}", m.key(), suite.name),
                            "seed",
                        ));
                    }
                }
            }
            for &m in &methods {
                let run = format!("{m}/seed_00");
                out.push((format!("/training/{run}/paths"), "epoch"));
                out.push((format!("/memory/{run}/saliency"), "static"));
                out.push((format!("/memory/{run}/saliency_over_epochs"), "epoch"));
                for c in [
                    "sampled_return",
                    "sampled_success",
                    "sampled_contact",
                    "group_lasso",
                    "effective_dims",
                ] {
                    out.push((format!("/curves/{c}/{run}"), "epoch"));
                }
                for suite in &v.suites {
                    let name = &suite.name;
                    out.push((format!("/world/{name}/apartment/walls"), "static"));
                    out.push((format!("/world/{name}/apartment/goal"), "static"));
                    let at = format!("{name}/episode_00/{run}");
                    out.push((format!("/world/{at}/path"), "static"));
                    out.push((format!("/world/{at}/robot"), "step"));
                    for c in ["rgb", "depth", "looks"] {
                        out.push((format!("/camera/{at}/{c}"), "step"));
                    }
                    out.push((format!("/memory/{at}/activation"), "static"));
                    for metric in crate::common::VISION_RESULT_METRICS {
                        out.push((format!("/results/{m}/{name}/{metric}"), "seed"));
                    }
                }
            }
        }
    }
    out
}

fn missing(
    got: &BTreeMap<String, BTreeSet<String>>,
    want: &[(String, &'static str)],
) -> Vec<String> {
    want.iter()
        .filter(|(e, t)| !got.get(e).is_some_and(|ts| ts.contains(*t)))
        .map(|(e, t)| format!("{e} on {t} (has: {:?})", got.get(e)))
        .collect()
}

#[test]
fn every_shipped_scenario_runs_from_a_clean_state_and_records_its_layout() {
    let all = shipped();
    assert!(
        all.len() >= 6,
        "grid, maze, maze-quick and the three evaluation-only files"
    );
    for (f, mut s) in all {
        // A clean state per scenario: the evaluation-only ones must train what they miss.
        let dir = TempDir::new("shipped");
        crate::common::at_a_tiny_budget(&mut s);
        s.checkpoints = dir.path().join("checkpoints");
        s.record.path = dir.path().join("brief.rrd");
        let options = RunOptions {
            verbosity: amr::run::Verbosity::Quiet,
            ..Default::default()
        };
        run_scenario(&s, &options).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(
            !dir.path().join(".brief.rrd.partial").exists(),
            "the partial file was left behind"
        );
        let got = entities(&s.record.path).unwrap();
        let lost = missing(&got, &promised(&s));
        assert!(lost.is_empty(), "{}: missing {lost:#?}", f.display());
        if matches!(s.env, EnvConfig::Maze(_)) {
            // The most salient dimensions of each recorded episode, over the step timeline.
            let salient = got
                .iter()
                .filter(|(e, ts)| e.contains("/salient/dim_") && ts.contains("step"))
                .count();
            assert!(salient > 0, "{}: no salient-dimension lines", f.display());
        }
    }
}

/// `amr inspect` on shipped policies prints what the write-up quotes from them: the
/// blind phase of the authors'-setup AMR-PG seed 0 (penalty wiped at epoch 443-449,
/// sampled success below 1 % until epoch 1222) against `maze.toml`'s seed 0 (never
/// below 1 %), and the turn commands of the authors' PG seed 1 (274 of 1600 greedy
/// steps below -20, down to -46), and the first layer's weight on the leftmost ray's
/// colour in a diagonal and a wall-route policy.
#[test]
fn inspect_prints_the_blind_phase_and_turn_commands_of_shipped_policies() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let inspect = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_amr"))
            .arg("inspect")
            .args(args)
            .current_dir(root)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {stderr}");
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let text = inspect(&[
        "checkpoints/f57b3b9408b231ac/amr-seed0.ckpt",
        "checkpoints/d5e7e6fbe758d978/amr-seed0.ckpt",
        "checkpoints/063574951f9ad393/pg-seed0.ckpt",
    ]);
    let paragraphs: Vec<&str> = text.split("checkpoints/").skip(1).collect();
    assert_eq!(paragraphs.len(), 3, "{text}");
    let wiped = |p: &str| -> usize {
        let at = p.find("penalty below 1 % at epoch ").expect(p) + 27;
        p[at..].split(';').next().unwrap().parse().unwrap()
    };
    assert!((443..=449).contains(&wiped(paragraphs[0])), "{text}");
    assert!(
        paragraphs[0].contains("AMR-PG seed 0") && paragraphs[0].contains("-1222)"),
        "{text}"
    );
    assert!((443..=449).contains(&wiped(paragraphs[1])), "{text}");
    assert!(paragraphs[1].contains("below 1 % on 0 epochs"), "{text}");
    assert!(paragraphs[2].contains("no penalty (PG)"), "{text}");
    assert!(paragraphs[0].contains("3000 epochs trained"), "{text}");

    let text = inspect(&[
        "checkpoints/1b0c4a392eff38c1/pg-seed1.ckpt",
        "--commands",
        "scenarios/authors/maze-authors.toml",
        "--greedy",
    ]);
    assert!(
        text.contains("1600 steps: 274 with a command below -20, lowest -46"),
        "{text}"
    );
    assert_eq!(text.matches("episode ").count(), 20, "{text}");

    // The first layer's reading of the leftmost ray's colour: strong in a diagonal
    // policy of maze.toml (seed 0), near its initial size in the wall-route one (seed
    // 1). And what moves the turn command in the states they visit: the diagonal
    // policy's gradient is almost all colour, the wall-route one's reads depth too.
    let inputs = |ckpt: &str| -> (f64, f64) {
        let text = inspect(&[ckpt, "--inputs", "scenarios/maze.toml"]);
        let ray0 = text
            .lines()
            .find(|l| l.trim_start().starts_with("ray  0 "))
            .expect(&text);
        let weights: f64 = ray0.split_whitespace().nth(2).unwrap().parse().unwrap();
        let shares = text
            .lines()
            .find(|l| l.contains("gradient shares"))
            .expect(&text);
        let depth: f64 = shares
            .split("depth ")
            .nth(1)
            .unwrap()
            .split(" %")
            .next()
            .unwrap()
            .parse()
            .unwrap();
        (weights, depth)
    };
    let (diagonal, wall) = (
        inputs("checkpoints/d5e7e6fbe758d978/amr-seed0.ckpt"),
        inputs("checkpoints/d5e7e6fbe758d978/amr-seed1.ckpt"),
    );
    assert!(
        diagonal.0 > 50.0 && wall.0 < 35.0,
        "diagonal {diagonal:?}, wall {wall:?}"
    );
    assert!(
        diagonal.1 < 8.0 && wall.1 > 10.0,
        "depth shares: diagonal {diagonal:?}, wall {wall:?}"
    );

    // The vision AMR-PG with the sqrt(g)-weighted penalty (docs/vision.md): its curves
    // in six rows, the penalty term 1088 at the start, about 1 after epoch 1000, no
    // success in any stretch.
    let text = inspect(&[
        "checkpoints/33bdb24c42990ad7/amr-seed0.ckpt",
        "--curves",
        "6",
    ]);
    assert_eq!(wiped(&text), 448, "{text}");
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip_while(|l| !l.contains("group_lasso"))
        .skip(1)
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(rows.len(), 6, "{text}");
    assert_eq!(rows[0][0], "0-999", "{text}");
    let penalty = |r: &[&str]| -> f64 { r[4].parse().unwrap() };
    assert!(penalty(&rows[0]) > 100.0, "{text}");
    assert!(rows[1..].iter().all(|r| penalty(r) < 2.0), "{text}");
    assert!(rows.iter().all(|r| r[2] == "0.0"), "{text}");

    // A file that is not there is named as missing, not as unusable.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_amr"))
        .args(["inspect", "checkpoints/nowhere/amr-seed0.progress"])
        .current_dir(root)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no such file"), "{stderr}");

    // Another kind's scenario, or a maze network of another shape, is refused by name.
    for (scenario, words) in [
        (
            "scenarios/grid.toml",
            "inspect --inputs has no report for a grid scenario",
        ),
        (
            "scenarios/experiments/maze-time-varying-quick.toml",
            "trained on another network",
        ),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_amr"))
            .args(["inspect", "checkpoints/d5e7e6fbe758d978/amr-seed0.ckpt"])
            .args(["--inputs", scenario])
            .current_dir(root)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{scenario}: {stderr}");
        assert!(stderr.contains(words), "{scenario}: {stderr}");
    }
}
