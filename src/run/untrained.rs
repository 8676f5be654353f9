//! A run whose policies are not all trained yet: an evaluation-only scenario refuses
//! (`--no-train`) or says what it is about to train and for about how long, and any
//! scenario that saves its policies can evaluate the trained ones alone (`--partial`),
//! for every kind alike, so that nobody waits hours for what they took for a
//! seconds-long evaluation.

use super::{Job, RunOptions};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use std::path::PathBuf;

/// A job without a trained policy: which one, and where its checkpoint would be.
pub struct Untrained<'j> {
    /// The job.
    pub job: &'j Job,
    /// Its checkpoint's path under the training key.
    pub path: PathBuf,
}

/// The jobs of `jobs` whose checkpoint (`path_of`) does not exist.
pub fn untrained<'j>(jobs: &'j [Job], path_of: impl Fn(&Job) -> PathBuf) -> Vec<Untrained<'j>> {
    jobs.iter()
        .map(|job| Untrained {
            job,
            path: path_of(job),
        })
        .filter(|u| !u.path.exists())
        .collect()
}

/// The job whose first epoch the announcement times: AMR-PG (the slower method, its
/// penalty step included) on the scenario's first seed.
pub fn probe_job(scenario: &Scenario) -> Job {
    Job {
        method: crate::scenario::Method::Amr,
        seed: scenario.seeds.start,
    }
}

/// The scenario that trains what an evaluation-only one evaluates, for messages.
pub fn trainer(scenario: &Scenario) -> String {
    scenario.base.as_ref().map_or_else(
        || "the scenario that trains these policies".to_owned(),
        |b| b.display().to_string(),
    )
}

/// The jobs a run goes on with: a training run's all of them; an evaluation-only
/// run's all of them too (the missing ones announced, then trained), or under
/// `--partial` (any scenario that saves its policies) the trained ones alone, naming
/// the others. `key_of` is the kind's training key of a method, which names the
/// checkpoints looked for.
pub fn settle(
    scenario: &Scenario,
    jobs: Vec<Job>,
    key_of: impl Fn(crate::scenario::Method) -> String,
    options: &RunOptions,
    epoch_seconds: impl FnOnce() -> Result<f64>,
) -> Result<Vec<Job>> {
    if scenario.mode != crate::scenario::Mode::Evaluate && !options.partial {
        return Ok(jobs);
    }
    let missing = untrained(&jobs, |j| {
        crate::train::checkpoint::path(&scenario.checkpoints, &key_of(j.method), j.method, j.seed)
    });
    if missing.is_empty() {
        return Ok(jobs);
    }
    if !options.partial {
        let (workers, _) = super::thread_split(options.threads, jobs.len());
        announce(scenario, &missing, options, workers, epoch_seconds)?;
        return Ok(jobs);
    }
    let names: Vec<String> = missing.iter().map(|u| u.job.label()).collect();
    if missing.len() == jobs.len() {
        return Err(Error::MissingCheckpoint {
            path: missing[0].path.clone(),
            hint: format!(
                "--partial evaluates the trained policies of {} and none is trained yet; train them with `amr run {}`",
                scenario.source.display(),
                match scenario.mode {
                    crate::scenario::Mode::Evaluate => trainer(scenario),
                    crate::scenario::Mode::Train => scenario.source.display().to_string(),
                }
            ),
        });
    }
    if !options.quiet() {
        eprintln!(
            "{}: --partial: evaluating the {} trained of {} policies; not trained yet: {}",
            scenario.source.display(),
            jobs.len() - missing.len(),
            jobs.len(),
            names.join(", ")
        );
    }
    let gone: Vec<Job> = missing.iter().map(|u| *u.job).collect();
    Ok(jobs.into_iter().filter(|j| !gone.contains(j)).collect())
}

/// Refuses under `--no-train`; otherwise (unless quiet) says which policies will be
/// trained, as the base scenario would train them, and about how long it takes from
/// `epoch_seconds` (one epoch timed on this machine). Nothing when none is missing.
pub fn announce(
    scenario: &Scenario,
    missing: &[Untrained],
    options: &RunOptions,
    workers: usize,
    epoch_seconds: impl FnOnce() -> Result<f64>,
) -> Result<()> {
    let Some(first) = missing.first() else {
        return Ok(());
    };
    let names: Vec<String> = missing.iter().map(|u| u.job.label()).collect();
    if options.no_train {
        return Err(Error::MissingCheckpoint {
            path: first.path.clone(),
            hint: format!(
                "{} only evaluates trained policies and --no-train forbids training them; train them first with `amr run {}` (same seeds); missing: {}",
                scenario.source.display(),
                trainer(scenario),
                names.join(", ")
            ),
        });
    }
    if options.quiet() {
        return Ok(());
    }
    let per_epoch = epoch_seconds()?;
    let epochs = scenario.train.epochs;
    let rounds = missing.len().div_ceil(workers.max(1));
    eprintln!(
        "{}: no trained policy for {} ({} of them, {epochs} epochs each); training them as `amr run {}` would, into {}: about {:.0} min ({per_epoch:.2} s per epoch of a fresh policy measured now, {} job(s) at a time; episodes change length as the policy learns). Use --no-train to refuse instead.",
        scenario.source.display(),
        names.join(", "),
        missing.len(),
        trainer(scenario),
        scenario.checkpoints.display(),
        rounds as f64 * epochs as f64 * per_epoch / 60.0,
        workers.max(1),
    );
    Ok(())
}

/// The scenario as a `--partial` evaluation reports it: only the methods that have a
/// job left (`None`: all of them have, the scenario as it is).
pub fn narrowed(scenario: &Scenario, jobs: &[Job]) -> Option<Scenario> {
    let present: Vec<_> = scenario
        .train
        .methods
        .iter()
        .copied()
        .filter(|&m| jobs.iter().any(|j| j.method == m))
        .collect();
    (present.len() < scenario.train.methods.len()).then(|| {
        let mut s = scenario.clone();
        s.train.methods = present;
        s
    })
}

/// How many distinct seeds `jobs` hold (all of the scenario's, unless `--partial`
/// left some out).
pub fn seed_count<T: AsRef<Job>>(jobs: &[T]) -> usize {
    let mut seeds: Vec<u64> = jobs.iter().map(|j| j.as_ref().seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    seeds.len()
}
