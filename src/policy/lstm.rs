//! An LSTM layer with PyTorch's gate order and parameterisation (`torch.nn.LSTM`), its
//! forward pass over a batch of sequences and its backpropagation through time: the
//! groundwork of a gated memory stage, not yet a variant of `Memory`.
//!
//! ```text
//! i = sigmoid(W_ii x + b_ii + W_hi h + b_hi)      f = sigmoid(W_if x + b_if + W_hf h + b_hf)
//! g = tanh(W_ig x + b_ig + W_hg h + b_hg)         o = sigmoid(W_io x + b_io + W_ho h + b_ho)
//! c' = f * c + i * g                              h' = o * tanh(c')
//! ```
//!
//! Parameters, in this order in one flat slice: `weight_ih` (`4H x I`, rows i, f, g,
//! o), `weight_hh` (`4H x H`), `bias_ih` (`4H`), `bias_hh` (`4H`). Unit k's group is
//! row k of every gate's input and recurrent matrix and entry k of every bias: with it
//! at zero the unit's gates are 1/2 and its candidate 0, so from a zero start its cell
//! and its output stay 0. The memory a step carries is `(h, c)`.

use super::bptt::Truncation;
use super::gated::{row_dot, sigmoid, Gated, Gates};
use crate::linalg::Real;

/// An LSTM of `inputs` inputs and `hidden` units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lstm {
    /// Input width I.
    pub inputs: usize,
    /// Units H.
    pub hidden: usize,
}

/// What the forward pass keeps for BPTT.
#[derive(Clone, Debug)]
pub struct LstmTape<R> {
    /// `h_0 .. h_T`, `(T + 1) x B x H`.
    pub h: Vec<R>,
    /// `c_0 .. c_T`, `(T + 1) x B x H`.
    pub c: Vec<R>,
    /// The gates `i, f, g, o` of every step, `T x B x H` each, side by side.
    gates: [Vec<R>; 4],
    batch: usize,
    steps: usize,
}

impl Gated for Lstm {
    fn layout(&self) -> Gates {
        Gates {
            gates: 4,
            inputs: self.inputs,
            hidden: self.hidden,
        }
    }
}

impl Lstm {
    /// Runs `steps` steps of `batch` sequences: `x` is `T x B x I`, `(h0, c0)` `B x H`.
    pub fn forward<R: Real>(
        &self,
        p: &[R],
        x: &[R],
        (h0, c0): (&[R], &[R]),
        batch: usize,
        steps: usize,
    ) -> LstmTape<R> {
        let (ni, nh, layout) = (self.inputs, self.hidden, self.layout());
        assert_eq!(p.len(), self.num_params(), "LSTM parameters");
        assert!(x.len() == steps * batch * ni && h0.len() == batch * nh && c0.len() == batch * nh);
        let (w_ih, w_hh) = (&p[layout.w_ih()], &p[layout.w_hh()]);
        let (b_ih, b_hh) = (&p[layout.b_ih()], &p[layout.b_hh()]);
        let per = batch * nh;
        let zeros = || vec![R::ZERO; steps * per];
        let mut tape = LstmTape {
            h: vec![R::ZERO; (steps + 1) * per],
            c: vec![R::ZERO; (steps + 1) * per],
            gates: [zeros(), zeros(), zeros(), zeros()],
            batch,
            steps,
        };
        tape.h[..per].copy_from_slice(h0);
        tape.c[..per].copy_from_slice(c0);
        for t in 0..steps {
            for b in 0..batch {
                let xb = &x[(t * batch + b) * ni..(t * batch + b + 1) * ni];
                let hb: Vec<R> = tape.h[t * per + b * nh..t * per + (b + 1) * nh].to_vec();
                for k in 0..nh {
                    let pre = |g: usize| {
                        let row = g * nh + k;
                        row_dot(w_ih, row, xb) + b_ih[row] + row_dot(w_hh, row, &hb) + b_hh[row]
                    };
                    let (i, f) = (sigmoid(pre(0)), sigmoid(pre(1)));
                    let (g, o) = (pre(2).tanh(), sigmoid(pre(3)));
                    let at = t * per + b * nh + k;
                    let c = f * tape.c[at] + i * g;
                    for (store, v) in tape.gates.iter_mut().zip([i, f, g, o]) {
                        store[at] = v;
                    }
                    tape.c[at + per] = c;
                    tape.h[at + per] = o * c.tanh();
                }
            }
        }
        tape
    }

    /// Backpropagation through time of `dh` (`dL/dh_t` for `t = 1..=T`, `T x B x H`)
    /// into `grad` (added) and `dx` (overwritten); returns `(dL/dh_0, dL/dc_0)`. With
    /// [`Truncation::OneStep`] each step's `(h_{t-1}, c_{t-1})` is a constant.
    pub fn backward<R: Real>(
        &self,
        p: &[R],
        (x, tape): (&[R], &LstmTape<R>),
        dh: &[R],
        truncation: Truncation,
        (grad, dx): (&mut [R], &mut [R]),
    ) -> (Vec<R>, Vec<R>) {
        let (ni, nh, batch, steps) = (self.inputs, self.hidden, tape.batch, tape.steps);
        let layout = self.layout();
        let per = batch * nh;
        assert!(
            dh.len() == steps * per && dx.len() == steps * batch * ni,
            "LSTM gradients"
        );
        let (w_ih, w_hh) = (&p[layout.w_ih()], &p[layout.w_hh()]);
        let (gi, gh, gbi, gbh) = (layout.w_ih(), layout.w_hh(), layout.b_ih(), layout.b_hh());
        dx.iter_mut().for_each(|v| *v = R::ZERO);
        let (mut carry_h, mut carry_c) = (vec![R::ZERO; per], vec![R::ZERO; per]);
        for t in (0..steps).rev() {
            let (mut next_h, mut next_c) = (vec![R::ZERO; per], vec![R::ZERO; per]);
            for b in 0..batch {
                let xb = &x[(t * batch + b) * ni..(t * batch + b + 1) * ni];
                let hb = &tape.h[t * per + b * nh..t * per + (b + 1) * nh];
                for k in 0..nh {
                    let at = t * per + b * nh + k;
                    let [i, f, g, o] = [0, 1, 2, 3].map(|q| tape.gates[q][at]);
                    let (c_prev, c) = (tape.c[at], tape.c[at + per]);
                    let tc = c.tanh();
                    let d_h = dh[at] + carry_h[b * nh + k];
                    let d_c = carry_c[b * nh + k] + d_h * o * (R::ONE - tc * tc);
                    next_c[b * nh + k] += d_c * f;
                    let pre = [
                        d_c * g * i * (R::ONE - i),
                        d_c * c_prev * f * (R::ONE - f),
                        d_c * i * (R::ONE - g * g),
                        d_h * tc * o * (R::ONE - o),
                    ];
                    for (gate, &d) in pre.iter().enumerate() {
                        let row = gate * nh + k;
                        for j in 0..ni {
                            grad[gi.start + row * ni + j] += d * xb[j];
                            dx[(t * batch + b) * ni + j] += w_ih[row * ni + j] * d;
                        }
                        for j in 0..nh {
                            grad[gh.start + row * nh + j] += d * hb[j];
                            next_h[b * nh + j] += w_hh[row * nh + j] * d;
                        }
                        grad[gbi.start + row] += d;
                        grad[gbh.start + row] += d;
                    }
                }
            }
            (carry_h, carry_c) = match truncation {
                Truncation::OneStep if t > 0 => (vec![R::ZERO; per], vec![R::ZERO; per]),
                _ => (next_h, next_c),
            };
        }
        (carry_h, carry_c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_close, numeric_gradient as numeric};
    use rand::rngs::StdRng;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Uniform};

    /// `L = sum_t w_t . h_t`.
    fn loss(
        l: &Lstm,
        p: &[f64],
        x: &[f64],
        h0c0: (&[f64], &[f64]),
        w: &[f64],
        b: usize,
        t: usize,
    ) -> f64 {
        let tape = l.forward(p, x, h0c0, b, t);
        tape.h[b * l.hidden..]
            .iter()
            .zip(w)
            .map(|(h, w)| h * w)
            .sum()
    }

    fn close(a: &[f64], n: &[f64], what: &str) {
        assert_close(a, n, 1e-7, what);
    }

    #[test]
    fn the_gradients_match_finite_differences() {
        let l = Lstm {
            inputs: 3,
            hidden: 4,
        };
        let (b, t) = (2, 5);
        let mut rng = StdRng::seed_from_u64(5);
        let p: Vec<f64> = l.init_params(&mut rng);
        let u = Uniform::new(-1.0, 1.0).unwrap();
        let mut draw = |n: usize| -> Vec<f64> { (0..n).map(|_| u.sample(&mut rng)).collect() };
        let (x, h0, c0, w) = (draw(t * b * 3), draw(b * 4), draw(b * 4), draw(t * b * 4));
        let tape = l.forward(&p, &x, (&h0, &c0), b, t);
        let (mut grad, mut dx) = (vec![0.0; p.len()], vec![0.0; x.len()]);
        let (dh0, dc0) = l.backward(&p, (&x, &tape), &w, Truncation::Full, (&mut grad, &mut dx));
        close(
            &grad,
            &numeric(&|p| loss(&l, p, &x, (&h0, &c0), &w, b, t), &p),
            "parameters",
        );
        close(
            &dx,
            &numeric(&|x| loss(&l, &p, x, (&h0, &c0), &w, b, t), &x),
            "dL/dx",
        );
        close(
            &dh0,
            &numeric(&|h| loss(&l, &p, &x, (h, &c0), &w, b, t), &h0),
            "dL/dh0",
        );
        close(
            &dc0,
            &numeric(&|c| loss(&l, &p, &x, (&h0, c), &w, b, t), &c0),
            "dL/dc0",
        );
        // Truncated: each step differentiated with (h_{t-1}, c_{t-1}) held at the tape's.
        let (mut g1, mut dx1) = (vec![0.0; p.len()], vec![0.0; x.len()]);
        l.backward(
            &p,
            (&x, &tape),
            &w,
            Truncation::OneStep,
            (&mut g1, &mut dx1),
        );
        let mut want = vec![0.0; p.len()];
        for s in 0..t {
            let hs = &tape.h[s * b * 4..(s + 1) * b * 4];
            let cs = &tape.c[s * b * 4..(s + 1) * b * 4];
            let (xs, ws) = (
                &x[s * b * 3..(s + 1) * b * 3],
                &w[s * b * 4..(s + 1) * b * 4],
            );
            let one = |p: &[f64]| loss(&l, p, xs, (hs, cs), ws, b, 1);
            for (acc, g) in want.iter_mut().zip(numeric(&one, &p)) {
                *acc += g;
            }
        }
        close(&g1, &want, "truncated parameters");
    }

    #[test]
    fn a_unit_whose_group_is_zero_stays_zero_from_a_zero_start() {
        let l = Lstm {
            inputs: 2,
            hidden: 3,
        };
        let mut p: Vec<f64> = l.init_params(&mut StdRng::seed_from_u64(2));
        let groups = l.groups(0);
        assert_eq!((groups.units(), groups.size()), (3, 4 * (2 + 3 + 2)));
        for r in groups.unit(2) {
            p[r.clone()].iter_mut().for_each(|v| *v = 0.0);
        }
        let x: Vec<f64> = (0..20 * 2).map(|i| (i as f64 * 0.61).cos() * 3.0).collect();
        let tape = l.forward(&p, &x, (&[0.0; 3], &[0.0; 3]), 1, 20);
        for s in 0..=20 {
            assert_eq!(
                (tape.h[s * 3 + 2], tape.c[s * 3 + 2]),
                (0.0, 0.0),
                "step {s}"
            );
        }
        assert!(tape.h[20 * 3] != 0.0 && tape.h[20 * 3 + 1] != 0.0);
    }
}
