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
        verbosity: amr::run::Verbosity::Quiet,
        stop,
        ..Default::default()
    };
    assert!(run_scenario(&s, &options).is_err());
    let progress = the_file(&s.checkpoints, "amr-seed0.progress");
    every_flip_is_refused(&progress, Progress::load);
    // The finished checkpoint.
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Quiet,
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
        verbosity: amr::run::Verbosity::Quiet,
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

/// The final checkpoint of `dir`'s one job without its last 12 bytes (the training
/// seconds and the checksum over them).
fn policy_bytes(dir: &Path) -> Vec<u8> {
    let b = std::fs::read(the_file(dir, "amr-seed0.ckpt")).unwrap();
    b[..b.len() - 12].to_vec()
}

/// No temporary file of a failed write is left in `dir`'s checkpoint folders.
fn no_partial_files(dir: &Path) {
    for sub in std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()) {
        for f in std::fs::read_dir(sub.path())
            .unwrap()
            .filter_map(|e| e.ok())
        {
            let name = f.file_name().to_string_lossy().into_owned();
            assert!(!name.contains(".partial-"), "left behind: {name}");
        }
    }
}

/// A full disk while a progress file, then the final checkpoint, is written: each
/// failed write stops the run with a message naming the file, leaves the previous
/// progress as it was, and the same run afterwards resumes to exactly the policy of
/// a run that never failed.
#[test]
fn a_failed_progress_or_checkpoint_write_leaves_the_previous_file_and_the_run_resumes() {
    let dir = TempDir::new("faults");
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Quiet,
        ..Default::default()
    };
    let mut whole = kept_grid(dir.path());
    whole.checkpoints = dir.path().join("whole");
    let reference = run_scenario(&whole, &options).unwrap();
    let s = kept_grid(dir.path());
    // Progress at epochs 3 and 6, then the checkpoint: the second progress write fails.
    amr::store::fail_nth_write_under(&s.checkpoints, 2);
    let e = run_scenario(&s, &options).unwrap_err().to_string();
    assert!(
        e.contains("amr-seed0.progress") && e.contains("no space left"),
        "{e}"
    );
    let progress = the_file(&s.checkpoints, "amr-seed0.progress");
    assert_eq!(
        Progress::load(&progress).unwrap().epoch,
        3,
        "the previous progress"
    );
    no_partial_files(&s.checkpoints);
    // Resumed at 3: progress at 6, then the final checkpoint, which fails.
    amr::store::fail_nth_write_under(&s.checkpoints, 2);
    let e = run_scenario(&s, &options).unwrap_err().to_string();
    assert!(
        e.contains("amr-seed0.ckpt") && e.contains("no space left"),
        "{e}"
    );
    assert_eq!(Progress::load(&progress).unwrap().epoch, 6);
    assert!(!progress.with_extension("ckpt").exists());
    no_partial_files(&s.checkpoints);
    // Nothing fails now: resumed at 6, finished, the same policy and results.
    let done = run_scenario(&s, &options).unwrap();
    assert_eq!(done.results, reference.results);
    assert_eq!(
        policy_bytes(&s.checkpoints),
        policy_bytes(&whole.checkpoints)
    );
    assert!(!progress.exists(), "the finished job's progress is removed");
}

/// A recording that cannot be written fails the run, leaves no recording under
/// either name, and keeps the trained checkpoints: the run again only records.
#[test]
fn a_run_whose_recording_cannot_be_written_keeps_its_checkpoints() {
    let dir = TempDir::new("faults-recording");
    let s = kept_grid(dir.path());
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Quiet,
        ..Default::default()
    };
    amr::store::fail_nth_write_under(&s.record.path, 1);
    let e = run_scenario(&s, &options).unwrap_err();
    assert!(matches!(e, amr::Error::Recording(_)), "{e}");
    assert!(!s.record.path.exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("rrd"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let ckpt = the_file(&s.checkpoints, "amr-seed0.ckpt");
    let trained = std::fs::read(&ckpt).unwrap();
    let again = run_scenario(&s, &options).unwrap();
    assert!(s.record.path.exists());
    assert_eq!(
        std::fs::read(&ckpt).unwrap(),
        trained,
        "loaded, not trained again"
    );
    assert_eq!(again.results.len(), 1);
}

/// A shard whose checksum cannot be written is removed with the error, so the job
/// counts as not run; running it again makes both.
#[test]
fn a_shard_whose_checksum_cannot_be_written_is_run_again() {
    let dir = TempDir::new("faults-shard");
    let d = dir.path();
    std::fs::write(
        d.join("base.toml"),
        "name = \"b\"\ndescription = \"d\"\n[grid]\n[train]\nepochs = 4\nrollouts = 8\n",
    )
    .unwrap();
    std::fs::write(
        d.join("s.toml"),
        "base = \"base.toml\"\nname = \"s\"\ndescription = \"d\"\n[sweep]\naxes = { \"train.lambda\" = [0.1] }\n",
    )
    .unwrap();
    let sweep = amr::sweep::load(&d.join("s.toml")).unwrap();
    let out = d.join("out");
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        ..Default::default()
    };
    // Under jobs/: the shard's own rename, then its checksum.
    amr::store::fail_nth_write_under(&out.join("jobs"), 2);
    let e = amr::sweep::run_job(&sweep, 0, &out, &options)
        .unwrap_err()
        .to_string();
    assert!(e.contains(".crc32") && e.contains("no space left"), "{e}");
    let shard = amr::sweep::shard_path(&sweep, &out, &sweep.jobs()[0]);
    assert!(!shard.exists(), "the shard without its checksum is removed");
    amr::sweep::run_job(&sweep, 0, &out, &options).unwrap();
    assert!(shard.exists());
    amr::sweep::run_job(&sweep, 1, &out, &options).unwrap();
    amr::sweep::collect(&sweep, &out).unwrap();
}

/// The binary under a full disk: the first write fails, it exits with 1 (the work
/// failed, not the input) naming the file and writes no recording; the same command
/// afterwards succeeds.
#[test]
fn the_binary_stops_non_zero_on_a_failed_write_and_the_same_command_then_runs() {
    let dir = TempDir::new("faults-cli");
    let d = dir.path();
    std::fs::write(
        d.join("kept.toml"),
        "name = \"kept\"\ndescription = \"d\"\ncheckpoints = \"ck\"\n[grid]\n[train]\nepochs = 5\nrollouts = 8\nsave_checkpoints = true\n",
    )
    .unwrap();
    let amr = |fail: Option<&str>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_amr"));
        c.args([
            "run",
            "kept.toml",
            "--quiet",
            "--threads",
            "1",
            "--out",
            "r.rrd",
        ])
        .current_dir(d);
        if let Some(n) = fail {
            c.env("AMR_FAIL_WRITE_AT", n);
        }
        let o = c.output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = amr(Some("1"));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("pg-seed0.ckpt") && err.contains("no space left"),
        "{err}"
    );
    assert!(!d.join("r.rrd").exists());
    let (code, err) = amr(None);
    assert_eq!(code, Some(0), "{err}");
    assert!(d.join("r.rrd").exists());
}
