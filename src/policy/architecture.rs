//! What a network looks like, independent of its parameter values: the layer table of
//! `[y_t; m_{t-1}] -> hidden... -> W_m (no bias) = m_t -> readout... -> head`, where every weight
//! lives in one flat parameter vector, and the initial draw of those parameters.
//!
//! A time-varying memory (paper section 4) has one `W_m_t` per step, stored side by
//! side as the one matrix `[W_m_0 | W_m_1 | ...]` the penalty acts on: row `i` of it
//! is dimension `i`'s incoming weights at every step, so a dead row removes the same
//! dimension at every step.

use super::cnn::{Cnn, CnnSpec, TowerSplit};
use super::conv::{ConvSpec, ShapeError};
use super::init::Init;
use crate::linalg::Real;
use rand::Rng;
use rand_distr::{Distribution, Uniform};

pub use super::activation::Activation;

/// One dense layer's shape and where its weights live in the flat parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Nonlinearity applied to `W x + b`.
    pub activation: Activation,
    /// Offset of the `outputs x (steps * inputs)` weight matrix in the parameter vector.
    pub weight_offset: usize,
    /// Offset of the bias vector, if the layer has one.
    pub bias_offset: Option<usize>,
    /// Number of weight matrices side by side, one per time step (1: the same at
    /// every step; only the memory layer of a time-varying memory has more).
    pub steps: usize,
}

impl Layer {
    /// Number of weights (without the bias), every step's matrix together.
    pub fn weight_len(&self) -> usize {
        self.inputs * self.outputs * self.steps
    }

    /// Which of the layer's matrices step `t` uses: its own, or the last one for
    /// steps beyond the stored ones.
    pub fn step_index(&self, t: usize) -> usize {
        t.min(self.steps - 1)
    }
}

/// What turns the raw observation into the cell's `y_t`.
#[derive(Clone, Debug, PartialEq)]
pub enum Encoder {
    /// `y_t` is the observation itself (the grid's one-hot cell, the maze's rays).
    Identity,
    /// A convolutional network (the vision kind's camera), its parameters behind the
    /// cell's and the head's in the flat vector.
    Cnn(Box<Cnn>),
}

/// The recurrent block between the encoder and the head, one variant per kind of
/// memory: each says which dense layers it runs and which parameters form a memory
/// unit's group ([`Architecture::memory_groups`]). A gated cell is a sibling variant.
#[derive(Clone, Debug, PartialEq)]
pub enum Memory {
    /// The paper's block: dense layers over `[y_t; m_{t-1}]`, the last the bias-free
    /// memory layer `W_m`, `m_t = act(W_m h)`; unit k's group is row k of `W_m`.
    Paper {
        /// Its layers in [`Architecture::layers`], the memory layer last.
        layers: std::ops::Range<usize>,
    },
}

impl Memory {
    /// The memory layer `W_m`: its output is `m_t`.
    pub fn memory_layer(&self) -> usize {
        match self {
            Memory::Paper { layers } => layers.end - 1,
        }
    }

    /// The block's layers (hidden layers, then the memory layer).
    pub fn layers(&self) -> std::ops::Range<usize> {
        match self {
            Memory::Paper { layers } => layers.clone(),
        }
    }
}

/// The network's stages, held as data: the encoder in front, the recurrent block
/// (whose units' groups the group-LASSO penalises), the readout and the head, the dense
/// ones as indices into [`Architecture::layers`]. Everything that means "the memory
/// layer" or "the head" (the penalty, saliency, pruning, BPTT's carry) goes through
/// these, never through a layer's position.
#[derive(Clone, Debug, PartialEq)]
pub struct Stages {
    /// The encoder in front of the memory.
    pub encoder: Encoder,
    /// The recurrent block.
    pub memory: Memory,
    /// Dense layers between the memory and the head (the authors' vision network has
    /// one, 128 ReLU); empty: the head reads the memory.
    pub readout: std::ops::Range<usize>,
    /// The head layer: its output parameterises the action distribution.
    pub head: usize,
}

/// What a network looks like, independent of its parameter values.
#[derive(Clone, Debug, PartialEq)]
pub struct Architecture {
    /// Width of the observation `y_t`.
    pub obs_dim: usize,
    /// Width of the memory `m_t` (the paper's D).
    pub memory_dim: usize,
    /// Every dense layer, in the order the forward pass runs them.
    pub layers: Vec<Layer>,
    /// Which layers are which stage.
    pub stages: Stages,
    /// Total number of parameters.
    pub num_params: usize,
    /// How [`Architecture::init_params`] draws them.
    pub init: Init,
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
        Self::with_memory_steps(obs_dim, hidden, memory_dim, memory_activation, head_dim, 1)
    }

    /// The layer table of [`Architecture::new`] with `memory_steps` memory matrices
    /// `W_m_0 ... W_m_{memory_steps-1}` (1: a time-invariant memory).
    pub fn with_memory_steps(
        obs_dim: usize,
        hidden: &[(usize, Activation)],
        memory_dim: usize,
        memory_activation: Activation,
        head_dim: usize,
        memory_steps: usize,
    ) -> Self {
        assert!(
            memory_steps >= 1,
            "a memory layer needs at least one matrix"
        );
        let mut layers = Vec::new();
        let mut offset = 0;
        let mut push = |inputs: usize, outputs: usize, activation, bias: bool, steps: usize| {
            let weight_offset = offset;
            offset += inputs * outputs * steps;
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
                steps,
            });
        };
        let mut width = obs_dim + memory_dim;
        for &(h, act) in hidden {
            push(width, h, act, true, 1);
            width = h;
        }
        push(width, memory_dim, memory_activation, false, memory_steps);
        push(memory_dim, head_dim, Activation::Identity, true, 1);
        let head = layers.len() - 1;
        Architecture {
            obs_dim,
            memory_dim,
            stages: Stages {
                encoder: Encoder::Identity,
                memory: Memory::Paper { layers: 0..head },
                readout: head..head,
                head,
            },
            layers,
            num_params: offset,
            init: Init::FanIn,
        }
    }

    /// The same network with one more head output after the action head's: a value
    /// estimate read from the same memory (PPO's shared critic). The head is the last
    /// layer of a network without an encoder, so its new row and bias come last.
    pub fn with_value_output(mut self) -> Self {
        assert!(
            self.cnn().is_none() && self.stages.head + 1 == self.layers.len(),
            "the value output goes on the last layer of a network without an encoder"
        );
        let head = &mut self.layers[self.stages.head];
        head.outputs += 1;
        let bias = head.weight_offset + head.inputs * head.outputs;
        head.bias_offset = Some(bias);
        self.num_params = bias + head.outputs;
        self
    }

    /// The same network, its parameters drawn by `init`.
    pub fn with_init(mut self, init: Init) -> Self {
        self.init = init;
        self
    }

    /// The same network with dense layers of these widths and activations between
    /// the memory and the head; their parameters follow the memory layer's, the
    /// head's follow theirs. Before [`Architecture::with_cnn`].
    pub fn with_readout(mut self, widths: &[(usize, Activation)]) -> Self {
        assert!(
            self.cnn().is_none(),
            "the readout goes in before the encoder"
        );
        let head = self.layers.pop().expect("a network has a head");
        let mut offset = head.weight_offset;
        let mut inputs = self.memory_dim;
        for &(outputs, activation) in widths {
            let weight_offset = offset;
            offset += inputs * outputs;
            self.layers.push(Layer {
                inputs,
                outputs,
                activation,
                weight_offset,
                bias_offset: Some(offset),
                steps: 1,
            });
            offset += outputs;
            inputs = outputs;
        }
        let weight_offset = offset;
        offset += inputs * head.outputs;
        self.layers.push(Layer {
            inputs,
            weight_offset,
            bias_offset: Some(offset),
            ..head
        });
        offset += head.outputs;
        let memory = self.memory_layer();
        self.stages.readout = memory + 1..self.layers.len() - 1;
        self.stages.head = self.layers.len() - 1;
        self.num_params = offset;
        self
    }

    /// The same network behind a convolutional encoder of `image` (`[height, width,
    /// channels]`), one stack over every channel, whose dense layer gives the cell's
    /// `obs_dim` features.
    pub fn with_cnn(
        self,
        image: [usize; 3],
        convs: &[ConvSpec],
        activation: Activation,
    ) -> Result<Self, ShapeError> {
        let spec = CnnSpec {
            convs: convs.to_vec(),
            split: TowerSplit::One,
            tower_features: 0,
            activation,
        };
        self.with_encoder(image, &spec)
    }

    /// The same network behind the convolutional encoder `spec` of `image`, whose
    /// features are the cell's `obs_dim` inputs.
    pub fn with_encoder(mut self, image: [usize; 3], spec: &CnnSpec) -> Result<Self, ShapeError> {
        if matches!(spec.activation, Activation::Softmax { .. }) {
            return Err(ShapeError(
                "the encoder's features cannot be a softmax".into(),
            ));
        }
        let cnn = Cnn::new(image, spec, self.obs_dim, self.num_params)?;
        self.num_params = cnn.params.end;
        self.stages.encoder = Encoder::Cnn(Box::new(cnn));
        Ok(self)
    }

    /// The encoder, if the network has one.
    pub fn cnn(&self) -> Option<&Cnn> {
        match &self.stages.encoder {
            Encoder::Identity => None,
            Encoder::Cnn(c) => Some(c),
        }
    }

    /// Width of the raw observation the environment gives (the encoder's input).
    pub fn raw_obs_dim(&self) -> usize {
        self.cnn().map_or(self.obs_dim, |c| c.input_dim())
    }

    /// Index of the memory layer (the one whose weights are `W_m`).
    pub fn memory_layer(&self) -> usize {
        self.stages.memory.memory_layer()
    }

    /// Index of the head layer.
    pub fn head_layer(&self) -> usize {
        self.stages.head
    }

    /// The cell's layers (hidden layers, then the memory layer).
    pub fn cell(&self) -> &[Layer] {
        &self.layers[self.stages.memory.layers()]
    }

    /// Every layer before the head: the cell, then the readout.
    pub fn trunk(&self) -> &[Layer] {
        &self.layers[..self.stages.head]
    }

    /// The head layer.
    pub fn head(&self) -> &Layer {
        &self.layers[self.stages.head]
    }

    /// Width of the head's output (the distribution parameters).
    pub fn head_dim(&self) -> usize {
        self.head().outputs
    }

    /// Width of the cell input `[y_t; m_{t-1}]`.
    pub fn input_dim(&self) -> usize {
        self.obs_dim + self.memory_dim
    }

    /// Columns of `W_m` (every step's matrix side by side): the group size `g` of the penalty.
    pub fn memory_inputs(&self) -> usize {
        let l = &self.layers[self.memory_layer()];
        l.inputs * l.steps
    }

    /// Number of memory matrices `W_m_t` (1: time-invariant).
    pub fn memory_steps(&self) -> usize {
        self.layers[self.memory_layer()].steps
    }

    /// Range of `W_m` in the parameter vector.
    pub fn memory_weights(&self) -> std::ops::Range<usize> {
        let l = &self.layers[self.memory_layer()];
        l.weight_offset..l.weight_offset + l.weight_len()
    }

    /// Each memory unit's parameter group, what the penalty and saliency act on: row k
    /// of `W_m` (every step's matrix side by side) for unit k.
    pub fn memory_groups(&self) -> super::MemoryGroups {
        match &self.stages.memory {
            Memory::Paper { .. } => {
                let l = &self.layers[self.memory_layer()];
                super::MemoryGroups::rows(l.weight_offset, l.outputs, l.inputs * l.steps)
            }
        }
    }

    /// The saliency of every memory unit of the policy `params` (paper section 4.3):
    /// the l1 norm of its group.
    pub fn memory_saliency<R: Real>(&self, params: &[R]) -> Vec<f64> {
        let groups = self.memory_groups();
        super::saliency::saliency(&groups.gather(params), groups.size())
    }

    /// Multiply-adds of one forward step for one rollout.
    pub fn macs_per_step(&self) -> usize {
        self.layers
            .iter()
            .map(|l| l.inputs * l.outputs)
            .sum::<usize>()
            + self.cnn().map_or(0, |c| c.macs())
    }

    /// Draws initial parameters as [`Architecture::init`] says (by default weights and
    /// biases ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)), PyTorch's `nn.Linear` default).
    pub fn init_params<R: Real>(&self, rng: &mut impl Rng) -> Vec<R> {
        let mut p = vec![R::ZERO; self.num_params];
        for l in &self.layers {
            let bound = self.init.bound(l.inputs, l.outputs);
            let u = Uniform::new_inclusive(-bound, bound).expect("finite bound");
            for w in &mut p[l.weight_offset..l.weight_offset + l.weight_len()] {
                *w = R::from_f64(u.sample(rng));
            }
            if let (Some(b), Init::FanIn) = (l.bias_offset, self.init) {
                for w in &mut p[b..b + l.outputs] {
                    *w = R::from_f64(u.sample(rng));
                }
            }
        }
        // Drawn after the cell's, so a network without an encoder draws what it always did.
        if let Some(cnn) = self.cnn() {
            cnn.init_params(&mut p, self.init, rng);
        }
        p
    }
}
