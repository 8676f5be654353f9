//! The blind phase of trained AMR-PG checkpoints, read from their training curves:
//! the epoch at which the penalty term `sqrt(g) sum ||W_m,i||` falls below 1 % of its
//! start, and the sampled success (20-epoch mean) from then on.
//!
//! `cargo run --release --example blind_phase -- CHECKPOINT...`

use amr::train::checkpoint::Checkpoint;
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    if paths.is_empty() {
        eprintln!("usage: blind_phase CHECKPOINT...");
        return ExitCode::FAILURE;
    }
    for path in &paths {
        match Checkpoint::load(Path::new(path)) {
            Ok(c) => println!("{path}: {}", report(&c)),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}

fn curve<'c>(c: &'c Checkpoint, name: &str) -> Option<&'c [f64]> {
    c.curves
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| v.as_slice())
}

fn report(c: &Checkpoint) -> String {
    let (Some(penalty), Some(success)) = (curve(c, "group_lasso"), curve(c, "success")) else {
        return "no group_lasso or success curve".into();
    };
    let Some(wiped) = penalty.iter().position(|&g| g < 0.01 * penalty[0]) else {
        return "the penalty term never falls below 1 % of its start".into();
    };
    // The sampled success of one epoch is noisy; a 20-epoch mean is what the docs quote.
    let mean: Vec<f64> = (0..success.len())
        .map(|i| {
            let w = &success[i.saturating_sub(19)..=i];
            w.iter().sum::<f64>() / w.len() as f64
        })
        .collect();
    let blind: Vec<usize> = (wiped..mean.len()).filter(|&i| mean[i] < 0.01).collect();
    let lowest = mean[wiped..].iter().copied().fold(f64::INFINITY, f64::min);
    let span = match (blind.first(), blind.last()) {
        (Some(a), Some(b)) => format!(" (epochs {a}-{b})"),
        _ => String::new(),
    };
    let back = (blind.last().copied().unwrap_or(wiped)..mean.len()).find(|&i| mean[i] >= 0.2);
    format!(
        "penalty below 1 % at epoch {wiped}; success (20-epoch mean) lowest {lowest:.2} after it, below 1 % on {} epochs{span}, {}, final {:.2}",
        blind.len(),
        back.map_or("never back to 0.2".into(), |e| format!("back to 0.2 at epoch {e}")),
        mean[mean.len() - 1]
    )
}
