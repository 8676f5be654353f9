//! What one vision job produced (its trained policy and every suite's episodes):
//! plain data shared by the driver, the report and the recording.

use crate::analysis::stats::{late_effective_dims, late_effective_dims_motion};
use crate::env::vision::Pose;
use crate::run::{reduce, Job, SeedResult};
use crate::train::job::Trained;

/// Training curves of a vision run: `(metric, title)`, in checkpoint order.
pub const CURVES: [(&str, &str); 5] = [
    (
        "sampled_return",
        "Mean return (sampled rollouts, higher is better)",
    ),
    (
        "sampled_success",
        "Fraction of sampled rollouts reaching the goal",
    ),
    (
        "sampled_contact",
        "Fraction of sampled rollouts with a contact",
    ),
    (
        "group_lasso",
        "sqrt(g) ||W_m||_2,1 (penalty without lambda)",
    ),
    ("effective_dims", "Effective memory dimension (100x rule)"),
];

/// One evaluation episode's outcome.
#[derive(Clone, Debug)]
pub struct Episode {
    /// Positions `x_0 .. x_T`.
    pub path: Vec<[f32; 2]>,
    /// The return (higher is better; the trainer's cost is its negative).
    pub ret: f64,
    /// Reached the goal.
    pub success: bool,
    /// Steps with a contact.
    pub contact_steps: usize,
    /// Geodesic distance to the goal at the end, in metres.
    pub final_geodesic: f64,
    /// Geodesic distance from the start, in metres.
    pub initial_geodesic: f64,
    /// Metres driven.
    pub path_length: f64,
    /// The command `(v, omega)` of every step, in [-1, 1]^2 before scaling.
    pub commands: Vec<[f64; 2]>,
}

impl Episode {
    /// Success weighted by path length (Anderson et al.): `S * l / max(p, l)` with `l`
    /// the geodesic distance from the start and `p` the path driven.
    pub fn spl(&self) -> f64 {
        if !self.success {
            return 0.0;
        }
        let l = self.initial_geodesic.max(1e-9);
        l / self.path_length.max(l)
    }
}

/// What a recorded episode looked like step by step.
#[derive(Clone, Debug)]
pub struct EpisodeDetail {
    /// Pose per step.
    pub poses: Vec<Pose>,
    /// Camera colour per step, 8-bit RGB rows (`height x width x 3`).
    pub rgb: Vec<Vec<u8>>,
    /// Depth channel per step as the policy sees it (`height x width`, in [0, 1]).
    pub depth: Vec<Vec<f32>>,
    /// Input saliency per step: `|d mean / d pixel|` summed over channels and both
    /// commands, normalised to [0, 1] per frame (`height x width`).
    pub looks: Vec<Vec<f32>>,
    /// `m_t` per step, row-major `T x D`.
    pub memory: Vec<f32>,
}

/// One suite's evaluation of one policy.
#[derive(Clone, Debug)]
pub struct SuiteRun {
    /// Suite name.
    pub suite: String,
    /// Every episode.
    pub episodes: Vec<Episode>,
    /// Step-by-step detail of the first `record.episodes` episodes.
    pub details: Vec<EpisodeDetail>,
}

impl SuiteRun {
    /// Mean of `f` over the suite's episodes.
    pub fn mean(&self, f: impl Fn(&Episode) -> f64) -> f64 {
        self.episodes.iter().map(f).sum::<f64>() / self.episodes.len() as f64
    }
}

impl reduce::Compare for SuiteRun {
    /// The largest difference of either command and the largest return difference.
    fn differences(&self, other: &Self) -> (f64, f64) {
        let mut command: f64 = 0.0;
        let mut ret: f64 = 0.0;
        for (a, b) in self.episodes.iter().zip(&other.episodes) {
            ret = ret.max((a.ret - b.ret).abs());
            for (x, y) in a.commands.iter().zip(&b.commands) {
                command = command.max((x[0] - y[0]).abs()).max((x[1] - y[1]).abs());
            }
        }
        (command, ret)
    }
}

/// The AMR-PG policy with its cut memory dimensions removed, evaluated again.
pub type PrunedOutcome = reduce::PrunedOutcome<SuiteRun>;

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
    /// The hard-reduced policy (AMR-PG with `[vision.prune] enabled`).
    pub pruned: Option<PrunedOutcome>,
}

impl AsRef<Job> for JobOutcome {
    fn as_ref(&self) -> &Job {
        &self.job
    }
}

impl crate::run::driver::Outcome for JobOutcome {
    fn trained(&self) -> &Trained {
        &self.trained
    }

    /// Per-seed metrics: `{suite}/{metric}` names, recorded under `results/{method}/`.
    fn seed_result(&self) -> SeedResult {
        let o = self;
        let mut metrics = Vec::new();
        let (median, min, max) = late_effective_dims(&o.trained.checkpoint);
        let (rises, steady) = late_effective_dims_motion(&o.trained.checkpoint);
        for s in &o.suites {
            let n = s.episodes.len() as f64;
            let mut put = |m: &str, v: f64| metrics.push((format!("{}/{m}", s.suite), v));
            put("return", s.mean(|e| e.ret));
            put("success", s.mean(|e| e.success as u8 as f64));
            put(
                "contact_episodes",
                s.mean(|e| (e.contact_steps > 0) as u8 as f64) * n,
            );
            put("contact_steps", s.mean(|e| e.contact_steps as f64));
            put("final_geodesic", s.mean(|e| e.final_geodesic));
            put("path_length", s.mean(|e| e.path_length));
            put("spl", s.mean(Episode::spl));
            put("effective_dims", o.effective_dims as f64);
            put("effective_dims_late_median", median);
            put("effective_dims_late_min", min);
            put("effective_dims_late_max", max);
            put("effective_dims_late_rises", rises);
            put("effective_dims_late_steady", steady);
        }
        if let Some(p) = &o.pruned {
            for ((run, command, ret), full) in p.suites.iter().zip(&o.suites) {
                let n = run.episodes.len() as f64;
                let mut put = |m: &str, v: f64| metrics.push((format!("{}/{m}", run.suite), v));
                put("pruned_memory_dim", p.memory_dim() as f64);
                put("pruned_params", p.footprint.1.params as f64);
                put("pruned_return", run.mean(|e| e.ret));
                put("pruned_success", run.mean(|e| e.success as u8 as f64));
                put(
                    "pruned_contact_episodes",
                    run.mean(|e| (e.contact_steps > 0) as u8 as f64) * n,
                );
                put("pruned_max_command_diff", *command);
                put("pruned_max_return_diff", *ret);
                put(
                    "pruned_return_change",
                    run.mean(|e| e.ret) - full.mean(|e| e.ret),
                );
            }
            for run in p.tuned.iter().flat_map(|t| &t.suites) {
                let n = run.episodes.len() as f64;
                let mut put = |m: &str, v: f64| metrics.push((format!("{}/{m}", run.suite), v));
                put("tuned_return", run.mean(|e| e.ret));
                put("tuned_success", run.mean(|e| e.success as u8 as f64));
                put(
                    "tuned_contact_episodes",
                    run.mean(|e| (e.contact_steps > 0) as u8 as f64) * n,
                );
            }
        }
        SeedResult {
            method: o.job.method,
            seed: o.job.seed,
            metrics,
        }
    }
}
