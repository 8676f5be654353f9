//! The group-LASSO penalty `lambda * w * ||W_m||_{2,1}` on the rows of the memory layer.
//!
//! `w` is `sqrt(g)` by default, `g` the group size (the number of columns of `W_m`):
//! the usual group-LASSO weighting that the authors' grid and maze code apply; their
//! vision code and the paper's formula use 1 (`[train] group_weight = "one"`).

use crate::linalg::Real;
use crate::policy::{Adam, MemoryGroups};

pub use crate::scenario::{GroupWeight, Penalty};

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

/// The proximal step of `tau * ||.||_2` in the metric `diag(d)` on every row of a
/// row-major `rows x cols` matrix `z`: each row becomes
/// `argmin_w tau ||w|| + 1/2 sum_j d_j (w_j - z_j)^2`.
///
/// The row is zero exactly when `||d z|| <= tau`. Otherwise `w_j = d_j z_j / (d_j + s)`
/// with `s = tau / ||w||`, the root of the increasing `s ||d z / (d + s)|| - tau`,
/// found by bisection (no closed form when the `d_j` differ; with equal `d_j = d` it
/// is the soft-threshold of [`prox`] with `tau / d`).
pub fn prox_scaled<R: Real>(z: &mut [R], d: &[f64], cols: usize, tau: f64) {
    assert_eq!(z.len(), d.len(), "one metric weight per entry");
    for (row, d) in z.chunks_exact_mut(cols).zip(d.chunks_exact(cols)) {
        let dz: f64 = row
            .iter()
            .zip(d)
            .map(|(v, &dj)| (dj * v.to_f64()).powi(2))
            .sum::<f64>()
            .sqrt();
        if dz <= tau {
            row.iter_mut().for_each(|v| *v = R::ZERO);
            continue;
        }
        let f = |s: f64| {
            let norm = row
                .iter()
                .zip(d)
                .map(|(v, &dj)| (dj * v.to_f64() / (dj + s)).powi(2))
                .sum::<f64>()
                .sqrt();
            s * norm - tau
        };
        let (mut lo, mut hi) = (0.0, tau.max(f64::MIN_POSITIVE));
        while f(hi) < 0.0 {
            hi *= 2.0;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let s = 0.5 * (lo + hi);
        for (v, &dj) in row.iter_mut().zip(d) {
            *v = R::from_f64(dj * v.to_f64() / (dj + s));
        }
    }
}

/// Every zero row's cost gradients summed since it became zero, for the zero test of
/// [`Penalty::ProximalAdamAveraged`].
///
/// The test of [`prox_scaled`] at a zero row compares Adam's first moment, an average
/// over about ten batches, with `tau`, so one batch with a large REINFORCE gradient
/// lifts many dead rows at once (docs/measures.md). Regularised dual averaging (Xiao,
/// 2010) keeps a coordinate at zero while the mean of all its gradients is within the
/// penalty's reach; here that mean runs over the epochs since the row died, so its
/// noise falls as one over the root of that time and a row that stays unneeded stays
/// zero, while a row whose gradient keeps pointing away from zero still comes back.
#[derive(Clone, Debug, PartialEq)]
pub struct DeadRows {
    cols: usize,
    /// Per row, the sum of the cost gradient over the epochs since it died.
    sum: Vec<f64>,
    /// Per row, how many epochs that sum holds (0: the row is alive).
    count: Vec<u64>,
}

impl DeadRows {
    /// No row dead yet, for a `rows x cols` matrix.
    pub fn new(rows: usize, cols: usize) -> Self {
        DeadRows {
            cols,
            sum: vec![0.0; rows * cols],
            count: vec![0; rows],
        }
    }

    /// The sums and counts, to save a run's progress.
    pub fn state(&self) -> (&[f64], &[u64]) {
        (&self.sum, &self.count)
    }

    /// Restores what [`DeadRows::state`] returned, refusing another shape.
    pub fn restore(&mut self, sum: Vec<f64>, count: Vec<u64>) -> Result<(), String> {
        if sum.len() != self.sum.len() || count.len() != self.count.len() {
            return Err(format!(
                "dead-row sums for {} x {} entries, this network has {} x {}",
                count.len(),
                sum.len() / count.len().max(1),
                self.count.len(),
                self.cols
            ));
        }
        (self.sum, self.count) = (sum, count);
        Ok(())
    }

    /// After the proximal step: `before` is `W` before the Adam step, `w` after the
    /// prox, `grad` the cost gradient of the step. A row that was zero before adds
    /// `grad` to its sum and is set back to zero unless the mean exceeds `tau`; a row
    /// that is nonzero after the step starts afresh (its sum begins when it next dies).
    pub fn hold<R: Real>(&mut self, before: &[R], w: &mut [R], grad: &[R], tau: f64) {
        let c = self.cols;
        assert!(
            before.len() == self.sum.len()
                && w.len() == self.sum.len()
                && grad.len() == self.sum.len(),
            "one gradient sum per entry of W_m"
        );
        for (i, ((b, row), g)) in before
            .chunks_exact(c)
            .zip(w.chunks_exact_mut(c))
            .zip(grad.chunks_exact(c))
            .enumerate()
        {
            let sum = &mut self.sum[i * c..(i + 1) * c];
            if b.iter().any(|v| *v != R::ZERO) {
                sum.iter_mut().for_each(|s| *s = 0.0);
                self.count[i] = 0;
                continue;
            }
            sum.iter_mut().zip(g).for_each(|(s, g)| *s += g.to_f64());
            self.count[i] += 1;
            let n = self.count[i] as f64;
            let mean = sum.iter().map(|s| (s / n).powi(2)).sum::<f64>().sqrt();
            if mean <= tau {
                row.iter_mut().for_each(|v| *v = R::ZERO);
            } else if row.iter().any(|v| *v != R::ZERO) {
                // Revived (both averages beyond the penalty's reach).
                sum.iter_mut().for_each(|s| *s = 0.0);
                self.count[i] = 0;
            }
        }
    }
}

/// `sqrt(cols) * sum_i ||row_i(W)||_2` of a row-major `rows x cols` matrix (no lambda):
/// the `group_lasso` curve, comparable across runs whatever their `group_weight`.
pub fn value<R: Real>(w: &[R], cols: usize) -> f64 {
    weighted(w, cols, GroupWeight::SqrtSize)
}

/// `weight * sum_i ||row_i(W)||_2` (no lambda): the penalty a learner minimises.
pub fn weighted<R: Real>(w: &[R], cols: usize, weight: GroupWeight) -> f64 {
    weight.factor(cols)
        * w.chunks_exact(cols)
            .map(|row| {
                row.iter()
                    .map(|v| v.to_f64() * v.to_f64())
                    .sum::<f64>()
                    .sqrt()
            })
            .sum::<f64>()
}

/// `grad += lambda * weight * row_i / ||row_i||` for every row.
///
/// At an all-zero row the norm is not differentiable; we take the subgradient 0
/// (the minimum-norm element of the subdifferential), so a dead row stays dead
/// unless the cost gradient revives it.
pub fn add_gradient<R: Real>(
    w: &[R],
    cols: usize,
    lambda: f64,
    weight: GroupWeight,
    grad: &mut [R],
) {
    if lambda == 0.0 {
        return;
    }
    let scale = lambda * weight.factor(cols);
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

/// The penalty as a learner composes it, on the memory units' groups (row k of `W_m`
/// for today's memory): a learner adds [`GroupLasso::add_subgradient`] to its
/// gradient, and brackets its optimiser's step with [`GroupLasso::before_step`] and
/// [`GroupLasso::after_step`], which take the proximal step of the proximal variants.
/// Every row-wise routine above runs on the groups gathered as one matrix.
#[derive(Clone, Debug)]
pub struct GroupLasso {
    /// Its weight; 0: no penalty at all.
    pub lambda: f64,
    /// In the gradient, or as a proximal step after the optimiser's.
    pub penalty: Penalty,
    /// The factor of each group norm besides lambda.
    pub group_weight: GroupWeight,
    /// Which parameters form each memory unit's group.
    pub groups: MemoryGroups,
    /// The dead groups' gradient sums of `penalty = "proximal-adam-averaged"` (part of
    /// a run's progress).
    pub dead_rows: Option<DeadRows>,
}

impl GroupLasso {
    /// The penalty `lambda w sum_k ||group_k||_2` on `groups`.
    pub fn new(
        lambda: f64,
        penalty: Penalty,
        group_weight: GroupWeight,
        groups: MemoryGroups,
    ) -> Self {
        let dead_rows = (penalty == Penalty::ProximalAdamAveraged)
            .then(|| DeadRows::new(groups.units(), groups.size()));
        GroupLasso {
            lambda,
            penalty,
            group_weight,
            groups,
            dead_rows,
        }
    }

    /// `lambda w sum_k ||group_k||` at `params`.
    pub fn value<R: Real>(&self, params: &[R]) -> f64 {
        let g = &self.groups;
        self.lambda * weighted(&g.gather(params), g.size(), self.group_weight)
    }

    /// `sqrt(g) sum_k ||group_k||` at `params`, without lambda: the `group_lasso` curve.
    pub fn curve<R: Real>(&self, params: &[R]) -> f64 {
        value(&self.groups.gather(params), self.groups.size())
    }

    /// With `penalty = "subgradient"`: adds its gradient at `params` to `grad`.
    pub fn add_subgradient<R: Real>(&self, params: &[R], grad: &mut [R]) {
        if self.penalty == Penalty::Subgradient {
            let g = &self.groups;
            let mut dg = g.gather(grad);
            add_gradient(
                &g.gather(params),
                g.size(),
                self.lambda,
                self.group_weight,
                &mut dg,
            );
            g.scatter(&dg, grad);
        }
    }

    /// What [`GroupLasso::after_step`] needs of the parameters before the optimiser's
    /// step (the groups, where dead ones are kept).
    pub fn before_step<R: Real>(&self, params: &[R]) -> Option<Vec<R>> {
        self.dead_rows.as_ref().map(|_| self.groups.gather(params))
    }

    /// After Adam's step on `params` (from `before`, with the cost gradient `grad`):
    /// the proximal step with Adam's step size (`"proximal"`), or in Adam's metric
    /// (`"proximal-adam"`, and `"proximal-adam-averaged"` holding dead groups at zero
    /// while the mean of their gradients is within reach); nothing for the
    /// subgradient, nor when lambda is 0.
    pub fn after_step<R: Real>(
        &mut self,
        params: &mut [R],
        grad: &[R],
        adam: &Adam<R>,
        before: Option<Vec<R>>,
    ) {
        let g = &self.groups;
        let size = g.size();
        let tau = self.lambda * self.group_weight.factor(size);
        match self.penalty {
            _ if self.lambda == 0.0 => {}
            Penalty::Subgradient => {}
            Penalty::Proximal => {
                // The penalty's proximal step with Adam's step size (docs/measures.md).
                let threshold = adam.learning_rate * tau;
                let mut w = g.gather(params);
                prox(&mut w, size, threshold);
                g.scatter(&w, params);
            }
            Penalty::ProximalAdam | Penalty::ProximalAdamAveraged => {
                let d: Vec<f64> = g.ranges().flat_map(|r| adam.metric(r.clone())).collect();
                let mut w = g.gather(params);
                prox_scaled(&mut w, &d, size, tau);
                if let (Some(dead), Some(before)) = (&mut self.dead_rows, &before) {
                    dead.hold(before, &mut w, &g.gather(grad), tau);
                }
                g.scatter(&w, params);
            }
        }
    }
}
