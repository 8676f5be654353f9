//! Stopping a run cleanly: SIGINT and SIGTERM set a flag that every training job checks
//! after each epoch (it then saves its progress); a second signal exits at once.

use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Arc;

/// The signal that asked the process to stop (0: none yet).
static SIGNALLED: AtomicI32 = AtomicI32::new(0);

const SIGINT: i32 = 2;
const SIGPIPE: i32 = 13;
const SIGTERM: i32 = 15;
/// `SIG_DFL`: the signal's default action.
const DEFAULT_ACTION: usize = 0;

extern "C" {
    // From the C library std already links: the two calls the handler needs, without
    // another dependency for them.
    fn signal(signum: i32, handler: usize) -> usize;
    fn _exit(status: i32) -> !;
}

extern "C" fn on_signal(signum: i32) {
    // Only async-signal-safe work here: an atomic swap, and `_exit` on the second signal.
    if SIGNALLED.swap(signum, Ordering::SeqCst) != 0 {
        unsafe { _exit(128 + signum) }
    }
}

/// Routes SIGINT and SIGTERM to [`StopFlag::signals`] (the CLI calls this once).
pub fn install_signal_handlers() {
    let handler = on_signal as extern "C" fn(i32) as usize;
    unsafe {
        signal(SIGINT, handler);
        signal(SIGTERM, handler);
    }
}

/// Lets a closed pipe end the process quietly, as it does any Unix tool (`amr results
/// FILE | head`): Rust programs start with SIGPIPE ignored, so printing would panic.
pub fn default_sigpipe() {
    unsafe {
        signal(SIGPIPE, DEFAULT_ACTION);
    }
}

/// Whether a run should stop, and why: set by a signal, or by whoever holds the flag.
#[derive(Clone, Debug, Default)]
pub enum StopFlag {
    /// Never set (except by a signal if handlers are installed: see [`StopFlag::signals`]).
    #[default]
    Signals,
    /// Set by its holder (tests, or a caller embedding runs).
    Manual(Arc<AtomicI32>),
}

impl StopFlag {
    /// The process's signals.
    pub fn signals() -> Self {
        StopFlag::Signals
    }

    /// A flag of its own; [`StopFlag::request`] sets it.
    pub fn manual() -> Self {
        StopFlag::Manual(Arc::new(AtomicI32::new(0)))
    }

    /// Asks the run to stop as if by `SIGINT`.
    pub fn request(&self) {
        match self {
            StopFlag::Signals => SIGNALLED.store(SIGINT, Ordering::SeqCst),
            StopFlag::Manual(f) => f.store(SIGINT, Ordering::SeqCst),
        }
    }

    /// The signal number that asked to stop, if any.
    pub fn requested(&self) -> Option<i32> {
        let v = match self {
            StopFlag::Signals => SIGNALLED.load(Ordering::SeqCst),
            StopFlag::Manual(f) => f.load(Ordering::SeqCst),
        };
        (v != 0).then_some(v)
    }
}

/// `SIGINT` or `SIGTERM`.
pub fn name(signum: i32) -> &'static str {
    if signum == SIGTERM {
        "SIGTERM"
    } else {
        "SIGINT"
    }
}

/// The exit code of a run stopped by `signum`: 130 for SIGINT, 143 for SIGTERM.
pub fn exit_code(signum: i32) -> u8 {
    (128 + signum) as u8
}
