//! Backpropagation through time: the time loop carries the activation gradients
//! (the chain rule of every layer, [`backward_chain`]), then each weight gradient is
//! one sum over every recorded row, in a fixed order, whatever the thread count.

use super::architecture::Architecture;
use super::cnn::{Cnn, CnnWork};
use super::conv::Frames;
use super::layer::activation_backward;
use super::tape::{Tape, Weights};
use crate::linalg::rows::{
    by_shard, live_rows, needs_packing, on_shards, pack_rows, split_consecutive, split_rows,
    unpack_rows,
};
use crate::linalg::{gemm, gemm_packed, Mat, Real};

/// Scratch buffers for the backward pass, allocated once and reused every epoch.
pub struct Workspace<R> {
    /// `dL/d(pre-activation)` of every layer before the head at every step (`horizon x
    /// batch x outputs`), kept so that each weight gradient is one GEMM after the time
    /// loop.
    dz: Vec<Vec<R>>,
    /// `dL/dm_t` arriving from step `t + 1` through the next cell input (`batch x memory_dim`).
    carry: Vec<R>,
    /// The live rows of a step, packed: head gradient, carry and every trunk layer's
    /// `dz` (`batch x (head_dim + memory_dim + trunk outputs)`).
    packed: Vec<R>,
    /// With an encoder: `dL/dy_t` of every step (`horizon x batch x obs_dim`) and the
    /// encoder's scratch for one chunk of frames.
    encoder: Option<(Vec<R>, CnnWork<R>)>,
}

/// Frames per chunk of the encoder's backward pass: large enough for long products,
/// small enough that a chunk's activations stay a few megabytes.
const ENCODER_CHUNK: usize = 32;

impl<R: Real> Workspace<R> {
    /// Buffers for `batch` rollouts of up to `horizon` steps.
    pub fn new(arch: &Architecture, batch: usize, horizon: usize) -> Self {
        let trunk = arch.trunk();
        let width =
            arch.head_dim() + arch.memory_dim + trunk.iter().map(|l| l.outputs).sum::<usize>();
        Workspace {
            dz: trunk
                .iter()
                .map(|l| vec![R::ZERO; horizon * batch * l.outputs])
                .collect(),
            carry: vec![R::ZERO; batch * arch.memory_dim],
            packed: vec![R::ZERO; batch * width],
            encoder: arch.cnn().map(|c| {
                (
                    vec![R::ZERO; horizon * batch * arch.obs_dim],
                    c.workspace(ENCODER_CHUNK),
                )
            }),
        }
    }
}

/// How far back the policy gradient flows through the memory chain (`train.gradient`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Truncation {
    /// Exact gradient: backpropagation through the whole memory chain.
    #[serde(rename = "full-bptt")]
    Full,
    /// The authors' maze code: `m_{t-1}` is treated as a recorded constant.
    OneStep,
}

impl Truncation {
    /// Every setting, in the order the scenario schema lists them.
    pub const ALL: [Truncation; 2] = [Truncation::Full, Truncation::OneStep];

    /// The name in scenario files, summaries and checkpoints: `full-bptt`, `one-step`.
    pub fn key(self) -> &'static str {
        match self {
            Truncation::Full => "full-bptt",
            Truncation::OneStep => "one-step",
        }
    }

    /// The setting named `key` (see [`Truncation::key`]).
    pub fn from_key(key: &str) -> Option<Truncation> {
        Truncation::ALL.into_iter().find(|g| g.key() == key)
    }
}

impl std::fmt::Display for Truncation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

/// Backpropagation through time through the policy the tape was reset with, on as
/// many threads as the tape has shards.
///
/// `head_grad` holds `dL/d(head output)` for every recorded step (`steps x batch x
/// head_dim`), zero wherever the tape recorded a finished episode; the parameter
/// gradient is *added* to `grad`. The time loop carries only the gradients w.r.t.
/// activations (rows are independent, so shards run it in parallel, and a tape that
/// skips finished episodes skips their rows here too: their gradient is zero); every
/// weight gradient `sum_t dZ_t^T X_t` is then one sum over all `steps * batch` rows in
/// one fixed order (see [`weight_gradients`]), split by output rows across the threads.
pub fn backward<R: Real>(
    arch: &Architecture,
    tape: &Tape<R>,
    head_grad: &[R],
    gradient: Truncation,
    ws: &mut Workspace<R>,
    grad: &mut [R],
) {
    let (b, steps) = (tape.batch, tape.steps);
    let (hd, nmem) = (arch.head_dim(), arch.memory_dim);
    assert_eq!(
        head_grad.len(),
        steps * b * hd,
        "head gradient has the wrong size"
    );
    let (skip, w) = (tape.skip_finished, &tape.weights);
    debug_assert!(
        !skip
            || head_grad
                .chunks_exact(hd)
                .zip(&tape.live)
                .all(|(g, &l)| l || g.iter().all(|&v| v == R::ZERO)),
        "a finished episode has a nonzero head gradient"
    );
    ws.carry.iter_mut().for_each(|v| *v = R::ZERO);
    let width = ws.packed.len() / b.max(1);
    for t in (0..steps).rev() {
        let dz: Vec<&mut [R]> = ws
            .dz
            .iter_mut()
            .zip(&arch.layers)
            .map(|(d, l)| &mut d[t * b * l.outputs..(t + 1) * b * l.outputs])
            .collect();
        let hg = &head_grad[t * b * hd..(t + 1) * b * hd];
        let live = &tape.live[t * b..(t + 1) * b];
        let dz = by_shard(
            dz.into_iter()
                .zip(&arch.layers)
                .map(|(d, l)| split_rows(d, &tape.starts, l.outputs))
                .collect(),
            tape.shards(),
        );
        let carries = split_rows(&mut ws.carry, &tape.starts, nmem);
        let packs = split_rows(&mut ws.packed, &tape.starts, width);
        let pieces: Vec<_> = dz.into_iter().zip(carries).zip(packs).collect();
        on_shards(
            tape.pool.as_deref(),
            pieces,
            |k, ((mut dz_k, carry_k), pack_k)| {
                let rows = tape.shard_rows(k);
                let hg_k = &hg[rows.start * hd..rows.end * hd];
                let live_k = &live[rows.clone()];
                let out = |li: usize, r: usize| {
                    let w = arch.layers[li].outputs;
                    &tape.output(arch, li, t)[(rows.start + r) * w..(rows.start + r + 1) * w]
                };
                let step = StepBack {
                    arch,
                    w,
                    t,
                    out: &out,
                    gradient,
                };
                if !needs_packing(skip, live_k) {
                    let all = 0..live_k.len();
                    backward_chain(&step, all, hg_k, &mut dz_k, carry_k);
                } else {
                    backward_live_rows(&step, live_k, hg_k, &mut dz_k, carry_k, pack_k);
                }
            },
        );
    }
    weight_gradients(arch, tape, head_grad, ws, grad);
    if let Some(cnn) = arch.cnn() {
        encoder_gradient(arch, cnn, tape, ws, grad);
    }
}

/// The encoder's share of the gradient: `dL/dy_t` from the cell, then back through the
/// encoder over every recorded frame that has one (all of them, or the running
/// episodes' on a skipping tape), in chunks, from the activations the rollout kept.
fn encoder_gradient<R: Real>(
    arch: &Architecture,
    cnn: &Cnn,
    tape: &Tape<R>,
    ws: &mut Workspace<R>,
    grad: &mut [R],
) {
    let (mut dy, mut work) = ws
        .encoder
        .take()
        .expect("a workspace for this architecture");
    work.set_threads(crate::linalg::Threads::new(tape.pool.clone()));
    let (b, nobs, raw) = (tape.batch, arch.obs_dim, cnn.input_dim());
    let (nin, len) = (arch.input_dim(), cnn.activations_len());
    let rows = tape.steps * b;
    observation_gradient(arch, tape, ws, &mut dy[..rows * nobs]);
    assert!(
        !tape.frames.is_empty(),
        "the tape let its frames go; it cannot train an encoder"
    );
    let used: Vec<usize> = (0..rows)
        .filter(|&k| !tape.skip_finished || tape.live[k])
        .collect();
    let mut frames = vec![R::ZERO; ENCODER_CHUNK * raw];
    let mut d_feats = vec![R::ZERO; ENCODER_CHUNK * nobs];
    let mut feats = vec![R::ZERO; ENCODER_CHUNK * nobs];
    for chunk in used.chunks(ENCODER_CHUNK) {
        let n = chunk.len();
        // Consecutive frames are read where the tape keeps them: a frame is 256 KB at
        // 128 x 128, and copies took a tenth of a profiled `amr bench --part vision`.
        let consecutive = chunk[n - 1] - chunk[0] == n - 1;
        for (j, &k) in chunk.iter().enumerate() {
            if !consecutive {
                frames[j * raw..(j + 1) * raw]
                    .copy_from_slice(&tape.frames[k * raw..(k + 1) * raw]);
            }
            d_feats[j * nobs..(j + 1) * nobs].copy_from_slice(&dy[k * nobs..(k + 1) * nobs]);
            // y_t is the first part of the cell input the tape kept.
            feats[j * nobs..(j + 1) * nobs].copy_from_slice(&tape.inputs[k * nin..k * nin + nobs]);
            cnn.load_activations(&mut work, j, &tape.activations[k * len..(k + 1) * len]);
        }
        let x = match consecutive {
            true => &tape.frames[chunk[0] * raw..(chunk[0] + n) * raw],
            false => &frames[..n * raw],
        };
        let (f, df) = (&feats[..n * nobs], &d_feats[..n * nobs]);
        cnn.backward(
            &tape.weights.params,
            Frames {
                frames: x,
                features: f,
                d_features: df,
                n,
            },
            &mut work,
            grad,
            None,
        );
    }
    ws.encoder = Some((dy, work));
}

/// `dL/dy_t` of the last [`backward`], for every recorded step and rollout (`steps x
/// batch x obs_dim`, written to `out`): `dY_t = dZ_0,t W_0,t[:, :obs_dim]`, from the
/// first layer's pre-activation gradients that [`backward`] keeps. It is what trains an
/// encoder in front of the cell and what an input saliency map is made of. Computed
/// apart from the time loop, so that a training step that does not ask for it does
/// not pay for it; with [`Truncation::OneStep`] it is the gradient of that truncation.
/// Rows of finished episodes on a skipping tape get zero, as their `dZ` is zero.
pub fn observation_gradient<R: Real>(
    arch: &Architecture,
    tape: &Tape<R>,
    ws: &Workspace<R>,
    out: &mut [R],
) {
    let (b, nobs) = (tape.batch, arch.obs_dim);
    let first = &arch.layers[0];
    let rows = b * first.outputs;
    assert_eq!(
        out.len(),
        tape.steps * b * nobs,
        "observation gradient buffer has the wrong size"
    );
    let w = &tape.weights.params[first.weight_offset..first.weight_offset + first.weight_len()];
    let w = Mat::new(w, first.outputs, first.inputs * first.steps);
    for t in 0..tape.steps {
        let at = first.step_index(t) * first.inputs;
        let dz = Mat::new(&ws.dz[0][t * rows..(t + 1) * rows], b, first.outputs);
        let dy = &mut out[t * b * nobs..(t + 1) * b * nobs];
        gemm(dz, w.columns(at..at + nobs), R::ZERO, dy);
    }
}

/// One step of BPTT as every block of rows runs it: the network and its weights, the
/// step `t`, the tape's cached outputs (`out(l, r)`: layer `l`'s output of the shard's
/// row `r`) and how far the gradient flows back.
struct StepBack<'a, R, F> {
    arch: &'a Architecture,
    w: &'a Weights<R>,
    t: usize,
    out: &'a F,
    gradient: Truncation,
}

/// Step `t` of BPTT for a block of rows: from the head gradient and the carry to every
/// cell layer's `dz`, and the new carry `dL/dm_{t-1}`. Row `j` of the block is row
/// `rows[j]` of the shard.
fn backward_chain<'o, R: Real, F: Fn(usize, usize) -> &'o [R]>(
    step: &StepBack<'_, R, F>,
    rows: impl Iterator<Item = usize> + Clone,
    head_grad: &[R],
    dz: &mut [&mut [R]],
    carry: &mut [R],
) {
    let StepBack {
        arch,
        w,
        t,
        out,
        gradient,
    } = *step;
    let n = carry.len() / arch.memory_dim;
    // The head sits on the trunk's last layer: the memory, or the readout's last.
    let hl = arch.head_layer();
    gemm_packed(
        Mat::new(head_grad, n, arch.head().outputs),
        w.backward_at(arch, hl, t),
        dz[hl - 1],
    );
    for li in (0..hl).rev() {
        let layer = &arch.layers[li];
        let (lower, upper) = dz.split_at_mut(li);
        let d = &mut *upper[0];
        if li == arch.memory_layer() {
            d.iter_mut().zip(carry.iter()).for_each(|(g, &c)| *g += c);
        }
        let width = layer.outputs;
        for (d_row, r) in d.chunks_exact_mut(width).zip(rows.clone()) {
            activation_backward(layer.activation, out(li, r), d_row, width);
        }
        let d = Mat::new(&*d, n, width);
        if li > 0 {
            gemm_packed(d, w.backward_at(arch, li, t), lower[li - 1]);
        } else if gradient == Truncation::Full {
            // Only the memory half of the cell input needs a gradient (packed so).
            gemm_packed(d, w.backward_at(arch, 0, t), carry);
        }
    }
}

/// The BPTT step of a block where some episodes have finished: the live rows' head
/// gradient and carry are packed into `pack`, run through [`backward_chain`] as one
/// block, and their `dz` and new carry unpacked; finished rows get zero, which is
/// what the full block computes for them.
fn backward_live_rows<'o, R: Real, F: Fn(usize, usize) -> &'o [R]>(
    step: &StepBack<'_, R, F>,
    live: &[bool],
    head_grad: &[R],
    dz: &mut [&mut [R]],
    carry: &mut [R],
    pack: &mut [R],
) {
    let (arch, gradient) = (step.arch, step.gradient);
    let n = live_rows(live).count();
    let (hd, nmem) = (arch.head_dim(), arch.memory_dim);
    let trunk = arch.trunk();
    let (hg_p, rest) = pack.split_at_mut(n * hd);
    let (carry_p, rest) = rest.split_at_mut(n * nmem);
    let mut dz_p = split_consecutive(rest, n, trunk.iter().map(|l| l.outputs));
    if n > 0 {
        pack_rows(head_grad, live, hd, hg_p);
        pack_rows(carry, live, nmem, carry_p);
        backward_chain(step, live_rows(live), hg_p, &mut dz_p, carry_p);
    }
    for ((d_p, d), l) in dz_p.iter().zip(dz.iter_mut()).zip(trunk) {
        unpack_rows(d_p, live, l.outputs, d);
    }
    if gradient == Truncation::Full {
        unpack_rows(carry_p, live, nmem, carry);
    }
}

/// Rows per weight-gradient block when finished rows are skipped: the GEMM's own
/// k-block (matrixmultiply's `KC`, 256 for f32 and f64). Inside one k-block each
/// element of the product is a single sequential fused multiply-add chain, so leaving
/// out rows that are zero in both factors changes no bit; summing the blocks one after
/// the other is what the GEMM does across its k-blocks. A different `KC` would still
/// be deterministic, only no longer equal to the one-product sum, which
/// `sharded_and_skipping_batches_give_the_same_rollout_and_gradient` would report.
const GRAD_BLOCK_ROWS: usize = 256;

/// `grad_W += sum_t dZ_t^T X_t` and `grad_b += sum_t 1^T dZ_t` for every layer, split by
/// output rows across the tape's shards. A full tape does each as one product over all
/// recorded rows; a skipping one sums blocks of [`GRAD_BLOCK_ROWS`] rows in order,
/// each over its live rows only (finished rows are zero in `dZ` and in `X`).
fn weight_gradients<R: Real>(
    arch: &Architecture,
    tape: &Tape<R>,
    head_grad: &[R],
    ws: &Workspace<R>,
    grad: &mut [R],
) {
    let rows = tape.steps * tape.batch;
    let live = &tape.live[..rows];
    for (li, layer) in arch.layers.iter().enumerate() {
        let (inp, out) = (layer.inputs, layer.outputs);
        let dz = if li == arch.head_layer() {
            head_grad
        } else {
            &ws.dz[li][..rows * out]
        };
        let x = tape.layer_inputs(arch, li);
        let (gw, gb) = {
            let (w, rest) = grad[layer.weight_offset..].split_at_mut(layer.weight_len());
            let b = layer.bias_offset.map(|bo| {
                let off = bo - layer.weight_offset - layer.weight_len();
                &mut rest[off..off + out]
            });
            (w, b)
        };
        // Blocks of at least 32 output rows, so that the head is not split.
        let parts = tape.shards().min(out / 32).max(1);
        let starts: Vec<usize> = (0..=parts).map(|k| k * out / parts).collect();
        let gws = split_rows(gw, &starts, inp * layer.steps);
        let gbs: Vec<Option<&mut [R]>> = match gb {
            Some(g) => split_rows(g, &starts, 1).into_iter().map(Some).collect(),
            None => (0..parts).map(|_| None).collect(),
        };
        let pieces: Vec<_> = gws.into_iter().zip(gbs).collect();
        on_shards(tape.pool.as_deref(), pieces, |k, (gw_k, gb_k)| {
            let cols = starts[k]..starts[k + 1];
            let dz_cols = |r: std::ops::Range<usize>| {
                Mat::new(&dz[r.start * out..r.end * out], r.len(), out).columns(cols.clone())
            };
            if layer.steps > 1 {
                // Each step's rows add to that step's matrix (finished rows are zero
                // in `dZ` and in `X`, so they need no skipping).
                let (b, width) = (tape.batch, inp * layer.steps);
                let mut step_grad = vec![R::ZERO; cols.len() * inp];
                for t in 0..tape.steps {
                    let block = t * b..(t + 1) * b;
                    let x_t = Mat::new(&x[block.start * inp..block.end * inp], b, inp);
                    gemm(dz_cols(block).t(), x_t, R::ZERO, &mut step_grad);
                    let at = layer.step_index(t) * inp;
                    for (g_row, s_row) in gw_k
                        .chunks_exact_mut(width)
                        .zip(step_grad.chunks_exact(inp))
                    {
                        g_row[at..at + inp]
                            .iter_mut()
                            .zip(s_row)
                            .for_each(|(g, &v)| *g += v);
                    }
                }
            } else if !tape.skip_finished {
                gemm(dz_cols(0..rows).t(), Mat::new(x, rows, inp), R::ONE, gw_k);
            } else {
                let mut pack = vec![R::ZERO; GRAD_BLOCK_ROWS.min(rows) * (inp + cols.len())];
                for r0 in (0..rows).step_by(GRAD_BLOCK_ROWS) {
                    let block = r0..(r0 + GRAD_BLOCK_ROWS).min(rows);
                    let live_b = &live[block.clone()];
                    let n = live_rows(live_b).count();
                    let x_b = &x[block.start * inp..block.end * inp];
                    if n == block.len() {
                        gemm(dz_cols(block).t(), Mat::new(x_b, n, inp), R::ONE, gw_k);
                    } else if n > 0 {
                        let (x_p, dz_p) = pack.split_at_mut(n * inp);
                        let dz_p = &mut dz_p[..n * cols.len()];
                        pack_rows(x_b, live_b, inp, x_p);
                        let dz_live = live_rows(live_b).map(|r| r + block.start);
                        for (dst, r) in dz_p.chunks_exact_mut(cols.len()).zip(dz_live) {
                            dst.copy_from_slice(&dz[r * out..(r + 1) * out][cols.clone()]);
                        }
                        let dz_m = Mat::new(&*dz_p, n, cols.len());
                        gemm(dz_m.t(), Mat::new(&*x_p, n, inp), R::ONE, gw_k);
                    }
                }
            }
            if let Some(gb_k) = gb_k {
                // Finished rows are zero: leaving them out changes no bit of a sum
                // that started at +0 (as the learner's gradient does; such a sum is
                // never -0), only, otherwise, possibly the sign of a zero.
                let rows = live.iter().map(|&l| l || !tape.skip_finished);
                for (row, _) in dz.chunks_exact(out).zip(rows).filter(|&(_, l)| l) {
                    gb_k.iter_mut()
                        .zip(&row[cols.clone()])
                        .for_each(|(g, &d)| *g += d);
                }
            }
        });
    }
}
