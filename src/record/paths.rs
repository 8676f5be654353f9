//! Every entity path and timeline name of a recording, in one place (README documents them).

use crate::method::Method;

/// Training iterations.
pub const EPOCH: &str = "epoch";
/// Time steps within an episode.
pub const STEP: &str = "step";
/// Seeds, for per-seed results.
pub const SEED: &str = "seed";

/// Static world geometry (grid lines, start, goal, walls).
pub const WORLD: &str = "world";
/// The markdown summary.
pub const SUMMARY: &str = "summary";

/// `seed_07`: seeds sorted as text sort by number.
pub fn seed_key(seed: u64) -> String {
    format!("seed_{seed:02}")
}

/// `pg/seed_03`: the part of every per-run path that names the method and seed.
pub fn run(method: Method, seed: u64) -> String {
    policy_run(method.key(), seed)
}

/// `amr-pruned/seed_03`: [`run`] for any policy name (a method, or a reduced policy).
pub fn policy_run(policy: &str, seed: u64) -> String {
    format!("{policy}/{}", seed_key(seed))
}

/// The name of a method's pruned policy (`amr-pruned`), used where a method's is.
pub fn pruned(method: Method) -> String {
    format!("{}-pruned", method.key())
}

/// The name of a method's pruned policy after fine-tuning (`amr-tuned`).
pub fn tuned(method: Method) -> String {
    format!("{}-tuned", method.key())
}

/// Static world geometry shared by every run: `world/map`.
pub fn map() -> String {
    format!("{WORLD}/map")
}

/// All spatial data of one method: `world/pg`.
pub fn world_method(method: Method) -> String {
    format!("{WORLD}/{}", method.key())
}

/// Greedy path of one run, in world coordinates: `world/pg/seed_03/path`.
pub fn path(method: Method, seed: u64) -> String {
    format!("{WORLD}/{}/path", run(method, seed))
}

/// The robot marker moving along the greedy path on the `step` timeline.
pub fn robot(method: Method, seed: u64) -> String {
    format!("{WORLD}/{}/robot", run(method, seed))
}

/// Memory activations of the greedy episode (steps x dims): `memory/pg/seed_03/activation`.
pub fn memory_activation(method: Method, seed: u64) -> String {
    format!("memory/{}/activation", run(method, seed))
}

/// Final memory saliency bars (static).
pub fn saliency(method: Method, seed: u64) -> String {
    format!("memory/{}/saliency", run(method, seed))
}

/// Memory saliency bars over the `epoch` timeline.
pub fn saliency_over_epochs(method: Method, seed: u64) -> String {
    format!("memory/{}/saliency_over_epochs", run(method, seed))
}

/// The minimised Moore machine: `machine_minimal/pg/seed_03`.
pub fn minimal_machine(method: Method, seed: u64) -> String {
    format!("machine_minimal/{}", run(method, seed))
}

/// The recovered Moore machine: `machine/pg/seed_03`.
pub fn machine(method: Method, seed: u64) -> String {
    format!("machine/{}", run(method, seed))
}

/// The machine a task is known to need (one per recording): `machine_known`.
pub fn known_machine() -> String {
    "machine_known".to_owned()
}

/// A per-seed result as a static bar chart (bar k = k-th seed): `charts/memory_states/pg`.
pub fn result_bars(metric: &str, method: Method) -> String {
    format!("charts/{metric}/{}", method.key())
}

/// The mean over seeds of one training curve: `curves/cost/pg/mean`.
pub fn curve_mean(metric: &str, method: Method) -> String {
    format!("curves/{metric}/{}/mean", method.key())
}

/// One training curve of one run: `curves/cost/pg/seed_03`.
pub fn curve(metric: &str, method: Method, seed: u64) -> String {
    policy_curve(metric, method.key(), seed)
}

/// [`curve`] for any policy name: `curves/cost/amr-tuned/seed_03` (fine-tuning).
pub fn policy_curve(metric: &str, policy: &str, seed: u64) -> String {
    format!("curves/{metric}/{}", policy_run(policy, seed))
}

/// Root of one training-curve metric: `curves/cost`.
pub fn curve_root(metric: &str) -> String {
    format!("curves/{metric}")
}

/// A per-seed result on the `seed` timeline: `results/amr/memory_states`
/// (or `results/amr/{suite}/cost` when `suite` is given). Other tools read these.
pub fn result(method: Method, suite: Option<&str>, metric: &str) -> String {
    match suite {
        Some(s) => format!("results/{}/{s}/{metric}", method.key()),
        None => format!("results/{}/{metric}", method.key()),
    }
}

/// Whether an entity-path part names one recorded episode of a suite: a maze's
/// `maze_03` or a vision episode's `episode_00` (what [`suite_map`] and
/// [`vision_episode`] write).
pub fn is_episode(part: &str) -> bool {
    ["maze_", "episode_"].iter().any(|p| {
        part.strip_prefix(p)
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// One evaluation maze's static map in a suite's colours: `world/testing/maze_03/map`.
pub fn suite_map(suite: &str, maze: usize) -> String {
    format!("{WORLD}/{suite}/maze_{maze:02}/map")
}

/// Root of one evaluation episode's spatial data: `world/testing/maze_03/amr/seed_01`
/// (`policy`: a method's key, or a reduced policy's name such as `amr-pruned`).
pub fn episode(suite: &str, maze: usize, policy: &str, seed: u64) -> String {
    format!(
        "{WORLD}/{suite}/maze_{maze:02}/{}",
        policy_run(policy, seed)
    )
}

/// Memory activations of one evaluation episode (steps x dims).
pub fn episode_memory(suite: &str, maze: usize, policy: &str, seed: u64) -> String {
    format!(
        "memory/{suite}/maze_{maze:02}/{}/activation",
        policy_run(policy, seed)
    )
}

/// The most salient memory dimensions of one evaluation episode, as lines over `step`.
pub fn episode_salient(suite: &str, maze: usize, policy: &str, seed: u64) -> String {
    format!(
        "memory/{suite}/maze_{maze:02}/{}/salient",
        policy_run(policy, seed)
    )
}

/// The apartment seen from above, in a suite's colours: `world/testing/apartment`.
pub fn apartment(suite: &str) -> String {
    format!("{WORLD}/{suite}/apartment")
}

/// Root of one vision evaluation episode's top-down data: `world/testing/episode_00/amr/seed_01`.
pub fn vision_episode(suite: &str, episode: usize, policy: &str, seed: u64) -> String {
    format!(
        "{WORLD}/{suite}/episode_{episode:02}/{}",
        policy_run(policy, seed)
    )
}

/// Root of what the robot saw in one vision episode: `camera/testing/episode_00/amr/seed_01`
/// (children `rgb`, `depth`, `looks`).
pub fn camera(suite: &str, episode: usize, policy: &str, seed: u64) -> String {
    format!(
        "camera/{suite}/episode_{episode:02}/{}",
        policy_run(policy, seed)
    )
}

/// Memory activations of one vision episode (steps x dims).
pub fn vision_memory(suite: &str, episode: usize, policy: &str, seed: u64) -> String {
    format!(
        "memory/{suite}/episode_{episode:02}/{}/activation",
        policy_run(policy, seed)
    )
}

/// The arena without obstacles, under the sampled training rollouts: `training/map`.
pub const TRAINING_MAP: &str = "training/map";

/// Sampled training rollouts of one run on the `epoch` timeline.
pub fn training_paths(method: Method, seed: u64) -> String {
    format!("training/{}/paths", run(method, seed))
}

/// The timeline of a sweep's per-seed spread: the cell's index in the sweep.
pub const CELL: &str = "cell";

/// A sweep's markdown summary (what produced it, the mean ± std table).
pub const SWEEP_SETTINGS: &str = "sweep/settings";

/// Every cell's training curves, copied from the shards: `sweep/curves`.
pub const SWEEP_CURVES: &str = "sweep/curves";

/// `suite/metric`, or `metric` where results have no suite (the grid).
fn suite_metric(suite: &str, metric: &str) -> String {
    if suite.is_empty() {
        metric.to_owned()
    } else {
        format!("{suite}/{metric}")
    }
}

/// A method's mean of one metric per cell, as bars: `sweep/overview/testing/cost/amr`.
pub fn sweep_overview(suite: &str, metric: &str, method: Method) -> String {
    format!(
        "sweep/overview/{}/{}",
        suite_metric(suite, metric),
        method.key()
    )
}

/// One metric against the cell index, every method and seed: `sweep/by_cell/testing/cost`.
pub fn sweep_by_cell(suite: &str, metric: &str) -> String {
    format!("sweep/by_cell/{}", suite_metric(suite, metric))
}

/// A method's mean over seeds against the cell index.
pub fn sweep_by_cell_mean(suite: &str, metric: &str, method: Method) -> String {
    format!("{}/{}/mean", sweep_by_cell(suite, metric), method.key())
}

/// The marker of the sweep's reference cell on a method's mean.
pub fn sweep_by_cell_reference(suite: &str, metric: &str, method: Method) -> String {
    format!(
        "{}/{}/reference",
        sweep_by_cell(suite, metric),
        method.key()
    )
}

/// One seed's value against the cell index.
pub fn sweep_by_cell_seed(suite: &str, metric: &str, method: Method, seed: u64) -> String {
    format!(
        "{}/{}/{}",
        sweep_by_cell(suite, metric),
        method.key(),
        seed_key(seed)
    )
}

/// A shard's curve `rest` (`cost/pg/seed_00`) under its cell: `sweep/curves/CELL/rest`.
pub fn sweep_cell_curve(cell: &str, rest: &str) -> String {
    format!("{SWEEP_CURVES}/{cell}/{rest}")
}
