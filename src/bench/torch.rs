//! The PyTorch reference of one maze update (`benches/reference/torch_update.py`),
//! run with the interpreter given by `--python`.

use crate::error::{Error, Result};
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

pub(super) fn torch_reference(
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
