//! The recurrent policy network `m_t = q(y_t, m_{t-1})`, `pi(u_t | m_t)`: parameters,
//! batched forward over all rollouts of an epoch, cached activations, and BPTT.
//!
//! Layout: the cell is a stack of dense layers fed with `[y_t; m_{t-1}]`; its last
//! layer is the memory layer, whose bias-free weight matrix is `W_m`; a linear head
//! maps `m_t` to the parameters of the action distribution. Every matrix is
//! row-major `outputs x inputs`, and every batch is row-major `rollouts x features`,
//! so each layer at each step is one GEMM over the whole batch.

use crate::linalg::{gemm, Mat, Real};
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
/// `inputs[t]` is `[y_t; m_{t-1}]` for every rollout; `outputs[l]` holds layer `l`'s
/// activations for every step, so the update never recomputes the forward pass.
pub struct Tape<R> {
    batch: usize,
    steps: usize,
    inputs: Vec<R>,
    outputs: Vec<Vec<R>>,
    initial_memory: Vec<R>,
}

impl<R: Real> Tape<R> {
    /// An empty tape for `batch` rollouts of up to `horizon` steps.
    pub fn new(arch: &Architecture, batch: usize, horizon: usize) -> Self {
        Tape {
            batch,
            steps: 0,
            inputs: vec![R::ZERO; horizon * batch * arch.input_dim()],
            outputs: arch
                .layers
                .iter()
                .map(|l| vec![R::ZERO; horizon * batch * l.outputs])
                .collect(),
            initial_memory: vec![R::ZERO; batch * arch.memory_dim],
        }
    }

    /// Starts a new episode batch from the given initial memory (`batch x memory_dim`).
    pub fn reset(&mut self, initial_memory: &[R]) {
        self.initial_memory.copy_from_slice(initial_memory);
        self.steps = 0;
    }

    /// Number of rollouts.
    pub fn batch(&self) -> usize {
        self.batch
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

    fn input(&self, arch: &Architecture, t: usize) -> &[R] {
        let w = arch.input_dim() * self.batch;
        &self.inputs[t * w..(t + 1) * w]
    }
}

/// Scratch buffers for the backward pass, allocated once and reused every epoch.
pub struct Workspace<R> {
    upstream: Vec<Vec<R>>,
    input_grad: Vec<R>,
    carry: Vec<R>,
}

impl<R: Real> Workspace<R> {
    /// Buffers for `batch` rollouts.
    pub fn new(arch: &Architecture, batch: usize) -> Self {
        Workspace {
            upstream: arch
                .layers
                .iter()
                .map(|l| vec![R::ZERO; batch * l.outputs])
                .collect(),
            input_grad: vec![R::ZERO; batch * arch.input_dim()],
            carry: vec![R::ZERO; batch * arch.memory_dim],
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

/// Runs one forward step for the whole batch and records it on the tape.
///
/// `obs` is `batch x obs_dim`. Returns the head output (`batch x head_dim`).
pub fn forward_step<'t, R: Real>(
    arch: &Architecture,
    params: &[R],
    tape: &'t mut Tape<R>,
    obs: &[R],
) -> &'t [R] {
    let b = tape.batch;
    let t = tape.steps;
    let (nin, nobs, nmem) = (arch.input_dim(), arch.obs_dim, arch.memory_dim);
    assert_eq!(obs.len(), b * nobs, "observation batch has the wrong size");
    assert!(
        (t + 1) * b * nin <= tape.inputs.len(),
        "tape horizon exceeded"
    );
    {
        let mem_layer = arch.memory_layer();
        let mem_width = b * nmem;
        let (prev_outputs, input) = (&tape.outputs[mem_layer], &mut tape.inputs);
        let prev: &[R] = if t == 0 {
            &tape.initial_memory
        } else {
            &prev_outputs[(t - 1) * mem_width..t * mem_width]
        };
        let x = &mut input[t * b * nin..(t + 1) * b * nin];
        for r in 0..b {
            x[r * nin..r * nin + nobs].copy_from_slice(&obs[r * nobs..(r + 1) * nobs]);
            x[r * nin + nobs..(r + 1) * nin].copy_from_slice(&prev[r * nmem..(r + 1) * nmem]);
        }
    }
    for (li, layer) in arch.layers.iter().enumerate() {
        let (before, rest) = tape.outputs.split_at_mut(li);
        let input: &[R] = if li == 0 {
            &tape.inputs[t * b * nin..(t + 1) * b * nin]
        } else {
            let w = arch.layers[li - 1].outputs * b;
            &before[li - 1][t * w..(t + 1) * w]
        };
        let out = &mut rest[0][t * b * layer.outputs..(t + 1) * b * layer.outputs];
        dense_forward(layer, params, input, out, b);
    }
    tape.steps += 1;
    tape.head(arch, t)
}

fn dense_forward<R: Real>(layer: &Layer, params: &[R], input: &[R], out: &mut [R], batch: usize) {
    let w = Mat::new(
        &params[layer.weight_offset..layer.weight_offset + layer.weight_len()],
        layer.outputs,
        layer.inputs,
    );
    gemm(Mat::new(input, batch, layer.inputs), w.t(), R::ZERO, out);
    if let Some(bo) = layer.bias_offset {
        let bias = &params[bo..bo + layer.outputs];
        for row in out.chunks_exact_mut(layer.outputs) {
            for (o, &bv) in row.iter_mut().zip(bias) {
                *o += bv;
            }
        }
    }
    match layer.activation {
        Activation::Identity => {}
        Activation::Tanh => out.iter_mut().for_each(|v| *v = v.tanh()),
        Activation::Elu => out.iter_mut().for_each(|v| {
            if *v <= R::ZERO {
                *v = v.exp() - R::ONE;
            }
        }),
        Activation::Softmax { beta } => {
            let beta = R::from_f64(beta);
            for row in out.chunks_exact_mut(layer.outputs) {
                softmax_in_place(row, beta);
            }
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

/// Backpropagation through time.
///
/// `head_grad` holds `dL/d(head output)` for every recorded step (`steps x batch x
/// head_dim`); the parameter gradient is *added* to `grad`, because every weight is
/// used at every step.
pub fn backward<R: Real>(
    arch: &Architecture,
    params: &[R],
    tape: &Tape<R>,
    head_grad: &[R],
    reach: GradientReach,
    ws: &mut Workspace<R>,
    grad: &mut [R],
) {
    let b = tape.batch;
    let steps = tape.steps;
    let hd = arch.head_dim();
    let nmem = arch.memory_dim;
    let nobs = arch.obs_dim;
    let nin = arch.input_dim();
    let mem_layer = arch.memory_layer();
    let nl = arch.layers.len();
    assert_eq!(
        head_grad.len(),
        steps * b * hd,
        "head gradient has the wrong size"
    );
    ws.carry.iter_mut().for_each(|v| *v = R::ZERO);
    for t in (0..steps).rev() {
        ws.upstream[nl - 1].copy_from_slice(&head_grad[t * b * hd..(t + 1) * b * hd]);
        for li in (0..nl).rev() {
            let layer = &arch.layers[li];
            let (lower, upper) = ws.upstream.split_at_mut(li);
            let dz = &mut upper[0];
            if li == mem_layer {
                for (g, &c) in dz.iter_mut().zip(&ws.carry) {
                    *g += c;
                }
            }
            activation_backward(
                layer.activation,
                tape.output(arch, li, t),
                dz,
                layer.outputs,
            );
            let input: &[R] = if li == 0 {
                tape.input(arch, t)
            } else {
                tape.output(arch, li - 1, t)
            };
            let dz_mat = Mat::new(dz.as_slice(), b, layer.outputs);
            let gw = &mut grad[layer.weight_offset..layer.weight_offset + layer.weight_len()];
            gemm(dz_mat.t(), Mat::new(input, b, layer.inputs), R::ONE, gw);
            if let Some(bo) = layer.bias_offset {
                let gb = &mut grad[bo..bo + layer.outputs];
                for row in dz.chunks_exact(layer.outputs) {
                    for (g, &d) in gb.iter_mut().zip(row) {
                        *g += d;
                    }
                }
            }
            let w = Mat::new(
                &params[layer.weight_offset..layer.weight_offset + layer.weight_len()],
                layer.outputs,
                layer.inputs,
            );
            let din: &mut Vec<R> = if li > 0 {
                &mut lower[li - 1]
            } else if reach == GradientReach::FullBptt {
                &mut ws.input_grad
            } else {
                continue; // one-step truncation: m_{t-1} is a constant
            };
            gemm(dz_mat, w, R::ZERO, din);
        }
        if reach == GradientReach::FullBptt {
            let dx = &ws.input_grad;
            for r in 0..b {
                ws.carry[r * nmem..(r + 1) * nmem]
                    .copy_from_slice(&dx[r * nin + nobs..(r + 1) * nin]);
            }
        }
    }
}

/// A batch's tape split into contiguous row shards, so that the forward and backward
/// passes of one learner can run on several cores.
///
/// Every row's forward values are the same for any number of shards (each GEMM row
/// is computed alone, with the same inner-dimension order); only the parameter
/// gradient, a sum over rows, is added up shard by shard, so it matches across shard
/// counts to rounding, and exactly for a given count.
pub struct ShardedTape<R> {
    tapes: Vec<Tape<R>>,
    starts: Vec<usize>,
    obs_dim: usize,
}

impl<R: Real> ShardedTape<R> {
    /// `shards` shards (at least 1, at most one per rollout) for `batch` rollouts.
    pub fn new(arch: &Architecture, batch: usize, horizon: usize, shards: usize) -> Self {
        let s = shards.clamp(1, batch.max(1));
        let starts: Vec<usize> = (0..=s).map(|k| k * batch / s).collect();
        let tapes = starts
            .windows(2)
            .map(|w| Tape::new(arch, w[1] - w[0], horizon))
            .collect();
        ShardedTape {
            tapes,
            starts,
            obs_dim: arch.obs_dim,
        }
    }

    /// The shards.
    pub fn shards(&self) -> &[Tape<R>] {
        &self.tapes
    }

    /// First row of each shard, then the batch size.
    pub fn starts(&self) -> &[usize] {
        &self.starts
    }

    /// Steps recorded so far.
    pub fn steps(&self) -> usize {
        self.tapes[0].steps()
    }

    /// Starts a new episode batch (`initial_memory` is `batch x memory_dim`).
    pub fn reset(&mut self, arch: &Architecture, initial_memory: &[R]) {
        let d = arch.memory_dim;
        for (k, tape) in self.tapes.iter_mut().enumerate() {
            tape.reset(&initial_memory[self.starts[k] * d..self.starts[k + 1] * d]);
        }
    }

    /// One forward step of every shard, the shards in parallel.
    pub fn forward_step(&mut self, arch: &Architecture, params: &[R], obs: &[R]) {
        let od = self.obs_dim;
        let starts = &self.starts;
        if self.tapes.len() == 1 {
            forward_step(arch, params, &mut self.tapes[0], obs);
            return;
        }
        std::thread::scope(|scope| {
            let mut rest = self.tapes.iter_mut().enumerate();
            let (_, first) = rest.next().expect("at least one shard");
            for (k, tape) in rest {
                let o = &obs[starts[k] * od..starts[k + 1] * od];
                scope.spawn(move || {
                    forward_step(arch, params, tape, o);
                });
            }
            forward_step(arch, params, first, &obs[..starts[1] * od]);
        });
    }

    fn locate(&self, i: usize) -> (usize, usize) {
        let k = self.starts.partition_point(|&s| s <= i) - 1;
        (k, i - self.starts[k])
    }

    /// The head output of rollout `i` at step `t`.
    pub fn head_row(&self, arch: &Architecture, t: usize, i: usize) -> &[R] {
        let (k, j) = self.locate(i);
        let hd = arch.head_dim();
        &self.tapes[k].head(arch, t)[j * hd..(j + 1) * hd]
    }

    /// The memory `m_t` of rollout `i`.
    pub fn memory_row(&self, arch: &Architecture, t: usize, i: usize) -> &[R] {
        let (k, j) = self.locate(i);
        let d = arch.memory_dim;
        &self.tapes[k].memory(arch, t)[j * d..(j + 1) * d]
    }
}

/// BPTT of every shard in parallel; the shards' parameter gradients are then added to
/// `grad` in shard order. `head_grads[k]` is shard k's `steps x rows x head_dim` gradient.
#[allow(clippy::too_many_arguments)]
pub fn backward_sharded<R: Real>(
    arch: &Architecture,
    params: &[R],
    tape: &ShardedTape<R>,
    head_grads: &[Vec<R>],
    reach: GradientReach,
    ws: &mut [Workspace<R>],
    shard_grads: &mut [Vec<R>],
    grad: &mut [R],
) {
    let shards = tape.shards();
    if shards.len() == 1 {
        backward(
            arch,
            params,
            &shards[0],
            &head_grads[0],
            reach,
            &mut ws[0],
            grad,
        );
        return;
    }
    std::thread::scope(|scope| {
        for (((t, hg), w), g) in shards
            .iter()
            .zip(head_grads)
            .zip(ws.iter_mut())
            .zip(shard_grads.iter_mut())
        {
            scope.spawn(move || {
                g.iter_mut().for_each(|v| *v = R::ZERO);
                backward(arch, params, t, hg, reach, w, g);
            });
        }
    });
    for g in shard_grads.iter() {
        for (a, &b) in grad.iter_mut().zip(g) {
            *a += b;
        }
    }
}
