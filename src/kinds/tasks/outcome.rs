//! What one task job produced: plain data shared by the driver, the report and the
//! recording.

use crate::analysis::carried::{Carried, GreedyPass};
use crate::run::{Job, SeedResult};
use crate::scenario::Task;
use crate::train::job::Trained;

/// Training curves of a task run: `(metric, title)`, in checkpoint order.
pub const CURVES: [(&str, &str); 4] = [
    ("sampled_cost", "Mean episode cost (sampled rollouts)"),
    ("sampled_success", "Share of sampled rollouts solved"),
    (
        "group_lasso",
        "sqrt(g) ||W_m||_2,1 (penalty without lambda)",
    ),
    ("effective_dims", "Effective memory dimension (100x rule)"),
];

/// Everything one (method, seed) job produced.
#[derive(Clone, Debug)]
pub struct JobOutcome {
    /// Which job.
    pub job: Job,
    /// The task it was trained on.
    pub task: Task,
    /// The trained policy, its named curves and saliency snapshots.
    pub trained: Trained,
    /// Final saliency per memory dimension.
    pub saliency: Vec<f64>,
    /// The units the 100x rule keeps: the ones the machine quantises.
    pub live_units: Vec<usize>,
    /// The greedy policy on the evaluation suite: share of episodes solved.
    pub success: f64,
    /// Mean share of scored steps right (the T-maze: of junction choices).
    pub accuracy: f64,
    /// Mean episode cost (negative reward).
    pub cost: f64,
    /// The machine of the carried memory, read on the suite.
    pub carried: Carried,
    /// Share of fresh episodes' steps where the minimised machine acts as the network.
    pub fidelity: f64,
    /// The greedy pass over the suite (the recording draws its first episode).
    pub trace: GreedyPass,
    /// Those episodes' symbols (the T-maze's: its cue).
    pub symbols: Vec<Vec<usize>>,
}

impl JobOutcome {
    /// The task's known answer reached: solved on at least 99 % of the suite's episodes,
    /// a minimised machine of the known minimal number of carried states, and that
    /// machine acting as the network on at least 99 % of fresh steps.
    pub fn found_minimum(&self) -> bool {
        self.success >= 0.99
            && self.carried.minimised.count == self.task.minimal_states()
            && self.fidelity >= 0.99
    }

    /// The training curve `name` (one of [`CURVES`]), a value per epoch.
    pub fn curve(&self, name: &str) -> &[f64] {
        self.trained
            .checkpoint
            .curve(name)
            .unwrap_or_else(|| panic!("a task job records the curve {name}"))
    }
}

impl crate::run::driver::Outcome for JobOutcome {
    fn trained(&self) -> &Trained {
        &self.trained
    }

    /// The per-seed metrics recorded under `results/{method}/`.
    fn seed_result(&self) -> SeedResult {
        let flag = |b: bool| f64::from(u8::from(b));
        let c = &self.carried;
        SeedResult {
            method: self.job.method,
            seed: self.job.seed,
            metrics: vec![
                ("success".into(), self.success),
                // What memory-search bisects on: 0 when every episode is solved.
                ("failure".into(), 1.0 - self.success),
                ("accuracy".into(), self.accuracy),
                ("cost".into(), self.cost),
                ("effective_dims".into(), self.live_units.len() as f64),
                ("carried_states".into(), c.minimised.count as f64),
                ("carried_proven".into(), flag(c.minimised.proven)),
                ("moore_states".into(), c.moore_states as f64),
                ("bits".into(), f64::from(c.bits())),
                ("machine_conflicts".into(), c.machine.conflicts as f64),
                ("reading_levels".into(), c.levels as f64),
                ("unsaturated".into(), c.unsaturated),
                ("machine_fidelity".into(), self.fidelity),
                ("minimal_states".into(), self.task.minimal_states() as f64),
                ("found_minimum".into(), flag(self.found_minimum())),
            ],
        }
    }
}

impl AsRef<Job> for JobOutcome {
    fn as_ref(&self) -> &Job {
        &self.job
    }
}
