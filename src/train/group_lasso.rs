//! The group-LASSO penalty `lambda * sqrt(g) * ||W_m||_{2,1}` on the rows of the memory layer.
//!
//! `g` is the group size (the number of columns of `W_m`), the usual group-LASSO
//! weighting that the authors' code applies.

use crate::linalg::Real;
use serde::Deserialize;

/// How the penalty enters the update.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Penalty {
    /// Its subgradient is added to the gradient before the Adam step (the paper's
    /// Algorithm 1): dead rows jitter around zero at about Adam's step size.
    Subgradient,
    /// After each Adam step on the cost gradient alone, every row of `W_m` is
    /// shrunk by the group soft-threshold, so dead rows are exactly zero.
    Proximal,
}

/// The proximal step of `threshold * ||.||_2` on every row of a row-major
/// `rows x cols` matrix: `row <- row * max(0, 1 - threshold / ||row||)`; a row whose
/// norm is at most `threshold` becomes exactly zero.
pub fn prox<R: Real>(w: &mut [R], cols: usize, threshold: f64) {
    for row in w.chunks_exact_mut(cols) {
        let norm = row
            .iter()
            .map(|v| v.to_f64() * v.to_f64())
            .sum::<f64>()
            .sqrt();
        let keep = if norm > threshold {
            1.0 - threshold / norm
        } else {
            0.0
        };
        let k = R::from_f64(keep);
        row.iter_mut()
            .for_each(|v| *v = if keep == 0.0 { R::ZERO } else { *v * k });
    }
}

/// `sqrt(cols) * sum_i ||row_i(W)||_2` of a row-major `rows x cols` matrix (no lambda).
pub fn value<R: Real>(w: &[R], cols: usize) -> f64 {
    let g = (cols as f64).sqrt();
    g * w
        .chunks_exact(cols)
        .map(|row| {
            row.iter()
                .map(|v| v.to_f64() * v.to_f64())
                .sum::<f64>()
                .sqrt()
        })
        .sum::<f64>()
}

/// `grad += lambda * sqrt(cols) * row_i / ||row_i||` for every row.
///
/// At an all-zero row the norm is not differentiable; we take the subgradient 0
/// (the minimum-norm element of the subdifferential), so a dead row stays dead
/// unless the cost gradient revives it.
pub fn add_gradient<R: Real>(w: &[R], cols: usize, lambda: f64, grad: &mut [R]) {
    if lambda == 0.0 {
        return;
    }
    let scale = lambda * (cols as f64).sqrt();
    for (row, grow) in w.chunks_exact(cols).zip(grad.chunks_exact_mut(cols)) {
        let norm = row
            .iter()
            .map(|v| v.to_f64() * v.to_f64())
            .sum::<f64>()
            .sqrt();
        if norm > 0.0 {
            let k = R::from_f64(scale / norm);
            for (g, &v) in grow.iter_mut().zip(row) {
                *g += k * v;
            }
        }
    }
}
