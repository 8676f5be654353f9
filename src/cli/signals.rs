//! The process's signals: SIGINT and SIGTERM ask every training job to stop after its
//! current epoch (it saves its progress); a second one exits at once. Exit codes follow
//! the shell's `128 + signal`.

use crate::train::StopFlag;
use std::sync::atomic::{AtomicI32, Ordering};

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

/// Routes SIGINT and SIGTERM to the flag [`stop_flag`] hands out.
pub fn install_handlers() {
    let handler = on_signal as extern "C" fn(i32) as usize;
    unsafe {
        signal(SIGINT, handler);
        signal(SIGTERM, handler);
    }
}

/// The flag the signal handlers set, for the jobs to watch.
pub fn stop_flag() -> StopFlag {
    StopFlag::watching(&SIGNALLED)
}

/// Lets a closed pipe end the process quietly, as it does any Unix tool (`amr results
/// FILE | head`): Rust programs start with SIGPIPE ignored, so printing would panic.
pub fn default_sigpipe() {
    unsafe {
        signal(SIGPIPE, DEFAULT_ACTION);
    }
}

/// The exit code of a run stopped by `signum`: 130 for SIGINT, 143 for SIGTERM.
pub fn exit_code(signum: i32) -> u8 {
    (128 + signum.clamp(1, 127)) as u8
}
