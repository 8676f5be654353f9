//! One forward step of the policy for a whole batch, recorded on the tape: every
//! layer is one product over the batch's rows (the running episodes' rows only, on a
//! tape that skips finished ones), its shards on their threads.

use super::architecture::Architecture;
use super::cnn::Cnn;
use super::layer::dense_forward;
use super::tape::{Tape, Weights};
use crate::linalg::rows::{
    by_shard, live_rows, needs_packing, on_shards, split_consecutive, split_rows, unpack_rows,
};
use crate::linalg::Real;

/// Runs one forward step of the policy given to [`Tape::reset`] for the whole batch
/// (its shards in parallel) and records it on the tape. `obs` is `batch x
/// raw_obs_dim` (the encoder's input, or `y_t` itself); `live[n]` says whether
/// rollout `n`'s episode is still running (once false, it stays false). Returns the
/// head output (`batch x head_dim`).
pub fn forward_step<'t, R: Real>(
    arch: &Architecture,
    tape: &'t mut Tape<R>,
    obs: &[R],
    live: &[bool],
) -> &'t [R] {
    match arch.cnn() {
        None => cell_step(arch, tape, obs, live),
        Some(cnn) => {
            let y = encode(cnn, tape, obs, live);
            cell_step(arch, tape, &y, live)
        }
    }
}

/// The encoder on one step's frames (the running episodes' only, on a tape that
/// skips finished ones; theirs read zero), keeping the frames for the backward pass.
fn encode<R: Real>(cnn: &Cnn, tape: &mut Tape<R>, obs: &[R], live: &[bool]) -> Vec<R> {
    let (b, t, raw) = (tape.batch, tape.steps, cnn.input_dim());
    assert_eq!(obs.len(), b * raw, "frame batch has the wrong size");
    if !tape.frames.is_empty() {
        tape.frames[t * b * raw..(t + 1) * b * raw].copy_from_slice(obs);
    }
    let rows: Vec<usize> = (0..b).filter(|&i| !tape.skip_finished || live[i]).collect();
    let mut y = vec![R::ZERO; b * cnn.outputs];
    if rows.is_empty() {
        return y;
    }
    let work = tape.encoder.as_mut().expect("a tape for this architecture");
    let n = rows.len();
    let mut feats = vec![R::ZERO; n * cnn.outputs];
    if n == b {
        cnn.forward(&tape.weights.params, obs, n, work, &mut feats);
    } else {
        let input: Vec<R> = rows
            .iter()
            .flat_map(|&i| obs[i * raw..(i + 1) * raw].iter().copied())
            .collect();
        cnn.forward(&tape.weights.params, &input, n, work, &mut feats);
    }
    let len = cnn.activations_len();
    for (k, &i) in rows.iter().enumerate() {
        y[i * cnn.outputs..(i + 1) * cnn.outputs]
            .copy_from_slice(&feats[k * cnn.outputs..(k + 1) * cnn.outputs]);
        if !tape.activations.is_empty() {
            let at = (t * b + i) * len;
            cnn.save_activations(work, k, &mut tape.activations[at..at + len]);
        }
    }
    y
}

/// The cell and the head on `y_t` (`batch x obs_dim`), recorded on the tape.
fn cell_step<'t, R: Real>(
    arch: &Architecture,
    tape: &'t mut Tape<R>,
    obs: &[R],
    live: &[bool],
) -> &'t [R] {
    let (b, t) = (tape.batch, tape.steps);
    let (nin, nobs, nmem) = (arch.input_dim(), arch.obs_dim, arch.memory_dim);
    let mem_layer = arch.memory_layer();
    assert_eq!(obs.len(), b * nobs, "observation batch has the wrong size");
    assert_eq!(live.len(), b, "live mask has the wrong size");
    assert!(t < tape.horizon, "tape horizon exceeded");
    if t > 0 {
        let before = &tape.live[(t - 1) * b..t * b];
        // A skipped row has no memory to continue from.
        assert!(
            live.iter().zip(before).all(|(&now, &was)| was || !now),
            "an episode continued after it had finished"
        );
    }
    tape.live[t * b..(t + 1) * b].copy_from_slice(live);
    let Tape {
        inputs,
        outputs,
        initial_memory,
        starts,
        weights,
        pool,
        skip_finished,
        packed,
        ..
    } = tape;
    let (weights, skip): (&Weights<R>, bool) = (weights, *skip_finished);
    let x = &mut inputs[t * b * nin..(t + 1) * b * nin];
    let mut prev: &[R] = initial_memory;
    let mut outs: Vec<&mut [R]> = Vec::with_capacity(outputs.len());
    for (li, o) in outputs.iter_mut().enumerate() {
        let w = b * arch.layers[li].outputs;
        let (before, rest) = o.split_at_mut(t * w);
        if li == mem_layer && t > 0 {
            prev = &before[(t - 1) * w..];
        }
        outs.push(&mut rest[..w]);
    }
    let starts: &[usize] = starts;
    let shards = starts.len() - 1;
    let xs = split_rows(x, starts, nin);
    let outs = by_shard(
        outs.into_iter()
            .zip(&arch.layers)
            .map(|(o, l)| split_rows(o, starts, l.outputs))
            .collect(),
        shards,
    );
    let pack_width = packed.len() / b.max(1);
    let packs = split_rows(packed, starts, pack_width);
    let pieces: Vec<_> = xs.into_iter().zip(outs).zip(packs).collect();
    on_shards(pool.as_deref(), pieces, |k, ((x_k, mut outs_k), pack_k)| {
        let rows = starts[k]..starts[k + 1];
        let obs_k = &obs[rows.start * nobs..rows.end * nobs];
        let prev_k = &prev[rows.start * nmem..rows.end * nmem];
        let live_k = &live[rows];
        if !needs_packing(skip, live_k) {
            fill_inputs(arch, obs_k, prev_k, 0..live_k.len(), x_k);
            layer_chain(arch, weights, t, x_k, &mut outs_k);
        } else {
            let inputs = StepInputs {
                obs: obs_k,
                prev: prev_k,
                live: live_k,
            };
            forward_live_rows(arch, weights, t, inputs, x_k, &mut outs_k, pack_k);
        }
    });
    tape.steps += 1;
    tape.head(arch, t)
}

/// Writes `[obs_r; prev_r]` for each row `r` of `rows`, in order, into `x`.
fn fill_inputs<R: Real>(
    arch: &Architecture,
    obs: &[R],
    prev: &[R],
    rows: impl Iterator<Item = usize>,
    x: &mut [R],
) {
    let (nobs, nmem) = (arch.obs_dim, arch.memory_dim);
    for (row, r) in x.chunks_exact_mut(nobs + nmem).zip(rows) {
        row[..nobs].copy_from_slice(&obs[r * nobs..(r + 1) * nobs]);
        row[nobs..].copy_from_slice(&prev[r * nmem..(r + 1) * nmem]);
    }
}

/// Every layer of the cell and the head at step `t` for a block of rows, from the
/// cell input `x` into `outs[l]`.
fn layer_chain<R: Real>(
    arch: &Architecture,
    w: &Weights<R>,
    t: usize,
    x: &[R],
    outs: &mut [&mut [R]],
) {
    let rows = x.len() / arch.input_dim();
    for (li, layer) in arch.layers.iter().enumerate() {
        let (before, rest) = outs.split_at_mut(li);
        let input: &[R] = if li == 0 { x } else { before[li - 1] };
        let wt = w.forward_at(arch, li, t);
        dense_forward(layer, wt, &w.params, input, rest[0], rows);
    }
}

/// What one step of a block of rows reads: the observations, the memory carried in
/// (`m_{t-1}`) and which episodes still run.
#[derive(Clone, Copy)]
struct StepInputs<'a, R> {
    obs: &'a [R],
    prev: &'a [R],
    live: &'a [bool],
}

/// The forward step of a block where some episodes have finished: the live rows are
/// packed into `pack`, computed as one block (a row's GEMM result does not depend on
/// the other rows, so the values are those of the full block), and unpacked; finished
/// rows are set to zero.
fn forward_live_rows<R: Real>(
    arch: &Architecture,
    weights: &Weights<R>,
    t: usize,
    inputs: StepInputs<'_, R>,
    x: &mut [R],
    outs: &mut [&mut [R]],
    pack: &mut [R],
) {
    let StepInputs { obs, prev, live } = inputs;
    let n = live_rows(live).count();
    let nin = arch.input_dim();
    let (x_p, rest) = pack.split_at_mut(n * nin);
    let mut outs_p = split_consecutive(rest, n, arch.layers.iter().map(|l| l.outputs));
    if n > 0 {
        fill_inputs(arch, obs, prev, live_rows(live), x_p);
        layer_chain(arch, weights, t, x_p, &mut outs_p);
    }
    unpack_rows(x_p, live, nin, x);
    for ((o_p, o), l) in outs_p.iter().zip(outs.iter_mut()).zip(&arch.layers) {
        unpack_rows(o_p, live, l.outputs, o);
    }
}

impl<R: Real> Tape<R> {
    /// Records step 0 again from another initial memory (`batch x memory_dim`), with
    /// the observations and live mask it was recorded with; the later steps keep the
    /// memory the rollout carried. With the one-step gradient this is the authors'
    /// grid update, which evaluates `log pi(u_0)` with a zero `m_{-1}` while the
    /// rollout started from the one-hot start state.
    pub fn rerecord_first_step(&mut self, arch: &Architecture, initial_memory: &[R]) {
        assert!(self.steps > 0, "nothing recorded yet");
        let (b, nin, nobs) = (self.batch, arch.input_dim(), arch.obs_dim);
        let obs: Vec<R> = self.inputs[..b * nin]
            .chunks_exact(nin)
            .flat_map(|row| row[..nobs].to_vec())
            .collect();
        let live = self.live[..b].to_vec();
        let steps = self.steps;
        self.initial_memory.copy_from_slice(initial_memory);
        self.steps = 0;
        // `obs` holds y_0 (the encoder's features, if any): only the cell runs again.
        cell_step(arch, self, &obs, &live);
        self.steps = steps;
    }
}
