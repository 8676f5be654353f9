//! Parsers that never panic: random and mutated inputs for the scenario parser and
//! validator, the checkpoint and progress readers, the results CSV reader and the
//! recording reader behind `amr results`. Every input must give `Ok` or a typed error
//! whose message names the file; a panic fails the test with the input that caused it.
//! `AMR_FUZZ_CASES=N` runs N cases per reader instead of the default (a long soak).

use crate::common::TempDir;
use amr::scenario;
use amr::train::checkpoint::{Checkpoint, Progress};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

fn cases(default: usize) -> usize {
    std::env::var("AMR_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One random edit of `bytes`: flip bits, cut, duplicate or splice in random bytes,
/// or overwrite a run with a number a parser might choke on.
fn mutate(bytes: &[u8], rng: &mut StdRng) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let edits = rng.random_range(1..4);
    for _ in 0..edits {
        let at = if b.is_empty() {
            0
        } else {
            rng.random_range(0..b.len())
        };
        match rng.random_range(0..6) {
            0 if !b.is_empty() => b[at] ^= 1 << rng.random_range(0..8),
            1 => b.truncate(at),
            2 => {
                let end = (at + rng.random_range(0..64)).min(b.len());
                let piece = b[at..end].to_vec();
                b.splice(at..at, piece);
            }
            3 => {
                let junk: Vec<u8> = (0..rng.random_range(1..16)).map(|_| rng.random()).collect();
                b.splice(at..at, junk);
            }
            4 => {
                let n = [
                    "0",
                    "-1",
                    "1e400",
                    "nan",
                    "-inf",
                    "18446744073709551615",
                    "-9223372036854775808",
                    "[]",
                    "{}",
                    "\"\"",
                    "[1e308, -1e308]",
                ][rng.random_range(0..11)];
                let end = (at + rng.random_range(0..8)).min(b.len());
                b.splice(at..end, n.bytes());
            }
            _ if !b.is_empty() => {
                let end = (at + rng.random_range(0..32)).min(b.len());
                b.drain(at..end);
            }
            _ => {}
        }
    }
    b
}

/// Runs `read` on every case, failing on a panic with the case that caused it; an
/// error must name `path`.
fn never_panics<T>(
    what: &str,
    path: &Path,
    inputs: impl Iterator<Item = Vec<u8>>,
    read: impl Fn(&Path) -> amr::Result<T>,
) -> (usize, usize) {
    let (mut ok, mut refused) = (0, 0);
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    for (i, bytes) in inputs.enumerate() {
        std::fs::write(path, &bytes).unwrap();
        match catch_unwind(AssertUnwindSafe(|| read(path))) {
            Ok(Ok(_)) => ok += 1,
            Ok(Err(e)) => {
                let m = e.to_string();
                assert!(
                    m.contains(&name),
                    "{what}, case {i}: the error does not name the file: {m}"
                );
                refused += 1;
            }
            Err(_) => {
                let keep = path.with_extension(format!("panic-{i}"));
                std::fs::write(&keep, &bytes).unwrap();
                panic!(
                    "{what}, case {i}: a panic (input kept in {})",
                    keep.display()
                );
            }
        }
    }
    (ok, refused)
}

#[test]
fn the_scenario_parser_and_validator_never_panic() {
    let dir = TempDir::new("fuzz-scenario");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let texts: Vec<Vec<u8>> = [
        "grid.toml",
        "maze.toml",
        "maze-quick.toml",
        "maze-widened-starts.toml",
    ]
    .iter()
    .map(|f| std::fs::read(shipped.join(f)).unwrap())
    .collect();
    let mut rng = StdRng::seed_from_u64(1);
    let n = cases(1500);
    let inputs = (0..n).map(|_| {
        let base = &texts[rng.random_range(0..texts.len())];
        mutate(base, &mut rng)
    });
    let path = dir.path().join("fuzzed.toml");
    // The base files of the mutated ones sit beside them.
    for f in ["grid.toml", "maze.toml", "maze-quick.toml"] {
        std::fs::copy(shipped.join(f), dir.path().join(f)).unwrap();
    }
    let (ok, refused) = never_panics("scenario", &path, inputs, scenario::load);
    assert!(
        ok > 0 && refused > 0,
        "the mutations reach both outcomes: {ok} ok, {refused} refused"
    );
}

#[test]
fn the_checkpoint_progress_and_results_readers_never_panic() {
    let dir = TempDir::new("fuzz-readers");
    let d = dir.path();
    let mut rng = StdRng::seed_from_u64(2);
    let n = cases(600);
    // A real checkpoint, in both formats: format 1 (no checksum) lets the mutations
    // reach the section parser behind the checksum.
    // The first finished checkpoint of any folder (a folder may hold only the progress
    // of a job still running).
    let ckpt = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("checkpoints")
        .read_dir()
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .flat_map(|d| d.read_dir().into_iter().flatten())
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|e| e == "ckpt"))
        .expect("a shipped checkpoint");
    let v2 = std::fs::read(&ckpt).unwrap();
    // Keep the cases small: the head of the file (key, method, seed, the first
    // parameters) with its lengths intact is where a parser can go wrong.
    let mut v1 = v2[..v2.len() - 4].to_vec();
    v1[8..12].copy_from_slice(&1u32.to_le_bytes());
    let heads = [v1[..v1.len().min(4096)].to_vec(), v1.clone(), v2.clone()];
    let inputs = (0..n).map(|i| match i % 4 {
        0 => (0..rng.random_range(0..64)).map(|_| rng.random()).collect(),
        k => mutate(&heads[k - 1], &mut rng),
    });
    never_panics(
        "checkpoint",
        &d.join("fuzzed.ckpt"),
        inputs.collect::<Vec<_>>().into_iter(),
        Checkpoint::load,
    );
    let inputs = (0..n).map(|i| match i % 3 {
        0 => (0..rng.random_range(0..64)).map(|_| rng.random()).collect(),
        _ => {
            let mut b = mutate(&heads[0], &mut rng);
            if b.len() >= 8 {
                b[..8].copy_from_slice(b"AMRPROG\n");
            }
            b
        }
    });
    never_panics(
        "progress",
        &d.join("fuzzed.progress"),
        inputs.collect::<Vec<_>>().into_iter(),
        Progress::load,
    );
    let csv = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("results/maze-sensor.csv"))
        .unwrap();
    let inputs = (0..n).map(|i| match i % 3 {
        0 => (0..rng.random_range(0..256))
            .map(|_| rng.random())
            .collect(),
        _ => mutate(&csv[..csv.len().min(3000)], &mut rng),
    });
    never_panics(
        "results CSV",
        &d.join("fuzzed.csv"),
        inputs.collect::<Vec<_>>().into_iter(),
        amr::results::read_csv,
    );
    // The recording reader behind `amr results FILE.rrd`, on bytes that are no recording.
    let inputs = (0..n / 10).map(|_| {
        (0..rng.random_range(0..512))
            .map(|_| rng.random())
            .collect()
    });
    never_panics(
        "recording",
        &d.join("fuzzed.rrd"),
        inputs.collect::<Vec<_>>().into_iter(),
        amr::results::read,
    );
}
