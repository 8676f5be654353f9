//! The grid scenario end to end: determinism, every shipped scenario, and the
//! paper's result read back from the recording with rerun's own reader.

use crate::common::TempDir;
use amr::kinds::run_scenario;
use amr::record::{paths, reader::read_scalars};
use amr::run::RunOptions;
use amr::scenario::{self, Scenario, Seeds};
use std::path::Path;

fn load(path: &str) -> Scenario {
    scenario::load(Path::new(env!("CARGO_MANIFEST_DIR")).join(path).as_path()).unwrap()
}

fn quiet(threads: usize) -> RunOptions {
    RunOptions {
        verbosity: amr::run::Verbosity::Quiet,
        threads,
        ..Default::default()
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

/// The grid scenario at the paper's settings, run to a temporary .rrd, with the
/// per-seed results read back from it with rerun's own reader.
struct PaperGrid {
    amr_states: Vec<f64>,
    amr_success: Vec<f64>,
    pg_states: Vec<f64>,
    pg_success: Vec<f64>,
    report: String,
}

fn paper_grid() -> PaperGrid {
    let dir = TempDir::new("grid-paper");
    let mut s = load("scenarios/grid.toml");
    assert_eq!(
        (s.seeds.count, s.train.epochs, s.train.rollouts),
        (20, 300, 100)
    );
    s.record.path = dir.path().join("grid.rrd");
    let summary = run_scenario(&s, &quiet(0)).unwrap();
    let series = read_scalars(&s.record.path, "results", paths::SEED).unwrap();
    let get = |m: &str, metric: &str| -> Vec<f64> {
        let v = series
            .get(&format!("/results/{m}/{metric}"))
            .unwrap_or_else(|| panic!("no /results/{m}/{metric} in {:?}", series.keys()));
        assert_eq!(
            v.iter().map(|(s, _)| *s).collect::<Vec<_>>(),
            (0..20).collect::<Vec<_>>()
        );
        v.iter().map(|(_, x)| *x).collect()
    };
    for m in ["pg", "amr"] {
        for metric in ["memory_states", "cost", "success", "effective_dims"] {
            assert_eq!(get(m, metric).len(), 20, "{m}/{metric}");
        }
    }
    // The recorded 0/1 outcome is the count the verdict line prints, seed by seed.
    for m in ["pg", "amr"] {
        let (states, success) = (get(m, "memory_states"), get(m, "success"));
        let two: Vec<f64> = states
            .iter()
            .zip(&success)
            .map(|(&n, &ok)| f64::from(u8::from(n == 2.0 && ok == 1.0)))
            .collect();
        assert_eq!(get(m, "two_state_goal"), two, "{m}");
    }
    // What was recorded is what the run returned.
    for r in &summary.results {
        let v = get(r.method.key(), "memory_states");
        assert_eq!(v[r.seed as usize], r.get("memory_states").unwrap());
    }
    let g = PaperGrid {
        amr_states: get("amr", "memory_states"),
        amr_success: get("amr", "success"),
        pg_states: get("pg", "memory_states"),
        pg_success: get("pg", "success"),
        report: format!("{:?}", summary.verdicts),
    };
    PaperGrid {
        report: format!(
            "AMR-PG states {:?}, goal {:?}; PG states {:?}, goal {:?}; {}",
            g.amr_states, g.amr_success, g.pg_states, g.pg_success, g.report
        ),
        ..g
    }
}

fn two_state_seeds(states: &[f64], success: &[f64]) -> usize {
    states
        .iter()
        .zip(success)
        .filter(|(n, ok)| **n == 2.0 && **ok == 1.0)
        .count()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Paper section 5.1, figure 4a: over 20 seeds AMR-PG always finds the 2-state
/// machine, PG needs 2 to 5 states. Asserted as the issue states it: AMR-PG's
/// 2-state machine (reaching the goal) in at least 18 of 20 seeds, PG's mean above
/// AMR-PG's. It does NOT reproduce (README, "Grid results": 17/20, and PG collapses
/// to a memoryless stochastic policy), so it is kept, unweakened, out of the default
/// run; `cargo test --release -- --ignored` shows the numbers.
#[test]
#[ignore = "the paper's 20/20 does not reproduce: see README, Grid results"]
fn grid_paper_claim_two_states_in_18_of_20_and_pg_uses_more() {
    let g = paper_grid();
    assert!(
        two_state_seeds(&g.amr_states, &g.amr_success) >= 18,
        "{}",
        g.report
    );
    assert!(mean(&g.pg_states) > mean(&g.amr_states), "{}", g.report);
}

/// What does reproduce at the paper's settings (and over 100 seeds, README): AMR-PG
/// finds the memory-optimal 2-state machine, and reaches the goal greedily, in more
/// seeds than PG.
#[test]
fn grid_amr_pg_finds_the_two_state_machine_more_often_than_pg() {
    let g = paper_grid();
    let amr = two_state_seeds(&g.amr_states, &g.amr_success);
    let pg = two_state_seeds(&g.pg_states, &g.pg_success);
    assert!(
        amr > pg,
        "2-state machines: AMR-PG {amr}, PG {pg}; {}",
        g.report
    );
    assert!(mean(&g.amr_success) > mean(&g.pg_success), "{}", g.report);
}

#[test]
fn memory_search_bisects_to_the_smallest_size_within_tolerance() {
    use amr::memory_search::{search, Sizes};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/grid.toml");
    let overrides = scenario::Overrides::new()
        .set("train.epochs", 30)
        .set("seeds", 3);
    let s = scenario::load_with(&path, &overrides).unwrap();
    let dir = crate::common::TempDir::new("memsearch");
    let options = amr::run::RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        ..Default::default()
    };
    let sizes = Sizes {
        path: &path,
        overrides: &overrides,
        out: dir.path(),
    };
    let found = search(&s, &sizes, 0.05, &options, |_| {}).unwrap();
    let p = &found.probes;
    assert_eq!(p[0].memory_dim, 10, "the full size first");
    let limit = p[0].cost * 1.05;
    for q in p {
        assert_eq!(q.within, q.cost <= limit, "{q:?}");
    }
    // Bisection on 1..=10 needs at most ceil(log2 10) = 4 probes after the full size.
    assert!(p.len() <= 5, "{p:?}");
    // The answer is a size that was within (or the full one), and the size just below
    // it, if tried, was not.
    assert!(p.iter().any(|q| q.memory_dim == found.found && q.within));
    if let Some(below) = p.iter().find(|q| q.memory_dim + 1 == found.found) {
        assert!(!below.within);
    }
    assert!(found.amr.1 >= 1.0 && found.amr.2 > 0.0);
    // The CSV: a header, a row per PG size in the order tried, then AMR-PG.
    let csv = amr::memory_search::render_csv(&s, 0.05, &found);
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), p.len() + 2);
    for (row, q) in rows[1..].iter().zip(p) {
        let expected = format!("pg,{},{},{},", q.memory_dim, q.cost, q.within as u8);
        assert!(row.starts_with(&expected), "{row}");
    }
    assert!(rows[rows.len() - 1].starts_with("amr,10,"));
}

/// Through the one job driver the grid gains what the maze had: with
/// `train.save_checkpoints` its jobs save their progress, a run stopped after every
/// epoch resumes each time where it stopped, and the finished policies are the same
/// bytes as those of a run never stopped (the training seconds and the checksum
/// over them aside); a second run
/// loads them and prints the same results.
#[test]
fn a_grid_run_with_checkpoints_resumes_bit_for_bit_and_reloads() {
    use amr::train::StopFlag;
    let dir = TempDir::new("grid-resume");
    let setup = |name: &str| {
        let mut s = load("scenarios/grid.toml");
        s.seeds = Seeds { start: 4, count: 1 };
        s.train.epochs = 12;
        s.train.save_checkpoints = true;
        s.train.checkpoint_every = 5;
        s.checkpoints = dir.path().join(name);
        s.record.path = dir.path().join(format!("{name}.rrd"));
        s
    };
    let whole = setup("whole");
    let reference = run_scenario(&whole, &quiet(1)).unwrap();
    let parts = setup("parts");
    let mut stops = 0;
    let last = loop {
        // A stop asked for before the run: each job that runs stops after one epoch.
        let stop = StopFlag::manual();
        stop.request();
        let options = RunOptions { stop, ..quiet(1) };
        match run_scenario(&parts, &options) {
            Err(amr::Error::Interrupted { saved, .. }) => {
                assert_eq!(saved.len(), 1, "one job ran and saved: {saved:?}");
                stops += 1;
                assert!(stops < 100, "the run never finished");
            }
            Ok(summary) => break summary,
            Err(e) => panic!("{e}"),
        }
    };
    assert!(
        stops >= 2 * 11,
        "every epoch of both jobs stopped once: {stops}"
    );
    assert_eq!(last.results, reference.results);
    let bytes = |name: &str| {
        let mut out = Vec::new();
        for m in ["pg", "amr"] {
            let folder = std::fs::read_dir(dir.path().join(name))
                .unwrap()
                .filter_map(|e| e.ok().map(|e| e.path()))
                .find(|p| p.join(format!("{m}-seed4.ckpt")).exists())
                .unwrap_or_else(|| panic!("{name}: no {m} checkpoint"));
            let b = std::fs::read(folder.join(format!("{m}-seed4.ckpt"))).unwrap();
            out.push(b[..b.len() - 12].to_vec());
        }
        out
    };
    assert_eq!(bytes("parts"), bytes("whole"));
    // Loaded, not trained: the same results again.
    let again = run_scenario(&whole, &quiet(1)).unwrap();
    assert_eq!(again.results, reference.results);
}
