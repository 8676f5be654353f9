//! `amr bench`: where a paper-config maze epoch spends its time, how close the network
//! gets to the machine's product peak, the full grid run, recording overhead, peak memory,
//! and (when PyTorch is installed) the same update in PyTorch, all in one run.

use crate::analysis::stats::median_min_max;
use crate::env::maze::MazeSets;
use crate::env::MazeBatch;
use crate::error::{Error, Result};
use crate::linalg::{gemm, gemm_packed, Mat, PackedB};
use crate::policy::paper::maze_head;
use crate::policy::Gaussian;
use crate::run::maze::architecture;
use crate::run::{run_scenario, RunOptions};
use crate::scenario::{self, EnvConfig, Scenario};
use crate::train::{fit, EpochStats, Learner, Observer, PhaseTimes};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::Path;
use std::time::{Duration, Instant};

/// Bench settings.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Timed repetitions after one warm-up.
    pub reps: usize,
    /// Folder holding maze.toml and grid.toml.
    pub scenarios: std::path::PathBuf,
    /// Skip the PyTorch reference even if torch is importable.
    pub no_torch: bool,
    /// The Python interpreter that runs the PyTorch reference.
    pub python: std::path::PathBuf,
}

fn secs(d: Duration) -> f64 {
    d.as_secs_f64()
}

/// Median, min and max.
fn summary(v: Vec<f64>) -> (f64, f64, f64) {
    median_min_max(&v)
}

/// Floating-point operations of one dense update (every row computed): forward
/// `2 B T sum(in out)`; backward the weight gradients (as much again) and the input
/// gradients, which for the first layer cover only the memory half of its input
/// (full BPTT; one-step truncation would skip that too).
pub fn update_flops(
    arch: &crate::policy::Architecture,
    batch: usize,
    horizon: usize,
) -> (f64, f64) {
    let rows = (batch * horizon) as f64;
    let macs = arch.macs_per_step() as f64 * rows;
    let first_obs_part = (arch.layers[0].outputs * arch.obs_dim) as f64 * rows;
    (2.0 * macs, 2.0 * (2.0 * macs - first_obs_part))
}

/// Which product [`gemm_peak`] times.
#[derive(Clone, Copy, PartialEq)]
enum Product {
    /// matrixmultiply's GEMM, packing both operands on every call.
    Gemm,
    /// [`gemm_packed`] with the right operand packed once beforehand, as the layers use it.
    Packed,
}

/// Peak f32 product rate at a layer's shape (`m x k @ k x n`) with `threads` threads
/// multiplying at once, each its own matrices: the best of many short trials (on a
/// shared machine one can be disturbed), each timed from a common start to the last
/// thread's finish. Two vCPUs may share one core's vector units, so two threads are
/// not twice one.
fn gemm_peak(product: Product, m: usize, k: usize, n: usize, threads: usize, reps: usize) -> f64 {
    let barrier = std::sync::Barrier::new(threads);
    let mut best = 0.0f64;
    for _ in 0..reps.max(10) {
        let start = std::sync::Mutex::new(None::<Instant>);
        std::thread::scope(|scope| {
            for _ in 0..threads {
                scope.spawn(|| {
                    let a = vec![0.5f32; m * k];
                    let b = vec![0.25f32; k * n];
                    let mut c = vec![0.0f32; m * n];
                    let mut packed = PackedB::default();
                    if product == Product::Packed {
                        packed.pack(Mat::new(&b, n, k).t());
                    }
                    let multiply = |c: &mut [f32]| match product {
                        Product::Gemm => gemm(Mat::new(&a, m, k), Mat::new(&b, n, k).t(), 0.0, c),
                        Product::Packed => gemm_packed(Mat::new(&a, m, k), &packed, c),
                    };
                    multiply(&mut c);
                    barrier.wait();
                    start
                        .lock()
                        .expect("timer")
                        .get_or_insert_with(Instant::now);
                    for _ in 0..20 {
                        multiply(&mut c);
                    }
                });
            }
        });
        let took = start
            .lock()
            .expect("timer")
            .map_or(f64::INFINITY, |t| secs(t.elapsed()));
        best = best.max(threads as f64 * 20.0 * 2.0 * (m * k * n) as f64 / took / 1e9);
    }
    best
}

/// A `/proc/self/status` memory figure (`VmHWM`: peak, `VmRSS`: now) in MB.
fn status_mb(field: &str) -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Runs the benchmark and prints its figures.
pub fn run(options: &BenchOptions) -> Result<()> {
    let maze_path = options.scenarios.join("maze.toml");
    let s: Scenario = scenario::load(&maze_path)?;
    let EnvConfig::Maze(cfg) = &s.env else {
        return Err(Error::Usage(format!(
            "{} is not a maze scenario",
            maze_path.display()
        )));
    };
    let arch = architecture(&s, cfg);
    let (batch, horizon) = (s.train.rollouts, cfg.horizon);
    let (f_fwd, f_bwd) = update_flops(&arch, batch, horizon);
    println!(
        "machine: {} logical cores; network {}-{:?}-{} memory, batch {batch}, horizon {horizon}, {} parameters",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        arch.obs_dim,
        s.policy.hidden,
        arch.memory_dim,
        arch.num_params
    );
    println!(
        "one update: {:.1} GFLOP (forward {:.1} + BPTT backward {:.1})",
        (f_fwd + f_bwd) / 1e9,
        f_fwd / 1e9,
        f_bwd / 1e9
    );
    let first = &arch.layers[0];
    let (k, n) = (first.inputs, first.outputs);
    let kernel = if crate::linalg::packed::kernel_available() {
        "our AVX-512 kernel"
    } else {
        "no AVX-512: the GEMM on a plain copy"
    };
    // The live blocks shrink as episodes end, and the packed operand pays off there.
    println!(
        "f32 product rates, one thread, {k}x{n} right operand, best of 10 trials: matrixmultiply's GEMM (packs both operands per call) and the product with the right operand packed once ({kernel})"
    );
    let mut peaks = (0.0f64, 0.0f64);
    for m in [batch, batch * 2 / 5, batch / 8] {
        let g = gemm_peak(Product::Gemm, m, k, n, 1, options.reps);
        let p = gemm_peak(Product::Packed, m, k, n, 1, options.reps);
        println!(
            "  {m:>3} rows: GEMM {g:>5.1} GFLOP/s, packed once {p:>5.1} GFLOP/s ({:.2}x)",
            p / g
        );
        if m == batch {
            peaks = (g, p);
        }
    }
    // The network part runs both: the packed product for the forward pass and BPTT,
    // the GEMM for the weight gradients.
    let (product, peak) = match peaks.1 > peaks.0 {
        true => (Product::Packed, peaks.1),
        false => (Product::Gemm, peaks.0),
    };
    println!("one-thread peak: {peak:.1} GFLOP/s (the faster of the two at {batch} rows)");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let peak_all = if cores > 1 {
        let p = gemm_peak(product, batch, k, n, cores, options.reps);
        println!(
            "peak, {cores} threads at once (same product): {p:.1} GFLOP/s ({:.2}x the one-thread peak)",
            p / peak
        );
        p
    } else {
        peak
    };

    let sets = MazeSets::new(cfg);
    let rss_before = status_mb("VmHWM:");
    let mut growth = Vec::new();
    // (shards, median epoch) of the configurations that skip finished episodes.
    let mut medians: Vec<(usize, f64)> = Vec::new();
    // The last configuration computes the finished episodes' steps too, as a plain
    // batched implementation does, to show what skipping them saves.
    let mut configs = vec![(1, true)];
    if cores > 1 {
        configs.push((cores, true));
    }
    configs.push((cores, false));
    let (mut dense_median, mut skipped_flops) = (0.0, 0.0);
    let mut fingerprints = Vec::new();
    for (shards, skip) in configs {
        let Timed {
            phases: times,
            totals,
            live,
            rss,
            fingerprint,
        } = time_epochs(&s, cfg, &arch, &sets, shards, skip, options.reps)?;
        let phase = |f: &dyn Fn(&PhaseTimes) -> Duration| {
            summary(times.iter().map(|p| secs(f(p))).collect())
        };
        let rows: [(&str, (f64, f64, f64)); 4] = [
            ("simulate (env + sensor)", phase(&|p| p.simulate)),
            ("forward (rollout)", phase(&|p| p.forward)),
            ("backward (BPTT + penalty)", phase(&|p| p.backward)),
            ("optimiser (Adam)", phase(&|p| p.optimiser)),
        ];
        let finished = match skip {
            true => "finished episodes skipped",
            false => "finished episodes computed",
        };
        println!(
            "\npaper-config maze epoch, {shards} thread(s) ({shards} row shard(s)), {finished}, median of {} after a warm-up (min, max):",
            options.reps
        );
        for (name, (med, lo, hi)) in rows {
            println!("  {name:<28} {med:>7.3} s   ({lo:.3}, {hi:.3})");
        }
        let (med, lo, hi) = summary(totals);
        println!("  {:<28} {med:>7.3} s   ({lo:.3}, {hi:.3})", "total");
        let (lm, llo, lhi) = summary(live);
        println!(
            "  steps of episodes still running: {:.1} % of {batch} x {horizon} ({:.1}, {:.1})",
            100.0 * lm,
            100.0 * llo,
            100.0 * lhi
        );
        // When skipping, the forward pass, BPTT and the weight gradients all run over
        // the running episodes' rows only.
        let share = if skip { lm } else { 1.0 };
        let done = (f_fwd + f_bwd) * share;
        let net = rows[1].1 .0 + rows[2].1 .0;
        let rate = done / net / 1e9;
        let (limit, whose) = match shards {
            1 => (peak, "the one-thread peak".to_string()),
            n => (peak_all, format!("the {n}-thread peak")),
        };
        println!(
            "  network part: {:.1} GFLOP done, {rate:.1} GFLOP/s = {:.0} % of {whose}",
            done / 1e9,
            100.0 * rate / limit
        );
        if skip {
            skipped_flops = done;
            growth.push((shards, rss));
            medians.push((shards, med));
        } else {
            dense_median = med;
            let skipped = medians.last().map_or(med, |m| m.1);
            println!(
                "  skipping the finished episodes' steps makes the epoch {:.2}x faster ({skipped:.3} s vs {med:.3} s)",
                med / skipped
            );
        }
        fingerprints.push(fingerprint);
    }
    // Every configuration trained from the same seed on the same mazes.
    let same = fingerprints.windows(2).all(|w| w[0] == w[1]);
    println!(
        "  parameters after the {} epochs bit-identical across these configurations: {}",
        options.reps + 1,
        if same { "yes" } else { "NO" }
    );
    if let [(1, a), (n, b)] = medians[..] {
        println!("  speed-up with {n} threads: {:.2}x", a / b);
    }
    // The first configuration runs on one thread; the last skipping one on every core.
    let (one_thread_median, med) = (medians[0].1, medians[medians.len() - 1].1);
    println!(
        "  paper config ({} epochs): {:.0} min per (method, seed) job on one thread; jobs run side by side, one per core",
        s.train.epochs,
        one_thread_median * s.train.epochs as f64 / 60.0,
    );
    let rss_after = status_mb("VmHWM:");
    if let (Some(a), Some(b)) = (rss_before, rss_after) {
        println!("  peak RSS: {b:.0} MB (before the first learner existed: {a:.0} MB)");
    }
    for (shards, (warm, last)) in &growth {
        if let (Some(w), Some(l)) = (warm, last) {
            println!(
                "  resident memory, {shards} thread(s): {w:.0} MB after the warm-up epoch, {l:.0} MB after the timed ones"
            );
        }
    }

    // The full grid run, with and without its recording.
    let grid_path = options.scenarios.join("grid.toml");
    let mut g = scenario::load(&grid_path)?;
    let dir = std::env::temp_dir().join(format!("amr-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| Error::Usage(format!("temp dir: {e}")))?;
    g.record.path = dir.join("grid.rrd");
    let quiet = RunOptions {
        quiet: true,
        ..Default::default()
    };
    let (mut grid_times, mut record_share) = (Vec::new(), Vec::new());
    for _ in 0..options.reps.max(1) {
        let t = Instant::now();
        let r = run_scenario(&g, &quiet)?;
        let total = secs(t.elapsed());
        grid_times.push(total);
        record_share.push(secs(r.recording_time) / total);
    }
    let (gm, glo, ghi) = summary(grid_times);
    let (rs, _, _) = summary(record_share);
    println!(
        "\nfull grid run ({} seeds x {} methods x {} epochs x {} rollouts, recording included): {gm:.2} s ({glo:.2}, {ghi:.2})",
        g.seeds.count,
        g.train.methods.len(),
        g.train.epochs,
        g.train.rollouts
    );
    println!(
        "  of which writing the recording (every curve, path, heat map, machine): {:.1} %",
        100.0 * rs
    );
    let _ = std::fs::remove_dir_all(&dir);

    if options.no_torch {
        return Ok(());
    }
    torch_reference(
        &options.python,
        Path::new("benches/reference/torch_update.py"),
        batch,
        horizon,
        &s,
        Ours {
            epoch: med,
            dense_epoch: dense_median,
            flops: skipped_flops,
            peak_all_cores: peak_all,
        },
    )
}

/// Our side of the comparison with PyTorch.
struct Ours {
    /// Median epoch on every core, seconds.
    epoch: f64,
    /// The same with the finished episodes' steps computed, as PyTorch's batched code does.
    dense_epoch: f64,
    /// Floating-point operations of one update, as done (finished episodes skipped).
    flops: f64,
    /// The product peak of every core multiplying at once, GFLOP/s.
    peak_all_cores: f64,
}

/// What [`time_epochs`] measured.
#[derive(Default)]
struct Timed {
    phases: Vec<PhaseTimes>,
    totals: Vec<f64>,
    /// Per timed epoch, the fraction of `batch x horizon` steps whose episode was still running.
    live: Vec<f64>,
    /// The bits of the parameters after the last epoch, hashed.
    fingerprint: u64,
    /// Resident MB after the warm-up epoch and after the last one.
    rss: (Option<f64>, Option<f64>),
}

/// Times every epoch after the first (the warm-up), and reads the resident memory
/// after the warm-up.
struct EpochTimer {
    started: Instant,
    timed: Timed,
}

impl<'w> Observer<MazeBatch<'w>, f32, Gaussian> for EpochTimer {
    fn before_epoch(&mut self, _epoch: usize, _env: &mut MazeBatch<'w>, _rng: &mut impl Rng) {
        self.started = Instant::now();
    }

    fn after_epoch(
        &mut self,
        epoch: usize,
        stats: &EpochStats,
        learner: &Learner<f32, Gaussian>,
        _env: &mut MazeBatch<'w>,
    ) {
        let t = &mut self.timed;
        if epoch == 0 {
            t.rss.0 = status_mb("VmRSS:");
            return;
        }
        t.totals.push(secs(self.started.elapsed()));
        t.phases.push(stats.times);
        let live = &learner.rollouts().live;
        t.live
            .push(live.iter().filter(|&&l| l).count() as f64 / live.len() as f64);
    }
}

/// One warm-up epoch, then `reps` timed ones, of a fresh learner with `shards` row
/// shards (skipping the steps of finished episodes or not); also the resident memory
/// after the warm-up and after the last epoch.
fn time_epochs(
    s: &Scenario,
    cfg: &crate::scenario::MazeConfig,
    arch: &crate::policy::Architecture,
    sets: &MazeSets,
    shards: usize,
    skip_finished: bool,
    reps: usize,
) -> Result<Timed> {
    let (batch, horizon) = (s.train.rollouts, cfg.horizon);
    let mut rng = StdRng::seed_from_u64(0);
    let params = arch.init_params::<f32>(&mut rng);
    let mut learner = Learner::new(
        arch.clone(),
        params,
        maze_head(cfg.robot.mean_scale),
        crate::run::learner_config(&s.train, crate::scenario::Method::Amr),
        vec![0.0; arch.memory_dim],
        batch,
        horizon,
    )
    .with_shards(shards);
    if !skip_finished {
        learner = learner.computing_finished_episodes();
    }
    let starts = crate::env::maze::draw_starts(&cfg.start, batch, &mut rng);
    let mut env = MazeBatch::new(
        cfg,
        &sets.train_worlds,
        crate::env::maze::palette(cfg, None),
        starts,
    );
    let mut timer = EpochTimer {
        started: Instant::now(),
        timed: Timed::default(),
    };
    fit(
        &mut learner,
        &mut env,
        &mut rng,
        0..reps + 1,
        "bench",
        &mut timer,
    )?;
    let Timed {
        phases: times,
        totals,
        live,
        rss: (warm, _),
        ..
    } = timer.timed;
    Ok(Timed {
        phases: times,
        totals,
        live,
        fingerprint: {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            learner.params.iter().for_each(|p| p.to_bits().hash(&mut h));
            h.finish()
        },
        rss: (warm, status_mb("VmRSS:")),
    })
}

fn torch_reference(
    python: &Path,
    script: &Path,
    batch: usize,
    horizon: usize,
    s: &Scenario,
    ours: Ours,
) -> Result<()> {
    let has_torch = std::process::Command::new(python)
        .args(["-c", "import torch"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_torch {
        println!(
            "\nPyTorch reference: skipped ({} -c 'import torch' fails; pip install torch, or pass --python)",
            python.display()
        );
        return Ok(());
    }
    if !script.exists() {
        println!(
            "\nPyTorch reference: skipped ({} not found; run from the repository root)",
            script.display()
        );
        return Ok(());
    }
    let out = std::process::Command::new(python)
        .arg(script)
        .args([
            "--batch",
            &batch.to_string(),
            "--horizon",
            &horizon.to_string(),
            "--memory",
            &s.policy.memory_dim.to_string(),
            "--hidden",
            &s.policy.hidden.first().copied().unwrap_or(369).to_string(),
        ])
        .output()
        .map_err(|e| Error::Usage(format!("cannot run {}: {e}", script.display())))?;
    let text = String::from_utf8_lossy(&out.stdout);
    print!("\nPyTorch reference ({}):\n{text}", script.display());
    let figure = |key: &str| -> Option<f64> {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().parse().ok())
    };
    let (update, rollout) = (
        figure("update_seconds "),
        figure("rollout_forward_seconds "),
    );
    match update {
        Some(t) => {
            let (ours_epoch, dense) = (ours.epoch, ours.dense_epoch);
            println!(
                "  PyTorch, update alone (forward with autograd, backward, Adam): {t:.3} s; ours, whole epoch on every core: {ours_epoch:.3} s\n  PyTorch takes {:.2}x our time ({:.2}x our time with the finished episodes computed, {dense:.3} s, as its batched code does)",
                t / ours_epoch,
                t / dense
            );
            if let Some(f) = rollout {
                println!(
                    "  PyTorch's epoch without simulation (rollout forward {f:.3} s + update): {:.3} s, {:.2}x our whole epoch",
                    f + t,
                    (f + t) / ours_epoch
                );
            }
            // Half of PyTorch's update time, at the arithmetic we do, against the cores.
            let needed = ours.flops / (t / 2.0) / 1e9;
            println!(
                "  twice PyTorch's update speed needs {needed:.0} GFLOP/s over our {:.1} GFLOP; the cores' product peak is {:.0} GFLOP/s",
                ours.flops / 1e9,
                ours.peak_all_cores
            );
        }
        None => println!(
            "  (no update_seconds line: {})",
            String::from_utf8_lossy(&out.stderr).trim()
        ),
    }
    Ok(())
}
