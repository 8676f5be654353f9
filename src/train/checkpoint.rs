//! Trained policies on disk: a versioned binary format keyed by the training part of
//! the scenario and the seed, so evaluation-only scenarios reuse what `maze.toml` trained.
//!
//! Layout (little endian): magic `AMRCKPT\n`, format version `u32`, then sections of
//! `u64` lengths followed by their contents: key text, method, seed, gradient reach,
//! parameters (`f32`), curves, saliency snapshots, sampled training paths; last, the
//! CRC-32 of every byte before it (format 2), so that a file changed after it was
//! written (one flipped bit anywhere) is refused instead of evaluated. Format-1 files
//! (no checksum) still load, with a one-line notice.

use crate::error::{Error, Result};
use crate::policy::Truncation;
use crate::scenario::Method;
use std::io::Read;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"AMRCKPT\n";
/// Bumped whenever the layout changes; files of other versions are refused with a
/// clear message, but for [`UNCHECKED_VERSION`].
pub const VERSION: u32 = 2;

/// The format before checksums: the same layout without the trailing CRC-32. Still
/// read (the policies it holds are no less valid), with a notice that its integrity
/// cannot be checked.
pub const UNCHECKED_VERSION: u32 = 1;

/// The CRC-32 (IEEE) of `bytes`.
pub fn checksum(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// Everything a trained run leaves behind.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The training configuration it was trained with (human-readable).
    pub key: String,
    /// The method (stored as its key, `pg` or `amr`).
    pub method: Method,
    /// Training seed.
    pub seed: u64,
    /// How the gradient was computed (stored as its key, `full-bptt` or `one-step`).
    pub gradient: Truncation,
    /// Flat network parameters.
    pub params: Vec<f32>,
    /// Training curves: `(name, value per epoch)`.
    pub curves: Vec<(String, Vec<f64>)>,
    /// Epochs of the saliency snapshots.
    pub saliency_epochs: Vec<i64>,
    /// Saliency snapshots.
    pub saliency: Vec<Vec<f64>>,
    /// Sampled training rollouts: `(epoch, paths)`, each path a list of `[x, y]`.
    pub training_paths: Vec<(i64, Vec<Vec<[f32; 2]>>)>,
    /// Training wall-clock seconds.
    pub train_seconds: f64,
}

/// FNV-1a, 64 bit: a stable hash (unlike `std`'s), so checkpoint names survive rebuilds.
pub fn stable_hash(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// `{dir}/{hash of key}/{method}-seed{seed}.ckpt`.
pub fn path(dir: &Path, key: &str, method: Method, seed: u64) -> PathBuf {
    dir.join(format!("{:016x}", stable_hash(key)))
        .join(format!("{}-seed{seed}.ckpt", method.key()))
}

/// `{dir}/{hash of key}/pruned/{method}-seed{seed}-{hash of reduction}.ckpt`: a reduced
/// network of the job trained under `key`, the last hash naming the reduction.
pub fn pruned_path(dir: &Path, key: &str, method: Method, seed: u64, reduction: &str) -> PathBuf {
    dir.join(format!("{:016x}", stable_hash(key)))
        .join("pruned")
        .join(format!(
            "{}-seed{seed}-{:016x}.ckpt",
            method.key(),
            stable_hash(reduction)
        ))
}

struct W(Vec<u8>);

impl W {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
}

struct R<'a> {
    data: &'a [u8],
    at: usize,
}

impl R<'_> {
    fn take(&mut self, n: usize) -> std::result::Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let end = end.ok_or_else(|| "truncated file".to_string())?;
        let s = &self.data[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn len(&mut self) -> std::result::Result<usize, String> {
        let n = self.u64()? as usize;
        if n > self.data.len() {
            return Err(format!("corrupt length {n}"));
        }
        Ok(n)
    }
    fn f64(&mut self) -> std::result::Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f32(&mut self) -> std::result::Result<f32, String> {
        Ok(f32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn str(&mut self) -> std::result::Result<String, String> {
        let n = self.len()?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| "invalid text".to_string())
    }
    fn f64s(&mut self) -> std::result::Result<Vec<f64>, String> {
        let n = self.len()?;
        (0..n).map(|_| self.f64()).collect()
    }
}

impl Checkpoint {
    /// The training curve `name`, a value per epoch.
    pub fn curve(&self, name: &str) -> Option<&[f64]> {
        self.curves
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    fn write(&self, w: &mut W) {
        w.str(&self.key);
        w.str(self.method.key());
        w.u64(self.seed);
        w.str(self.gradient.key());
        w.u64(self.params.len() as u64);
        self.params.iter().for_each(|&p| w.f32(p));
        w.u64(self.curves.len() as u64);
        for (name, v) in &self.curves {
            w.str(name);
            w.f64s(v);
        }
        w.u64(self.saliency_epochs.len() as u64);
        for (e, s) in self.saliency_epochs.iter().zip(&self.saliency) {
            w.u64(*e as u64);
            w.f64s(s);
        }
        w.u64(self.training_paths.len() as u64);
        for (e, paths) in &self.training_paths {
            w.u64(*e as u64);
            w.u64(paths.len() as u64);
            for p in paths {
                w.u64(p.len() as u64);
                for xy in p {
                    w.f32(xy[0]);
                    w.f32(xy[1]);
                }
            }
        }
        w.f64(self.train_seconds);
    }

    fn read(r: &mut R) -> std::result::Result<Checkpoint, String> {
        let key = r.str()?;
        let method = r.str()?;
        let method = Method::from_key(&method)
            .ok_or_else(|| format!("unknown method `{method}` (allowed: pg, amr)"))?;
        let seed = r.u64()?;
        let gradient = r.str()?;
        let gradient = Truncation::from_key(&gradient).ok_or_else(|| {
            format!("unknown gradient `{gradient}` (allowed: full-bptt, one-step)")
        })?;
        let n = r.len()?;
        let params = (0..n)
            .map(|_| r.f32())
            .collect::<std::result::Result<_, _>>()?;
        let n = r.len()?;
        let mut curves = Vec::with_capacity(n);
        for _ in 0..n {
            curves.push((current_curve_name(r.str()?), r.f64s()?));
        }
        let n = r.len()?;
        let (mut saliency_epochs, mut saliency) = (Vec::new(), Vec::new());
        for _ in 0..n {
            saliency_epochs.push(r.u64()? as i64);
            saliency.push(r.f64s()?);
        }
        let n = r.len()?;
        let mut training_paths = Vec::with_capacity(n);
        for _ in 0..n {
            let e = r.u64()? as i64;
            let np = r.len()?;
            let mut paths = Vec::with_capacity(np);
            for _ in 0..np {
                let len = r.len()?;
                let mut p = Vec::with_capacity(len);
                for _ in 0..len {
                    p.push([r.f32()?, r.f32()?]);
                }
                paths.push(p);
            }
            training_paths.push((e, paths));
        }
        let train_seconds = r.f64()?;
        Ok(Checkpoint {
            key,
            method,
            seed,
            gradient,
            params,
            curves,
            saliency_epochs,
            saliency,
            training_paths,
            train_seconds,
        })
    }

    /// Writes the checkpoint atomically (temporary file, then rename).
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut w = W(Vec::new());
        self.write(&mut w);
        write_atomically(path, MAGIC, &w.0)
    }

    /// Reads a checkpoint, refusing other format versions and truncated files.
    pub fn load(path: &Path) -> Result<Checkpoint> {
        let data = read_file(path, MAGIC)?;
        let mut r = R {
            data: &data,
            at: 12,
        };
        let c = Checkpoint::read(&mut r).map_err(|m| unusable(path, m))?;
        finished(path, &r)?;
        Ok(c)
    }
}

/// A run interrupted at an epoch: everything needed to continue bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// What the run has produced so far (parameters, curves, snapshots, seconds).
    pub checkpoint: Checkpoint,
    /// The next epoch to run.
    pub epoch: usize,
    /// Adam's first and second moments and its step count.
    pub adam: (Vec<f32>, Vec<f32>, i32),
    /// The job's RNG.
    pub rng: RngState,
    /// The dead rows' gradient sums and epoch counts, for the penalty that keeps them
    /// (written last and only then, so other runs' files are as before).
    pub dead_rows: Option<(Vec<f64>, Vec<u64>)>,
}

/// Where a ChaCha generator stands: its seed, stream and word position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RngState {
    /// The 256-bit seed.
    pub seed: [u8; 32],
    /// The stream number.
    pub stream: u64,
    /// How many 32-bit words have been used.
    pub word_pos: u128,
}

impl RngState {
    /// The state of `rng`.
    pub fn of(rng: &rand_chacha::ChaCha12Rng) -> Self {
        RngState {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos(),
        }
    }

    /// A generator at this state: it continues exactly where the saved one stopped.
    pub fn restore(&self) -> rand_chacha::ChaCha12Rng {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha12Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos);
        rng
    }
}

const PROGRESS_MAGIC: &[u8; 8] = b"AMRPROG\n";

impl Progress {
    /// `{dir}/{hash of key}/{method}-seed{seed}.progress`: beside the final checkpoint.
    pub fn path(checkpoint: &Path) -> PathBuf {
        checkpoint.with_extension("progress")
    }

    /// Writes the progress atomically: a kill during the write leaves the previous file.
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut w = W(Vec::new());
        self.checkpoint.write(&mut w);
        w.u64(self.epoch as u64);
        let (m, v, t) = &self.adam;
        for moment in [m, v] {
            w.u64(moment.len() as u64);
            moment.iter().for_each(|&x| w.f32(x));
        }
        w.u64(*t as u64);
        w.0.extend_from_slice(&self.rng.seed);
        w.u64(self.rng.stream);
        w.0.extend_from_slice(&self.rng.word_pos.to_le_bytes());
        if let Some((sum, count)) = &self.dead_rows {
            w.f64s(sum);
            w.u64(count.len() as u64);
            count.iter().for_each(|&n| w.u64(n));
        }
        write_atomically(path, PROGRESS_MAGIC, &w.0)
    }

    /// Reads a progress file, refusing other format versions and truncated files.
    pub fn load(path: &Path) -> Result<Progress> {
        let data = read_file(path, PROGRESS_MAGIC)?;
        let mut r = R {
            data: &data,
            at: 12,
        };
        let parse = |r: &mut R| -> std::result::Result<Progress, String> {
            let checkpoint = Checkpoint::read(r)?;
            let epoch = r.u64()? as usize;
            let mut moments = Vec::new();
            for _ in 0..2 {
                let n = r.len()?;
                moments.push(
                    (0..n)
                        .map(|_| r.f32())
                        .collect::<std::result::Result<Vec<f32>, String>>()?,
                );
            }
            let t = r.u64()? as i32;
            let seed: [u8; 32] = r.take(32)?.try_into().expect("32 bytes");
            let stream = r.u64()?;
            let word_pos = u128::from_le_bytes(r.take(16)?.try_into().expect("16 bytes"));
            let v = moments.pop().expect("two moments");
            let m = moments.pop().expect("two moments");
            let dead_rows = if r.at < r.data.len() {
                let sum = r.f64s()?;
                let n = r.len()?;
                let count = (0..n)
                    .map(|_| r.u64())
                    .collect::<std::result::Result<_, _>>()?;
                Some((sum, count))
            } else {
                None
            };
            Ok(Progress {
                checkpoint,
                epoch,
                adam: (m, v, t),
                rng: RngState {
                    seed,
                    stream,
                    word_pos,
                },
                dead_rows,
            })
        };
        let p = parse(&mut r).map_err(|m| unusable(path, m))?;
        finished(path, &r)?;
        Ok(p)
    }
}

fn unusable(path: &Path, message: String) -> Error {
    Error::BadCheckpoint {
        path: path.to_owned(),
        message: format!("{message}; delete it, or run again with --retrain"),
    }
}

/// Bytes left over after the last section mean the file is not what it claims.
fn finished(path: &Path, r: &R) -> Result<()> {
    match r.data.len() - r.at {
        0 => Ok(()),
        n => Err(unusable(path, format!("{n} bytes after the last section"))),
    }
}

/// Writes `magic`, the format version, `body` and the checksum of all three through
/// [`crate::store::write_atomically`] (a temporary file named after this process, then
/// a rename: a failed write leaves the previous file).
fn write_atomically(path: &Path, magic: &[u8; 8], body: &[u8]) -> Result<()> {
    let mut data = Vec::with_capacity(body.len() + 16);
    data.extend_from_slice(magic);
    data.extend_from_slice(&VERSION.to_le_bytes());
    data.extend_from_slice(body);
    let crc = checksum(&data);
    data.extend_from_slice(&crc.to_le_bytes());
    crate::store::write_atomically(path, &data).map_err(|source| Error::Write {
        path: path.to_owned(),
        source,
    })
}

/// The file's bytes (magic, version and body, without the checksum) after checking
/// its magic, its version and its checksum.
fn read_file(path: &Path, magic: &[u8; 8]) -> Result<Vec<u8>> {
    let mut data = Vec::new();
    std::fs::File::open(path)
        .and_then(|mut f| f.read_to_end(&mut data))
        .map_err(|e| unusable(path, format!("cannot read: {e}")))?;
    if data.len() < 12 || &data[..8] != magic {
        return Err(unusable(path, "not an amr checkpoint of this kind".into()));
    }
    let version = u32::from_le_bytes(data[8..12].try_into().expect("4 bytes"));
    match version {
        VERSION => {
            if data.len() < 16 {
                return Err(unusable(path, "truncated file".into()));
            }
            let (content, tail) = data.split_at(data.len() - 4);
            let stored = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
            let actual = checksum(content);
            if stored != actual {
                return Err(unusable(
                    path,
                    format!(
                        "its checksum does not match its content (stored {stored:08x}, computed {actual:08x}): the file changed after it was written (damaged, truncated or edited)"
                    ),
                ));
            }
            data.truncate(data.len() - 4);
            Ok(data)
        }
        UNCHECKED_VERSION => {
            eprintln!(
                "notice: {} is a format-{UNCHECKED_VERSION} file without a checksum: read as it is (saving it again adds one)",
                path.display()
            );
            Ok(data)
        }
        _ => Err(Error::BadCheckpoint {
            path: path.to_owned(),
            message: format!(
                "format version {version}, this build reads versions {UNCHECKED_VERSION} and {VERSION}: retrain with --retrain"
            ),
        }),
    }
}

/// The curves measured on an epoch's sampled rollouts were once named as the
/// evaluation results are (`cost`, `success`, ...); a checkpoint that stores an old
/// name is read under the new one, so that every curve has one name.
const RENAMED_CURVES: [(&str, &str); 5] = [
    ("cost", "sampled_cost"),
    ("final_distance", "sampled_final_distance"),
    ("success", "sampled_success"),
    ("return", "sampled_return"),
    ("contact", "sampled_contact"),
];

/// Today's name of a stored curve (`cost` -> `sampled_cost`, others unchanged).
pub fn current_curve_name(name: String) -> String {
    match RENAMED_CURVES.iter().find(|(old, _)| *old == name) {
        Some((_, new)) => (*new).to_owned(),
        None => name,
    }
}
