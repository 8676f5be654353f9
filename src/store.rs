//! Writing the files the crate reads back (checkpoints, progress, shards' checksums,
//! recordings): to a temporary file named after this process, synced, then renamed
//! over the target, so that a failed write leaves the previous file as it was.
//!
//! Every such write passes [`check`] first, the seam through which a fault can be
//! injected: a test asks for the N-th write below a folder to fail
//! ([`fail_nth_write_under`]), and the binary does the same for every write when the
//! environment variable `AMR_FAIL_WRITE_AT=N` is set (what its tests use).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A write that is to fail: the `countdown`-th write below `under` (any path if `None`).
struct Fault {
    under: Option<PathBuf>,
    countdown: usize,
}

static FAULTS: Mutex<Vec<Fault>> = Mutex::new(Vec::new());
static FROM_ENV: std::sync::Once = std::sync::Once::new();

/// Makes the `n`-th write (1 for the next) of a file below `dir` fail as a full disk
/// would. Writes elsewhere are not counted, so tests in their own folders do not
/// disturb each other.
pub fn fail_nth_write_under(dir: &Path, n: usize) {
    let mut faults = FAULTS.lock().expect("no writer panicked holding the lock");
    faults.push(Fault {
        under: Some(dir.to_owned()),
        countdown: n.max(1),
    });
}

/// The fault seam: an error if this write of `path` is one asked to fail.
pub fn check(path: &Path) -> std::io::Result<()> {
    FROM_ENV.call_once(|| {
        if let Some(n) = std::env::var("AMR_FAIL_WRITE_AT")
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
        {
            FAULTS
                .lock()
                .expect("no writer panicked holding the lock")
                .push(Fault {
                    under: None,
                    countdown: n.max(1),
                });
        }
    });
    let mut faults = FAULTS.lock().expect("no writer panicked holding the lock");
    let hit = faults.iter_mut().position(|f| {
        let counts = f.under.as_deref().is_none_or(|d| path.starts_with(d));
        if counts {
            f.countdown -= 1;
        }
        counts && f.countdown == 0
    });
    match hit {
        Some(i) => {
            faults.remove(i);
            Err(std::io::Error::new(
                std::io::ErrorKind::StorageFull,
                "no space left on device (an injected fault)",
            ))
        }
        None => Ok(()),
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename; on an error the
/// previous `path` is untouched and the temporary file is removed.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".partial-{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let written = check(path).and_then(|()| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}
