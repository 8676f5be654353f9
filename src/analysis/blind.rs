//! The blind phase of an AMR-PG run, read from its training curves: the group-LASSO
//! term wipes the memory layer's incoming weights at some epoch (the penalty falls
//! below 1 % of its start), and the sampled success may then stay near zero for a
//! long time before the policy regrows.

/// The success curve's window: one epoch's sampled success is noisy, and the write-ups
/// quote a 20-epoch mean.
pub const WINDOW: usize = 20;

/// What the curves say about the blind phase.
#[derive(Clone, Debug, PartialEq)]
pub struct BlindPhase {
    /// First epoch at which the penalty term is below 1 % of its start.
    pub wiped_at: usize,
    /// The lowest 20-epoch mean success from that epoch on.
    pub lowest: f64,
    /// Epochs from `wiped_at` on with a 20-epoch mean success below 1 %.
    pub blind_epochs: usize,
    /// The first and last of those epochs.
    pub blind_span: Option<(usize, usize)>,
    /// First epoch after the blind span (or `wiped_at`) with a mean success of 0.2 or more.
    pub back_at: Option<usize>,
    /// First epoch after the blind span's first epoch with a mean success of 0.2 or
    /// more: the recovery, where a run relapses below 1 % later (then `back_at` is
    /// after the relapse).
    pub first_back: Option<usize>,
    /// The mean success over the last 20 epochs.
    pub last: f64,
}

/// The `WINDOW`-epoch trailing mean of `v` (shorter at the start).
pub fn trailing_mean(v: &[f64]) -> Vec<f64> {
    (0..v.len())
        .map(|i| {
            let w = &v[i.saturating_sub(WINDOW - 1)..=i];
            w.iter().sum::<f64>() / w.len() as f64
        })
        .collect()
}

/// The blind phase of a run with these `penalty` and `success` curves (a value per
/// epoch), or `None` if the penalty never falls below 1 % of its start.
pub fn blind_phase(penalty: &[f64], success: &[f64]) -> Option<BlindPhase> {
    let start = *penalty.first()?;
    let wiped_at = penalty.iter().position(|&g| g < 0.01 * start)?;
    let mean = trailing_mean(success);
    if wiped_at >= mean.len() {
        return None;
    }
    let blind: Vec<usize> = (wiped_at..mean.len()).filter(|&i| mean[i] < 0.01).collect();
    let blind_span = blind.first().zip(blind.last()).map(|(&a, &b)| (a, b));
    let from = blind_span.map_or(wiped_at, |(_, b)| b);
    let first = blind_span.map_or(wiped_at, |(a, _)| a);
    Some(BlindPhase {
        wiped_at,
        lowest: mean[wiped_at..]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
        blind_epochs: blind.len(),
        blind_span,
        back_at: (from..mean.len()).find(|&i| mean[i] >= 0.2),
        first_back: (first..mean.len()).find(|&i| mean[i] >= 0.2),
        last: mean[mean.len() - 1],
    })
}

impl std::fmt::Display for BlindPhase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "penalty below 1 % at epoch {}; success ({WINDOW}-epoch mean) lowest {:.2} after it, below 1 % on {} epochs",
            self.wiped_at, self.lowest, self.blind_epochs
        )?;
        if let Some((a, b)) = self.blind_span {
            write!(f, " (epochs {a}-{b})")?;
        }
        match (self.first_back, self.back_at) {
            (Some(a), Some(b)) if a < b => write!(
                f,
                ", back to 0.2 at epoch {a} (and, after its last epoch below 1 %, at epoch {b})"
            )?,
            (Some(a), None) => write!(
                f,
                ", back to 0.2 at epoch {a} (not again after its last epoch below 1 %)"
            )?,
            (_, Some(b)) => write!(f, ", back to 0.2 at epoch {b}")?,
            (None, None) => write!(f, ", never back to 0.2")?,
        }
        write!(f, ", final {:.2}", self.last)
    }
}
