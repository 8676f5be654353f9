//! The maze scenario (paper section 5.2): train PG and AMR-PG (or load them from
//! checkpoints), evaluate every suite, classify the paths, print Table 1, record.

use super::{jobs, progress, run_jobs, Job, RunOptions, RunSummary, SeedResult};
use crate::analysis::paths::{classify, PathClass, PathRule};
use crate::analysis::{effective_dimension, saliency};
use crate::env::maze::{draw_layouts, draw_starts, palette, worlds, Layout, MazeBatch};
use crate::env::physics::World;
use crate::env::robot::Pose;
use crate::env::sensor::RayReading;
use crate::env::Env;
use crate::error::{Error, Result};
use crate::policy::{Activation, Architecture, Gaussian, GradientReach, Tape};
use crate::record::Rgb;
use crate::report;
use crate::scenario::{EnvConfig, MazeConfig, MazeSet, Method, Mode, Scenario, SuiteConfig};
use crate::train::checkpoint::{self, Checkpoint};
use crate::train::{rollout, Actions, Learner, Rollouts};
use rand::rngs::StdRng;
use rand::SeedableRng;
use std::time::Instant;

/// Training curves of a maze run: `(metric, title)`, in checkpoint order.
pub const CURVES: [(&str, &str); 5] = [
    ("cost", "Mean trajectory cost (sampled rollouts)"),
    ("final_distance", "Mean final normalised distance"),
    ("success", "Fraction of rollouts reaching the goal"),
    (
        "group_lasso",
        "sqrt(g) ||W_m||_2,1 (penalty without lambda)",
    ),
    ("effective_dims", "Effective memory dimension (100x rule)"),
];

/// Colour of each method (as in the grid).
pub fn method_color(m: Method) -> Rgb {
    super::grid::method_color(m)
}

/// The network of the appendix: `[y; m] -> ELU -> tanh -> tanh (W_m, no bias) = m -> Gaussian`.
pub fn architecture(scenario: &Scenario, cfg: &MazeConfig) -> Architecture {
    let hidden: Vec<(usize, Activation)> = scenario
        .policy
        .hidden
        .iter()
        .enumerate()
        .map(|(i, &w)| {
            (
                w,
                if i == 0 {
                    Activation::Elu
                } else {
                    Activation::Tanh
                },
            )
        })
        .collect();
    Architecture::new(
        4 * cfg.sensor.rays + 1,
        &hidden,
        scenario.policy.memory_dim,
        Activation::Tanh,
        2,
    )
}

/// The Gaussian turn-command head.
pub fn head(cfg: &MazeConfig) -> Gaussian {
    Gaussian {
        mean_scale: cfg.robot.mean_scale,
        min_variance: 1e-3,
    }
}

/// Everything that decides what training produces for one method; its hash names the
/// checkpoint folder, so any change to it trains anew. The version counts changes to
/// the trainer's numerics (v2: vectorised tanh/ELU and whole-batch weight gradients).
pub fn training_key(scenario: &Scenario, cfg: &MazeConfig, method: Method) -> String {
    let t = &scenario.train;
    let lambda = super::learner_config(t, method).lambda;
    format!(
        "amr maze training v2\nmaze: {cfg:?}\npolicy: {:?}\nepochs {} rollouts {} learning_rate {} lambda {lambda} gradient {:?}",
        scenario.policy, t.epochs, t.rollouts, t.learning_rate, t.gradient
    )
}

fn gradient_name(g: GradientReach) -> &'static str {
    match g {
        GradientReach::FullBptt => "full-bptt",
        GradientReach::OneStep => "one-step",
    }
}

/// A trained policy and its training history (fresh or from a checkpoint).
#[derive(Clone, Debug)]
pub struct Trained {
    /// The checkpoint contents.
    pub checkpoint: Checkpoint,
    /// Whether it was trained in this run.
    pub fresh: bool,
}

fn train(
    scenario: &Scenario,
    cfg: &MazeConfig,
    worlds: &[World],
    job: &Job,
    shards: usize,
    on_epoch: &(dyn Fn() + Sync),
) -> Result<Trained> {
    let started = Instant::now();
    let arch = architecture(scenario, cfg);
    let t = &scenario.train;
    // The one RNG of this job: initial weights, start poses, every sampled command.
    let mut rng = StdRng::seed_from_u64(job.seed);
    let params = arch.init_params::<f32>(&mut rng);
    let mut learner = Learner::new(
        arch.clone(),
        params,
        head(cfg),
        super::learner_config(t, job.method),
        vec![0.0; arch.memory_dim],
        t.rollouts,
        cfg.horizon,
    )
    .with_shards(shards);
    let varied_start = cfg.start.x[0] != cfg.start.x[1]
        || cfg.start.y[0] != cfg.start.y[1]
        || cfg.start.theta_deg[0] != cfg.start.theta_deg[1];
    let mut env = MazeBatch::new(
        cfg,
        worlds,
        palette(cfg, None),
        draw_starts(&cfg.start, t.rollouts, &mut rng),
    );
    let cols = arch.layers[arch.memory_layer()].inputs;
    let cutoff = scenario.analysis.saliency_cutoff;
    let mut curves: Vec<(String, Vec<f64>)> = CURVES
        .iter()
        .map(|(k, _)| (k.to_string(), Vec::with_capacity(t.epochs)))
        .collect();
    let (mut saliency_epochs, mut saliency_history, mut samples) =
        (Vec::new(), Vec::new(), Vec::new());
    let rec = &scenario.record;
    for epoch in 0..t.epochs {
        let last = epoch + 1 == t.epochs;
        let sample = epoch % rec.sample_every == 0 || last;
        if sample {
            env.trace(rec.sample_rollouts);
        }
        if varied_start && epoch > 0 {
            env.set_starts(draw_starts(&cfg.start, t.rollouts, &mut rng));
        }
        let stats = learner
            .epoch(&mut env, &mut rng)
            .map_err(|what| Error::NonFinite {
                job: job.label(),
                epoch,
                what,
            })?;
        let n = env.batch();
        let final_distance = (0..n)
            .map(|i| env.normalised_distance(i) as f64)
            .sum::<f64>()
            / n as f64;
        let sal = saliency(learner.memory_weights(), cols);
        for (c, v) in curves.iter_mut().zip([
            stats.mean_cost,
            final_distance,
            stats.success,
            stats.group_lasso,
            effective_dimension(&sal, cutoff) as f64,
        ]) {
            c.1.push(v);
        }
        if sample {
            samples.push((
                epoch as i64,
                env.traces()
                    .iter()
                    .map(|p| p.iter().map(Pose::xy).collect())
                    .collect(),
            ));
            env.trace(0);
        }
        if epoch % rec.saliency_every == 0 || last {
            saliency_epochs.push(epoch as i64);
            saliency_history.push(sal);
        }
        on_epoch();
    }
    Ok(Trained {
        checkpoint: Checkpoint {
            key: training_key(scenario, cfg, job.method),
            method: job.method.key().into(),
            seed: job.seed,
            gradient: gradient_name(t.gradient).into(),
            params: learner.params,
            curves,
            saliency_epochs,
            saliency: saliency_history,
            samples,
            train_seconds: started.elapsed().as_secs_f64(),
        },
        fresh: true,
    })
}

/// Loads the job's checkpoint, or trains (and saves) it.
fn obtain(
    scenario: &Scenario,
    cfg: &MazeConfig,
    worlds: &[World],
    job: &Job,
    options: &RunOptions,
    shards: usize,
    on_epoch: &(dyn Fn() + Sync),
) -> Result<Trained> {
    let key = training_key(scenario, cfg, job.method);
    let path = checkpoint::path(&scenario.checkpoints, &key, job.method.key(), job.seed);
    let can_train = scenario.mode == Mode::Train;
    if path.exists() && !(options.retrain && can_train) {
        let c = Checkpoint::load(&path)?;
        if c.key != key || c.method != job.method.key() || c.seed != job.seed {
            return Err(Error::BadCheckpoint {
                path,
                message: "it was trained with another configuration (hash collision?); retrain with --retrain".into(),
            });
        }
        (0..scenario.train.epochs).for_each(|_| on_epoch());
        return Ok(Trained {
            checkpoint: c,
            fresh: false,
        });
    }
    if !can_train {
        let trainer = scenario.base.as_ref().map_or_else(
            || "the scenario that trains these policies".to_owned(),
            |b| b.display().to_string(),
        );
        return Err(Error::MissingCheckpoint {
            path,
            hint: format!(
                "{} only evaluates trained policies; train them first with `amr run {trainer}` (same seeds)",
                scenario.source.display()
            ),
        });
    }
    let trained = train(scenario, cfg, worlds, job, shards, on_epoch)?;
    trained.checkpoint.save(&path)?;
    if let Some(dir) = path.parent() {
        // For people browsing checkpoints/: what this folder was trained with.
        let _ = std::fs::write(dir.join("training.txt"), &key);
    }
    Ok(trained)
}

/// One evaluation episode's outcome.
#[derive(Clone, Debug)]
pub struct Episode {
    /// Positions `x_0 .. x_T`.
    pub path: Vec<[f32; 2]>,
    /// Trajectory cost.
    pub cost: f64,
    /// Final normalised distance.
    pub final_distance: f64,
    /// Reached the goal.
    pub success: bool,
    /// Stopped by a collision.
    pub collided: bool,
    /// Strategy label.
    pub class: PathClass,
}

/// What an episode looked like step by step (recorded only for the first few).
#[derive(Clone, Debug)]
pub struct EpisodeDetail {
    /// Pose per step.
    pub poses: Vec<Pose>,
    /// Ray readings per step.
    pub rays: Vec<Vec<RayReading>>,
    /// `m_t` per step, row-major `T x D`.
    pub memory: Vec<f32>,
}

/// One suite's evaluation of one policy.
#[derive(Clone, Debug)]
pub struct SuiteRun {
    /// Suite name.
    pub suite: String,
    /// Every episode (one per maze of the suite's set).
    pub episodes: Vec<Episode>,
    /// Step-by-step detail of the first `record.episodes` episodes.
    pub details: Vec<EpisodeDetail>,
}

impl SuiteRun {
    fn mean(&self, f: impl Fn(&Episode) -> f64) -> f64 {
        self.episodes.iter().map(f).sum::<f64>() / self.episodes.len() as f64
    }

    /// The most frequent path class (ties: wall-following, then diagonal).
    pub fn majority(&self) -> PathClass {
        let count = |c| self.episodes.iter().filter(|e| e.class == c).count();
        [
            PathClass::WallFollowing,
            PathClass::Diagonal,
            PathClass::Other,
        ]
        .into_iter()
        .max_by_key(|&c| (count(c), std::cmp::Reverse(c)))
        .expect("three classes")
    }
}

/// Start poses of a suite: the same for every method and seed.
fn suite_starts(cfg: &MazeConfig, suite: &SuiteConfig, count: usize) -> Vec<Pose> {
    let start = suite.start.as_ref().unwrap_or(&cfg.start);
    let mut rng = StdRng::seed_from_u64(checkpoint::stable_hash(&suite.name) ^ cfg.maze_seed);
    draw_starts(start, count, &mut rng)
}

/// Runs the greedy policy (mean command) once in every maze of the suite.
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    scenario: &Scenario,
    cfg: &MazeConfig,
    suite: &SuiteConfig,
    worlds: &[World],
    arch: &Architecture,
    params: &[f32],
    detailed: usize,
) -> SuiteRun {
    let n = worlds.len();
    let mut env = MazeBatch::new(
        cfg,
        worlds,
        palette(cfg, Some(suite)),
        suite_starts(cfg, suite, n),
    );
    env.trace(n);
    let mut tape = Tape::new(arch, n, cfg.horizon);
    let mut out = Rollouts::new(n, cfg.horizon, env.obs_dim());
    let k = detailed.min(n);
    let mut rays: Vec<Vec<Vec<RayReading>>> = vec![Vec::new(); k];
    rollout(
        &mut env,
        &head(cfg),
        arch,
        params,
        &mut tape,
        &vec![0.0; n * arch.memory_dim],
        Actions::<StdRng, f64>::Greedy,
        &mut out,
        |_, e| {
            for (i, r) in rays.iter_mut().enumerate() {
                r.push(e.rays(i));
            }
        },
    );
    let a = &scenario.analysis;
    let rule = PathRule {
        left_x: a.left_wall_x,
        top_y: a.top_wall_y,
        band: a.wall_band,
        fraction: a.wall_fraction,
        corridor: a.corridor,
        within: a.strategy_within,
    };
    let episodes = (0..n)
        .map(|i| {
            let path: Vec<[f32; 2]> = env.traces()[i].iter().map(Pose::xy).collect();
            let final_distance = env.normalised_distance(i) as f64;
            Episode {
                class: classify(&path, final_distance, &rule),
                path,
                cost: out.costs[i],
                final_distance,
                success: out.at_goal[i],
                collided: env.collided(i),
            }
        })
        .collect();
    let details = rays
        .into_iter()
        .enumerate()
        .map(|(i, rays)| EpisodeDetail {
            poses: env.traces()[i].clone(),
            rays,
            memory: (0..cfg.horizon)
                .flat_map(|t| tape.memory_row(arch, t, i).to_vec())
                .collect(),
        })
        .collect();
    SuiteRun {
        suite: suite.name.clone(),
        episodes,
        details,
    }
}

/// One job's whole outcome.
#[derive(Clone, Debug)]
pub struct JobOutcome {
    /// Which job.
    pub job: Job,
    /// The policy and its training history.
    pub trained: Trained,
    /// Final saliency per memory dimension.
    pub saliency: Vec<f64>,
    /// Effective memory dimension.
    pub effective_dims: usize,
    /// One evaluation per suite, in scenario order.
    pub suites: Vec<SuiteRun>,
}

/// The fixed maze sets of a scenario.
pub struct MazeSets {
    /// Training layouts.
    pub train: Vec<Layout>,
    /// Test layouts.
    pub test: Vec<Layout>,
    /// Their worlds.
    pub train_worlds: Vec<World>,
    /// Their worlds.
    pub test_worlds: Vec<World>,
}

impl MazeSets {
    /// Draws both sets from `maze_seed`.
    pub fn new(cfg: &MazeConfig) -> Self {
        let train = draw_layouts(cfg, cfg.training_mazes, 0);
        let test = draw_layouts(cfg, cfg.test_mazes, 1);
        MazeSets {
            train_worlds: worlds(cfg, &train),
            test_worlds: worlds(cfg, &test),
            train,
            test,
        }
    }

    /// Layouts and worlds of one set.
    pub fn get(&self, set: MazeSet) -> (&[Layout], &[World]) {
        match set {
            MazeSet::Train => (&self.train, &self.train_worlds),
            MazeSet::Test => (&self.test, &self.test_worlds),
        }
    }
}

/// Trains (or loads), evaluates, reports and records the maze scenario.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    let started = Instant::now();
    let EnvConfig::Maze(cfg) = &scenario.env else {
        unreachable!("run_scenario dispatches on the environment");
    };
    let sets = MazeSets::new(cfg);
    let arch = architecture(scenario, cfg);
    let jobs = jobs(scenario);
    let bar = progress((jobs.len() * scenario.train.epochs) as u64, options.quiet);
    bar.set_message(format!("{}: {} jobs", scenario.name, jobs.len()));
    let tick = || bar.inc(1);
    let (workers, shards) = super::thread_split(options.threads, jobs.len());
    let outcomes = run_jobs(&jobs, workers, |job| {
        let trained = obtain(
            scenario,
            cfg,
            &sets.train_worlds,
            job,
            options,
            shards,
            &tick,
        )?;
        let cols = arch.layers[arch.memory_layer()].inputs;
        let wm = &trained.checkpoint.params[arch.memory_weights()];
        let sal = saliency(wm, cols);
        let suites = scenario
            .suites
            .iter()
            .map(|s| {
                let (_, w) = sets.get(s.mazes);
                evaluate(
                    scenario,
                    cfg,
                    s,
                    w,
                    &arch,
                    &trained.checkpoint.params,
                    scenario.record.episodes,
                )
            })
            .collect();
        Ok(JobOutcome {
            job: *job,
            effective_dims: effective_dimension(&sal, scenario.analysis.saliency_cutoff),
            saliency: sal,
            trained,
            suites,
        })
    })?;
    bar.finish_and_clear();

    let results = seed_results(&outcomes);
    let verdicts = verdicts(scenario, &arch, &outcomes);
    let table = report::maze_table(scenario, &outcomes);
    let elapsed = started.elapsed();
    let summary_md = report::maze_markdown(scenario, &table, &verdicts, &outcomes, elapsed);
    super::finish(
        started,
        results,
        verdicts,
        std::slice::from_ref(&table),
        options.quiet,
        |r| super::maze_record::record(scenario, cfg, &sets, &arch, &outcomes, r, &summary_md),
    )
}

/// Per-seed metrics: `{suite}/{metric}` names, recorded under `results/{method}/`.
fn seed_results(outcomes: &[JobOutcome]) -> Vec<SeedResult> {
    outcomes
        .iter()
        .map(|o| {
            let mut metrics = Vec::new();
            for s in &o.suites {
                let n = s.episodes.len() as f64;
                metrics.push((format!("{}/cost", s.suite), s.mean(|e| e.cost)));
                metrics.push((
                    format!("{}/final_distance", s.suite),
                    s.mean(|e| e.final_distance),
                ));
                metrics.push((
                    format!("{}/success", s.suite),
                    s.mean(|e| e.success as u8 as f64),
                ));
                metrics.push((
                    format!("{}/collisions", s.suite),
                    s.mean(|e| e.collided as u8 as f64) * n,
                ));
                metrics.push((
                    format!("{}/wall_following", s.suite),
                    s.mean(|e| (e.class == PathClass::WallFollowing) as u8 as f64),
                ));
                metrics.push((
                    format!("{}/effective_dims", s.suite),
                    o.effective_dims as f64,
                ));
            }
            SeedResult {
                method: o.job.method,
                seed: o.job.seed,
                metrics,
            }
        })
        .collect()
}

/// The suite a verdict speaks about: `testing` if present, else the first.
pub fn verdict_suite(scenario: &Scenario) -> usize {
    scenario
        .suites
        .iter()
        .position(|s| s.name == "testing")
        .unwrap_or(0)
}

/// e.g. `AMR-PG: wall-following in 5/5 seeds (testing), 3 of 300 dims (median; per seed 3 4 3 2 3)`.
fn verdicts(scenario: &Scenario, arch: &Architecture, outcomes: &[JobOutcome]) -> Vec<String> {
    let si = verdict_suite(scenario);
    scenario
        .train
        .methods
        .iter()
        .map(|&m| {
            let mine: Vec<&JobOutcome> = outcomes.iter().filter(|o| o.job.method == m).collect();
            let count = |c: PathClass| mine.iter().filter(|o| o.suites[si].majority() == c).count();
            let mut dims: Vec<usize> = mine.iter().map(|o| o.effective_dims).collect();
            let per_seed = dims.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(" ");
            dims.sort();
            let late: Vec<String> = mine
                .iter()
                .map(|o| {
                    let (med, lo, hi) = late_effective_dims(&o.trained.checkpoint);
                    format!("{med:.0} ({lo:.0}-{hi:.0})")
                })
                .collect();
            format!(
                "{}: wall-following in {}/{n} seeds, diagonal in {}/{n} ({}), {} of {} dims (median of the final values {per_seed}; over the last 10% of epochs: median (range) {}), gradient {}",
                m.label(),
                count(PathClass::WallFollowing),
                count(PathClass::Diagonal),
                scenario.suites[si].name,
                dims[dims.len() / 2],
                arch.memory_dim,
                late.join(", "),
                gradient_name(scenario.train.gradient),
                n = mine.len(),
            )
        })
        .collect()
}

/// Median, min and max of the effective-dimension curve over the last tenth of training:
/// under Adam the dead rows jitter around zero, so one epoch's 100x count is noisy.
pub fn late_effective_dims(c: &Checkpoint) -> (f64, f64, f64) {
    let Some((_, v)) = c.curves.iter().find(|(n, _)| n == "effective_dims") else {
        return (f64::NAN, f64::NAN, f64::NAN);
    };
    let mut late: Vec<f64> = v[v.len() - (v.len() / 10).max(1)..].to_vec();
    late.sort_by(f64::total_cmp);
    (late[late.len() / 2], late[0], late[late.len() - 1])
}
