//! The nonlinearities a layer (dense or the encoder's last) applies to its output.

/// Elementwise (or row-wise, for softmax) nonlinearity after a dense layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activation {
    /// No nonlinearity.
    Identity,
    /// `x` for `x > 0`, `e^x - 1` otherwise.
    Elu,
    /// Hyperbolic tangent.
    Tanh,
    /// `max(x, 0)`.
    Relu,
    /// `softmax(beta * x)` over the layer's outputs (the grid's one-hot memory).
    Softmax {
        /// Inverse temperature; large values make the output nearly one-hot.
        beta: f64,
    },
}

/// `row <- max(row, 0)`.
pub fn relu_in_place<R: crate::linalg::Real>(row: &mut [R]) {
    row.iter_mut()
        .filter(|v| **v < R::ZERO)
        .for_each(|v| *v = R::ZERO);
}

impl Activation {
    /// Applies an elementwise nonlinearity to `row` (the encoder's dense layers; a
    /// softmax there is refused when the encoder is described).
    pub fn apply_elementwise<R: crate::linalg::Real>(self, row: &mut [R]) {
        match self {
            Activation::Tanh => R::tanh_in_place(row),
            Activation::Identity => {}
            Activation::Elu => R::elu_in_place(row),
            Activation::Relu => relu_in_place(row),
            Activation::Softmax { .. } => unreachable!("checked when the encoder is described"),
        }
    }

    /// `d <- d * f'(x)` given the outputs `y = f(x)` of an elementwise nonlinearity.
    pub fn backward_elementwise<R: crate::linalg::Real>(self, y: &[R], d: &mut [R]) {
        for (d, &y) in d.iter_mut().zip(y) {
            *d = match self {
                Activation::Tanh => *d * (R::ONE - y * y),
                Activation::Identity => *d,
                Activation::Elu if y > R::ZERO => *d,
                Activation::Elu => *d * (y + R::ONE),
                Activation::Relu if y > R::ZERO => *d,
                Activation::Relu => R::ZERO,
                Activation::Softmax { .. } => unreachable!("checked when the encoder is described"),
            };
        }
    }
}
