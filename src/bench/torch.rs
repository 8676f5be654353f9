//! The PyTorch reference of one maze update (`benches/reference/torch_update.py`),
//! run with the interpreter given by `--python`.

use crate::error::Result;
use crate::scenario::Scenario;
use std::path::Path;

/// Our side of the comparison with PyTorch.
pub(super) struct Ours {
    /// Median epoch on every core, seconds.
    pub(super) epoch: f64,
    /// The same with the finished episodes' steps computed, as PyTorch's batched code does.
    pub(super) dense_epoch: f64,
    /// Floating-point operations of one update, as done (finished episodes skipped).
    pub(super) flops: f64,
    /// The product peak of every core multiplying at once, GFLOP/s.
    pub(super) peak_all_cores: f64,
}

/// The interpreter with `MKL_CBWR=AVX2` set or removed (on AMD, MKL's default dispatch
/// was seen 10x slower on a dense product).
pub(super) fn python_with_mkl(python: &Path, avx2: bool) -> std::process::Command {
    let mut cmd = std::process::Command::new(python);
    if avx2 {
        cmd.env("MKL_CBWR", "AVX2");
    } else {
        cmd.env_remove("MKL_CBWR");
    }
    cmd
}

/// One run of the PyTorch script with `threads` and `MKL_CBWR=AVX2` or MKL's default
/// (on AMD the default dispatch was seen 10x slower on a dense product): its output.
fn torch_run(
    python: &Path,
    script: &Path,
    args: &[String],
    threads: usize,
    avx2: bool,
) -> Option<String> {
    let out = python_with_mkl(python, avx2)
        .arg(script)
        .args(args)
        .args(["--threads", &threads.to_string()])
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The PyTorch reference, run at each of its settings (1 and every thread, MKL_CBWR
/// unset and AVX2) in rounds alternating with `time_ours` (our epoch on every core), so
/// that machine noise hits both; the fastest setting is compared.
pub(super) fn torch_reference(
    python: &Path,
    script: &Path,
    batch: usize,
    horizon: usize,
    s: &Scenario,
    mut ours: Ours,
    time_ours: &mut dyn FnMut() -> Result<f64>,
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
    let args: Vec<String> = [
        "--batch".to_string(),
        batch.to_string(),
        "--horizon".into(),
        horizon.to_string(),
        "--memory".into(),
        s.policy.memory_dim.to_string(),
        "--hidden".into(),
        s.policy.hidden.first().copied().unwrap_or(369).to_string(),
    ]
    .into();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut settings = vec![(1, false), (1, true)];
    if cores > 1 {
        settings.extend([(cores, false), (cores, true)]);
    }
    let update = |text: &str| -> Option<f64> {
        text.lines()
            .find_map(|l| l.strip_prefix("update_seconds "))
            .and_then(|v| v.trim().parse().ok())
    };
    let mut epochs = Vec::new();
    // (update seconds, setting, output) of every PyTorch run.
    let mut runs: Vec<(f64, String, String)> = Vec::new();
    for _round in 0..2 {
        epochs.push(time_ours()?);
        for &(threads, avx2) in &settings {
            if let Some(text) = torch_run(python, script, &args, threads, avx2) {
                if let Some(u) = update(&text) {
                    let who = format!(
                        "{threads} thread(s), MKL_CBWR {}",
                        if avx2 { "AVX2" } else { "unset" }
                    );
                    runs.push((u, who, text));
                }
            }
        }
    }
    epochs.sort_by(f64::total_cmp);
    ours.epoch = epochs[epochs.len() / 2];
    println!(
        "\nPyTorch reference ({}), {} rounds alternating with our epoch on {cores} thread(s) (ours: {}):",
        script.display(),
        epochs.len(),
        epochs
            .iter()
            .map(|e| format!("{e:.3} s"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (u, who, _) in &runs {
        println!("  {who}: update {u:.3} s");
    }
    let Some((_, who, text)) = runs.iter().min_by(|a, b| a.0.total_cmp(&b.0)) else {
        println!("  (no run printed an update_seconds line)");
        return Ok(());
    };
    println!("  fastest: {who}");
    let text = text.clone();

    for line in text.lines() {
        println!("  {line}");
    }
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
        None => println!("  (no update_seconds line)"),
    }
    Ok(())
}
