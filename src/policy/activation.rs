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
