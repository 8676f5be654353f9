//! Hard memory reduction of a trained policy, for any kind: the cut dimensions
//! removed, the smaller network optionally fine-tuned without the penalty, saved as a
//! checkpoint of its own beside the trained one (so a second run loads it), and the
//! smaller network's evaluation compared with the full one's suite by suite.

use crate::analysis::kept_dimensions;
use crate::analysis::prune::{prune, Footprint, Pruned};
use crate::error::{Error, Result};
use crate::policy::Architecture;
use crate::run::{Job, RunOptions};
use crate::scenario::{Method, PruneConfig, PruneKeep, Scenario};
use crate::train::checkpoint::{self, Checkpoint};
use crate::train::job::{self, learner_config, Control, JobSpec, Trainable};
use std::path::{Path, PathBuf};

/// Mixed into the job's seed for the fine-tuning stream, so that its rollouts are
/// not a replay of the first training epochs' draws.
const FINE_TUNE_STREAM: u64 = 0x7072_756e_6564_0001;

/// The kind's `[<kind>.prune]`, when it asks for `method`'s policies to be reduced.
fn wanted(scenario: &Scenario, method: crate::scenario::Method) -> Option<&PruneConfig> {
    scenario
        .env
        .prune()
        .filter(|p| p.enabled && p.methods.contains(&method))
}

/// `[<kind>.prune] fine_tune_epochs` (0 for a kind without pruning).
fn fine_tune_epochs(scenario: &Scenario) -> usize {
    scenario.env.prune().map_or(0, |p| p.fine_tune_epochs)
}

/// The memory dimensions a reduction keeps, by `prune.keep`, from the final saliency
/// of the trained policy (`analysis_cutoff`: `[analysis] saliency_cutoff`); never none
/// (every row of `W_m` zero: dimension 0 stays, it outputs 0 and the layers need a
/// width).
pub fn kept(prune: &PruneConfig, analysis_cutoff: f64, saliency: &[f64]) -> Vec<usize> {
    let mut kept = match prune.keep {
        PruneKeep::Salient => kept_dimensions(saliency, prune.cutoff.unwrap_or(analysis_cutoff)),
        PruneKeep::Nonzero => (0..saliency.len()).filter(|&i| saliency[i] > 0.0).collect(),
    };
    if kept.is_empty() {
        kept.push(0);
    }
    kept
}

/// One job's trained policy, as a reduction reads it.
pub struct TrainedJob<'a, K> {
    /// The scenario the job belongs to.
    pub scenario: &'a Scenario,
    /// The kind's training (fine-tuning trains with it).
    pub training: &'a K,
    /// How the job driver saw the job.
    pub spec: JobSpec<'a>,
    /// Its network.
    pub arch: &'a Architecture,
    /// Its trained policy.
    pub trained: &'a Checkpoint,
    /// Row shards of the fine-tuning passes.
    pub shards: usize,
    /// How the run was asked for.
    pub options: &'a RunOptions,
}

/// A trained policy with its cut memory dimensions removed.
pub struct Reduced {
    /// The pruned network, parameters exactly as the trained policy had them.
    pub pruned: Pruned,
    /// The pruned network after `[<kind>.prune] fine_tune_epochs` epochs of PG (no penalty),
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

/// Where the reduction `reduction` of the trained policy is saved
/// ([`checkpoint::pruned_path`]).
pub fn path(dir: &Path, trained: &Checkpoint, reduction: &str) -> PathBuf {
    checkpoint::pruned_path(dir, &trained.key, trained.method, trained.seed, reduction)
}

/// Removes every dimension not in `kept` from the job's trained policy, fine-tunes the smaller network if the scenario asks for
/// it, and saves it (or loads it, when a previous run saved the same reduction).
pub fn reduce<K: Trainable>(job: &TrainedJob<'_, K>, kept: &[usize]) -> Result<Reduced> {
    let (scenario, trained, options) = (job.scenario, job.trained, job.options);
    let arch = job.arch;
    let pruned = prune(arch, &trained.params, kept);
    let epochs = fine_tune_epochs(scenario);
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
        fine_tune(job, &pruned, &key)?
    } else {
        Checkpoint {
            key: key.clone(),
            params: pruned.params.clone(),
            curves: Vec::new(),
            saliency_epochs: Vec::new(),
            saliency: Vec::new(),
            training_paths: Vec::new(),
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

/// Trains the pruned network with plain PG (lambda 0) for `[<kind>.prune] fine_tune_epochs`
/// epochs at the training settings (rollouts, step size, gradient), from fresh Adam
/// moments. Not resumable mid-way: a stop loses the fine-tuning, not the training.
fn fine_tune<K: Trainable>(
    job: &TrainedJob<'_, K>,
    pruned: &Pruned,
    key: &str,
) -> Result<Checkpoint> {
    let (scenario, spec, options) = (job.scenario, job.spec.clone(), job.options);
    let epochs = fine_tune_epochs(scenario);
    let label = format!("{} (pruned, fine-tuning)", spec.label);
    let spec = JobSpec {
        key: key.to_owned(),
        label: label.clone(),
        stream: spec.seed ^ FINE_TUNE_STREAM,
        epochs,
        learner: learner_config(&scenario.train, Method::Pg),
        ..spec
    };
    let ctl = Control {
        retrain: true,
        stop: &options.stop,
        resume: &options.command,
        shards: job.shards,
        on_epoch: &|| (),
        say: &|_| (),
        live: None,
    };
    let arch = pruned.arch.clone();
    job::train(job.training, &spec, arch, Some(pruned.params.clone()), None, &ctl).map_err(|e| match e {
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

/// A reduced policy's evaluation beside the full one's: what every kind reports.
#[derive(Clone, Debug)]
pub struct PrunedOutcome<S> {
    /// The original indices of the kept dimensions (D' of them).
    pub kept: Vec<usize>,
    /// Saliency of the kept dimensions in the pruned network.
    pub saliency: Vec<f64>,
    /// Memory floats and parameters before and after.
    pub footprint: (Footprint, Footprint),
    /// Per suite, in scenario order: the pruned policy's evaluation, the largest
    /// command difference from the full policy over every step of every episode,
    /// and the largest difference of an episode's score (cost or return).
    pub suites: Vec<(S, f64, f64)>,
    /// Where the reduced network is saved (the fine-tuned one, if fine-tuned).
    pub path: PathBuf,
    /// The pruned network after fine-tuning without the penalty, if asked for.
    pub tuned: Option<TunedOutcome<S>>,
}

impl<S> PrunedOutcome<S> {
    /// The table line of one pruned job: memory floats and parameters before and after,
    /// the fine-tuning done, and where the smaller network is saved.
    pub fn footprint_line(&self, job: &Job) -> String {
        let (a, b) = self.footprint;
        format!(
            "{:<7} {:>4}  memory floats {} -> {}, parameters {} -> {}{}; saved as {}",
            job.method.label(),
            job.seed,
            a.memory_floats,
            b.memory_floats,
            a.params,
            b.params,
            self.tuned.as_ref().map_or(String::new(), |c| format!(
                ", fine-tuned {} epochs in {:.1} s",
                c.checkpoint.curves.first().map_or(0, |(_, v)| v.len()),
                c.checkpoint.train_seconds
            )),
            self.path.display()
        )
    }
}

/// The pruned network after `[<kind>.prune] fine_tune_epochs` epochs of PG.
#[derive(Clone, Debug)]
pub struct TunedOutcome<S> {
    /// Its parameters and fine-tuning curves.
    pub checkpoint: Checkpoint,
    /// Saliency of the kept dimensions after fine-tuning.
    pub saliency: Vec<f64>,
    /// One evaluation per suite, in scenario order.
    pub suites: Vec<S>,
}

/// How a kind compares two evaluations of the same suite.
pub trait Compare {
    /// The largest command difference over every step of every episode, and the
    /// largest difference of an episode's score, between `self` and `other`.
    fn differences(&self, other: &Self) -> (f64, f64);
}

impl<S: Compare> PrunedOutcome<S> {
    /// Memory dimensions kept (D').
    pub fn memory_dim(&self) -> usize {
        self.kept.len()
    }

    /// Compares the pruned policy's suites with the unpruned ones (same order).
    pub fn new(
        kept: Vec<usize>,
        saliency: Vec<f64>,
        footprint: (Footprint, Footprint),
        full: &[S],
        pruned: Vec<S>,
        path: PathBuf,
        tuned: Option<TunedOutcome<S>>,
    ) -> Self {
        let suites = full
            .iter()
            .zip(pruned)
            .map(|(f, p)| {
                let (command, score) = f.differences(&p);
                (p, command, score)
            })
            .collect();
        PrunedOutcome {
            kept,
            saliency,
            footprint,
            suites,
            path,
            tuned,
        }
    }
}

/// Where `[<kind>.prune]` asks for it (none otherwise), reduces the job's trained policy
/// (its saliency `saliency`) and evaluates the smaller network (and its fine-tuned version) on every suite with
/// `evaluate_all`, beside the full policy's `full` evaluation.
pub fn reduce_and_evaluate<K: Trainable, S: Compare>(
    job: &TrainedJob<'_, K>,
    saliency: &[f64],
    full: &[S],
    evaluate_all: impl Fn(&Architecture, &[f32]) -> Vec<S>,
) -> Result<Option<PrunedOutcome<S>>> {
    let Some(prune) = wanted(job.scenario, job.spec.method) else {
        return Ok(None);
    };
    let kept = kept(prune, job.scenario.analysis.saliency_cutoff, saliency);
    let r = reduce(job, &kept)?;
    let arch = job.arch;
    let small = &r.pruned;
    let small_saliency = |params: &[f32]| small.arch.memory_saliency(params);
    let tuned = r.tuned.map(|c| TunedOutcome {
        saliency: small_saliency(&c.params),
        suites: evaluate_all(&small.arch, &c.params),
        checkpoint: c,
    });
    Ok(Some(PrunedOutcome::new(
        kept,
        small_saliency(&small.params),
        (Footprint::of(arch), Footprint::of(&small.arch)),
        full,
        evaluate_all(&small.arch, &small.params),
        r.path,
        tuned,
    )))
}
