//! The tape: one episode batch's forward pass over time, every activation kept for
//! BPTT, with the batch's weights packed once for the products, the row shards that
//! threads compute, and which episodes were still running at each step.

use super::architecture::Architecture;
use super::cnn::CnnWork;
use super::layer::step_weights;
use crate::linalg::{PackedB, Real};

/// One empty packed operand per stored step of `layer`.
fn packs<R: Real>(layer: &super::architecture::Layer) -> Vec<PackedB<R>> {
    (0..layer.steps).map(|_| PackedB::default()).collect()
}

/// The forward pass of a batch over time, kept for BPTT.
///
/// Every buffer is `steps x batch x features`, row-major, whatever the number of row
/// shards: a shard is a range of rollouts, whose rows are contiguous at each step, so
/// shards compute disjoint pieces of the same buffers. `inputs[t]` is `[y_t; m_{t-1}]`;
/// `outputs[l]` holds layer `l`'s activations, so the update never recomputes the
/// forward pass.
pub struct Tape<R> {
    pub(super) batch: usize,
    pub(super) horizon: usize,
    pub(super) steps: usize,
    pub(super) starts: Vec<usize>,
    pub(super) inputs: Vec<R>,
    pub(super) outputs: Vec<Vec<R>>,
    pub(super) initial_memory: Vec<R>,
    /// `live[t * batch + n]`: whether rollout `n`'s episode was still running at step `t`.
    pub(super) live: Vec<bool>,
    /// Whether rows of finished episodes are skipped (see [`Tape::set_skip_finished`]).
    pub(super) skip_finished: bool,
    /// The live rows of a step, packed (`batch x (inputs + every layer's outputs)`),
    /// allocated only when finished rows are skipped.
    pub(super) packed: Vec<R>,
    /// The parameters of this batch, as the passes use them.
    pub(super) weights: Weights<R>,
    /// Threads for shards 1.. (shard 0 runs on the caller); `None` with one shard.
    pub(super) pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    /// With an encoder: every step's raw frames (`steps x batch x raw_obs_dim`), for
    /// its backward pass; empty when not kept (see [`Tape::set_keep_frames`]).
    pub(super) frames: Vec<R>,
    /// Whether `frames` is filled (allocated at the first reset that needs it).
    pub(super) keep_frames: bool,
    /// With kept frames: each frame's convolution outputs (`steps x batch x
    /// activations_len`), so that the encoder's backward pass does not recompute them.
    pub(super) activations: Vec<R>,
    /// With an encoder: its scratch for one step's batch.
    pub(super) encoder: Option<CnnWork<R>>,
}

/// The parameters of one episode batch, as the passes use them: a layer's weights
/// are the same at every step (or, time-varying, the same at every step `t` of every
/// batch), so they are packed for the products once per batch.
pub(super) struct Weights<R> {
    /// The parameter vector (the biases are read from it).
    pub(super) params: Vec<R>,
    /// Each layer's `W^T` (`inputs x outputs`) per stored step, the right operand of
    /// its forward product.
    pub(super) forward: Vec<Vec<PackedB<R>>>,
    /// Each layer's `W` (`outputs x inputs`; for the first layer only the memory
    /// columns) per stored step, the right operand of BPTT's input gradient.
    pub(super) backward: Vec<Vec<PackedB<R>>>,
}

impl<R: Real> Weights<R> {
    /// Layer `li`'s packed `W^T` at time step `t`.
    pub(super) fn forward_at(&self, arch: &Architecture, li: usize, t: usize) -> &PackedB<R> {
        &self.forward[li][arch.layers[li].step_index(t)]
    }

    /// Layer `li`'s packed `W` (input-gradient operand) at time step `t`.
    pub(super) fn backward_at(&self, arch: &Architecture, li: usize, t: usize) -> &PackedB<R> {
        &self.backward[li][arch.layers[li].step_index(t)]
    }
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
                forward: arch.layers.iter().map(packs).collect(),
                backward: arch.layers.iter().map(packs).collect(),
            },
            pool: None,
            frames: Vec::new(),
            keep_frames: true,
            activations: Vec::new(),
            encoder: arch.cnn().map(|c| c.workspace(batch)),
        }
    }

    /// Whether the raw frames are kept for the encoder's backward pass (the default
    /// with an encoder). An evaluation tape lets them go: at 128 x 128 a batch of 20
    /// episodes of 200 steps would keep a gigabyte.
    pub fn set_keep_frames(&mut self, keep: bool) {
        self.keep_frames = keep;
        if !keep {
            self.frames = Vec::new();
            self.activations = Vec::new();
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
    /// one per rollout), each computed on its own thread; an encoder cuts each of its
    /// products' outputs among the same threads.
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
        if let Some(work) = self.encoder.as_mut() {
            work.set_threads(crate::linalg::Threads::new(self.pool.clone()));
        }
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
        if let (Some(cnn), true, true) = (arch.cnn(), self.keep_frames, self.frames.is_empty()) {
            let rows = self.horizon * self.batch;
            self.frames = vec![R::ZERO; rows * arch.raw_obs_dim()];
            self.activations = vec![R::ZERO; rows * cnn.activations_len()];
        }
        let w = &mut self.weights;
        w.params.copy_from_slice(params);
        for (li, l) in arch.layers.iter().enumerate() {
            // BPTT needs the first layer's input gradient for the memory half only.
            let inputs = if li == 0 {
                arch.obs_dim..l.inputs
            } else {
                0..l.inputs
            };
            for s in 0..l.steps {
                w.forward[li][s].pack(step_weights(l, params, s).t());
                w.backward[li][s].pack(step_weights(l, params, s).columns(inputs.clone()));
            }
        }
        if let (Some(cnn), Some(work)) = (arch.cnn(), self.encoder.as_mut()) {
            cnn.pack_weights(params, work);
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

    /// The threads the passes use, for other work of the same rollout.
    pub fn threads(&self) -> crate::linalg::Threads {
        crate::linalg::Threads::new(self.pool.clone())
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
        self.output(arch, arch.head_layer(), t)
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
    pub(super) fn layer_inputs(&self, arch: &Architecture, layer: usize) -> &[R] {
        let rows = self.steps * self.batch;
        if layer == 0 {
            &self.inputs[..rows * arch.input_dim()]
        } else {
            &self.outputs[layer - 1][..rows * arch.layers[layer].inputs]
        }
    }

    /// Row range of shard `k`.
    pub(super) fn shard_rows(&self, k: usize) -> std::ops::Range<usize> {
        self.starts[k]..self.starts[k + 1]
    }
}
