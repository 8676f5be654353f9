//! The epoch loop every scenario and every learner shares: Algorithm 1's `repeat ...
//! until the epoch budget is spent`, with the scenario's bookkeeping (curves, snapshots, progress)
//! kept outside it in an [`Observer`].

use super::learner::{EpochStats, Learner};
use super::stop::StopFlag;
use crate::env::Env;
use crate::error::{Error, Result};
use crate::linalg::Real;
use crate::policy::ActionHead;
use rand::Rng;
use std::ops::Range;

/// What a scenario watches while a learner trains.
pub trait Observer<E, R: Real, H: ActionHead> {
    /// Before epoch `epoch`: the place to prepare its batch (the maze draws new start
    /// poses from the job's `rng` here, and chooses which rollouts to trace).
    fn before_epoch(&mut self, _epoch: usize, _env: &mut E, _rng: &mut impl Rng) {}

    /// After epoch `epoch`, with what it did, the updated learner and the batch as the
    /// epoch left it.
    fn after_epoch(
        &mut self,
        epoch: usize,
        stats: &EpochStats,
        learner: &impl Learner<R, H>,
        env: &mut E,
    );
}

/// How [`fit`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fitted {
    /// Every epoch of the range ran.
    Done,
    /// A stop was requested (by `signal`): the epochs before `next` ran.
    Stopped {
        /// The first epoch that did not run.
        next: usize,
        /// The signal number that asked to stop.
        signal: i32,
    },
}

/// Runs the epochs `epochs` of any learner (Algorithm 1 for REINFORCE) for the job named `job`, every random draw
/// from `rng`, checking `stop` after each. Fails with [`Error::NonFinite`] as soon as
/// the gradient or the parameters stop being finite.
pub fn fit<L, E, R, H, G, O>(
    learner: &mut L,
    env: &mut E,
    rng: &mut G,
    epochs: Range<usize>,
    job: &str,
    observer: &mut O,
    stop: &StopFlag,
) -> Result<Fitted>
where
    L: Learner<R, H>,
    E: Env<Action = H::Action>,
    R: Real,
    H: ActionHead,
    G: Rng,
    O: Observer<E, R, H>,
{
    for epoch in epochs {
        observer.before_epoch(epoch, env, rng);
        let stats = learner.epoch(env, rng).map_err(|what| Error::NonFinite {
            job: job.to_owned(),
            epoch,
            what: what.to_string(),
        })?;
        observer.after_epoch(epoch, &stats, learner, env);
        if let Some(signal) = stop.requested() {
            return Ok(Fitted::Stopped {
                next: epoch + 1,
                signal,
            });
        }
    }
    Ok(Fitted::Done)
}
