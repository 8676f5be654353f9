//! The one job driver every scenario kind shares: one (method, seed) trained from its
//! seeded random generator, with named curves and saliency snapshots as it goes, its
//! progress saved every `train.checkpoint_every` epochs and on a stop, resumed bit for
//! bit, and its final checkpoint saved under the training key, so that a later run
//! (or an evaluation-only scenario) loads it instead of training again.
//!
//! What differs between kinds (the network, the environment batch, what a curve
//! measures, what else is sampled) comes in through [`Trainable`].

use super::checkpoint::{self, Checkpoint, Progress, RngState};
use super::fit::{fit, Fitted, Observer};
use super::learner::{EpochStats, Learner, OptimiserState};
use super::reinforce::{LearnerConfig, Reinforce};
use super::stop::StopFlag;
use crate::env::Env;
use crate::error::{Error, Result};
use crate::policy::saliency::effective_dimension;
use crate::policy::{ActionHead, Architecture};
use crate::scenario::{Method, Scenario, TrainConfig};
use rand::{Rng, SeedableRng};
use std::path::Path;
use std::time::Instant;

/// The one random generator type of every job: ChaCha12, which is `StdRng`'s generator
/// (the same stream from the same seed), with a position that can be saved and restored.
pub type JobRng = rand_chacha::ChaCha12Rng;

/// Algorithm 1's settings for one method: PG is AMR-PG with `lambda = 0`.
pub fn learner_config(train: &TrainConfig, method: Method) -> LearnerConfig {
    LearnerConfig {
        learning_rate: train.learning_rate,
        lambda: match method {
            Method::Pg => 0.0,
            Method::Amr => train.lambda,
        },
        gradient: train.gradient,
        logprob_after_end: train.logprob_after_end,
        update_first_memory: train.update_first_memory,
        penalty: train.penalty,
        // A zero penalty has no weighting: PG's key stays the same whatever it says.
        group_weight: match method {
            Method::Pg => Default::default(),
            Method::Amr => train.group_weight,
        },
        returns: match train.returns {
            crate::scenario::ReturnsKind::Trajectory => super::Returns::Trajectory,
            crate::scenario::ReturnsKind::Discounted => super::Returns::Discounted {
                discount: train.discount,
            },
        },
    }
}

/// What a scenario kind gives the driver to train one of its jobs.
pub trait Trainable {
    /// The training batch of environments.
    type Batch: Env;
    /// The action distribution.
    type Head: ActionHead<Action = <Self::Batch as Env>::Action>;

    /// The network a fresh job starts from.
    fn architecture(&self) -> Architecture;
    /// The action head.
    fn head(&self) -> Self::Head;
    /// `m_{-1}`.
    fn initial_memory(&self, arch: &Architecture) -> Vec<f32>;
    /// The training batch; any start state it draws comes from `rng`, right after the
    /// initial parameters.
    fn batch(&self, rng: &mut JobRng) -> Self::Batch;
    /// Changes a fresh draw of the initial parameters (after the draw, so the random
    /// stream is the same either way); nothing by default.
    fn shape_initial_params(&self, _arch: &Architecture, _params: &mut [f32]) {}
    /// The curves one epoch adds to, `(name, title)` in checkpoint order.
    fn curves(&self) -> &'static [(&'static str, &'static str)];
    /// Before epoch `epoch` of a job of `epochs`: prepare the batch (new start states
    /// drawn from `rng`, rollouts to trace).
    fn before_epoch(
        &self,
        _epoch: usize,
        _epochs: usize,
        _env: &mut Self::Batch,
        _rng: &mut impl Rng,
    ) {
    }
    /// After an epoch: one value per curve of [`Trainable::curves`], in that order, and
    /// anything sampled, into `log`.
    fn after_epoch(
        &self,
        end: &EpochEnd,
        learner: &impl Learner<f32, Self::Head>,
        env: &mut Self::Batch,
        log: &mut Checkpoint,
    );
}

/// One epoch just run, as a kind logs it.
pub struct EpochEnd<'a> {
    /// Its index.
    pub epoch: usize,
    /// The job's epochs.
    pub epochs: usize,
    /// What it did.
    pub stats: &'a EpochStats,
    /// The effective dimension the driver measured after it.
    pub dims: usize,
}

/// One job as the driver trains it.
#[derive(Clone, Debug)]
pub struct JobSpec<'a> {
    /// The training key: names the checkpoint, and must match any progress resumed.
    pub key: String,
    /// The job's name in messages (`AMR-PG seed 3`).
    pub label: String,
    /// The method, stored in its checkpoint.
    pub method: Method,
    /// The job's seed, stored in its checkpoint.
    pub seed: u64,
    /// The seed of its random generator (the job's seed, or a stream of it).
    pub stream: u64,
    /// How many epochs.
    pub epochs: usize,
    /// The training settings (rollouts, checkpoint interval, gradient reach).
    pub train: &'a TrainConfig,
    /// Algorithm 1's settings ([`learner_config`] of the method, as a rule).
    pub learner: LearnerConfig,
    /// Epochs between two saliency snapshots (the last epoch is always one).
    pub saliency_every: usize,
    /// The saliency cut-off of the effective dimension.
    pub saliency_cutoff: f64,
}

impl<'a> JobSpec<'a> {
    /// A scenario's job `(method, seed)` trained under `key`, as every kind trains
    /// it: all of `train.epochs`, from its own seed, the scenario's snapshot settings.
    pub fn of(scenario: &'a Scenario, key: String, method: Method, seed: u64) -> Self {
        JobSpec {
            key,
            label: format!("{} seed {seed}", method.label()),
            method,
            seed,
            stream: seed,
            epochs: scenario.train.epochs,
            train: &scenario.train,
            learner: learner_config(&scenario.train, method),
            saliency_every: scenario.record.saliency_every,
            saliency_cutoff: scenario.analysis.saliency_cutoff,
        }
    }
}

/// What the driver needs from the run around it.
pub struct Control<'a> {
    /// Train even where a checkpoint or progress exists.
    pub retrain: bool,
    /// Asks the job to stop after its current epoch.
    pub stop: &'a StopFlag,
    /// The command that resumes, for the message of a stop.
    pub resume: &'a str,
    /// Row shards of the job's passes.
    pub shards: usize,
    /// Called after every epoch (progress bars), and once per epoch already done when
    /// a job resumes or loads.
    pub on_epoch: &'a (dyn Fn() + Sync),
    /// Notices for people (a resumed job).
    pub say: &'a (dyn Fn(String) + Sync),
    /// A viewer watching the run: each epoch's curves and sampled paths go there.
    pub live: Option<&'a crate::record::live::Live>,
}

/// A trained policy and its training history (fresh or from a checkpoint).
#[derive(Clone, Debug)]
pub struct Trained {
    /// The checkpoint contents.
    pub checkpoint: Checkpoint,
    /// Whether it was trained in this run.
    pub fresh: bool,
}

/// Fills a job's curves and saliency snapshots as it trains; the kind adds its own.
struct Log<'a, K> {
    kind: &'a K,
    epochs: usize,
    saliency_every: usize,
    cutoff: f64,
    checkpoint: Checkpoint,
    on_epoch: &'a (dyn Fn() + Sync),
    live: Option<&'a crate::record::live::Live>,
}

impl<'a, K: Trainable> Log<'a, K> {
    /// An empty log of `spec`'s job: its checkpoint without parameters, one empty curve
    /// per curve the kind draws.
    fn new(kind: &'a K, spec: &JobSpec, ctl: &Control<'a>) -> Self {
        Log {
            kind,
            epochs: spec.epochs,
            saliency_every: spec.saliency_every,
            cutoff: spec.saliency_cutoff,
            checkpoint: Checkpoint {
                key: spec.key.clone(),
                method: spec.method,
                seed: spec.seed,
                gradient: spec.train.gradient,
                params: Vec::new(),
                curves: kind
                    .curves()
                    .iter()
                    .map(|(k, _)| (k.to_string(), Vec::with_capacity(spec.epochs)))
                    .collect(),
                saliency_epochs: Vec::new(),
                saliency: Vec::new(),
                training_paths: Vec::new(),
                train_seconds: 0.0,
            },
            on_epoch: ctl.on_epoch,
            live: ctl.live,
        }
    }
}

impl<K: Trainable> Observer<K::Batch, f32, K::Head> for Log<'_, K> {
    fn before_epoch(&mut self, epoch: usize, env: &mut K::Batch, rng: &mut impl Rng) {
        self.kind.before_epoch(epoch, self.epochs, env, rng);
    }

    fn after_epoch(
        &mut self,
        epoch: usize,
        stats: &EpochStats,
        learner: &impl Learner<f32, K::Head>,
        env: &mut K::Batch,
    ) {
        let sal = learner.arch().memory_saliency(learner.params());
        let dims = effective_dimension(&sal, self.cutoff);
        let c = &mut self.checkpoint;
        let end = EpochEnd {
            epoch,
            epochs: self.epochs,
            stats,
            dims,
        };
        self.kind.after_epoch(&end, learner, env, c);
        if epoch.is_multiple_of(self.saliency_every) || epoch + 1 == self.epochs {
            c.saliency_epochs.push(epoch as i64);
            c.saliency.push(sal);
        }
        if let Some(live) = self.live {
            live.epoch(c.method, c.seed, epoch, &so_far(c));
        }
        (self.on_epoch)();
    }
}

/// What the live view shows of a job's checkpoint.
fn so_far(c: &Checkpoint) -> crate::record::live::JobSoFar<'_> {
    crate::record::live::JobSoFar {
        curves: &c.curves,
        training_paths: &c.training_paths,
    }
}

/// Seconds of one training epoch of `spec`'s job from fresh parameters on one thread,
/// nothing saved: what the announcement of training still to come quotes.
pub fn seconds_per_epoch<K: Trainable>(kind: &K, spec: &JobSpec) -> Result<f64> {
    let mut spec = spec.clone();
    spec.epochs = 1;
    let stop = StopFlag::default();
    let ctl = Control {
        retrain: true,
        stop: &stop,
        resume: "",
        shards: 1,
        on_epoch: &|| (),
        say: &|_| (),
        live: None,
    };
    let started = Instant::now();
    train(
        kind,
        &spec,
        network(spec.train, kind.architecture()),
        None,
        None,
        &ctl,
    )?;
    Ok(started.elapsed().as_secs_f64())
}

/// Trains one job: from `params` (a fresh draw from the job's generator if `None`) on
/// `arch`, resuming from the progress file if one is given and exists, saving it every
/// `train.checkpoint_every` epochs and when a stop is requested (then failing with
/// [`Error::Interrupted`]).
pub fn train<K: Trainable>(
    kind: &K,
    spec: &JobSpec,
    arch: Architecture,
    params: Option<Vec<f32>>,
    progress: Option<&Path>,
    ctl: &Control,
) -> Result<Checkpoint> {
    let started = Instant::now();
    // The one generator of this job: initial weights, start states, every sampled action.
    let mut rng = JobRng::seed_from_u64(spec.stream);
    let params = params.unwrap_or_else(|| {
        let mut p = arch.init_params::<f32>(&mut rng);
        kind.shape_initial_params(&arch, &mut p);
        p
    });
    let env = kind.batch(&mut rng);
    let initial = kind.initial_memory(&arch);
    let (batch, horizon) = (spec.train.rollouts, env.horizon());
    // `[train] learner`: REINFORCE (Algorithm 1), or PPO on the network with its value.
    match &spec.train.ppo {
        None => {
            let learner = Reinforce::new(
                arch,
                params,
                kind.head(),
                spec.learner.clone(),
                initial,
                batch,
                horizon,
            )
            .with_shards(ctl.shards);
            train_with(kind, spec, learner, (env, rng), progress, ctl, started)
        }
        Some(ppo) => {
            let learner = super::Ppo::new(
                arch,
                params,
                kind.head(),
                (spec.learner.clone(), ppo.clone()),
                initial,
                batch,
                horizon,
                spec.epochs,
            )
            .with_shards(ctl.shards);
            train_with(kind, spec, learner, (env, rng), progress, ctl, started)
        }
    }
}

/// The network `spec`'s learner trains from the kind's: with PPO, one more head output
/// (the value).
pub fn network(train: &TrainConfig, arch: Architecture) -> Architecture {
    match train.ppo {
        None => arch,
        Some(_) => arch.with_value_output(),
    }
}

/// The rest of [`train`] for any learner: resume, the epochs between progress files, the
/// checkpoint.
fn train_with<K: Trainable, L: Learner<f32, K::Head>>(
    kind: &K,
    spec: &JobSpec,
    mut learner: L,
    (mut env, mut rng): (K::Batch, JobRng),
    progress: Option<&Path>,
    ctl: &Control,
    started: Instant,
) -> Result<Checkpoint> {
    let (tc, epochs, label) = (spec.train, spec.epochs, &spec.label);
    let mut log = Log::new(kind, spec, ctl);
    let mut next = 0;
    let mut seconds_before = 0.0;
    if let Some(path) = progress.filter(|p| p.exists() && !ctl.retrain) {
        let p = Progress::load(path)?;
        check_progress(path, &p, spec, learner.arch())?;
        (ctl.say)(format!(
            "{label}: resuming at epoch {} of {epochs}",
            p.epoch
        ));
        restore(&mut learner, &p, path)?;
        rng = p.rng.restore();
        next = p.epoch;
        seconds_before = p.checkpoint.train_seconds;
        (0..next).for_each(|_| (ctl.on_epoch)());
        log.checkpoint = p.checkpoint;
        if let Some(live) = ctl.live {
            live.history(spec.method, spec.seed, &so_far(&log.checkpoint));
        }
    }
    let seconds = || seconds_before + started.elapsed().as_secs_f64();
    let save = |log: &Log<K>, learner: &L, rng: &JobRng, epoch| {
        let Some(path) = progress else {
            return Ok(None);
        };
        snapshot(&log.checkpoint, learner, rng, epoch, seconds()).save(path)?;
        Ok::<_, Error>(Some(path.to_owned()))
    };
    let every = match tc.checkpoint_every {
        0 => epochs,
        n => n,
    };
    while next < epochs {
        let end = (next + every).min(epochs);
        match fit(
            &mut learner,
            &mut env,
            &mut rng,
            next..end,
            label,
            &mut log,
            ctl.stop,
        )? {
            Fitted::Done => next = end,
            // Stopped after the last epoch: the job is done; the run reports the stop.
            Fitted::Stopped { next: at, .. } if at == epochs => next = at,
            Fitted::Stopped { next: at, signal } => {
                let saved = save(&log, &learner, &rng, at)?;
                return Err(Error::Interrupted {
                    signal,
                    saved: saved
                        .map(|path| {
                            format!("{label} at epoch {at} of {epochs}: {}", path.display())
                        })
                        .into_iter()
                        .collect(),
                    resume: ctl.resume.to_owned(),
                });
            }
        }
        if next < epochs {
            save(&log, &learner, &rng, next)?;
        }
    }
    let mut checkpoint = log.checkpoint;
    checkpoint.params = learner.into_params();
    checkpoint.train_seconds = seconds();
    Ok(checkpoint)
}

/// Puts a progress file's parameters and optimiser state (Adam's moments, the dead
/// rows' sums) into a fresh learner.
fn restore<H: ActionHead>(
    learner: &mut impl Learner<f32, H>,
    p: &Progress,
    path: &Path,
) -> Result<()> {
    let state = OptimiserState {
        adam: p.adam.clone(),
        dead_rows: p.dead_rows.clone(),
    };
    learner
        .restore(&p.checkpoint.params, state)
        .map_err(|message| retrain_hint(path, message))
}

/// Where a job stands before epoch `epoch`, `seconds` into its training: what a
/// progress file holds.
fn snapshot<H: ActionHead>(
    log: &Checkpoint,
    learner: &impl Learner<f32, H>,
    rng: &JobRng,
    epoch: usize,
    seconds: f64,
) -> Progress {
    let OptimiserState { adam, dead_rows } = learner.optimiser_state();
    let mut checkpoint = log.clone();
    checkpoint.params = learner.params().to_vec();
    checkpoint.train_seconds = seconds;
    Progress {
        checkpoint,
        epoch,
        adam,
        rng: RngState::of(rng),
        dead_rows,
    }
}

/// Loads the job's checkpoint from `dir` (named by its training key), or trains it
/// there (resuming its progress) and saves it. `retrain` trains even where one exists.
pub fn obtain<K: Trainable>(
    kind: &K,
    spec: &JobSpec,
    dir: &Path,
    ctl: &Control,
) -> Result<Trained> {
    let path = checkpoint::path(dir, &spec.key, spec.method, spec.seed);
    if path.exists() && !ctl.retrain {
        let c = Checkpoint::load(&path)?;
        if c.key != spec.key || c.method != spec.method || c.seed != spec.seed {
            return Err(Error::BadCheckpoint {
                path,
                message: "it was trained with another configuration (hash collision?); retrain with --retrain".into(),
            });
        }
        (0..spec.epochs).for_each(|_| (ctl.on_epoch)());
        return Ok(Trained {
            checkpoint: c,
            fresh: false,
        });
    }
    let progress = Progress::path(&path);
    let arch = network(spec.train, kind.architecture());
    let checkpoint = train(kind, spec, arch, None, Some(&progress), ctl)?;
    checkpoint.save(&path)?;
    // The final checkpoint holds everything the progress did.
    let _ = std::fs::remove_file(&progress);
    if let Some(dir) = path.parent() {
        // For people browsing checkpoints/: what this folder was trained with.
        let _ = std::fs::write(dir.join("training.txt"), &spec.key);
    }
    Ok(Trained {
        checkpoint,
        fresh: true,
    })
}

/// [`obtain`] from the checkpoint folder `dir`, or, without one, trains the job afresh
/// and keeps nothing on disk.
pub fn obtain_or_train<K: Trainable>(
    kind: &K,
    spec: &JobSpec,
    dir: Option<&Path>,
    ctl: &Control,
) -> Result<Trained> {
    match dir {
        Some(dir) => obtain(kind, spec, dir, ctl),
        None => Ok(Trained {
            checkpoint: train(
                kind,
                spec,
                network(spec.train, kind.architecture()),
                None,
                None,
                ctl,
            )?,
            fresh: true,
        }),
    }
}

/// A saved progress fits this job: same key, method and seed, an epoch inside the
/// run and the network's size.
fn check_progress(path: &Path, p: &Progress, spec: &JobSpec, arch: &Architecture) -> Result<()> {
    let c = &p.checkpoint;
    if c.key != spec.key || c.method != spec.method || c.seed != spec.seed {
        return Err(retrain_hint(
            path,
            "it holds the progress of another configuration".into(),
        ));
    }
    if p.epoch == 0 || p.epoch >= spec.epochs || c.params.len() != arch.num_params {
        return Err(retrain_hint(
            path,
            format!(
                "epoch {} of {} with {} parameters does not fit this run",
                p.epoch,
                spec.epochs,
                c.params.len()
            ),
        ));
    }
    Ok(())
}

fn retrain_hint(path: &Path, message: String) -> Error {
    Error::BadCheckpoint {
        path: path.to_owned(),
        message: format!("{message}; delete it, or run again with --retrain"),
    }
}
