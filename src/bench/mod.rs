//! `amr bench`: where a paper-config maze epoch spends its time, how close the network
//! gets to the machine's product peak, the full grid run, recording overhead, peak memory,
//! and (when PyTorch is installed) the same update in PyTorch, all in one run.

mod epoch;
mod gemm;
mod torch;
mod vision;

use crate::analysis::stats::median_min_max;
use crate::env::maze::MazeSets;
use crate::error::{Error, Result};
use crate::kinds::maze::architecture;
use crate::kinds::run_scenario;
use crate::run::RunOptions;
use crate::scenario::{self, EnvConfig, Scenario};
use crate::train::PhaseTimes;
use epoch::{status_mb, time_epochs, Timed};
use gemm::{gemm_peak, update_flops, Product};
use std::path::Path;
use std::time::{Duration, Instant};
use torch::{torch_reference, Ours};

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
    /// Which figures to measure.
    pub part: Part,
}

/// Which part of the benchmark runs (`amr bench --part`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Part {
    /// Everything.
    All,
    /// The maze epoch, the grid run, the maze's PyTorch reference.
    Maze,
    /// The vision encoder and epochs, the vision PyTorch reference.
    Vision,
}

fn secs(d: Duration) -> f64 {
    d.as_secs_f64()
}

/// Median, min and max.
fn summary(v: Vec<f64>) -> (f64, f64, f64) {
    median_min_max(&v)
}

/// Runs the benchmark and prints its figures.
pub fn run(options: &BenchOptions) -> Result<()> {
    if options.part != Part::Vision {
        maze_and_grid(options)?;
    }
    if options.part != Part::Maze {
        vision::run(options)?;
    }
    Ok(())
}

fn maze_and_grid(options: &BenchOptions) -> Result<()> {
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
    let (peak, peak_all) = product_peaks(&arch, batch, options);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());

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

    grid_run(options)?;

    if options.no_torch {
        return Ok(());
    }
    let reps = options.reps.min(3);
    let mut time_ours = || -> Result<f64> {
        let timed = time_epochs(&s, cfg, &arch, &sets, cores, true, reps)?;
        Ok(summary(timed.totals).0)
    };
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
        &mut time_ours,
    )
}

/// The one-thread f32 product rate at the network's first layer (the GEMM's and the
/// packed product's, the faster one kept) and the rate of that product on every core
/// at once: the peaks the network part is measured against.
fn product_peaks(
    arch: &crate::policy::Architecture,
    batch: usize,
    options: &BenchOptions,
) -> (f64, f64) {
    let first = &arch.layers[0];
    let (k, n) = (first.inputs, first.outputs);
    let kernel = match crate::linalg::packed::kernel() {
        Some(crate::linalg::packed::Kernel::Avx512) => "our AVX-512 kernel",
        Some(crate::linalg::packed::Kernel::Avx2) => "our AVX2 + FMA kernel",
        None => "no AVX-512 or AVX2: the GEMM on a plain copy",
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

    (peak, peak_all)
}

/// The full grid run, with its recording, timed `options.reps` times.
fn grid_run(options: &BenchOptions) -> Result<()> {
    let grid_path = options.scenarios.join("grid.toml");
    let mut g = scenario::load(&grid_path)?;
    let dir = std::env::temp_dir().join(format!("amr-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| Error::Usage(format!("temp dir: {e}")))?;
    g.record.path = dir.join("grid.rrd");
    // The run's tables are not figures of the benchmark: print nothing of it.
    let quiet = RunOptions {
        verbosity: crate::run::Verbosity::Silent,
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

    Ok(())
}
