//! One sweep job on its own: a method on a seed in a cell, run through `amr run`'s
//! machinery into its shard (a recording per job; maze policies in the checkpoints).

use super::{file_name, Sweep, SweepJob};
use crate::error::{Error, Result};
use crate::kinds::run_scenario;
use crate::run::RunOptions;
use crate::scenario::{Scenario, Seeds};
use crate::train::checkpoint::checksum;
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
    seal(&s.record.path, &checkpoint_folder(&s, job))?;
    Ok(s.record.path)
}

/// The checkpoint folder name (hash of the training key) of the policy a job trains:
/// sealed with its shard, so a shard made before the scenario changed is not taken
/// for the job's result.
fn checkpoint_folder(job_scenario: &Scenario, job: &SweepJob) -> String {
    let key = crate::kinds::training_key(job_scenario, job.method);
    format!("{:016x}", crate::train::checkpoint::stable_hash(&key))
}

/// Moves the checkpoints of every job of the sweep saved under their legacy key to
/// their canonical folder ([`crate::rekey`]), and reseals the shards that were sealed
/// with the legacy folder (they evaluated the same policy) with the canonical one.
pub fn rekey(sweep: &Sweep, out: &Path) -> Result<Vec<crate::rekey::Moved>> {
    let mut moved = Vec::new();
    for job in sweep.jobs() {
        let s = job_scenario(sweep, out, &job);
        moved.extend(crate::rekey::rekey(&s)?);
        let shard = shard_path(sweep, out, &job);
        let Ok(stored) = std::fs::read_to_string(checksum_path(&shard)) else {
            continue;
        };
        let made = stored.lines().find_map(|l| l.strip_prefix("key "));
        let legacy = crate::rekey::legacy_folder(&s, job.method);
        let Some(legacy) = legacy.filter(|l| made.is_some_and(|m| m.trim() == l)) else {
            continue;
        };
        let folder = checkpoint_folder(&s, &job);
        let sum = stored.lines().next().unwrap_or_default().trim();
        let text = format!("{sum}\nkey {folder}\n");
        let path = checksum_path(&shard);
        crate::store::write_atomically(&path, text.as_bytes()).map_err(|source| Error::Write {
            path: path.clone(),
            source,
        })?;
        moved.push(crate::rekey::Moved {
            from: PathBuf::from(format!("{}: key {legacy}", path.display())),
            to: PathBuf::from(format!("key {folder}")),
        });
    }
    Ok(moved)
}

/// The checksum file beside a shard: `SHARD.rrd.crc32`, the shard's CRC-32 in hex,
/// then `key HASH`, the checkpoint folder of the policy it evaluated.
pub fn checksum_path(shard: &Path) -> PathBuf {
    let mut p = shard.as_os_str().to_owned();
    p.push(".crc32");
    PathBuf::from(p)
}

/// Writes the checksum of a finished shard, and the folder of its policy, beside it.
fn seal(shard: &Path, folder: &str) -> Result<()> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| Error::Io { path, source }
    };
    let bytes = std::fs::read(shard).map_err(io(shard))?;
    let sum = format!("{:08x}\nkey {folder}\n", checksum(&bytes));
    let path = checksum_path(shard);
    crate::store::write_atomically(&path, sum.as_bytes()).map_err(|e| {
        // A shard without its checksum would pass for an old one: remove it, so the
        // job counts as not run and runs again (it loads its checkpoint).
        let _ = std::fs::remove_file(shard);
        Error::Write {
            path: path.clone(),
            source: e,
        }
    })
}

/// Checks job `job`'s shard in `out` against the checksum written beside it when it
/// was finished, and against the policy the job trains now; a shard without a
/// checksum (written before shards had them) is read with a notice.
pub fn verify(sweep: &Sweep, out: &Path, job: &SweepJob) -> Result<()> {
    let shard = &shard_path(sweep, out, job);
    let again = format!(
        "delete it and run the job again: amr sweep {} --job {}",
        sweep.source.display(),
        job.index
    );
    let Ok(stored) = std::fs::read_to_string(checksum_path(shard)) else {
        eprintln!(
            "notice: {} has no checksum file beside it: read as it is",
            shard.display()
        );
        return Ok(());
    };
    let bytes = std::fs::read(shard).map_err(|source| Error::Io {
        path: shard.to_owned(),
        source,
    })?;
    let actual = format!("{:08x}", checksum(&bytes));
    let mut lines = stored.lines();
    let sum = lines.next().unwrap_or_default().trim();
    if sum != actual {
        return Err(Error::Usage(format!(
            "{}: the shard's checksum does not match its content (stored {sum}, computed {actual}): it changed after it was written; {again}",
            shard.display(),
        )));
    }
    // Shards sealed before the key line existed are read as they are.
    if let Some(made) = lines.find_map(|l| l.strip_prefix("key ")) {
        let s = job_scenario(sweep, out, job);
        let now = checkpoint_folder(&s, job);
        if made.trim() != now {
            return Err(Error::Usage(format!(
                "{}: the shard evaluated the policy of checkpoints/{} but job {} now trains checkpoints/{now}: the scenario changed since the shard was made (or the shard is older than the canonical key: `amr rekey {}` reseals it); {again}",
                shard.display(),
                made.trim(),
                job.index,
                sweep.source.display()
            )));
        }
    }
    Ok(())
}
