//! Memory saliency (paper section 4.3) and the effective memory dimension.

use crate::linalg::Real;

/// Saliency of every memory dimension: `sum_j |W_m(i, j)|`, an upper bound on `|m_t(i)|`
/// when the memory layer's inputs pass through tanh.
pub fn saliency<R: Real>(w_m: &[R], cols: usize) -> Vec<f64> {
    w_m.chunks_exact(cols)
        .map(|row| row.iter().map(|v| v.abs().to_f64()).sum())
        .collect()
}

/// Which dimensions survive the cut-off rule: those whose saliency is *not* at least
/// `cutoff` times smaller than the largest one (`s_i > max / cutoff`).
pub fn kept_dimensions(saliency: &[f64], cutoff: f64) -> Vec<usize> {
    let max = saliency.iter().copied().fold(0.0, f64::max);
    if max <= 0.0 {
        return Vec::new();
    }
    (0..saliency.len())
        .filter(|&i| saliency[i] * cutoff > max)
        .collect()
}

/// The effective memory dimension: how many dimensions survive the cut-off.
pub fn effective_dimension(saliency: &[f64], cutoff: f64) -> usize {
    kept_dimensions(saliency, cutoff).len()
}
