//! Nothing silently wrong: a checkpoint, a progress file or a sweep shard that is not
//! what was written (one byte flipped anywhere) is refused, naming the file.

use crate::common::TempDir;
use amr::kinds::run_scenario;
use amr::run::RunOptions;
use amr::scenario::{self, Scenario, Seeds};
use amr::train::checkpoint::{Checkpoint, Progress};
use amr::train::StopFlag;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A small grid scenario that keeps its checkpoints (and progress every 3 epochs).
fn kept_grid(dir: &Path) -> Scenario {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/grid.toml");
    let mut s = scenario::load(&shipped).unwrap();
    s.seeds = Seeds { start: 0, count: 1 };
    s.train.epochs = 9;
    s.train.methods = vec![amr::scenario::Method::Amr];
    s.train.save_checkpoints = true;
    s.train.checkpoint_every = 3;
    s.checkpoints = dir.join("checkpoints");
    s.record.path = dir.join("run.rrd");
    s
}

/// The one file named `name` one folder below `dir` (a checkpoint folder).
fn the_file(dir: &Path, name: &str) -> PathBuf {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .map(|d| d.join(name))
        .filter(|p| p.exists())
        .collect();
    assert_eq!(found.len(), 1, "{found:?}");
    found.pop().unwrap()
}

/// Flips each byte of `path` in turn (all of them, for these small files) and checks
/// that `load` refuses every altered copy with an error that names the file; then
/// that the untouched file still loads.
fn every_flip_is_refused<T>(path: &Path, load: impl Fn(&Path) -> amr::Result<T>) {
    let good = std::fs::read(path).unwrap();
    let copy = path.with_extension("flipped");
    for i in 0..good.len() {
        let mut bad = good.clone();
        bad[i] ^= 0x10;
        std::fs::write(&copy, &bad).unwrap();
        match load(&copy) {
            Ok(_) => panic!(
                "{}: byte {i} of {} flipped, and it loaded",
                path.display(),
                good.len()
            ),
            Err(e) => {
                let m = e.to_string();
                assert!(
                    m.contains("flipped"),
                    "byte {i}: the message names the file: {m}"
                );
            }
        }
    }
    std::fs::remove_file(&copy).unwrap();
    assert!(load(path).is_ok());
}

#[test]
fn a_flipped_byte_anywhere_in_a_checkpoint_or_progress_file_is_refused() {
    let dir = TempDir::new("integrity");
    let s = kept_grid(dir.path());
    // A progress file: the run stopped after its first epoch.
    let stop = StopFlag::manual();
    stop.request();
    let options = RunOptions {
        quiet: true,
        stop,
        ..Default::default()
    };
    assert!(run_scenario(&s, &options).is_err());
    let progress = the_file(&s.checkpoints, "amr-seed0.progress");
    every_flip_is_refused(&progress, Progress::load);
    // The finished checkpoint.
    let options = RunOptions {
        quiet: true,
        ..Default::default()
    };
    run_scenario(&s, &options).unwrap();
    let ckpt = the_file(&s.checkpoints, "amr-seed0.ckpt");
    every_flip_is_refused(&ckpt, Checkpoint::load);
    let m = Checkpoint::load(&ckpt.with_extension("none"))
        .unwrap_err()
        .to_string();
    assert!(m.contains("none"), "{m}");
}

/// A format-1 file (the same layout without the checksum) still loads, to the same
/// checkpoint.
#[test]
fn a_checkpoint_of_the_format_before_checksums_still_loads() {
    let dir = TempDir::new("integrity-v1");
    let s = kept_grid(dir.path());
    let options = RunOptions {
        quiet: true,
        ..Default::default()
    };
    run_scenario(&s, &options).unwrap();
    let ckpt = the_file(&s.checkpoints, "amr-seed0.ckpt");
    let v2 = std::fs::read(&ckpt).unwrap();
    let mut v1 = v2[..v2.len() - 4].to_vec();
    v1[8..12].copy_from_slice(&1u32.to_le_bytes());
    let old = dir.path().join("old.ckpt");
    std::fs::write(&old, &v1).unwrap();
    assert_eq!(
        Checkpoint::load(&old).unwrap(),
        Checkpoint::load(&ckpt).unwrap()
    );
    // Any other version is refused by name.
    v1[8..12].copy_from_slice(&7u32.to_le_bytes());
    std::fs::write(&old, &v1).unwrap();
    let m = Checkpoint::load(&old).unwrap_err().to_string();
    assert!(
        m.contains("old.ckpt") && m.contains("format version 7"),
        "{m}"
    );
}

/// From the command line: `amr run` over a saved policy with one byte flipped in
/// the middle of its parameters stops with exit code 2, names the file, and writes
/// no recording.
#[test]
fn the_binary_refuses_an_altered_checkpoint_and_writes_nothing() {
    let dir = TempDir::new("integrity-cli");
    let d = dir.path();
    std::fs::write(
        d.join("kept.toml"),
        "name = \"kept\"\ndescription = \"d\"\ncheckpoints = \"ck\"\n[grid]\n[train]\nepochs = 5\nrollouts = 8\nsave_checkpoints = true\n",
    )
    .unwrap();
    let amr = |out: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_amr"))
            .args(["run", "kept.toml", "--quiet", "--out", out])
            .current_dir(d)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    assert_eq!(amr("first.rrd").0, Some(0));
    let ckpt = the_file(&d.join("ck"), "amr-seed0.ckpt");
    let mut bytes = std::fs::read(&ckpt).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 1;
    std::fs::write(&ckpt, bytes).unwrap();
    let (code, err) = amr("second.rrd");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("amr-seed0.ckpt") && err.contains("checksum"),
        "{err}"
    );
    assert!(err.contains("--retrain"), "{err}");
    assert!(!d.join("second.rrd").exists());
}
