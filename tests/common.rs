//! Helpers shared by the test modules.

use amr::env::Env;
use std::path::{Path, PathBuf};

/// A temporary folder removed on drop (std only, no extra dependency).
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> Self {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let p = std::env::temp_dir().join(format!(
            "amr-test-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Compares an analytic gradient with central differences of `f`, failing with the
/// parameter's name, index and both numbers.
pub fn check_gradient(
    name: &str,
    params: &[f64],
    analytic: &[f64],
    mut f: impl FnMut(&[f64]) -> f64,
    tol: f64,
) {
    assert_eq!(params.len(), analytic.len());
    let h = 1e-6;
    let mut p = params.to_vec();
    let mut worst = 0.0f64;
    for i in 0..p.len() {
        let orig = p[i];
        p[i] = orig + h;
        let fp = f(&p);
        p[i] = orig - h;
        let fm = f(&p);
        p[i] = orig;
        let numeric = (fp - fm) / (2.0 * h);
        let a = analytic[i];
        // Relative error, with a floor so that round-off on near-zero entries does not count.
        let err = (a - numeric).abs() / (a.abs() + numeric.abs()).max(1e-3);
        worst = worst.max(err);
        assert!(
            err < tol,
            "{name}: parameter {i}: analytic {a:.9e} vs finite difference {numeric:.9e} (relative error {err:.2e})"
        );
    }
    // A check where every gradient is ~0 proves nothing.
    assert!(
        analytic.iter().any(|g| g.abs() > 1e-6),
        "{name}: the analytic gradient is all zero; the check would be vacuous"
    );
}

/// An environment that replays fixed observations and costs, with episodes that end
/// at given steps, so the network's gradient can be checked apart from any physics.
pub struct ScriptedEnv<A> {
    pub obs_dim: usize,
    pub horizon: usize,
    pub observations: Vec<f32>, // [i][t][k]
    pub ends_at: Vec<usize>,
    pub costs: Vec<f64>,
    pub t: Vec<usize>,
    _a: std::marker::PhantomData<A>,
}

impl<A> ScriptedEnv<A> {
    pub fn new(batch: usize, horizon: usize, obs_dim: usize, seed: u64) -> Self {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        ScriptedEnv {
            obs_dim,
            horizon,
            observations: (0..batch * horizon * obs_dim)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect(),
            // Some episodes stop early: their later actions are forced and must not count.
            ends_at: (0..batch)
                .map(|i| horizon - (i % 3).min(horizon - 1))
                .collect(),
            costs: (0..batch).map(|i| 1.0 + (i as f64 * 0.7).sin()).collect(),
            t: vec![0; batch],
            _a: std::marker::PhantomData,
        }
    }
}

impl<A: Copy + Default> Env for ScriptedEnv<A> {
    type Action = A;
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    fn horizon(&self) -> usize {
        self.horizon
    }
    fn batch(&self) -> usize {
        self.t.len()
    }
    fn reset(&mut self, i: usize) {
        self.t[i] = 0;
    }
    fn observe(&self, i: usize, out: &mut [f32]) {
        let k = (i * self.horizon + self.t[i].min(self.horizon - 1)) * self.obs_dim;
        out.copy_from_slice(&self.observations[k..k + self.obs_dim]);
    }
    fn live(&self, i: usize) -> bool {
        self.t[i] < self.ends_at[i]
    }
    fn step(&mut self, i: usize, _u: A) {
        self.t[i] += 1;
    }
    fn cost(&self, i: usize) -> f64 {
        self.costs[i]
    }
    fn at_goal(&self, _i: usize) -> bool {
        false
    }
}

/// The paper's 5x5 grid (section 5.1): start (5, 1), goal (1, 5), 8 steps, open border.
pub fn paper_grid() -> amr::scenario::GridConfig {
    amr::scenario::GridConfig {
        rows: 5,
        cols: 5,
        start: [5, 1],
        goal: [1, 5],
        horizon: 8,
        obstacles: vec![],
        border: amr::scenario::Border::Open,
    }
}

/// The per-suite results README promises for every maze method and seed (`results/{method}/{suite}/...`).
pub const MAZE_RESULT_METRICS: [&str; 9] = [
    "cost",
    "final_distance",
    "success",
    "collisions",
    "wall_following",
    "diagonal",
    "other",
    "effective_dims",
    "effective_dims_late_median",
];

/// The per-suite results README promises for every vision method and seed.
pub const VISION_RESULT_METRICS: [&str; 9] = [
    "return",
    "success",
    "contact_episodes",
    "contact_steps",
    "final_geodesic",
    "path_length",
    "spl",
    "effective_dims",
    "effective_dims_late_median",
];

/// Fails when a checkpoint's stored training key is not `expected`, naming the
/// settings that differ (`name = value` lines of the canonical key) and the file.
pub fn assert_same_key(stored: &str, expected: &str, file: &Path) {
    if stored == expected {
        return;
    }
    let lines =
        |t: &str| -> std::collections::BTreeSet<String> { t.lines().map(str::to_owned).collect() };
    let (s, e) = (lines(stored), lines(expected));
    let only = |a: &std::collections::BTreeSet<String>, b: &std::collections::BTreeSet<String>| {
        a.difference(b).cloned().collect::<Vec<_>>().join("\n  ")
    };
    panic!(
        "{}: its training key differs from the scenario's\n stored only:\n  {}\n scenario only:\n  {}",
        file.display(),
        only(&s, &e),
        only(&e, &s)
    );
}

/// Runs the `amr` binary in `cwd`: exit code, stdout, stderr (a panic fails the test).
pub fn run_amr(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_amr"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "panic:\n{stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    (out.status.code().unwrap_or(-1), stdout, stderr)
}

/// The `[maze]` section of a maze scenario.
pub fn maze_config(s: &amr::scenario::Scenario) -> &amr::scenario::MazeConfig {
    match &s.env {
        amr::scenario::EnvConfig::Maze(cfg) => cfg,
        _ => panic!("{} is not a maze scenario", s.source.display()),
    }
}

/// A scenario at a smoke-test budget: one seed, two epochs, short episodes and
/// evaluation suites of two episodes each. What a run writes (its tables' rows, its
/// recording's entities, one per suite, method and seed) keeps its shape; only the
/// numbers shrink, which is what the tests that run every shipped file ask of it.
pub fn at_a_tiny_budget(s: &mut amr::scenario::Scenario) {
    use amr::scenario::{EnvConfig, Seeds, SuiteStarts};
    s.seeds = Seeds { start: 0, count: 1 };
    s.train.epochs = 2;
    s.record.episodes = s.record.episodes.min(1);
    if let Some(p) = s.env.prune_mut() {
        p.fine_tune_epochs = p.fine_tune_epochs.min(2);
    }
    match &mut s.env {
        EnvConfig::Grid(_) => {}
        EnvConfig::Maze(m) => {
            m.horizon = m.horizon.min(30);
            m.training_mazes = m.training_mazes.min(2);
            m.test_mazes = m.test_mazes.min(2);
        }
        EnvConfig::Tasks(t) => {
            t.evaluate.episodes = t.evaluate.episodes.min(20);
            t.evaluate.fresh_episodes = t.evaluate.fresh_episodes.min(20);
        }
        EnvConfig::Vision(v) => {
            v.horizon = v.horizon.min(20);
            for suite in &mut v.suites {
                match &mut suite.starts {
                    SuiteStarts::Training { episodes, .. } => *episodes = (*episodes).min(2),
                    SuiteStarts::Offsets(offsets) => offsets.truncate(2),
                }
            }
        }
    }
}
