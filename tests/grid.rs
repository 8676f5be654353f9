//! The grid scenario end to end: determinism, every shipped scenario, and the
//! paper's result read back from the recording with rerun's own reader.

use crate::common::TempDir;
use amr::record::{paths, reader::read_scalars};
use amr::run::{run_scenario, RunOptions};
use amr::scenario::{self, Scenario, Seeds};
use std::path::Path;

fn load(path: &str) -> Scenario {
    scenario::load(Path::new(env!("CARGO_MANIFEST_DIR")).join(path).as_path()).unwrap()
}

fn quiet(threads: usize) -> RunOptions {
    RunOptions {
        quiet: true,
        threads,
    }
}

#[test]
fn same_seed_gives_identical_metrics_for_any_thread_count() {
    let dir = TempDir::new("determinism");
    let mut s = load("scenarios/grid.toml");
    s.seeds = Seeds { start: 3, count: 3 };
    s.train.epochs = 40;
    s.record.path = dir.path().join("a.rrd");
    let a = run_scenario(&s, &quiet(1)).unwrap();
    s.record.path = dir.path().join("b.rrd");
    let b = run_scenario(&s, &quiet(2)).unwrap();
    assert_eq!(a.results, b.results);
    assert_eq!(a.results.len(), 6);
    // Something was learnt or measured: not every row is identical.
    assert!(a.results.windows(2).any(|w| w[0].metrics != w[1].metrics));
}

#[test]
fn every_shipped_scenario_loads_and_runs_briefly() {
    let dir = TempDir::new("shipped");
    let files: Vec<_> = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    assert!(!files.is_empty());
    for f in files {
        let mut s = scenario::load(&f).unwrap_or_else(|e| panic!("{e}"));
        s.seeds = Seeds { start: 0, count: 1 };
        s.train.epochs = 2;
        s.record.path = dir.path().join("brief.rrd");
        run_scenario(&s, &quiet(0)).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(s.record.path.exists());
        let partial = dir.path().join(".brief.rrd.partial");
        assert!(!partial.exists(), "the partial file was left behind");
    }
}

/// Paper section 5.1, figure 4a: over 20 seeds AMR-PG always finds the 2-state
/// machine, PG needs 2 to 5 states. We require AMR-PG's 2-state machine (reaching
/// the goal) in at least 18 of 20 seeds and PG's mean above AMR-PG's, reading the
/// numbers back from the recording.
#[test]
fn grid_paper_result_reproduces_from_the_recording() {
    let dir = TempDir::new("grid-paper");
    let mut s = load("scenarios/grid.toml");
    assert_eq!(
        (s.seeds.count, s.train.epochs, s.train.rollouts),
        (20, 300, 100)
    );
    s.record.path = dir.path().join("grid.rrd");
    let summary = run_scenario(&s, &quiet(0)).unwrap();
    let series = read_scalars(&s.record.path, "results", paths::SEED).unwrap();
    let get = |m: &str, metric: &str| -> Vec<(i64, f64)> {
        series
            .get(&format!("/results/{m}/{metric}"))
            .unwrap_or_else(|| panic!("no /results/{m}/{metric} in {:?}", series.keys()))
            .clone()
    };
    for m in ["pg", "amr"] {
        for metric in ["memory_states", "cost", "success", "effective_dims"] {
            let v = get(m, metric);
            assert_eq!(v.len(), 20, "{m}/{metric}");
            assert_eq!(
                v.iter().map(|(s, _)| *s).collect::<Vec<_>>(),
                (0..20).collect::<Vec<_>>()
            );
        }
    }
    // What was recorded is what the run returned.
    for r in &summary.results {
        let v = get(r.method.key(), "memory_states");
        assert_eq!(v[r.seed as usize].1, r.get("memory_states").unwrap());
    }
    let amr_states = get("amr", "memory_states");
    let amr_success = get("amr", "success");
    let two_state = amr_states
        .iter()
        .zip(&amr_success)
        .filter(|((_, n), (_, ok))| *n == 2.0 && *ok == 1.0)
        .count();
    let mean = |v: &[(i64, f64)]| v.iter().map(|(_, x)| x).sum::<f64>() / v.len() as f64;
    let pg_states = get("pg", "memory_states");
    let report = format!(
        "AMR-PG 2-state in {two_state}/20; AMR-PG states {:?}; PG states {:?}; verdicts {:?}",
        amr_states.iter().map(|p| p.1).collect::<Vec<_>>(),
        pg_states.iter().map(|p| p.1).collect::<Vec<_>>(),
        summary.verdicts
    );
    assert!(two_state >= 18, "{report}");
    assert!(mean(&pg_states) > mean(&amr_states), "{report}");
}
