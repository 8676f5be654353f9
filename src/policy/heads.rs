//! Action distributions `pi(u | m)` parameterised by the network's head output.

use crate::linalg::Real;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// A distribution over actions whose parameters are the head output `z`.
pub trait ActionHead {
    /// One action (a discrete index, or a continuous command).
    type Action: Copy + Default + Send + Sync + std::fmt::Debug;
    /// Width of `z`.
    fn dim(&self) -> usize;
    /// Draws `u ~ pi(. | z)`.
    fn sample<R: Real>(&self, z: &[R], rng: &mut impl Rng) -> Self::Action;
    /// The most likely action (used for greedy evaluation).
    fn mode<R: Real>(&self, z: &[R]) -> Self::Action;
    /// `log pi(u | z)`.
    fn log_prob<R: Real>(&self, z: &[R], u: Self::Action) -> R;
    /// `dz += scale * d log pi(u | z) / dz`.
    fn add_grad_log_prob<R: Real>(&self, z: &[R], u: Self::Action, scale: R, dz: &mut [R]);
    /// The entropy of `pi(. | z)` (PPO's bonus).
    fn entropy<R: Real>(&self, z: &[R]) -> f64;
    /// `dz += scale * d entropy / dz`.
    fn add_grad_entropy<R: Real>(&self, z: &[R], scale: R, dz: &mut [R]);
}

/// `ln(2 pi e) / 2`: a unit Gaussian's entropy.
const GAUSSIAN_ENTROPY: f64 = 1.418_938_533_204_672_7;

/// Softmax over `n` discrete actions.
#[derive(Clone, Copy, Debug)]
pub struct Categorical {
    /// Number of actions.
    pub n: usize,
}

impl Categorical {
    /// The logits: the first `n` entries of `z` (a network may add outputs after them,
    /// as PPO's value).
    fn logits<'z, R>(&self, z: &'z [R]) -> &'z [R] {
        &z[..self.n]
    }
}

fn log_sum_exp<R: Real>(z: &[R]) -> R {
    let max = z
        .iter()
        .copied()
        .fold(z[0], |a, b| if b > a { b } else { a });
    let s = z.iter().fold(R::ZERO, |s, &v| s + (v - max).exp());
    max + s.ln()
}

impl ActionHead for Categorical {
    type Action = usize;

    fn dim(&self) -> usize {
        self.n
    }

    fn sample<R: Real>(&self, z: &[R], rng: &mut impl Rng) -> usize {
        let z = self.logits(z);
        let lse = log_sum_exp(z);
        let mut u: f64 = rng.random();
        for (i, &v) in z.iter().enumerate() {
            u -= (v - lse).exp().to_f64();
            if u < 0.0 {
                return i;
            }
        }
        // Rounding left a sliver of probability mass: give it to the last action.
        self.n - 1
    }

    fn mode<R: Real>(&self, z: &[R]) -> usize {
        crate::linalg::argmax(self.logits(z))
    }

    fn log_prob<R: Real>(&self, z: &[R], u: usize) -> R {
        let z = self.logits(z);
        z[u] - log_sum_exp(z)
    }

    fn add_grad_log_prob<R: Real>(&self, z: &[R], u: usize, scale: R, dz: &mut [R]) {
        let (z, dz) = (self.logits(z), &mut dz[..self.n]);
        let lse = log_sum_exp(z);
        for (i, (d, &v)) in dz.iter_mut().zip(z).enumerate() {
            let p = (v - lse).exp();
            let onehot = if i == u { R::ONE } else { R::ZERO };
            *d += scale * (onehot - p);
        }
    }

    fn entropy<R: Real>(&self, z: &[R]) -> f64 {
        let z = self.logits(z);
        let lse = log_sum_exp(z).to_f64();
        -z.iter()
            .map(|v| {
                let lp = v.to_f64() - lse;
                lp.exp() * lp
            })
            .sum::<f64>()
    }

    /// `dH / dz_j = -p_j (log p_j + H)`.
    fn add_grad_entropy<R: Real>(&self, z: &[R], scale: R, dz: &mut [R]) {
        let (z, dz) = (self.logits(z), &mut dz[..self.n]);
        let lse = log_sum_exp(z).to_f64();
        let h = self.entropy(z);
        for (d, v) in dz.iter_mut().zip(z) {
            let lp = v.to_f64() - lse;
            *d += scale * R::from_f64(-lp.exp() * (lp + h));
        }
    }
}

/// One-dimensional Gaussian: `z = [mean_raw, log_var]`, mean `= mean_scale * mean_raw`,
/// variance `= exp(log_var) + min_variance` (the authors' parameterisation).
#[derive(Clone, Copy, Debug)]
pub struct Gaussian {
    /// Factor from the network output to the command's mean.
    pub mean_scale: f64,
    /// Floor added to the variance so that it cannot collapse to zero.
    pub min_variance: f64,
}

impl Gaussian {
    fn mean_var<R: Real>(&self, z: &[R]) -> (f64, f64, f64) {
        let mean = self.mean_scale * z[0].to_f64();
        let ev = z[1].to_f64().exp();
        (mean, ev + self.min_variance, ev)
    }
}

impl ActionHead for Gaussian {
    /// The unclipped sample; the environment clips it to its command range.
    type Action = f64;

    fn dim(&self) -> usize {
        2
    }

    fn sample<R: Real>(&self, z: &[R], rng: &mut impl Rng) -> f64 {
        let (mean, var, _) = self.mean_var(z);
        let eps: f64 = StandardNormal.sample(rng);
        mean + var.sqrt() * eps
    }

    fn mode<R: Real>(&self, z: &[R]) -> f64 {
        self.mean_var(z).0
    }

    fn log_prob<R: Real>(&self, z: &[R], u: f64) -> R {
        let mean = R::from_f64(self.mean_scale) * z[0];
        let var = z[1].exp() + R::from_f64(self.min_variance);
        let d = R::from_f64(u) - mean;
        let two_pi = R::from_f64(2.0 * std::f64::consts::PI);
        -(two_pi * var).ln() / R::from_f64(2.0) - d * d / (R::from_f64(2.0) * var)
    }

    fn add_grad_log_prob<R: Real>(&self, z: &[R], u: f64, scale: R, dz: &mut [R]) {
        let (mean, var, ev) = self.mean_var(z);
        let d = u - mean;
        let dmean = d / var;
        let dvar = -0.5 / var + 0.5 * d * d / (var * var);
        dz[0] += scale * R::from_f64(dmean * self.mean_scale);
        dz[1] += scale * R::from_f64(dvar * ev);
    }

    fn entropy<R: Real>(&self, z: &[R]) -> f64 {
        GAUSSIAN_ENTROPY + 0.5 * self.mean_var(z).1.ln()
    }

    fn add_grad_entropy<R: Real>(&self, z: &[R], scale: R, dz: &mut [R]) {
        let (_, var, ev) = self.mean_var(z);
        dz[1] += scale * R::from_f64(0.5 / var * ev);
    }
}

/// Two independent Gaussians (the vision kind's linear and angular command):
/// `z = [mean_raw_0, mean_raw_1, log_var_0, log_var_1]`, each mean `mean_scale *
/// mean_raw` (or `mean_scale * tanh(mean_raw)`, bounded), each variance
/// `exp(log_var) + min_variance`. Or, with `squashed`, the authors' tanh-squashed
/// Gaussian: `z = [mean_raw_0, mean_raw_1, log_std_0, log_std_1]`, each mean
/// `mean_scale * mean_raw`, each log-std clipped to the range; the action is the sample
/// before the squash, which the environment applies.
#[derive(Clone, Copy, Debug)]
pub struct GaussianPair {
    /// Factor from the network output to each mean.
    pub mean_scale: f64,
    /// Floor added to each variance.
    pub min_variance: f64,
    /// Whether the means pass through tanh first, so that they stay within
    /// `mean_scale` of zero (with commands clipped to `[-1, 1]`, an unbounded mean
    /// drifts out of that range, where no sample changes anything any more).
    pub tanh_mean: bool,
    /// The log-std range of the tanh-squashed Gaussian (which then ignores
    /// `min_variance` and `tanh_mean`); none: the plain Gaussian.
    pub squashed: Option<[f64; 2]>,
}

/// `ln(1 - tanh(u)^2)`, exact for large `|u|` where `tanh` rounds to 1.
fn log_squash_slope(u: f64) -> f64 {
    let a = u.abs();
    2.0 * (std::f64::consts::LN_2 - a - (-2.0 * a).exp().ln_1p())
}

impl GaussianPair {
    /// Mean, variance, `d mean / d z_mean` and `d var / d z_spread` of dimension `d`.
    fn moments<R: Real>(&self, z: &[R], d: usize) -> (f64, f64, f64, f64) {
        let raw = z[d].to_f64();
        if let Some([low, high]) = self.squashed {
            let s = z[d + 2].to_f64();
            let var = (2.0 * s.clamp(low, high)).exp();
            // The clip passes no gradient outside its range.
            let dvar = if (low..=high).contains(&s) {
                2.0 * var
            } else {
                0.0
            };
            return (self.mean_scale * raw, var, self.mean_scale, dvar);
        }
        let (mean, dmean) = if self.tanh_mean {
            let t = raw.tanh();
            (self.mean_scale * t, self.mean_scale * (1.0 - t * t))
        } else {
            (self.mean_scale * raw, self.mean_scale)
        };
        let ev = z[d + 2].to_f64().exp();
        (mean, ev + self.min_variance, dmean, ev)
    }
}

impl ActionHead for GaussianPair {
    /// The two samples before the environment clips (or, squashed, squashes) them.
    type Action = [f64; 2];

    fn dim(&self) -> usize {
        4
    }

    fn sample<R: Real>(&self, z: &[R], rng: &mut impl Rng) -> [f64; 2] {
        // Dimension 0 first, then 1: the order fixes the random stream.
        let mut u = [0.0; 2];
        for (d, v) in u.iter_mut().enumerate() {
            let (mean, var, _, _) = self.moments(z, d);
            let eps: f64 = StandardNormal.sample(rng);
            *v = mean + var.sqrt() * eps;
        }
        u
    }

    fn mode<R: Real>(&self, z: &[R]) -> [f64; 2] {
        [self.moments(z, 0).0, self.moments(z, 1).0]
    }

    /// With `squashed`, the density of the squashed command `tanh(u)`: the Gaussian's
    /// minus `ln(1 - tanh(u)^2)`, a term that does not depend on `z`.
    fn log_prob<R: Real>(&self, z: &[R], u: [f64; 2]) -> R {
        let two = R::from_f64(2.0);
        let two_pi = R::from_f64(2.0 * std::f64::consts::PI);
        let mut lp = R::ZERO;
        for (d, &ud) in u.iter().enumerate() {
            let raw = z[d];
            let (mean, var) = match self.squashed {
                Some([low, high]) => {
                    let s = z[d + 2].to_f64();
                    let clipped = if (low..=high).contains(&s) {
                        z[d + 2]
                    } else {
                        R::from_f64(s.clamp(low, high))
                    };
                    lp -= R::from_f64(log_squash_slope(ud));
                    (R::from_f64(self.mean_scale) * raw, (two * clipped).exp())
                }
                None => {
                    let m = if self.tanh_mean { raw.tanh() } else { raw };
                    (
                        R::from_f64(self.mean_scale) * m,
                        z[d + 2].exp() + R::from_f64(self.min_variance),
                    )
                }
            };
            let diff = R::from_f64(ud) - mean;
            lp += -(two_pi * var).ln() / two - diff * diff / (two * var);
        }
        lp
    }

    fn add_grad_log_prob<R: Real>(&self, z: &[R], u: [f64; 2], scale: R, dz: &mut [R]) {
        for (d, &ud) in u.iter().enumerate() {
            let (mean, var, dmean, dvar) = self.moments(z, d);
            let diff = ud - mean;
            dz[d] += scale * R::from_f64(diff / var * dmean);
            dz[d + 2] += scale * R::from_f64((-0.5 / var + 0.5 * diff * diff / (var * var)) * dvar);
        }
    }

    /// With `squashed`, the Gaussian's entropy before the squash (the squashed one has
    /// no closed form; the squash adds a term that does not depend on `z` only per
    /// sample).
    fn entropy<R: Real>(&self, z: &[R]) -> f64 {
        (0..2)
            .map(|d| GAUSSIAN_ENTROPY + 0.5 * self.moments(z, d).1.ln())
            .sum()
    }

    fn add_grad_entropy<R: Real>(&self, z: &[R], scale: R, dz: &mut [R]) {
        for d in 0..2 {
            let (_, var, _, dvar) = self.moments(z, d);
            dz[d + 2] += scale * R::from_f64(0.5 / var * dvar);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_close, numeric_gradient};

    /// Checks `add_grad_entropy` against central differences of `entropy` at `z`.
    fn check_entropy_gradient(head: &impl ActionHead, z: &[f64]) {
        let mut g = vec![0.0; z.len()];
        head.add_grad_entropy(z, 1.0, &mut g);
        let numeric = numeric_gradient(&|z| head.entropy(z), z);
        assert_close(&g, &numeric, 1e-7, "d entropy / dz");
    }

    #[test]
    fn every_heads_entropy_gradient_matches_finite_differences() {
        let cat = Categorical { n: 4 };
        check_entropy_gradient(&cat, &[0.3, -1.2, 0.8, 0.0]);
        // Uniform logits: the entropy is ln n and flat.
        assert!((cat.entropy(&[0.5f64; 4]) - 4f64.ln()).abs() < 1e-12);
        let g = Gaussian {
            mean_scale: 0.5,
            min_variance: 0.01,
        };
        check_entropy_gradient(&g, &[0.4, -0.7]);
        for squashed in [None, Some([-5.0, 2.0]), Some([-0.5, 0.1])] {
            let pair = GaussianPair {
                mean_scale: 0.8,
                min_variance: 0.02,
                tanh_mean: true,
                squashed,
            };
            // The second log-std lies outside the narrow range: no gradient there.
            check_entropy_gradient(&pair, &[0.2, -0.3, -0.4, 0.6]);
        }
        // A unit Gaussian (log var 0, no floor): ln(2 pi e) / 2.
        let unit = Gaussian {
            mean_scale: 1.0,
            min_variance: 0.0,
        };
        assert!((unit.entropy(&[0.0f64, 0.0]) - GAUSSIAN_ENTROPY).abs() < 1e-15);
        assert!(
            (GAUSSIAN_ENTROPY - 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln())
                .abs()
                < 1e-15
        );
    }
}
