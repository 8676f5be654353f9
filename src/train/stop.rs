//! Stopping a run cleanly: every training job checks a [`StopFlag`] after each epoch
//! and, once it is set, saves its progress and stops. Who sets it (a signal handler,
//! a test, an embedding program) is not this module's business.

use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Arc;

/// The number a stop request carries when nobody names a signal: SIGINT's.
const SIGINT: i32 = 2;

/// Whether a run should stop, and why (a signal number; 0: not asked).
#[derive(Clone, Debug)]
pub struct StopFlag(Source);

#[derive(Clone, Debug)]
enum Source {
    /// A flag of its own, set through [`StopFlag::request`].
    Own(Arc<AtomicI32>),
    /// A process-wide value set elsewhere (the CLI's signal handler).
    Watch(&'static AtomicI32),
}

impl Default for StopFlag {
    /// A flag nobody else holds: never set unless [`StopFlag::request`] is called.
    fn default() -> Self {
        StopFlag::manual()
    }
}

impl StopFlag {
    /// A flag of its own; [`StopFlag::request`] sets it.
    pub fn manual() -> Self {
        StopFlag(Source::Own(Arc::new(AtomicI32::new(0))))
    }

    /// A flag that reads `value` (a signal number, 0 while none arrived): how the
    /// command line hands its signal handler's state to the jobs.
    pub fn watching(value: &'static AtomicI32) -> Self {
        StopFlag(Source::Watch(value))
    }

    /// Asks the run to stop as if by `SIGINT`.
    pub fn request(&self) {
        self.cell().store(SIGINT, Ordering::SeqCst);
    }

    /// The signal number that asked to stop, if any.
    pub fn requested(&self) -> Option<i32> {
        let v = self.cell().load(Ordering::SeqCst);
        (v != 0).then_some(v)
    }

    fn cell(&self) -> &AtomicI32 {
        match &self.0 {
            Source::Own(f) => f,
            Source::Watch(v) => v,
        }
    }
}
