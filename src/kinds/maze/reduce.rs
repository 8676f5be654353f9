//! Hard memory reduction of a trained maze policy: the cut dimensions removed, the
//! smaller network optionally fine-tuned without the penalty, and the result saved
//! as a checkpoint of its own beside the trained one, so a second run loads it.

use super::{architecture, MazeTraining};
use crate::analysis::prune::{prune, Pruned};
use crate::env::physics::World;
use crate::error::{Error, Result};
use crate::run::{Job, RunOptions};
use crate::scenario::{MazeConfig, Method, Scenario};
use crate::train::checkpoint::{self, stable_hash, Checkpoint};
use crate::train::job::{self, learner_config, Control};
use std::path::{Path, PathBuf};

/// Mixed into the job's seed for the fine-tuning stream, so that its rollouts are
/// not a replay of the first training epochs' draws.
const FINE_TUNE_STREAM: u64 = 0x7072_756e_6564_0001;

/// A trained policy with its cut memory dimensions removed.
pub struct Reduced {
    /// The pruned network, parameters exactly as the trained policy had them.
    pub pruned: Pruned,
    /// The pruned network after `[prune] fine_tune_epochs` epochs of PG (no penalty),
    /// with its fine-tuning curves; `None` without fine-tuning.
    pub tuned: Option<Checkpoint>,
    /// Where the reduced network was saved (the tuned one if there is one).
    pub path: PathBuf,
}

/// The key of a reduction: the trained policy's key, the kept dimensions and the
/// fine-tuning budget (its hyper-parameters are the training ones).
fn reduction_key(training_key: &str, kept: &[usize], fine_tune_epochs: usize) -> String {
    format!("{training_key}\nreduced to dimensions {kept:?}\nfine_tune_epochs {fine_tune_epochs}")
}

/// `{checkpoints}/{hash of the training key}/pruned/{method}-seed{seed}-{hash}.ckpt`,
/// the last hash naming the reduction (kept dimensions, fine-tuning).
pub fn path(dir: &Path, trained: &Checkpoint, reduction: &str) -> PathBuf {
    let trained_path = checkpoint::path(dir, &trained.key, trained.method, trained.seed);
    let folder = trained_path.parent().unwrap_or(dir).join("pruned");
    folder.join(format!(
        "{}-seed{}-{:016x}.ckpt",
        trained.method.key(),
        trained.seed,
        stable_hash(reduction)
    ))
}

/// Removes every dimension not in `kept` from the trained policy, fine-tunes the
/// smaller network if the scenario asks for it, and saves it (or loads it, when a
/// previous run saved the same reduction).
#[allow(clippy::too_many_arguments)]
pub fn reduce(
    scenario: &Scenario,
    cfg: &MazeConfig,
    worlds: &[World],
    job: &Job,
    trained: &Checkpoint,
    kept: &[usize],
    shards: usize,
    options: &RunOptions,
) -> Result<Reduced> {
    let arch = architecture(scenario, cfg);
    let pruned = prune(&arch, &trained.params, kept);
    let epochs = scenario.prune.fine_tune_epochs;
    let key = reduction_key(&trained.key, kept, epochs);
    let path = path(&scenario.checkpoints, trained, &key);
    if path.exists() && !options.retrain {
        let c = Checkpoint::load(&path)?;
        if c.key != key || c.params.len() != pruned.arch.num_params {
            return Err(Error::BadCheckpoint {
                path,
                message: "it holds another reduction (hash collision?); delete it, or run again with --retrain".into(),
            });
        }
        let tuned = (epochs > 0).then_some(c);
        return Ok(Reduced {
            pruned,
            tuned,
            path,
        });
    }
    let saved = if epochs > 0 {
        fine_tune(scenario, cfg, worlds, job, &pruned, &key, shards, options)?
    } else {
        Checkpoint {
            key: key.clone(),
            params: pruned.params.clone(),
            curves: Vec::new(),
            saliency_epochs: Vec::new(),
            saliency: Vec::new(),
            samples: Vec::new(),
            train_seconds: 0.0,
            ..trained.clone()
        }
    };
    saved.save(&path)?;
    Ok(Reduced {
        pruned,
        tuned: (epochs > 0).then_some(saved),
        path,
    })
}

/// Trains the pruned network with plain PG (lambda 0) for `[prune] fine_tune_epochs`
/// epochs at the training settings (rollouts, step size, gradient), from fresh Adam
/// moments. Not resumable mid-way: a stop loses the fine-tuning, not the training.
#[allow(clippy::too_many_arguments)]
fn fine_tune(
    scenario: &Scenario,
    cfg: &MazeConfig,
    worlds: &[World],
    job: &Job,
    pruned: &Pruned,
    key: &str,
    shards: usize,
    options: &RunOptions,
) -> Result<Checkpoint> {
    let epochs = scenario.prune.fine_tune_epochs;
    let kind = MazeTraining {
        scenario,
        cfg,
        worlds,
    };
    let label = format!("{} (pruned, fine-tuning)", job.label());
    let spec = job::JobSpec {
        key: key.to_owned(),
        label: label.clone(),
        stream: job.seed ^ FINE_TUNE_STREAM,
        epochs,
        learner: learner_config(&scenario.train, Method::Pg),
        ..kind.spec(job)
    };
    let ctl = Control {
        retrain: true,
        stop: &options.stop,
        resume: &options.command,
        shards,
        on_epoch: &|| (),
        say: &|_| (),
        live: None,
    };
    let arch = pruned.arch.clone();
    job::train(&kind, &spec, arch, Some(pruned.params.clone()), None, &ctl).map_err(|e| match e {
        Error::Interrupted { signal, resume, .. } => Error::Interrupted {
            signal,
            saved: vec![format!(
                "{label}: stopped before epoch {epochs}, the fine-tuning is not saved (the trained policy is)"
            )],
            resume,
        },
        e => e,
    })
}
