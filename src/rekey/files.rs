//! Checkpoints saved before the canonical training key (format 3): found under the
//! key their folder was named by then and moved to the canonical folder, holding the
//! canonical key and nothing else changed (parameters, curves, snapshots, progress
//! bit for bit). `amr rekey` does it for a scenario's (or a sweep's) jobs.

use crate::error::{Error, Result};
use crate::scenario::Method;
use crate::train::checkpoint::{self, Checkpoint, Progress};
use std::path::{Path, PathBuf};

/// One file moved from its legacy folder to its canonical one.
#[derive(Clone, Debug, PartialEq)]
pub struct Moved {
    /// Where it was.
    pub from: PathBuf,
    /// Where it is now.
    pub to: PathBuf,
}

/// Moves the job `(method, seed)`'s checkpoint, progress and reduced networks saved
/// under `legacy` in `dir` to `canonical`'s folder. Files already under the canonical
/// key win: nothing is overwritten; a file whose stored key is not `legacy` (a hash
/// collision, or someone's edit) stays where it is.
pub fn rekey(
    dir: &Path,
    legacy: &str,
    canonical: &str,
    method: Method,
    seed: u64,
) -> Result<Vec<Moved>> {
    let mut moved = Vec::new();
    if legacy == canonical {
        return Ok(moved);
    }
    let (old, new) = (
        checkpoint::path(dir, legacy, method, seed),
        checkpoint::path(dir, canonical, method, seed),
    );
    if old.exists() && !new.exists() {
        let mut c = Checkpoint::load(&old)?;
        if c.key == legacy && c.method == method && c.seed == seed {
            c.key = canonical.to_owned();
            c.save(&new)?;
            remove(&old)?;
            moved.push(Moved {
                from: old.clone(),
                to: new.clone(),
            });
        }
    }
    let (old_progress, new_progress) = (Progress::path(&old), Progress::path(&new));
    if old_progress.exists() && !new_progress.exists() && !new.exists() {
        let mut p = Progress::load(&old_progress)?;
        let c = &p.checkpoint;
        if c.key == legacy && c.method == method && c.seed == seed {
            p.checkpoint.key = canonical.to_owned();
            p.save(&new_progress)?;
            remove(&old_progress)?;
            moved.push(Moved {
                from: old_progress,
                to: new_progress,
            });
        }
    }
    moved.extend(rekey_pruned(dir, legacy, canonical, method, seed)?);
    if !moved.is_empty() {
        let folder = new.parent().expect("a checkpoint path has a folder");
        // For people browsing checkpoints/: what this folder was trained with.
        let text = folder.join("training.txt");
        std::fs::write(&text, canonical).map_err(|source| Error::Write { path: text, source })?;
        remove_if_done(old.parent().expect("a checkpoint path has a folder"));
    }
    Ok(moved)
}

/// The job's reduced networks: their key is the training key followed by the
/// reduction, so the reduction carries over and names the new file.
fn rekey_pruned(
    dir: &Path,
    legacy: &str,
    canonical: &str,
    method: Method,
    seed: u64,
) -> Result<Vec<Moved>> {
    let folder = checkpoint::path(dir, legacy, method, seed).with_file_name("pruned");
    let prefix = format!("{}-seed{seed}-", method.key());
    let Ok(entries) = std::fs::read_dir(&folder) else {
        return Ok(Vec::new());
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|e| e == "ckpt")
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(&prefix))
        })
        .collect();
    files.sort();
    let mut moved = Vec::new();
    for old in files {
        let mut c = Checkpoint::load(&old)?;
        let Some(reduction) = c.key.strip_prefix(legacy) else {
            continue;
        };
        let key = format!("{canonical}{reduction}");
        let new = checkpoint::pruned_path(dir, canonical, method, seed, &key);
        if new.exists() {
            continue;
        }
        c.key = key;
        c.save(&new)?;
        remove(&old)?;
        moved.push(Moved { from: old, to: new });
    }
    Ok(moved)
}

fn remove(path: &Path) -> Result<()> {
    std::fs::remove_file(path).map_err(|source| Error::Write {
        path: path.to_owned(),
        source,
    })
}

/// Removes a legacy folder that holds nothing but its `training.txt` (and an empty
/// `pruned/`); anything else in it stays.
fn remove_if_done(folder: &Path) {
    let _ = std::fs::remove_dir(folder.join("pruned"));
    let only_text = std::fs::read_dir(folder).is_ok_and(|entries| {
        entries
            .filter_map(|e| e.ok())
            .all(|e| e.file_name() == "training.txt")
    });
    if only_text {
        let _ = std::fs::remove_file(folder.join("training.txt"));
        let _ = std::fs::remove_dir(folder);
    }
}
