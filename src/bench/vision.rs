//! The vision figures of `amr bench`: the convolution layers' rate against the
//! machine's product peak, whole vision epochs at 64 x 64 and 128 x 128 by phase,
//! and the same epoch in PyTorch (`benches/reference/torch_vision.py`) at its best
//! thread and oneDNN setting, run between our repetitions.

use super::gemm::{gemm_peak, Product};
use super::{secs, summary, BenchOptions};
use crate::env::vision::{draw_starts, VisionBatch, VisionSetup, VisionWorld};
use crate::error::{Error, Result};
use crate::kinds::vision::{architecture, training::head};
use crate::policy::conv::Frames;
use crate::policy::Architecture;
use crate::scenario::{self, EnvConfig, Scenario, VisionConfig};
use crate::train::job::{learner_config, JobRng};
use crate::train::{Learner, Reinforce};
use rand::{Rng, SeedableRng};
use std::path::Path;
use std::time::Instant;

/// Floating-point operations of the encoder on one frame: forward, and backward
/// (weight gradients everywhere, input gradients for every layer but the first).
fn encoder_flops(arch: &Architecture) -> (f64, f64) {
    let cnn = arch.cnn().expect("a vision network");
    let fwd = 2.0 * cnn.macs() as f64;
    let first = cnn.first_conv_macs() as f64;
    (fwd, 2.0 * fwd - 2.0 * first)
}

/// The vision scenario at `size` x `size`, one method (AMR-PG).
fn at_size(base: &Scenario, size: usize) -> Result<(Scenario, VisionConfig)> {
    let mut s = base.clone();
    let EnvConfig::Vision(cfg) = &mut s.env else {
        return Err(Error::Usage(format!(
            "{} is not a vision scenario",
            base.source.display()
        )));
    };
    cfg.camera.resolution = [size, size];
    let cfg = cfg.clone();
    Ok((s, cfg))
}

/// Median seconds of the encoder's forward and forward + backward passes over
/// `frames` frames (`reps` timed after a warm-up).
fn time_encoder(arch: &Architecture, frames: usize, reps: usize) -> (f64, f64) {
    let cnn = arch.cnn().expect("a vision network");
    let mut rng = JobRng::seed_from_u64(1);
    let params: Vec<f32> = arch.init_params(&mut rng);
    let x: Vec<f32> = (0..frames * cnn.input_dim())
        .map(|_| rng.random::<f32>())
        .collect();
    let dy: Vec<f32> = (0..frames * cnn.outputs)
        .map(|_| rng.random::<f32>() - 0.5)
        .collect();
    let mut work = cnn.workspace(frames);
    let mut y = vec![0.0f32; frames * cnn.outputs];
    let mut grad = vec![0.0f32; arch.num_params];
    let (mut fwd, mut both) = (Vec::new(), Vec::new());
    for rep in 0..=reps {
        let t = Instant::now();
        cnn.forward(&params, &x, frames, &mut work, &mut y);
        let f = secs(t.elapsed());
        cnn.backward(
            &params,
            Frames {
                frames: &x,
                features: &y,
                d_features: &dy,
                n: frames,
            },
            &mut work,
            &mut grad,
            None,
        );
        if rep > 0 {
            fwd.push(f);
            both.push(secs(t.elapsed()));
        }
    }
    (summary(fwd).0, summary(both).0)
}

/// Median seconds of a whole training epoch (3 rollouts from the training range) on
/// `threads` threads, with the phases' medians.
fn time_epochs(
    s: &Scenario,
    cfg: &VisionConfig,
    threads: usize,
    reps: usize,
) -> Result<(f64, [f64; 4], f64)> {
    let world = VisionWorld::new(&VisionSetup::of(cfg, &Default::default()))
        .map_err(|e| Error::Usage(e.to_string()))?;
    let arch = architecture(s, cfg);
    let mut rng = JobRng::seed_from_u64(0);
    // f32, as training runs (an untyped zero memory below would make it f64).
    let params: Vec<f32> = arch.init_params(&mut rng);
    let batch = s.train.rollouts;
    let mut learner = Reinforce::new(
        arch.clone(),
        params,
        head(cfg),
        learner_config(&s.train, crate::scenario::Method::Amr),
        vec![0.0f32; arch.memory_dim],
        batch,
        cfg.horizon,
    )
    .with_shards(threads);
    let mut env = VisionBatch::new(&world, draw_starts(&cfg.start, batch, &mut rng));
    let (mut totals, mut phases, mut live) = (Vec::new(), vec![Vec::new(); 4], Vec::new());
    for rep in 0..=reps {
        let t = Instant::now();
        let stats = learner
            .epoch(&mut env, &mut rng)
            .map_err(|e| Error::Usage(format!("the bench's learner diverged ({e})")))?;
        if rep > 0 {
            totals.push(secs(t.elapsed()));
            let p = stats.times;
            for (v, d) in phases
                .iter_mut()
                .zip([p.simulate, p.forward, p.backward, p.optimiser])
            {
                v.push(secs(d));
            }
            let l = &learner.rollouts().live;
            live.push(l.iter().filter(|&&x| x).count() as f64 / l.len() as f64);
        }
    }
    let ph = [0, 1, 2, 3].map(|i| summary(phases[i].clone()).0);
    Ok((summary(totals).0, ph, summary(live).0))
}

/// One PyTorch setting: threads, oneDNN on or off, `MKL_CBWR=AVX2` or MKL's default
/// (on AMD the default dispatch was seen 10x slower on a dense product).
type TorchSetting = (usize, bool, bool);

/// PyTorch's epoch at `size` with one setting: its epoch and update seconds and the
/// line naming the setting.
fn torch_epoch(
    python: &Path,
    script: &Path,
    size: usize,
    (threads, mkldnn, avx2): TorchSetting,
    reps: usize,
) -> Option<(f64, f64, String)> {
    let out = super::torch::python_with_mkl(python, avx2)
        .arg(script)
        .args([
            "--size",
            &size.to_string(),
            "--threads",
            &threads.to_string(),
            "--mkldnn",
            if mkldnn { "1" } else { "0" },
            "--reps",
            &reps.to_string(),
        ])
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let figure = |key: &str| -> Option<f64> {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().parse().ok())
    };
    let who = format!(
        "{}, MKL_CBWR {}",
        text.lines().next().unwrap_or(""),
        if avx2 { "AVX2" } else { "unset" }
    );
    Some((figure("epoch_seconds ")?, figure("update_seconds ")?, who))
}

/// Runs the vision part of the benchmark and prints its figures.
pub(super) fn run(options: &BenchOptions) -> Result<()> {
    let path = options.scenarios.join("vision.toml");
    let base: Scenario = scenario::load(&path)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let peak = gemm_peak(Product::Gemm, 512, 512, 512, 1, options.reps);
    println!("\nvision: the machine's one-thread f32 product peak (512^3 GEMM, best of 10 trials): {peak:.1} GFLOP/s");
    let script = Path::new("benches/reference/torch_vision.py");
    let has_torch = !options.no_torch
        && script.exists()
        && std::process::Command::new(&options.python)
            .args(["-c", "import torch"])
            .output()
            .is_ok_and(|o| o.status.success());
    for size in [64, 128] {
        let (s, cfg) = at_size(&base, size)?;
        let arch = architecture(&s, &cfg);
        let (f_fwd, f_bwd) = encoder_flops(&arch);
        let frames = 32;
        let (t_fwd, t_both) = time_encoder(&arch, frames, options.reps);
        let n = frames as f64;
        println!(
            "vision {size}x{size}: encoder {:.1} MFLOP forward + {:.1} MFLOP backward per frame; on {frames} frames, one thread: forward {:.1} GFLOP/s ({:.0} % of peak), forward + backward {:.1} GFLOP/s ({:.0} % of peak)",
            f_fwd / 1e6,
            f_bwd / 1e6,
            n * f_fwd / t_fwd / 1e9,
            100.0 * n * f_fwd / t_fwd / 1e9 / peak,
            n * (f_fwd + f_bwd) / t_both / 1e9,
            100.0 * n * (f_fwd + f_bwd) / t_both / 1e9 / peak
        );
        // Ours and PyTorch's alternate, so that a noisy neighbour hits both alike.
        let mut ours = Vec::new();
        let mut ours_all = Vec::new();
        // The same epochs without the simulation (rendering and driving), which
        // PyTorch's reference does not have.
        let (mut ours_net, mut ours_all_net) = (Vec::new(), Vec::new());
        let mut theirs: Vec<(f64, String)> = Vec::new();
        let settings: Vec<TorchSetting> = [1, cores]
            .into_iter()
            .flat_map(|t| {
                [
                    (t, true, false),
                    (t, false, false),
                    (t, true, true),
                    (t, false, true),
                ]
            })
            .collect();
        for round in 0..2 {
            let (total, ph, live) = time_epochs(&s, &cfg, 1, options.reps.min(3))?;
            ours.push(total);
            ours_net.push(total - ph[0]);
            if round == 0 {
                println!(
                    "  one epoch ({} rollouts x {} steps, {:.0} % of steps running), one thread: {total:.3} s = simulate {:.3} + forward {:.3} + backward {:.3} + Adam {:.3}",
                    s.train.rollouts,
                    cfg.horizon,
                    100.0 * live,
                    ph[0],
                    ph[1],
                    ph[2],
                    ph[3]
                );
            }
            if cores > 1 {
                let (total, ph, _) = time_epochs(&s, &cfg, cores, options.reps.min(3))?;
                ours_all.push(total);
                ours_all_net.push(total - ph[0]);
                if round == 0 {
                    println!(
                        "  one epoch, {cores} threads: {total:.3} s = simulate {:.3} + forward {:.3} + backward {:.3} + Adam {:.3}",
                        ph[0], ph[1], ph[2], ph[3]
                    );
                }
            }
            if has_torch {
                for &setting in &settings {
                    if let Some((epoch, _, who)) =
                        torch_epoch(&options.python, script, size, setting, options.reps.min(2))
                    {
                        theirs.push((epoch, who));
                    }
                }
            }
        }
        let one = summary(ours.clone()).0;
        let one_net = summary(ours_net.clone()).0;
        let (ours_med, ours_net_med, ours_who) = match ours_all.is_empty() {
            true => (one, one_net, "one thread".to_string()),
            false => {
                let all = summary(ours_all.clone()).0;
                println!("  ours, median of {} interleaved rounds: {one:.3} s per epoch on one thread, {all:.3} s on {cores} ({:.2}x; rendering included)", ours.len(), one / all);
                match all < one {
                    true => (
                        all,
                        summary(ours_all_net.clone()).0,
                        format!("{cores} threads"),
                    ),
                    false => (one, one_net, "one thread".to_string()),
                }
            }
        };
        if ours_all.is_empty() {
            println!("  ours, median of {} interleaved rounds: {one:.3} s per epoch (one thread, rendering included)", ours.len());
        }
        if let Some((best, who)) = theirs.iter().min_by(|a, b| a.0.total_cmp(&b.0)) {
            println!(
                "  PyTorch at its best setting ({who}; of 1 and {cores} threads, oneDNN on and off, MKL_CBWR unset and AVX2): {best:.3} s per epoch without any simulation: PyTorch takes {:.2}x our time at our best ({ours_who})",
                best / ours_med
            );
            println!(
                "  the network alone (our epoch without its simulation, {ours_who}): {ours_net_med:.3} s: PyTorch takes {:.2}x our time",
                best / ours_net_med
            );
        } else if !options.no_torch {
            println!(
                "  PyTorch reference: skipped (torch not importable by {}, or {} missing)",
                options.python.display(),
                script.display()
            );
        }
    }
    Ok(())
}
