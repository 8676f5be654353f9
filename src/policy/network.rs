//! The recurrent policy network `m_t = q(y_t, m_{t-1})`, `pi(u_t | m_t)`: parameters,
//! batched forward over all rollouts of an epoch, cached activations, and BPTT.
//!
//! Layout: the cell is a stack of dense layers fed with `[y_t; m_{t-1}]`; its last
//! layer is the memory layer, whose bias-free weight matrix is `W_m`; a linear head
//! maps `m_t` to the parameters of the action distribution. Every matrix is
//! row-major `outputs x inputs`, and every batch is row-major `rollouts x features`,
//! so each layer at each step is one GEMM over the whole batch. BPTT carries only the
//! activation gradients through time; each weight gradient is one sum over every
//! recorded row afterwards, which is both faster and independent of the row shards.
//! A training tape skips the steps of episodes that have ended (their actions are
//! forced, their gradient is zero): the live rows of such a step are packed into one
//! block, computed, and unpacked, and the weight gradients leave them out too.

use crate::linalg::{gemm, gemm_packed, Mat, PackedB, Real};
use rand::Rng;
use rand_distr::{Distribution, Uniform};

/// Elementwise (or row-wise, for softmax) nonlinearity after a dense layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activation {
    /// No nonlinearity.
    Identity,
    /// `x` for `x > 0`, `e^x - 1` otherwise.
    Elu,
    /// Hyperbolic tangent.
    Tanh,
    /// `softmax(beta * x)` over the layer's outputs (the grid's one-hot memory).
    Softmax {
        /// Inverse temperature; large values make the output nearly one-hot.
        beta: f64,
    },
}

/// One dense layer's shape and where its weights live in the flat parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Nonlinearity applied to `W x + b`.
    pub activation: Activation,
    /// Offset of the `outputs x inputs` weight matrix in the parameter vector.
    pub weight_offset: usize,
    /// Offset of the bias vector, if the layer has one.
    pub bias_offset: Option<usize>,
}

impl Layer {
    /// Number of weights (without the bias).
    pub fn weight_len(&self) -> usize {
        self.inputs * self.outputs
    }
}

/// What a network looks like, independent of its parameter values.
#[derive(Clone, Debug, PartialEq)]
pub struct Architecture {
    /// Width of the observation `y_t`.
    pub obs_dim: usize,
    /// Width of the memory `m_t` (the paper's D).
    pub memory_dim: usize,
    /// Cell layers (hidden layers, then the memory layer), then the head layer.
    pub layers: Vec<Layer>,
    /// Total number of parameters.
    pub num_params: usize,
}

impl Architecture {
    /// Builds the layer table: `[y; m] -> hidden... -> memory (no bias) -> linear head`.
    pub fn new(
        obs_dim: usize,
        hidden: &[(usize, Activation)],
        memory_dim: usize,
        memory_activation: Activation,
        head_dim: usize,
    ) -> Self {
        let mut layers = Vec::new();
        let mut offset = 0;
        let mut push = |inputs: usize, outputs: usize, activation, bias: bool| {
            let weight_offset = offset;
            offset += inputs * outputs;
            let bias_offset = bias.then(|| {
                let b = offset;
                offset += outputs;
                b
            });
            layers.push(Layer {
                inputs,
                outputs,
                activation,
                weight_offset,
                bias_offset,
            });
        };
        let mut width = obs_dim + memory_dim;
        for &(h, act) in hidden {
            push(width, h, act, true);
            width = h;
        }
        push(width, memory_dim, memory_activation, false);
        push(memory_dim, head_dim, Activation::Identity, true);
        Architecture {
            obs_dim,
            memory_dim,
            layers,
            num_params: offset,
        }
    }

    /// Index of the memory layer (the one whose weights are `W_m`).
    pub fn memory_layer(&self) -> usize {
        self.layers.len() - 2
    }

    /// The head layer.
    pub fn head(&self) -> &Layer {
        self.layers.last().expect("an architecture has a head")
    }

    /// Width of the head's output (the distribution parameters).
    pub fn head_dim(&self) -> usize {
        self.head().outputs
    }

    /// Width of the cell input `[y_t; m_{t-1}]`.
    pub fn input_dim(&self) -> usize {
        self.obs_dim + self.memory_dim
    }

    /// Range of `W_m` in the parameter vector.
    pub fn memory_weights(&self) -> std::ops::Range<usize> {
        let l = &self.layers[self.memory_layer()];
        l.weight_offset..l.weight_offset + l.weight_len()
    }

    /// Multiply-adds of one forward step for one rollout.
    pub fn macs_per_step(&self) -> usize {
        self.layers.iter().map(Layer::weight_len).sum()
    }

    /// Draws initial parameters: weights ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)), biases likewise
    /// (PyTorch's `nn.Linear` default, which the authors used).
    pub fn init_params<R: Real>(&self, rng: &mut impl Rng) -> Vec<R> {
        let mut p = vec![R::ZERO; self.num_params];
        for l in &self.layers {
            let bound = 1.0 / (l.inputs as f64).sqrt();
            let u = Uniform::new_inclusive(-bound, bound).expect("finite bound");
            for w in &mut p[l.weight_offset..l.weight_offset + l.weight_len()] {
                *w = R::from_f64(u.sample(rng));
            }
            if let Some(b) = l.bias_offset {
                for w in &mut p[b..b + l.outputs] {
                    *w = R::from_f64(u.sample(rng));
                }
            }
        }
        p
    }
}

/// The forward pass of a batch over time, kept for BPTT.
///
/// Every buffer is `steps x batch x features`, row-major, whatever the number of row
/// shards: a shard is a range of rollouts, whose rows are contiguous at each step, so
/// shards compute disjoint pieces of the same buffers. `inputs[t]` is `[y_t; m_{t-1}]`;
/// `outputs[l]` holds layer `l`'s activations, so the update never recomputes the
/// forward pass.
pub struct Tape<R> {
    batch: usize,
    horizon: usize,
    steps: usize,
    starts: Vec<usize>,
    inputs: Vec<R>,
    outputs: Vec<Vec<R>>,
    initial_memory: Vec<R>,
    /// `live[t * batch + n]`: whether rollout `n`'s episode was still running at step `t`.
    live: Vec<bool>,
    /// Whether rows of finished episodes are skipped (see [`Tape::set_skip_finished`]).
    skip_finished: bool,
    /// The live rows of a step, packed (`batch x (inputs + every layer's outputs)`),
    /// allocated only when finished rows are skipped.
    packed: Vec<R>,
    /// The parameters of this batch, as the passes use them.
    weights: Weights<R>,
    /// Threads for shards 1.. (shard 0 runs on the caller); `None` with one shard.
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
}

/// The parameters of one episode batch, as the passes use them: a layer's weights
/// are the same at every step, so they are packed for the products once per batch.
struct Weights<R> {
    /// The parameter vector (the biases are read from it).
    params: Vec<R>,
    /// Each layer's `W^T` (`inputs x outputs`), the right operand of its forward product.
    forward: Vec<PackedB<R>>,
    /// Each layer's `W` (`outputs x inputs`; for the first layer only the memory
    /// columns), the right operand of BPTT's input gradient.
    backward: Vec<PackedB<R>>,
}

impl<R: Real> Tape<R> {
    /// An empty tape for `batch` rollouts of up to `horizon` steps, computed on one thread.
    pub fn new(arch: &Architecture, batch: usize, horizon: usize) -> Self {
        Tape {
            batch,
            horizon,
            steps: 0,
            starts: vec![0, batch],
            inputs: vec![R::ZERO; horizon * batch * arch.input_dim()],
            outputs: arch
                .layers
                .iter()
                .map(|l| vec![R::ZERO; horizon * batch * l.outputs])
                .collect(),
            initial_memory: vec![R::ZERO; batch * arch.memory_dim],
            live: vec![true; horizon * batch],
            skip_finished: false,
            packed: Vec::new(),
            weights: Weights {
                params: vec![R::ZERO; arch.num_params],
                forward: arch.layers.iter().map(|_| PackedB::default()).collect(),
                backward: arch.layers.iter().map(|_| PackedB::default()).collect(),
            },
            pool: None,
        }
    }

    /// With `skip`, the forward step and BPTT compute only the rollouts whose episode
    /// is still running; the rows of finished ones read zero. Their actions are
    /// forced, so they have no log-probability in the loss, and their gradient is
    /// exactly zero either way: skipping them leaves the gradient bit for bit as it
    /// was and saves the forward and BPTT work of every step after an episode ends
    /// (goal or collision).
    /// Evaluation tapes keep computing them, so that recordings show the memory to the
    /// last step.
    pub fn set_skip_finished(&mut self, arch: &Architecture, skip: bool) {
        self.skip_finished = skip;
        let width = arch.input_dim() + arch.layers.iter().map(|l| l.outputs).sum::<usize>();
        self.packed = if skip {
            vec![R::ZERO; self.batch * width]
        } else {
            Vec::new()
        };
    }

    /// Splits the rollouts into `shards` contiguous row ranges (at least 1, at most
    /// one per rollout), each computed on its own thread.
    ///
    /// Every value on the tape, and the gradient of [`backward`], is bit-identical for
    /// any shard count: each row's GEMM work is the same whichever thread does it, and
    /// the sums over rows happen after the time loop in one fixed order.
    pub fn set_shards(&mut self, shards: usize) {
        let s = shards.clamp(1, self.batch.max(1));
        self.starts = (0..=s).map(|k| k * self.batch / s).collect();
        self.pool = (s > 1).then(|| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(s - 1)
                .thread_name(|i| format!("amr-shard-{}", i + 1))
                .build()
                .expect("cannot start the row-shard threads");
            std::sync::Arc::new(pool)
        });
    }

    /// Starts a new episode batch of the policy `params` from the given initial memory
    /// (`batch x memory_dim`).
    pub fn reset(&mut self, arch: &Architecture, params: &[R], initial_memory: &[R]) {
        assert_eq!(
            params.len(),
            arch.num_params,
            "parameter vector has the wrong size"
        );
        self.initial_memory.copy_from_slice(initial_memory);
        let w = &mut self.weights;
        w.params.copy_from_slice(params);
        for (li, l) in arch.layers.iter().enumerate() {
            w.forward[li].pack(weights(l, params).t());
            // BPTT needs the first layer's input gradient for the memory half only.
            let inputs = if li == 0 {
                arch.obs_dim..l.inputs
            } else {
                0..l.inputs
            };
            w.backward[li].pack(weights(l, params).columns(inputs));
        }
        self.steps = 0;
    }

    /// Number of rollouts.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// Number of threads the passes use.
    pub fn shards(&self) -> usize {
        self.starts.len() - 1
    }

    /// Number of steps recorded so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Layer `layer`'s output at step `t` (`batch x outputs`).
    pub fn output(&self, arch: &Architecture, layer: usize, t: usize) -> &[R] {
        let w = arch.layers[layer].outputs * self.batch;
        &self.outputs[layer][t * w..(t + 1) * w]
    }

    /// The memory `m_t` of every rollout at step `t` (`batch x memory_dim`).
    pub fn memory(&self, arch: &Architecture, t: usize) -> &[R] {
        self.output(arch, arch.memory_layer(), t)
    }

    /// The head output (distribution parameters) at step `t` (`batch x head_dim`).
    pub fn head(&self, arch: &Architecture, t: usize) -> &[R] {
        self.output(arch, arch.layers.len() - 1, t)
    }

    /// The memory `m_t` of rollout `i`.
    pub fn memory_row(&self, arch: &Architecture, t: usize, i: usize) -> &[R] {
        let d = arch.memory_dim;
        &self.memory(arch, t)[i * d..(i + 1) * d]
    }

    /// The head output of rollout `i` at step `t`.
    pub fn head_row(&self, arch: &Architecture, t: usize, i: usize) -> &[R] {
        let hd = arch.head_dim();
        &self.head(arch, t)[i * hd..(i + 1) * hd]
    }

    /// Layer `layer`'s input over every recorded step (`steps * batch x inputs`).
    fn layer_inputs(&self, arch: &Architecture, layer: usize) -> &[R] {
        let rows = self.steps * self.batch;
        if layer == 0 {
            &self.inputs[..rows * arch.input_dim()]
        } else {
            &self.outputs[layer - 1][..rows * arch.layers[layer].inputs]
        }
    }

    /// Row range of shard `k`.
    fn shard_rows(&self, k: usize) -> std::ops::Range<usize> {
        self.starts[k]..self.starts[k + 1]
    }
}

/// Cuts `buf` into consecutive pieces of `rows[k] * width` elements.
fn split_rows<'a, R>(mut buf: &'a mut [R], starts: &[usize], width: usize) -> Vec<&'a mut [R]> {
    starts
        .windows(2)
        .map(|w| {
            let (piece, rest) = std::mem::take(&mut buf).split_at_mut((w[1] - w[0]) * width);
            buf = rest;
            piece
        })
        .collect()
}

/// Regroups one list of row pieces per layer into one list of layer pieces per shard.
fn by_shard<R>(per_layer: Vec<Vec<&mut [R]>>, shards: usize) -> Vec<Vec<&mut [R]>> {
    let mut out: Vec<Vec<&mut [R]>> = (0..shards)
        .map(|_| Vec::with_capacity(per_layer.len()))
        .collect();
    for layer in per_layer {
        for (k, piece) in layer.into_iter().enumerate() {
            out[k].push(piece);
        }
    }
    out
}

/// Runs `job(k, piece)` for every shard's piece: piece 0 on the calling thread, the
/// others on the tape's pool (all on the caller when there is no pool).
fn on_shards<T: Send>(
    pool: Option<&rayon::ThreadPool>,
    pieces: Vec<T>,
    job: impl Fn(usize, T) + Sync,
) {
    let mut pieces = pieces.into_iter().enumerate();
    let Some((_, first)) = pieces.next() else {
        return;
    };
    match pool {
        Some(pool) if pieces.len() > 0 => pool.in_place_scope(|scope| {
            let job = &job;
            for (k, piece) in pieces {
                scope.spawn(move |_| job(k, piece));
            }
            job(0, first);
        }),
        _ => {
            job(0, first);
            pieces.for_each(|(k, piece)| job(k, piece));
        }
    }
}

/// Runs one forward step of the policy given to [`Tape::reset`] for the whole batch
/// (its shards in parallel) and records it on the tape. `obs` is `batch x obs_dim`;
/// `live[n]` says whether rollout `n`'s episode is still running (once false, it stays
/// false). Returns the head output (`batch x head_dim`).
pub fn forward_step<'t, R: Real>(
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
            layer_chain(arch, weights, x_k, &mut outs_k);
        } else {
            forward_live_rows(
                arch,
                weights,
                obs_k,
                prev_k,
                live_k,
                x_k,
                &mut outs_k,
                pack_k,
            );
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

/// Every layer of the cell and the head for a block of rows, from the cell input `x`
/// into `outs[l]`.
fn layer_chain<R: Real>(arch: &Architecture, w: &Weights<R>, x: &[R], outs: &mut [&mut [R]]) {
    let rows = x.len() / arch.input_dim();
    for (li, layer) in arch.layers.iter().enumerate() {
        let (before, rest) = outs.split_at_mut(li);
        let input: &[R] = if li == 0 { x } else { before[li - 1] };
        dense_forward(layer, &w.forward[li], &w.params, input, rest[0], rows);
    }
}

/// The forward step of a block where some episodes have finished: the live rows are
/// packed into `pack`, computed as one block (a row's GEMM result does not depend on
/// the other rows, so the values are those of the full block), and unpacked; finished
/// rows are set to zero.
#[allow(clippy::too_many_arguments)]
fn forward_live_rows<R: Real>(
    arch: &Architecture,
    weights: &Weights<R>,
    obs: &[R],
    prev: &[R],
    live: &[bool],
    x: &mut [R],
    outs: &mut [&mut [R]],
    pack: &mut [R],
) {
    let n = live_rows(live).count();
    let nin = arch.input_dim();
    let (x_p, rest) = pack.split_at_mut(n * nin);
    let mut outs_p = split_consecutive(rest, n, &arch.layers);
    if n > 0 {
        fill_inputs(arch, obs, prev, live_rows(live), x_p);
        layer_chain(arch, weights, x_p, &mut outs_p);
    }
    unpack_rows(x_p, live, nin, x);
    for ((o_p, o), l) in outs_p.iter().zip(outs.iter_mut()).zip(&arch.layers) {
        unpack_rows(o_p, live, l.outputs, o);
    }
}

/// Consecutive pieces of `buf`, one per layer, `rows x outputs` elements each.
fn split_consecutive<'a, R>(
    mut buf: &'a mut [R],
    rows: usize,
    layers: &[Layer],
) -> Vec<&'a mut [R]> {
    layers
        .iter()
        .map(|l| {
            let (piece, rest) = std::mem::take(&mut buf).split_at_mut(rows * l.outputs);
            buf = rest;
            piece
        })
        .collect()
}

/// Indices of the live rows, in order.
fn live_rows(live: &[bool]) -> impl Iterator<Item = usize> + Clone + '_ {
    live.iter().enumerate().filter(|(_, &l)| l).map(|(r, _)| r)
}

/// Whether a block must be packed: its tape skips finished episodes and some are.
fn needs_packing(skip: bool, live: &[bool]) -> bool {
    skip && live.iter().any(|&l| !l)
}

/// Copies the packed rows of `packed` to the live rows of `full` (in order) and
/// zeroes the others.
fn unpack_rows<R: Real>(packed: &[R], live: &[bool], width: usize, full: &mut [R]) {
    let mut src = packed.chunks_exact(width);
    for (row, &l) in full.chunks_exact_mut(width).zip(live) {
        match l {
            true => row.copy_from_slice(src.next().expect("one packed row per live row")),
            false => row.fill(R::ZERO),
        }
    }
}

/// Copies the live rows of `full` (in order) into `packed`.
fn pack_rows<R: Real>(full: &[R], live: &[bool], width: usize, packed: &mut [R]) {
    let rows = full.chunks_exact(width).zip(live).filter(|(_, &l)| l);
    for (dst, (row, _)) in packed.chunks_exact_mut(width).zip(rows) {
        dst.copy_from_slice(row);
    }
}

fn weights<'p, R: Real>(layer: &Layer, params: &'p [R]) -> Mat<'p, R> {
    Mat::new(
        &params[layer.weight_offset..layer.weight_offset + layer.weight_len()],
        layer.outputs,
        layer.inputs,
    )
}

/// `out = act(input W^T + b)`, with `wt` holding `W^T` and the bias read from `params`.
fn dense_forward<R: Real>(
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
fn activation_backward<R: Real>(act: Activation, out: &[R], grad: &mut [R], width: usize) {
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

/// Scratch buffers for the backward pass, allocated once and reused every epoch.
pub struct Workspace<R> {
    /// `dL/d(pre-activation)` of every cell layer at every step (`horizon x batch x
    /// outputs`), kept so that each weight gradient is one GEMM after the time loop.
    dz: Vec<Vec<R>>,
    /// `dL/dm_t` arriving from step `t + 1` through the next cell input (`batch x memory_dim`).
    carry: Vec<R>,
    /// The live rows of a step, packed: head gradient, carry and every cell layer's
    /// `dz` (`batch x (head_dim + memory_dim + cell outputs)`).
    packed: Vec<R>,
}

impl<R: Real> Workspace<R> {
    /// Buffers for `batch` rollouts of up to `horizon` steps.
    pub fn new(arch: &Architecture, batch: usize, horizon: usize) -> Self {
        let cell = &arch.layers[..arch.layers.len() - 1];
        let width =
            arch.head_dim() + arch.memory_dim + cell.iter().map(|l| l.outputs).sum::<usize>();
        Workspace {
            dz: cell
                .iter()
                .map(|l| vec![R::ZERO; horizon * batch * l.outputs])
                .collect(),
            carry: vec![R::ZERO; batch * arch.memory_dim],
            packed: vec![R::ZERO; batch * width],
        }
    }
}

/// How far back the policy gradient flows through the memory chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GradientReach {
    /// Exact gradient: backpropagation through the whole memory chain.
    FullBptt,
    /// The authors' maze code: `m_{t-1}` is treated as a recorded constant.
    OneStep,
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
    reach: GradientReach,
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
                if !needs_packing(skip, live_k) {
                    let all = 0..live_k.len();
                    backward_chain(arch, w, &out, all, hg_k, &mut dz_k, carry_k, reach);
                } else {
                    backward_live_rows(
                        arch, w, &out, live_k, hg_k, &mut dz_k, carry_k, reach, pack_k,
                    );
                }
            },
        );
    }
    weight_gradients(arch, tape, head_grad, ws, grad);
}

/// Step `t` of BPTT for a block of rows: from the head gradient and the carry to every
/// cell layer's `dz`, and the new carry `dL/dm_{t-1}`. Row `j` of the block is row
/// `rows[j]` of the shard, whose cached output of layer `l` is `out(l, rows[j])`.
#[allow(clippy::too_many_arguments)]
fn backward_chain<'o, R: Real>(
    arch: &Architecture,
    w: &Weights<R>,
    out: &impl Fn(usize, usize) -> &'o [R],
    rows: impl Iterator<Item = usize> + Clone,
    head_grad: &[R],
    dz: &mut [&mut [R]],
    carry: &mut [R],
    reach: GradientReach,
) {
    let n = carry.len() / arch.memory_dim;
    let nl = arch.layers.len();
    let head = arch.head();
    gemm_packed(
        Mat::new(head_grad, n, head.outputs),
        &w.backward[nl - 1],
        dz[nl - 2],
    );
    for li in (0..nl - 1).rev() {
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
            gemm_packed(d, &w.backward[li], lower[li - 1]);
        } else if reach == GradientReach::FullBptt {
            // Only the memory half of the cell input needs a gradient (packed so).
            gemm_packed(d, &w.backward[0], carry);
        }
    }
}

/// The BPTT step of a block where some episodes have finished: the live rows' head
/// gradient and carry are packed into `pack`, run through [`backward_chain`] as one
/// block, and their `dz` and new carry unpacked; finished rows get zero, which is
/// what the full block computes for them.
#[allow(clippy::too_many_arguments)]
fn backward_live_rows<'o, R: Real>(
    arch: &Architecture,
    w: &Weights<R>,
    out: &impl Fn(usize, usize) -> &'o [R],
    live: &[bool],
    head_grad: &[R],
    dz: &mut [&mut [R]],
    carry: &mut [R],
    reach: GradientReach,
    pack: &mut [R],
) {
    let n = live_rows(live).count();
    let (hd, nmem) = (arch.head_dim(), arch.memory_dim);
    let cell = &arch.layers[..arch.layers.len() - 1];
    let (hg_p, rest) = pack.split_at_mut(n * hd);
    let (carry_p, rest) = rest.split_at_mut(n * nmem);
    let mut dz_p = split_consecutive(rest, n, cell);
    if n > 0 {
        pack_rows(head_grad, live, hd, hg_p);
        pack_rows(carry, live, nmem, carry_p);
        backward_chain(
            arch,
            w,
            out,
            live_rows(live),
            hg_p,
            &mut dz_p,
            carry_p,
            reach,
        );
    }
    for ((d_p, d), l) in dz_p.iter().zip(dz.iter_mut()).zip(cell) {
        unpack_rows(d_p, live, l.outputs, d);
    }
    if reach == GradientReach::FullBptt {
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
        let dz = if li + 1 == arch.layers.len() {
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
        let gws = split_rows(gw, &starts, inp);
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
            if !tape.skip_finished {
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
