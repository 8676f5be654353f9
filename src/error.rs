//! The crate's error type: every message names what was wrong and with what value.

use std::fmt;
use std::path::PathBuf;

/// Everything that can go wrong in a run, with enough context to act on.
#[derive(Debug)]
pub enum Error {
    /// A scenario file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A scenario file is not valid TOML or does not fit the schema.
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (names the key and, for enums, the allowed values).
        message: String,
    },
    /// A key has a value outside its allowed range.
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key, e.g. `train.learning_rate`.
        key: String,
        /// What is allowed, and what was given.
        message: String,
    },
    /// A command-line option is out of range.
    Usage(String),
    /// Training produced NaN or infinity.
    NonFinite {
        /// Which run.
        job: String,
        /// Epoch at which it was detected.
        epoch: usize,
        /// Which quantity.
        what: String,
    },
    /// An evaluation-only scenario found no trained policy.
    MissingCheckpoint {
        /// Where it looked.
        path: PathBuf,
        /// What to run first.
        hint: String,
    },
    /// A checkpoint file exists but cannot be used.
    BadCheckpoint {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A file could not be written (a full disk, a folder turned read-only); the
    /// previous file, if there was one, is as it was.
    Write {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// Writing or reading a recording failed.
    Recording(String),
    /// A signal stopped the run; what was saved to resume from.
    Interrupted {
        /// The signal number (2: SIGINT, 15: SIGTERM).
        signal: i32,
        /// One line per job that saved its progress (empty when nothing could be saved).
        saved: Vec<String>,
        /// The command that continues the run.
        resume: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io { path, source } => write!(f, "{}: cannot read: {source}", path.display()),
            Error::Parse { path, message } => write!(f, "{}: {}", path.display(), message.trim_end()),
            Error::Invalid { path, key, message } => {
                write!(f, "{}: key `{key}`: {message}", path.display())
            }
            Error::Usage(m) => write!(f, "{m}"),
            Error::NonFinite { job, epoch, what } => write!(
                f,
                "{job}: non-finite {what} at epoch {epoch}; training stopped (try a smaller learning rate)"
            ),
            Error::MissingCheckpoint { path, hint } => {
                write!(f, "no trained policy at {}: {hint}", path.display())
            }
            Error::BadCheckpoint { path, message } => {
                write!(f, "{}: unusable checkpoint: {message}", path.display())
            }
            Error::Write { path, source } => write!(
                f,
                "{}: cannot write: {source}; the previous file, if any, is as it was, and the same command continues once there is room",
                path.display()
            ),
            Error::Recording(m) => write!(f, "recording: {m}"),
            Error::Interrupted {
                signal,
                saved,
                resume,
            } => {
                // SIGTERM is 15; anything else that stops a run is reported as SIGINT.
                let name = if *signal == 15 { "SIGTERM" } else { "SIGINT" };
                write!(f, "interrupted by {name}")?;
                if saved.is_empty() {
                    write!(f, "; nothing to resume from (no job had saved progress)")?;
                } else {
                    write!(f, "; progress saved:")?;
                    for s in saved {
                        write!(f, "\n  {s}")?;
                    }
                }
                write!(f, "\nresume with: {resume}")
            }
        }
    }
}

impl std::error::Error for Error {}

/// Shorthand used across the crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Wraps any rerun error.
    pub fn recording(e: impl fmt::Display) -> Self {
        Error::Recording(e.to_string())
    }
}
