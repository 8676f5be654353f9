//! One sweep job on its own: a method on a seed in a cell, run through `amr run`'s
//! machinery into its shard (a recording per job; maze policies in the checkpoints).

use super::{file_name, Sweep, SweepJob};
use crate::error::{Error, Result};
use crate::kinds::run_scenario;
use crate::run::RunOptions;
use crate::scenario::{Scenario, Seeds};
use std::path::{Path, PathBuf};

/// The shard of a job: `OUT/jobs/K-CELL-METHOD-seedS.rrd`.
pub fn shard_path(sweep: &Sweep, out: &Path, job: &SweepJob) -> PathBuf {
    out.join("jobs").join(format!(
        "{:04}-{}-{}-seed{}.rrd",
        job.index,
        file_name(&sweep.cells[job.cell].name),
        job.method.key(),
        job.seed
    ))
}

/// The recording id every file of a sweep shares, so its shards merge into one recording.
pub fn recording_id(sweep: &Sweep) -> String {
    format!("amr-sweep-{}", file_name(&sweep.name))
}

/// The scenario that runs job `job` alone, recording into its shard.
pub fn job_scenario(sweep: &Sweep, out: &Path, job: &SweepJob) -> Scenario {
    let mut s = sweep.cells[job.cell].scenario.clone();
    s.train.methods = vec![job.method];
    s.seeds = Seeds {
        start: job.seed,
        count: 1,
    };
    s.record.path = shard_path(sweep, out, job);
    s.record.recording_id = Some(recording_id(sweep));
    s
}

/// Runs job `index` of the plan and writes its shard; an index outside the plan is
/// an error that says how many jobs there are.
pub fn run_job(sweep: &Sweep, index: usize, out: &Path, options: &RunOptions) -> Result<PathBuf> {
    let jobs = sweep.jobs();
    let job = jobs.get(index).ok_or_else(|| {
        Error::Usage(format!(
            "--job {index}: {} has jobs 0..{} (see --plan)",
            sweep.source.display(),
            jobs.len()
        ))
    })?;
    let s = job_scenario(sweep, out, job);
    run_scenario(&s, options)?;
    Ok(s.record.path)
}
