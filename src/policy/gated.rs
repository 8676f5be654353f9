//! What the GRU and the LSTM share: PyTorch's parameter layout of `G` gates over `I`
//! inputs and `H` units (`weight_ih` `G H x I`, `weight_hh` `G H x H`, `bias_ih`,
//! `bias_hh`, in that order in one flat slice), its initialisation, and each unit's
//! group (row k of every gate's matrices and entry k of every bias).

use super::groups::MemoryGroups;
use crate::linalg::Real;
use rand::Rng;
use rand_distr::{Distribution, Uniform};
use std::ops::Range;

/// The layout of a gated cell's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Gates {
    /// Gates G (GRU 3, LSTM 4).
    pub gates: usize,
    /// Input width I.
    pub inputs: usize,
    /// Units H.
    pub hidden: usize,
}

impl Gates {
    /// `G H (I + H + 2)`.
    pub fn num_params(&self) -> usize {
        self.gates * self.hidden * (self.inputs + self.hidden + 2)
    }

    /// `weight_ih`, `G H x I`.
    pub fn w_ih(&self) -> Range<usize> {
        0..self.gates * self.hidden * self.inputs
    }

    /// `weight_hh`, `G H x H`.
    pub fn w_hh(&self) -> Range<usize> {
        let s = self.w_ih().end;
        s..s + self.gates * self.hidden * self.hidden
    }

    /// `bias_ih`, `G H`.
    pub fn b_ih(&self) -> Range<usize> {
        let s = self.w_hh().end;
        s..s + self.gates * self.hidden
    }

    /// `bias_hh`, `G H`.
    pub fn b_hh(&self) -> Range<usize> {
        let s = self.b_ih().end;
        s..s + self.gates * self.hidden
    }

    /// Unit k's parameters (at `offset` in a larger vector): `G (I + H + 2)` of them.
    pub fn unit_group(&self, offset: usize, k: usize) -> Vec<Range<usize>> {
        let (g, nh) = (self.gates, self.hidden);
        let mut out = Vec::with_capacity(4 * g);
        for (m, width) in [(self.w_ih(), self.inputs), (self.w_hh(), nh)] {
            for gate in 0..g {
                let row = gate * nh + k;
                out.push(offset + m.start + row * width..offset + m.start + (row + 1) * width);
            }
        }
        for bias in [self.b_ih(), self.b_hh()] {
            for gate in 0..g {
                let at = offset + bias.start + gate * nh + k;
                out.push(at..at + 1);
            }
        }
        out
    }

    /// Every unit's group (the incoming half of Wen et al.'s ISS).
    pub fn groups(&self, offset: usize) -> MemoryGroups {
        MemoryGroups::new(
            (0..self.hidden)
                .map(|k| self.unit_group(offset, k))
                .collect(),
        )
        .expect("every unit of a gated cell owns as many parameters")
    }

    /// PyTorch's initialisation: every parameter `~ U(-1/sqrt(H), 1/sqrt(H))`.
    pub fn init_params<R: Real>(&self, rng: &mut impl Rng) -> Vec<R> {
        let bound = 1.0 / (self.hidden as f64).sqrt();
        let u = Uniform::new_inclusive(-bound, bound).expect("finite bound");
        (0..self.num_params())
            .map(|_| R::from_f64(u.sample(rng)))
            .collect()
    }
}

/// A gated cell, known by its layout: what every such cell answers alike.
pub trait Gated {
    /// Its parameter layout.
    fn layout(&self) -> Gates;

    /// Number of parameters: `G H (I + H + 2)`.
    fn num_params(&self) -> usize {
        self.layout().num_params()
    }

    /// Unit k's parameters (at `offset` in a larger vector): row k of each gate's input
    /// and recurrent matrices and entry k of each bias, `G (I + H + 2)` of them.
    fn unit_group(&self, offset: usize, k: usize) -> Vec<Range<usize>> {
        self.layout().unit_group(offset, k)
    }

    /// Every unit's group (the incoming half of Wen et al.'s ISS).
    fn groups(&self, offset: usize) -> MemoryGroups {
        self.layout().groups(offset)
    }

    /// PyTorch's initialisation: every parameter `~ U(-1/sqrt(H), 1/sqrt(H))`.
    fn init_params<R: Real>(&self, rng: &mut impl Rng) -> Vec<R> {
        self.layout().init_params(rng)
    }
}

/// Row `row` of the row-major matrix `w` (rows `v.len()` wide) times `v`.
pub(super) fn row_dot<R: Real>(w: &[R], row: usize, v: &[R]) -> R {
    w[row * v.len()..(row + 1) * v.len()]
        .iter()
        .zip(v)
        .fold(R::ZERO, |a, (&wi, &vi)| a + wi * vi)
}

/// `1 / (1 + e^-x)`.
pub(super) fn sigmoid<R: Real>(x: R) -> R {
    R::ONE / (R::ONE + (-x).exp())
}
