//! What one maze job produced (its trained policy and every suite's episodes): plain
//! data shared by the driver, the report and the recording.

use crate::analysis::routes::PathClass;
pub use crate::analysis::stats::{late_effective_dims, late_effective_dims_motion};
use crate::env::robot::Pose;
use crate::env::sensor::RayReading;
use crate::run::{reduce, Job, SeedResult};
use crate::train::job::Trained;

/// Training curves of a maze run: `(metric, title)`, in checkpoint order.
pub const CURVES: [(&str, &str); 5] = [
    ("sampled_cost", "Mean trajectory cost (sampled rollouts)"),
    (
        "sampled_final_distance",
        "Mean final normalised distance (sampled rollouts)",
    ),
    (
        "sampled_success",
        "Fraction of sampled rollouts reaching the goal",
    ),
    (
        "group_lasso",
        "sqrt(g) ||W_m||_2,1 (penalty without lambda)",
    ),
    ("effective_dims", "Effective memory dimension (100x rule)"),
];

/// A yes/no question about an episode (its path class, its route).
type EpisodeIs = fn(&Episode) -> bool;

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
    /// Strategy label, by the scenario's `[maze.routes] path_rule`.
    pub class: PathClass,
    /// Strategy label by the side of the route obstacle, whatever the rule.
    pub route: PathClass,
    /// The command of every step (0 once the episode is over).
    pub commands: Vec<f64>,
}

/// The AMR-PG policy with its cut memory dimensions removed, evaluated again.
pub type PrunedOutcome = reduce::PrunedOutcome<SuiteRun>;

/// The pruned network after `[maze.prune] fine_tune_epochs` epochs of PG.
pub type TunedOutcome = reduce::TunedOutcome<SuiteRun>;

impl reduce::Compare for SuiteRun {
    /// The largest steering difference and the largest trajectory-cost difference.
    fn differences(&self, other: &Self) -> (f64, f64) {
        let mut command: f64 = 0.0;
        let mut cost: f64 = 0.0;
        for (a, b) in self.episodes.iter().zip(&other.episodes) {
            cost = cost.max((a.cost - b.cost).abs());
            for (x, y) in a.commands.iter().zip(&b.commands) {
                command = command.max((x - y).abs());
            }
        }
        (command, cost)
    }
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
    /// Mean of `f` over the suite's episodes.
    pub fn mean(&self, f: impl Fn(&Episode) -> f64) -> f64 {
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
    /// The hard-reduced policy (AMR-PG with `[maze.prune] enabled`).
    pub pruned: Option<PrunedOutcome>,
}

impl crate::run::driver::Outcome for JobOutcome {
    fn trained(&self) -> &Trained {
        &self.trained
    }

    /// Per-seed metrics: `{suite}/{metric}` names, recorded under `results/{method}/`.
    fn seed_result(&self) -> SeedResult {
        let o = self;
        let mut metrics = Vec::new();
        // Training-curve figures: the same for every suite, computed once.
        let (median, min, max) = late_effective_dims(&o.trained.checkpoint);
        let (rises, steady) = late_effective_dims_motion(&o.trained.checkpoint);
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
            // Shares of episodes per class: by the scenario's rule, then by the side rule.
            let shares: [(&str, EpisodeIs); 5] = [
                ("wall_following", |e| e.class == PathClass::WallFollowing),
                ("diagonal", |e| e.class == PathClass::Diagonal),
                ("other", |e| e.class == PathClass::Other),
                ("route_wall", |e| e.route == PathClass::WallFollowing),
                ("route_diagonal", |e| e.route == PathClass::Diagonal),
            ];
            for (metric, is) in shares {
                metrics.push((
                    format!("{}/{metric}", s.suite),
                    s.mean(|e| is(e) as u8 as f64),
                ));
            }
            metrics.push((
                format!("{}/effective_dims", s.suite),
                o.effective_dims as f64,
            ));
            metrics.push((format!("{}/effective_dims_late_median", s.suite), median));
            metrics.push((format!("{}/effective_dims_late_min", s.suite), min));
            metrics.push((format!("{}/effective_dims_late_max", s.suite), max));
            metrics.push((format!("{}/effective_dims_late_rises", s.suite), rises));
            metrics.push((format!("{}/effective_dims_late_steady", s.suite), steady));
        }
        if let Some(p) = &o.pruned {
            for (run, command, cost) in &p.suites {
                let name = &run.suite;
                metrics.push((format!("{name}/pruned_memory_dim"), p.memory_dim() as f64));
                metrics.push((format!("{name}/pruned_cost"), run.mean(|e| e.cost)));
                metrics.push((
                    format!("{name}/pruned_success"),
                    run.mean(|e| e.success as u8 as f64),
                ));
                metrics.push((format!("{name}/pruned_max_command_diff"), *command));
                metrics.push((format!("{name}/pruned_max_cost_diff"), *cost));
                let full = o.suites.iter().find(|s| &s.suite == name);
                let full = full.map_or(f64::NAN, |s| s.mean(|e| e.cost));
                metrics.push((
                    format!("{name}/pruned_cost_change"),
                    (run.mean(|e| e.cost) - full) / full,
                ));
            }
            for run in p.tuned.iter().flat_map(|t| &t.suites) {
                let name = &run.suite;
                metrics.push((format!("{name}/tuned_cost"), run.mean(|e| e.cost)));
                metrics.push((
                    format!("{name}/tuned_success"),
                    run.mean(|e| e.success as u8 as f64),
                ));
                for (metric, class) in [
                    ("tuned_wall_following", PathClass::WallFollowing),
                    ("tuned_diagonal", PathClass::Diagonal),
                ] {
                    metrics.push((
                        format!("{name}/{metric}"),
                        run.mean(|e| (e.class == class) as u8 as f64),
                    ));
                }
            }
        }
        SeedResult {
            method: o.job.method,
            seed: o.job.seed,
            metrics,
        }
    }
}

impl AsRef<Job> for JobOutcome {
    fn as_ref(&self) -> &Job {
        &self.job
    }
}
