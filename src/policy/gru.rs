//! A GRU layer with PyTorch's gate order and parameterisation (`torch.nn.GRU`), its
//! forward pass over a batch of sequences and its backpropagation through time: the
//! groundwork of a gated memory stage, not yet a variant of `Memory`.
//!
//! ```text
//! r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//! z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//! n = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//! h' = (1 - z) * n + z * h
//! ```
//!
//! Parameters, in this order in one flat slice: `weight_ih` (`3H x I`, rows r, z, n),
//! `weight_hh` (`3H x H`), `bias_ih` (`3H`), `bias_hh` (`3H`), as PyTorch stores
//! them. Unit k's group for the penalty is row k of every gate's input and recurrent
//! matrix and entry k of every bias ([`Gru::unit_group`]): with it at zero, the unit's
//! gates are 1/2, its candidate 0, and from a zero start it stays 0.

use super::bptt::Truncation;
use super::gated::{row_dot, sigmoid, Gated, Gates};
use crate::linalg::Real;

/// A GRU of `inputs` inputs and `hidden` units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Gru {
    /// Input width I.
    pub inputs: usize,
    /// Units H.
    pub hidden: usize,
}

/// What the forward pass keeps for BPTT: every step's state and gates.
#[derive(Clone, Debug)]
pub struct GruTape<R> {
    /// `h_0 .. h_T`, `(T + 1) x B x H`.
    pub h: Vec<R>,
    r: Vec<R>,
    z: Vec<R>,
    n: Vec<R>,
    /// `W_hn h + b_hn`, which the reset gate scales.
    hn: Vec<R>,
    batch: usize,
    steps: usize,
}

impl Gated for Gru {
    fn layout(&self) -> Gates {
        Gates {
            gates: 3,
            inputs: self.inputs,
            hidden: self.hidden,
        }
    }
}

impl Gru {
    /// Runs `steps` steps of `batch` sequences: `x` is `T x B x I`, `h0` is `B x H`.
    pub fn forward<R: Real>(
        &self,
        p: &[R],
        x: &[R],
        h0: &[R],
        batch: usize,
        steps: usize,
    ) -> GruTape<R> {
        let (ni, nh, layout) = (self.inputs, self.hidden, self.layout());
        assert_eq!(p.len(), self.num_params(), "GRU parameters");
        assert!(
            x.len() == steps * batch * ni && h0.len() == batch * nh,
            "GRU inputs"
        );
        let (w_ih, w_hh) = (&p[layout.w_ih()], &p[layout.w_hh()]);
        let (b_ih, b_hh) = (&p[layout.b_ih()], &p[layout.b_hh()]);
        let per = batch * nh;
        let mut tape = GruTape {
            h: vec![R::ZERO; (steps + 1) * per],
            r: vec![R::ZERO; steps * per],
            z: vec![R::ZERO; steps * per],
            n: vec![R::ZERO; steps * per],
            hn: vec![R::ZERO; steps * per],
            batch,
            steps,
        };
        tape.h[..per].copy_from_slice(h0);
        for t in 0..steps {
            for b in 0..batch {
                let xb = &x[(t * batch + b) * ni..(t * batch + b + 1) * ni];
                let hb: Vec<R> = tape.h[t * per + b * nh..t * per + (b + 1) * nh].to_vec();
                for k in 0..nh {
                    let gate = |g: usize| {
                        let row = g * nh + k;
                        (
                            row_dot(w_ih, row, xb) + b_ih[row],
                            row_dot(w_hh, row, &hb) + b_hh[row],
                        )
                    };
                    let ((xr, hr), (xz, hz), (xn, hn)) = (gate(0), gate(1), gate(2));
                    let r = sigmoid(xr + hr);
                    let z = sigmoid(xz + hz);
                    let n = (xn + r * hn).tanh();
                    let at = t * per + b * nh + k;
                    (tape.r[at], tape.z[at], tape.n[at], tape.hn[at]) = (r, z, n, hn);
                    tape.h[(t + 1) * per + b * nh + k] = (R::ONE - z) * n + z * hb[k];
                }
            }
        }
        tape
    }

    /// Backpropagation through time of `dh` (`dL/dh_t` for `t = 1..=T`, `T x B x H`,
    /// from whatever reads the states) into `grad` (the parameters', added) and `dx`
    /// (`dL/dx_t`, overwritten); returns `dL/dh_0`. With [`Truncation::OneStep`] each
    /// step's `h_{t-1}` is a constant: nothing flows from one step to the one before.
    pub fn backward<R: Real>(
        &self,
        p: &[R],
        (x, tape): (&[R], &GruTape<R>),
        dh: &[R],
        truncation: Truncation,
        (grad, dx): (&mut [R], &mut [R]),
    ) -> Vec<R> {
        let (ni, nh, batch, steps) = (self.inputs, self.hidden, tape.batch, tape.steps);
        let layout = self.layout();
        let per = batch * nh;
        assert!(
            dh.len() == steps * per && dx.len() == steps * batch * ni,
            "GRU gradients"
        );
        let (w_ih, w_hh) = (&p[layout.w_ih()], &p[layout.w_hh()]);
        let (gi, gh, gbi, gbh) = (layout.w_ih(), layout.w_hh(), layout.b_ih(), layout.b_hh());
        dx.iter_mut().for_each(|v| *v = R::ZERO);
        let mut carry = vec![R::ZERO; per];
        for t in (0..steps).rev() {
            let mut next_carry = vec![R::ZERO; per];
            for b in 0..batch {
                let xb = &x[(t * batch + b) * ni..(t * batch + b + 1) * ni];
                let hb = &tape.h[t * per + b * nh..t * per + (b + 1) * nh];
                for k in 0..nh {
                    let at = t * per + b * nh + k;
                    let (r, z, n, hn) = (tape.r[at], tape.z[at], tape.n[at], tape.hn[at]);
                    let g = dh[at] + carry[b * nh + k];
                    let dn = g * (R::ONE - z);
                    let dz = g * (hb[k] - n);
                    next_carry[b * nh + k] += g * z;
                    let dn_pre = dn * (R::ONE - n * n);
                    let d_hn = dn_pre * r;
                    let dr_pre = dn_pre * hn * r * (R::ONE - r);
                    let dz_pre = dz * z * (R::ONE - z);
                    // Per gate: the pre-activation's gradient from the input side and
                    // from the recurrent side (they differ only for n).
                    for (gate, d_in, d_rec) in
                        [(0, dr_pre, dr_pre), (1, dz_pre, dz_pre), (2, dn_pre, d_hn)]
                    {
                        let row = gate * nh + k;
                        for j in 0..ni {
                            grad[gi.start + row * ni + j] += d_in * xb[j];
                            dx[(t * batch + b) * ni + j] += w_ih[row * ni + j] * d_in;
                        }
                        for j in 0..nh {
                            grad[gh.start + row * nh + j] += d_rec * hb[j];
                            next_carry[b * nh + j] += w_hh[row * nh + j] * d_rec;
                        }
                        grad[gbi.start + row] += d_in;
                        grad[gbh.start + row] += d_rec;
                    }
                }
            }
            carry = match truncation {
                Truncation::Full => next_carry,
                Truncation::OneStep if t > 0 => vec![R::ZERO; per],
                Truncation::OneStep => next_carry,
            };
        }
        carry
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_close, numeric_gradient as numeric};
    use rand::rngs::StdRng;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Uniform};

    /// `L = sum_t w_t . h_t` for fixed weights `w`: its `dL/dh_t` is `w_t`.
    fn loss(gru: &Gru, p: &[f64], x: &[f64], h0: &[f64], w: &[f64], b: usize, t: usize) -> f64 {
        let tape = gru.forward(p, x, h0, b, t);
        tape.h[b * gru.hidden..]
            .iter()
            .zip(w)
            .map(|(h, w)| h * w)
            .sum()
    }

    #[test]
    fn the_gradients_match_finite_differences() {
        let gru = Gru {
            inputs: 3,
            hidden: 4,
        };
        let (b, t) = (2, 5);
        let mut rng = StdRng::seed_from_u64(3);
        let p: Vec<f64> = gru.init_params(&mut rng);
        let u = Uniform::new(-1.0, 1.0).unwrap();
        let x: Vec<f64> = (0..t * b * 3).map(|_| u.sample(&mut rng)).collect();
        let h0: Vec<f64> = (0..b * 4).map(|_| u.sample(&mut rng)).collect();
        let w: Vec<f64> = (0..t * b * 4).map(|_| u.sample(&mut rng)).collect();
        let tape = gru.forward(&p, &x, &h0, b, t);
        let (mut grad, mut dx) = (vec![0.0; p.len()], vec![0.0; x.len()]);
        let dh0 = gru.backward(&p, (&x, &tape), &w, Truncation::Full, (&mut grad, &mut dx));
        let close = |a: &[f64], n: &[f64], what: &str| assert_close(a, n, 1e-7, what);
        close(
            &grad,
            &numeric(&|p| loss(&gru, p, &x, &h0, &w, b, t), &p),
            "parameters",
        );
        close(
            &dx,
            &numeric(&|x| loss(&gru, &p, x, &h0, &w, b, t), &x),
            "dL/dx",
        );
        close(
            &dh0,
            &numeric(&|h| loss(&gru, &p, &x, h, &w, b, t), &h0),
            "dL/dh0",
        );
        // Truncated: equal to differentiating each step with h_{t-1} held at the tape's.
        let (mut g1, mut dx1) = (vec![0.0; p.len()], vec![0.0; x.len()]);
        gru.backward(
            &p,
            (&x, &tape),
            &w,
            Truncation::OneStep,
            (&mut g1, &mut dx1),
        );
        let mut want = vec![0.0; p.len()];
        for s in 0..t {
            let prev = &tape.h[s * b * 4..(s + 1) * b * 4];
            let xs = &x[s * b * 3..(s + 1) * b * 3];
            let ws = &w[s * b * 4..(s + 1) * b * 4];
            let one = |p: &[f64]| loss(&gru, p, xs, prev, ws, b, 1);
            for (acc, g) in want.iter_mut().zip(numeric(&one, &p)) {
                *acc += g;
            }
        }
        close(&g1, &want, "truncated parameters");
    }

    #[test]
    fn a_unit_whose_group_is_zero_stays_zero_from_a_zero_start() {
        let gru = Gru {
            inputs: 2,
            hidden: 3,
        };
        let mut rng = StdRng::seed_from_u64(9);
        let mut p: Vec<f64> = gru.init_params(&mut rng);
        let groups = gru.groups(0);
        assert_eq!((groups.units(), groups.size()), (3, 3 * (2 + 3 + 2)));
        for r in groups.unit(1) {
            p[r.clone()].iter_mut().for_each(|v| *v = 0.0);
        }
        let x: Vec<f64> = (0..20 * 2).map(|i| (i as f64 * 0.37).sin() * 3.0).collect();
        let tape = gru.forward(&p, &x, &[0.0; 3], 1, 20);
        for s in 0..=20 {
            assert_eq!(tape.h[s * 3 + 1], 0.0, "step {s}");
        }
        assert!(tape.h[20 * 3] != 0.0 && tape.h[20 * 3 + 2] != 0.0);
        // Only the incoming half is zero: unit 1's column of W_hh still feeds the others,
        // and it carries nothing there because unit 1 is 0.
    }
}
