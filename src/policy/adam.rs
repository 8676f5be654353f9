//! Adam (Kingma and Ba, 2015) on a flat parameter vector.

use crate::linalg::Real;

/// Adam's moment estimates and settings.
#[derive(Clone, Debug)]
pub struct Adam<R> {
    /// Step size alpha.
    pub learning_rate: f64,
    /// Decay of the first moment.
    pub beta1: f64,
    /// Decay of the second moment.
    pub beta2: f64,
    /// Added to the root of the second moment.
    pub epsilon: f64,
    m: Vec<R>,
    v: Vec<R>,
    t: i32,
}

impl<R: Real> Adam<R> {
    /// Adam with PyTorch's defaults (betas 0.9 / 0.999, eps 1e-8) for `n` parameters.
    pub fn new(n: usize, learning_rate: f64) -> Self {
        Adam {
            learning_rate,
            beta1: 0.9,
            beta2: 0.999,
            epsilon: 1e-8,
            m: vec![R::ZERO; n],
            v: vec![R::ZERO; n],
            t: 0,
        }
    }

    /// Number of steps taken.
    pub fn steps(&self) -> i32 {
        self.t
    }

    /// The moment estimates and the step count, to save a run's progress.
    pub fn state(&self) -> (&[R], &[R], i32) {
        (&self.m, &self.v, self.t)
    }

    /// Restores what [`Adam::state`] returned; the moments must have this optimiser's size.
    pub fn restore(&mut self, m: Vec<R>, v: Vec<R>, t: i32) {
        assert_eq!(m.len(), self.m.len(), "first moment of another size");
        assert_eq!(v.len(), self.v.len(), "second moment of another size");
        (self.m, self.v, self.t) = (m, v, t);
    }

    /// The metric of the last step on the parameters `range`: `(sqrt(v_hat) + eps) / lr`
    /// per parameter, so that the step was `m_hat / metric`.
    pub fn metric(&self, range: std::ops::Range<usize>) -> Vec<f64> {
        let c2 = 1.0 - self.beta2.powi(self.t.max(1));
        self.v[range]
            .iter()
            .map(|v| ((v.to_f64() / c2).sqrt() + self.epsilon) / self.learning_rate)
            .collect()
    }

    /// `params <- params - lr * m_hat / (sqrt(v_hat) + eps)`.
    pub fn step(&mut self, params: &mut [R], grad: &[R]) {
        assert_eq!(params.len(), self.m.len());
        assert_eq!(grad.len(), self.m.len());
        self.t += 1;
        let (b1, b2) = (R::from_f64(self.beta1), R::from_f64(self.beta2));
        let c1 = R::from_f64(1.0 - self.beta1.powi(self.t));
        let c2 = R::from_f64(1.0 - self.beta2.powi(self.t));
        let lr = R::from_f64(self.learning_rate);
        let eps = R::from_f64(self.epsilon);
        for i in 0..params.len() {
            let g = grad[i];
            self.m[i] = b1 * self.m[i] + (R::ONE - b1) * g;
            self.v[i] = b2 * self.v[i] + (R::ONE - b2) * g * g;
            let mhat = self.m[i] / c1;
            let vhat = self.v[i] / c2;
            params[i] -= lr * mhat / (vhat.sqrt() + eps);
        }
    }
}
