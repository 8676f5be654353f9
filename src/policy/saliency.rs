//! Memory saliency (paper section 4.3) and the effective memory dimension.

use crate::linalg::Real;

/// Saliency of every memory dimension: `sum_j |W_m(i, j)|`, an upper bound on `|m_t(i)|`
/// when the memory layer's inputs pass through tanh.
pub fn saliency<R: Real>(w_m: &[R], cols: usize) -> Vec<f64> {
    w_m.chunks_exact(cols)
        .map(|row| row.iter().map(|v| v.abs().to_f64()).sum())
        .collect()
}

/// Saliency of each of the first `inputs` input columns of a `rows x cols` weight
/// matrix: `sum_i |W(i, c)|`, how strongly the layer reads input `c` (the first
/// layer's observation columns, say).
pub fn column_saliency<R: Real>(w: &[R], cols: usize, inputs: usize) -> Vec<f64> {
    let mut out = vec![0.0f64; inputs];
    for row in w.chunks_exact(cols) {
        for (o, v) in out.iter_mut().zip(&row[..inputs]) {
            *o += v.abs().to_f64();
        }
    }
    out
}

/// Which dimensions survive the cut-off rule: those whose saliency is *not* at least
/// `cutoff` times smaller than the largest one (`s_i > max / cutoff`).
pub fn kept_dimensions(saliency: &[f64], cutoff: f64) -> Vec<usize> {
    let max = saliency.iter().copied().fold(0.0, f64::max);
    if max <= 0.0 {
        return Vec::new();
    }
    (0..saliency.len())
        .filter(|&i| saliency[i] * cutoff > max)
        .collect()
}

/// The effective memory dimension: how many dimensions survive the cut-off.
pub fn effective_dimension(saliency: &[f64], cutoff: f64) -> usize {
    kept_dimensions(saliency, cutoff).len()
}

/// Input saliency (Simonyan et al.) of one step before any encoder:
/// `d(sum_k weights_k z_k) / d(y)` for observation `y` (the encoder's features when
/// there is one) from memory `prev` (`m_{t-1}`), where `z` is the head output. The
/// memory is held fixed: it says what in this observation moves this step's action,
/// not what the observation will do to later ones.
pub fn step_input_gradient(
    arch: &super::Architecture,
    params: &[f32],
    obs: &[f32],
    prev: &[f32],
    weights: &[f32],
) -> Vec<f32> {
    let mut tape = super::Tape::new(arch, 1, 1);
    tape.reset(arch, params, prev);
    super::forward_step(arch, &mut tape, obs, &[true]);
    let mut ws = super::Workspace::new(arch, 1, 1);
    // The parameter gradient is a by-product here; only dL/dy_0 is used.
    let mut scratch = vec![0.0f32; arch.num_params];
    super::backward(
        arch,
        &tape,
        weights,
        super::Truncation::Full,
        &mut ws,
        &mut scratch,
    );
    let mut dy = vec![0.0f32; arch.obs_dim];
    super::observation_gradient(arch, &tape, &ws, &mut dy);
    dy
}

/// [`step_input_gradient`] carried through the encoder to the raw frame (the
/// pixels); `None` without an encoder.
pub fn frame_gradient(
    arch: &super::Architecture,
    params: &[f32],
    frame: &[f32],
    prev: &[f32],
    weights: &[f32],
) -> Option<Vec<f32>> {
    let cnn = arch.cnn()?;
    let dy = step_input_gradient(arch, params, frame, prev, weights);
    let mut scratch = vec![0.0f32; arch.num_params];
    let mut work = cnn.workspace(1);
    let mut features = vec![0.0f32; cnn.outputs];
    cnn.forward(params, frame, 1, &mut work, &mut features);
    let mut d_frame = vec![0.0f32; frame.len()];
    cnn.backward(
        params,
        super::conv::Frames {
            frames: frame,
            features: &features,
            d_features: &dy,
            n: 1,
        },
        &mut work,
        &mut scratch,
        Some(&mut d_frame),
    );
    Some(d_frame)
}
