//! One dense layer, forward and backward side by side: `out = act(x W^T + b)`, and
//! the activation's derivative from the cached output alone.

use super::architecture::{Activation, Layer};
use crate::linalg::{gemm_packed, Mat, PackedB, Real};

/// Layer `layer`'s weights `W` (`outputs x (steps * inputs)`) as a view into `params`.
pub(super) fn weights<'p, R: Real>(layer: &Layer, params: &'p [R]) -> Mat<'p, R> {
    Mat::new(
        &params[layer.weight_offset..layer.weight_offset + layer.weight_len()],
        layer.outputs,
        layer.inputs * layer.steps,
    )
}

/// The weights matrix `s` of layer `layer` (`outputs x inputs`), see [`Layer::step_index`].
pub(super) fn step_weights<'p, R: Real>(layer: &Layer, params: &'p [R], s: usize) -> Mat<'p, R> {
    weights(layer, params).columns(s * layer.inputs..(s + 1) * layer.inputs)
}

/// `out = act(input W^T + b)`, with `wt` holding `W^T` and the bias read from `params`.
pub(super) fn dense_forward<R: Real>(
    layer: &Layer,
    wt: &PackedB<R>,
    params: &[R],
    input: &[R],
    out: &mut [R],
    batch: usize,
) {
    gemm_packed(Mat::new(input, batch, layer.inputs), wt, out);
    // Bias and activation row by row, while the row is still in L1.
    let bias = layer.bias_offset.map(|bo| &params[bo..bo + layer.outputs]);
    for row in out.chunks_exact_mut(layer.outputs) {
        if let Some(bias) = bias {
            row.iter_mut().zip(bias).for_each(|(o, &b)| *o += b);
        }
        match layer.activation {
            Activation::Identity => {}
            Activation::Tanh => R::tanh_in_place(row),
            Activation::Elu => R::elu_in_place(row),
            Activation::Relu => super::activation::relu_in_place(row),
            Activation::Softmax { beta } => softmax_in_place(row, R::from_f64(beta)),
        }
    }
}

/// `row <- softmax(beta * row)`, shifted by the maximum so that large `beta` cannot overflow.
pub fn softmax_in_place<R: Real>(row: &mut [R], beta: R) {
    let max = row
        .iter()
        .copied()
        .fold(row[0], |a, b| if b > a { b } else { a });
    let mut sum = R::ZERO;
    for v in row.iter_mut() {
        *v = (beta * (*v - max)).exp();
        sum += *v;
    }
    for v in row.iter_mut() {
        *v = *v / sum;
    }
}

/// Turns the gradient w.r.t. a layer's output (`grad`, in place) into the gradient
/// w.r.t. its pre-activation, using only the cached output `out`.
pub(super) fn activation_backward<R: Real>(
    act: Activation,
    out: &[R],
    grad: &mut [R],
    width: usize,
) {
    match act {
        Activation::Identity => {}
        Activation::Tanh => grad
            .iter_mut()
            .zip(out)
            .for_each(|(g, &a)| *g *= R::ONE - a * a),
        Activation::Elu => grad.iter_mut().zip(out).for_each(|(g, &a)| {
            if a <= R::ZERO {
                *g *= a + R::ONE;
            }
        }),
        // The output is zero exactly where the input was not positive.
        Activation::Relu => grad.iter_mut().zip(out).for_each(|(g, &a)| {
            if a <= R::ZERO {
                *g = R::ZERO;
            }
        }),
        Activation::Softmax { beta } => {
            let beta = R::from_f64(beta);
            for (g, a) in grad.chunks_exact_mut(width).zip(out.chunks_exact(width)) {
                let dot = g.iter().zip(a).fold(R::ZERO, |s, (&gi, &ai)| s + gi * ai);
                for (gi, &ai) in g.iter_mut().zip(a) {
                    *gi = beta * ai * (*gi - dot);
                }
            }
        }
    }
}
