//! What one grid job produced: plain data shared by the driver, the report and the
//! recording.

use crate::analysis::{GreedyEpisode, MinimalMachine};
use crate::run::{Job, SeedResult};
use crate::train::job::Trained;

/// Training curves of a grid run: `(metric, title)`, in checkpoint order.
pub const CURVES: [(&str, &str); 4] = [
    ("sampled_cost", "Mean trajectory cost (sampled rollouts)"),
    (
        "group_lasso",
        "sqrt(g) ||W_m||_2,1 (penalty without lambda)",
    ),
    ("effective_dims", "Effective memory dimension (100x rule)"),
    ("memory_states", "Memory states of the greedy policy"),
];

/// Everything one (method, seed) job produced.
#[derive(Clone, Debug)]
pub struct JobOutcome {
    /// Which job.
    pub job: Job,
    /// The trained policy, its named curves and saliency snapshots.
    pub trained: Trained,
    /// Final saliency per memory dimension.
    pub saliency: Vec<f64>,
    /// Final effective memory dimension.
    pub effective_dims: usize,
    /// The final greedy episode.
    pub greedy: GreedyEpisode,
    /// Its machine with equivalent states merged.
    pub minimal: MinimalMachine,
    /// How often the minimised machine's action is the network's greedy one, over
    /// [`FIDELITY_EPISODES`] episodes of uniformly random actions.
    pub fidelity: f64,
}

/// Random-action episodes over which a machine's fidelity to its network is measured
/// (drawn with the job's seed).
pub const FIDELITY_EPISODES: usize = 1000;

impl JobOutcome {
    /// Whether the greedy policy is the paper's memory-optimal answer: 2 memory states
    /// and the goal reached.
    pub fn found_two_state_machine(&self) -> bool {
        self.greedy.machine.memory_states() == 2 && self.greedy.success
    }

    /// The training curve `name` (one of [`CURVES`]), a value per epoch.
    pub fn curve(&self, name: &str) -> &[f64] {
        self.trained
            .checkpoint
            .curve(name)
            .unwrap_or_else(|| panic!("a grid job records the curve {name}"))
    }
}

impl crate::run::driver::Outcome for JobOutcome {
    fn trained(&self) -> &Trained {
        &self.trained
    }

    /// The per-seed metrics recorded under `results/{method}/`.
    fn seed_result(&self) -> SeedResult {
        let dims = self.curve("effective_dims");
        let (late_median, late_min, late_max) = crate::analysis::stats::last_tenth(dims);
        SeedResult {
            method: self.job.method,
            seed: self.job.seed,
            metrics: vec![
                (
                    "memory_states".into(),
                    self.greedy.machine.memory_states() as f64,
                ),
                ("cost".into(), self.greedy.cost),
                (
                    "success".into(),
                    if self.greedy.success { 1.0 } else { 0.0 },
                ),
                ("effective_dims".into(), self.effective_dims as f64),
                ("effective_dims_late_median".into(), late_median),
                ("effective_dims_late_min".into(), late_min),
                ("effective_dims_late_max".into(), late_max),
                (
                    "effective_dims_late_rises".into(),
                    crate::analysis::stats::late_rises(dims),
                ),
                (
                    "effective_dims_late_steady".into(),
                    crate::analysis::stats::late_share_near_median(
                        dims,
                        crate::analysis::stats::STEADY_BAND,
                    ),
                ),
                ("minimal_states".into(), self.minimal.memory_states() as f64),
                // The paper's figure-4 outcome as one 0/1 figure, so a seed table's
                // mean is the share of seeds that found the memory-optimal machine.
                (
                    "two_state_goal".into(),
                    if self.found_two_state_machine() {
                        1.0
                    } else {
                        0.0
                    },
                ),
                ("machine_fidelity".into(), self.fidelity),
            ],
        }
    }
}

impl AsRef<Job> for JobOutcome {
    fn as_ref(&self) -> &Job {
        &self.job
    }
}
