//! The maze scenario (paper section 5.2): train PG and AMR-PG (or load them from
//! checkpoints), evaluate every suite, classify the paths, print Table 1, record.

pub mod evaluate;
mod key;
pub mod outcome;
pub mod record;
pub mod reduce;
pub mod report;

pub use key::training_key;
pub use outcome::{JobOutcome, PrunedOutcome, Trained, TunedOutcome, CURVES};

use super::{jobs, learner_config, progress, run_jobs, Job, RunOptions, RunSummary};
use crate::analysis::prune::Footprint;
use crate::analysis::{effective_dimension, kept_dimensions, saliency};
use crate::env::maze::{draw_starts, palette, MazeBatch, MazeSets};
use crate::env::physics::World;
use crate::env::robot::Pose;
use crate::env::Env;
use crate::error::{Error, Result};
use crate::policy::paper::{maze_head, maze_network_over};
use crate::policy::{Architecture, Gaussian};
use crate::scenario::{EnvConfig, MazeConfig, Method, Mode, PruneKeep, Scenario};
use crate::train::checkpoint::{self, Checkpoint, Progress, RngState};
use crate::train::{fit, EpochStats, Fitted, Learner, Observer};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use std::time::Instant;

/// The appendix's network for a maze scenario.
pub fn architecture(scenario: &Scenario, cfg: &MazeConfig) -> Architecture {
    let steps = if scenario.policy.time_varying {
        cfg.horizon
    } else {
        1
    };
    maze_network_over(
        cfg.obs_dim(),
        &scenario.policy.hidden,
        scenario.policy.memory_dim,
        steps,
    )
}

/// Fills a job's curves, saliency snapshots and sampled rollouts as it trains, and
/// prepares each epoch's batch (tracing, new start poses).
struct MazeObserver<'a> {
    scenario: &'a Scenario,
    cfg: &'a MazeConfig,
    varied_start: bool,
    last_epoch: usize,
    checkpoint: Checkpoint,
    on_epoch: &'a (dyn Fn() + Sync),
}

impl<'a> MazeObserver<'a> {
    /// An observer of `epochs` epochs of `job`, its checkpoint named by `key`.
    fn new(
        scenario: &'a Scenario,
        cfg: &'a MazeConfig,
        key: String,
        job: &Job,
        epochs: usize,
        on_epoch: &'a (dyn Fn() + Sync),
    ) -> Self {
        MazeObserver {
            scenario,
            cfg,
            varied_start: !cfg.start.is_fixed(),
            last_epoch: epochs - 1,
            checkpoint: Checkpoint {
                key,
                method: job.method,
                seed: job.seed,
                gradient: scenario.train.gradient,
                params: Vec::new(),
                curves: CURVES
                    .iter()
                    .map(|(k, _)| (k.to_string(), Vec::with_capacity(epochs)))
                    .collect(),
                saliency_epochs: Vec::new(),
                saliency: Vec::new(),
                samples: Vec::new(),
                train_seconds: 0.0,
            },
            on_epoch,
        }
    }

    fn samples(&self, epoch: usize) -> bool {
        epoch.is_multiple_of(self.scenario.record.sample_every) || epoch == self.last_epoch
    }
}

impl<'w> Observer<MazeBatch<'w>, f32, Gaussian> for MazeObserver<'_> {
    fn before_epoch(&mut self, epoch: usize, env: &mut MazeBatch<'w>, rng: &mut impl Rng) {
        if self.samples(epoch) {
            env.trace(self.scenario.record.sample_rollouts);
        }
        if self.varied_start && epoch > 0 {
            let rollouts = self.scenario.train.rollouts;
            env.set_starts(draw_starts(&self.cfg.start, rollouts, rng));
        }
    }

    fn after_epoch(
        &mut self,
        epoch: usize,
        stats: &EpochStats,
        learner: &Learner<f32, Gaussian>,
        env: &mut MazeBatch<'w>,
    ) {
        let n = env.batch();
        let final_distance = (0..n)
            .map(|i| env.normalised_distance(i) as f64)
            .sum::<f64>()
            / n as f64;
        let sal = saliency(learner.memory_weights(), learner.arch.memory_inputs());
        let sample = self.samples(epoch);
        let c = &mut self.checkpoint;
        let dims = effective_dimension(&sal, self.scenario.analysis.saliency_cutoff);
        for (curve, v) in c.curves.iter_mut().zip([
            stats.mean_cost,
            final_distance,
            stats.success,
            stats.group_lasso,
            dims as f64,
        ]) {
            curve.1.push(v);
        }
        if sample {
            let paths = env.traces().iter();
            let paths = paths.map(|p| p.iter().map(Pose::xy).collect()).collect();
            c.samples.push((epoch as i64, paths));
            env.trace(0);
        }
        if epoch.is_multiple_of(self.scenario.record.saliency_every) || epoch == self.last_epoch {
            c.saliency_epochs.push(epoch as i64);
            c.saliency.push(sal);
        }
        (self.on_epoch)();
    }
}

/// A maze learner of `method` from `params` and its training batch, the first start
/// poses drawn from `rng` (the training scenario's rollouts, horizon and step size).
#[allow(clippy::too_many_arguments)]
fn learner_and_batch<'w>(
    scenario: &Scenario,
    cfg: &MazeConfig,
    worlds: &'w [World],
    arch: Architecture,
    params: Vec<f32>,
    method: Method,
    shards: usize,
    rng: &mut impl Rng,
) -> (Learner<f32, Gaussian>, MazeBatch<'w>) {
    let tc = &scenario.train;
    let memory = vec![0.0; arch.memory_dim];
    let learner = Learner::new(
        arch,
        params,
        maze_head(cfg.robot.mean_scale),
        learner_config(tc, method),
        memory,
        tc.rollouts,
        cfg.horizon,
    )
    .with_shards(shards);
    let env = MazeBatch::new(
        cfg,
        worlds,
        palette(cfg, None),
        draw_starts(&cfg.start, tc.rollouts, rng),
    );
    (learner, env)
}

/// Where one job's training stands, and where it keeps its progress.
struct TrainingJob<'a> {
    scenario: &'a Scenario,
    cfg: &'a MazeConfig,
    job: &'a Job,
    /// The progress file (`None`: progress is not saved, e.g. the time probe).
    progress: Option<std::path::PathBuf>,
}

/// Trains one job from its saved progress if there is one, else from the start;
/// saves its progress every `train.checkpoint_every` epochs and when a stop is
/// requested (then fails with [`Error::Interrupted`]).
fn train(
    t: &TrainingJob,
    worlds: &[World],
    shards: usize,
    options: &RunOptions,
    on_epoch: &(dyn Fn() + Sync),
    say: &(dyn Fn(String) + Sync),
) -> Result<Trained> {
    let (scenario, cfg, job) = (t.scenario, t.cfg, t.job);
    let started = Instant::now();
    let arch = architecture(scenario, cfg);
    let tc = &scenario.train;
    // The one RNG of this job: initial weights, start poses, every sampled command.
    // ChaCha12 is StdRng's generator (the same stream), with a position we can save.
    let mut rng = ChaCha12Rng::seed_from_u64(job.seed);
    let params = arch.init_params::<f32>(&mut rng);
    let (mut learner, mut env) = learner_and_batch(
        scenario,
        cfg,
        worlds,
        arch.clone(),
        params,
        job.method,
        shards,
        &mut rng,
    );
    let key = training_key(scenario, cfg, job.method);
    let mut observer = MazeObserver::new(scenario, cfg, key, job, tc.epochs, on_epoch);
    let mut next = 0;
    let mut seconds_before = 0.0;
    if let Some(path) = t
        .progress
        .as_deref()
        .filter(|p| p.exists() && !options.retrain)
    {
        let p = Progress::load(path)?;
        let c = &p.checkpoint;
        if c.key != observer.checkpoint.key || c.method != job.method || c.seed != job.seed {
            return Err(Error::BadCheckpoint {
                path: path.to_owned(),
                message: "it holds the progress of another configuration; delete it, or run again with --retrain".into(),
            });
        }
        if p.epoch == 0 || p.epoch >= tc.epochs || c.params.len() != arch.num_params {
            return Err(Error::BadCheckpoint {
                path: path.to_owned(),
                message: format!(
                    "epoch {} of {} with {} parameters does not fit this run; delete it, or run again with --retrain",
                    p.epoch, tc.epochs, c.params.len()
                ),
            });
        }
        say(format!(
            "{}: resuming at epoch {} of {}",
            job.label(),
            p.epoch,
            tc.epochs
        ));
        learner.params.copy_from_slice(&c.params);
        let (m, v, steps) = p.adam;
        learner.adam.restore(m, v, steps);
        match (&mut learner.dead_rows, p.dead_rows) {
            (None, None) => {}
            (Some(dead), Some((sum, count))) => {
                dead.restore(sum, count).map_err(|message| Error::BadCheckpoint {
                    path: path.to_owned(),
                    message: format!("{message}; delete it, or run again with --retrain"),
                })?
            }
            _ => {
                return Err(Error::BadCheckpoint {
                    path: path.to_owned(),
                    message: "its dead-row sums do not match the scenario's penalty; delete it, or run again with --retrain".into(),
                })
            }
        }
        rng = p.rng.restore();
        next = p.epoch;
        seconds_before = c.train_seconds;
        (0..next).for_each(|_| on_epoch());
        observer.checkpoint = p.checkpoint;
    }
    let every = match tc.checkpoint_every {
        0 => tc.epochs,
        n => n,
    };
    let save =
        |observer: &MazeObserver, learner: &Learner<f32, Gaussian>, rng: &ChaCha12Rng, epoch| {
            let Some(path) = &t.progress else {
                return Ok(None);
            };
            let (m, v, steps) = learner.adam.state();
            let mut checkpoint = observer.checkpoint.clone();
            checkpoint.params = learner.params.clone();
            checkpoint.train_seconds = seconds_before + started.elapsed().as_secs_f64();
            Progress {
                checkpoint,
                epoch,
                adam: (m.to_vec(), v.to_vec(), steps),
                rng: RngState::of(rng),
                dead_rows: learner.dead_rows.as_ref().map(|d| {
                    let (sum, count) = d.state();
                    (sum.to_vec(), count.to_vec())
                }),
            }
            .save(path)?;
            Ok::<_, Error>(Some(path.clone()))
        };
    while next < tc.epochs {
        let end = (next + every).min(tc.epochs);
        let range = next..end;
        match fit(
            &mut learner,
            &mut env,
            &mut rng,
            range,
            &job.label(),
            &mut observer,
            &options.stop,
        )? {
            Fitted::Done => next = end,
            // Stopped after the last epoch: the job is done; the run reports the stop.
            Fitted::Stopped { next: at, .. } if at == tc.epochs => next = at,
            Fitted::Stopped { next: at, signal } => {
                let saved = save(&observer, &learner, &rng, at)?;
                let line = match saved {
                    Some(path) => format!(
                        "{} at epoch {at} of {}: {}",
                        job.label(),
                        tc.epochs,
                        path.display()
                    ),
                    None => format!("{}: stopped at epoch {at}, nothing saved", job.label()),
                };
                return Err(Error::Interrupted {
                    signal,
                    saved: vec![line],
                    resume: options.command.clone(),
                });
            }
        }
        if next < tc.epochs {
            save(&observer, &learner, &rng, next)?;
        }
    }
    let mut checkpoint = observer.checkpoint;
    checkpoint.params = learner.params;
    checkpoint.train_seconds = seconds_before + started.elapsed().as_secs_f64();
    Ok(Trained {
        checkpoint,
        fresh: true,
    })
}

/// Loads the job's checkpoint, or trains (and saves) it.
#[allow(clippy::too_many_arguments)]
fn obtain(
    scenario: &Scenario,
    cfg: &MazeConfig,
    worlds: &[World],
    job: &Job,
    options: &RunOptions,
    shards: usize,
    on_epoch: &(dyn Fn() + Sync),
    say: &(dyn Fn(String) + Sync),
) -> Result<Trained> {
    let key = training_key(scenario, cfg, job.method);
    let path = checkpoint::path(&scenario.checkpoints, &key, job.method, job.seed);
    let retrain = options.retrain && scenario.mode == Mode::Train;
    if path.exists() && !retrain {
        let c = Checkpoint::load(&path)?;
        if c.key != key || c.method != job.method || c.seed != job.seed {
            return Err(Error::BadCheckpoint {
                path,
                message: "it was trained with another configuration (hash collision?); retrain with --retrain".into(),
            });
        }
        (0..scenario.train.epochs).for_each(|_| on_epoch());
        return Ok(Trained {
            checkpoint: c,
            fresh: false,
        });
    }
    let progress = Progress::path(&path);
    let training = TrainingJob {
        scenario,
        cfg,
        job,
        progress: Some(progress.clone()),
    };
    let trained = train(&training, worlds, shards, options, on_epoch, say)?;
    trained.checkpoint.save(&path)?;
    // The final checkpoint holds everything the progress did.
    let _ = std::fs::remove_file(&progress);
    if let Some(dir) = path.parent() {
        // For people browsing checkpoints/: what this folder was trained with.
        let _ = std::fs::write(dir.join("training.txt"), &key);
    }
    Ok(trained)
}

/// The jobs whose trained policy has no checkpoint yet.
fn untrained<'j>(scenario: &Scenario, cfg: &MazeConfig, jobs: &'j [Job]) -> Vec<&'j Job> {
    jobs.iter()
        .filter(|j| {
            let key = training_key(scenario, cfg, j.method);
            !checkpoint::path(&scenario.checkpoints, &key, j.method, j.seed).exists()
        })
        .collect()
}

/// The scenario that trains what an evaluation-only one evaluates, for messages.
fn trainer(scenario: &Scenario) -> String {
    scenario.base.as_ref().map_or_else(
        || "the scenario that trains these policies".to_owned(),
        |b| b.display().to_string(),
    )
}

/// An evaluation-only scenario whose policies are not all trained: refuse under
/// `--no-train`, else say what will be trained and about how long it takes (one
/// epoch of a throwaway learner timed on this machine), then let the run train them
/// exactly as the base scenario would.
fn announce_training(
    scenario: &Scenario,
    cfg: &MazeConfig,
    worlds: &[World],
    missing: &[&Job],
    options: &RunOptions,
    workers: usize,
) -> Result<()> {
    let first = missing[0];
    let path = checkpoint::path(
        &scenario.checkpoints,
        &training_key(scenario, cfg, first.method),
        first.method,
        first.seed,
    );
    let names: Vec<String> = missing.iter().map(|j| j.label()).collect();
    if options.no_train {
        return Err(Error::MissingCheckpoint {
            path,
            hint: format!(
                "{} only evaluates trained policies and --no-train forbids training them; train them first with `amr run {}` (same seeds); missing: {}",
                scenario.source.display(),
                trainer(scenario),
                names.join(", ")
            ),
        });
    }
    if options.quiet {
        return Ok(());
    }
    let per_epoch = epoch_seconds(scenario, cfg, worlds)?;
    let epochs = scenario.train.epochs;
    let rounds = missing.len().div_ceil(workers.max(1));
    eprintln!(
        "{}: no trained policy for {} ({} of them, {epochs} epochs each); training them as `amr run {}` would, into {}: about {:.0} min ({per_epoch:.2} s per epoch measured now, {} job(s) at a time; later epochs run longer episodes). Use --no-train to refuse instead.",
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

/// Seconds of one training epoch of a fresh learner (AMR-PG, one thread) on this machine.
fn epoch_seconds(scenario: &Scenario, cfg: &MazeConfig, worlds: &[World]) -> Result<f64> {
    let mut probe = scenario.clone();
    probe.train.epochs = 1;
    let job = Job {
        method: Method::Amr,
        seed: scenario.seeds.start,
    };
    let training = TrainingJob {
        scenario: &probe,
        cfg,
        job: &job,
        progress: None,
    };
    let started = Instant::now();
    let options = RunOptions {
        quiet: true,
        ..RunOptions::default()
    };
    train(&training, worlds, 1, &options, &|| (), &|_| ())?;
    Ok(started.elapsed().as_secs_f64())
}

/// Trains (or loads), evaluates, reports and records the maze scenario.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    let started = Instant::now();
    let EnvConfig::Maze(cfg) = &scenario.env else {
        unreachable!("run_scenario dispatches on the environment");
    };
    let sets = MazeSets::new(cfg);
    let arch = architecture(scenario, cfg);
    let jobs = jobs(scenario);
    let (workers, shards) = super::thread_split(options.threads, jobs.len());
    let missing = untrained(scenario, cfg, &jobs);
    if scenario.mode == Mode::Evaluate && !missing.is_empty() {
        announce_training(
            scenario,
            cfg,
            &sets.train_worlds,
            &missing,
            options,
            workers,
        )?;
    }
    let bar = progress((jobs.len() * scenario.train.epochs) as u64, options.quiet);
    bar.set_message(format!("{}: {} jobs", scenario.name, jobs.len()));
    let tick = || bar.inc(1);
    let say = |line: String| match (options.quiet, bar.is_hidden()) {
        (true, _) => {}
        (false, true) => eprintln!("{line}"),
        (false, false) => bar.println(line),
    };
    let outcomes = run_jobs(&jobs, workers, |job| {
        let trained = obtain(
            scenario,
            cfg,
            &sets.train_worlds,
            job,
            options,
            shards,
            &tick,
            &say,
        )?;
        let wm = &trained.checkpoint.params[arch.memory_weights()];
        let sal = saliency(wm, arch.memory_inputs());
        let evaluate_all = |arch: &Architecture, params: &[f32]| -> Vec<_> {
            scenario
                .suites
                .iter()
                .map(|s| {
                    evaluate::evaluate(
                        scenario,
                        cfg,
                        s,
                        sets.get(s.mazes),
                        arch,
                        params,
                        scenario.record.episodes,
                        job.seed,
                    )
                })
                .collect()
        };
        let suites = evaluate_all(&arch, &trained.checkpoint.params);
        let p = &scenario.prune;
        let pruned = if p.enabled && p.methods.contains(&job.method) {
            let mut kept = match p.keep {
                PruneKeep::Salient => kept_dimensions(&sal, scenario.analysis.saliency_cutoff),
                PruneKeep::Nonzero => (0..sal.len()).filter(|&i| sal[i] > 0.0).collect(),
            };
            if kept.is_empty() {
                // Every row of W_m is zero: keep one (it outputs 0, so nothing changes);
                // the layers need a width.
                kept.push(0);
            }
            let r = reduce::reduce(
                scenario,
                cfg,
                &sets.train_worlds,
                job,
                &trained.checkpoint,
                &kept,
                shards,
                options,
            )?;
            let small = &r.pruned;
            let small_saliency = |params: &[f32]| {
                saliency(
                    &params[small.arch.memory_weights()],
                    small.arch.memory_inputs(),
                )
            };
            let tuned = r.tuned.map(|c| TunedOutcome {
                saliency: small_saliency(&c.params),
                suites: evaluate_all(&small.arch, &c.params),
                checkpoint: c,
            });
            Some(PrunedOutcome::new(
                kept,
                small_saliency(&small.params),
                (Footprint::of(&arch), Footprint::of(&small.arch)),
                &suites,
                evaluate_all(&small.arch, &small.params),
                r.path,
                tuned,
            ))
        } else {
            None
        };
        Ok(JobOutcome {
            job: *job,
            effective_dims: effective_dimension(&sal, scenario.analysis.saliency_cutoff),
            saliency: sal,
            trained,
            suites,
            pruned,
        })
    })?;
    bar.finish_and_clear();
    if let Some(signal) = options.stop.requested() {
        // Every job finished training first: the next run loads them all.
        return Err(Error::Interrupted {
            signal,
            saved: vec![format!(
                "every job's trained policy, in {}",
                scenario.checkpoints.display()
            )],
            resume: options.command.clone(),
        });
    }

    let results = outcomes.iter().map(JobOutcome::seed_result).collect();
    let verdicts = report::verdicts(scenario, &arch, &outcomes);
    let mut table = report::table(scenario, &outcomes);
    table += &report::pruned_table(scenario, &outcomes);
    let elapsed = started.elapsed();
    let summary_md = report::markdown(scenario, &table, &verdicts, &outcomes, elapsed);
    let train_seconds = outcomes
        .iter()
        .map(|o| o.trained.checkpoint.train_seconds)
        .sum();
    super::summary::finish(
        started,
        train_seconds,
        results,
        verdicts,
        std::slice::from_ref(&table),
        options.quiet,
        options.silent,
        |r| record::record(scenario, cfg, &sets, &arch, &outcomes, r, &summary_md),
    )
}
