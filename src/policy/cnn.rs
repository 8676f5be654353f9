//! The convolutional encoder in front of the cell: one [`ConvStack`] over the whole
//! image (the paper's description), or one per channel group ("towers": the authors'
//! code runs RGB and depth through separate stacks) whose features are concatenated
//! and joined by a dense layer into `y_t`.
//!
//! With one tower the encoder is that stack and nothing else: the same parameters in
//! the same places, the same products, bit for bit.

use super::activation::Activation;
use super::conv::{ConvSpec, ConvStack, Frames, ShapeError, StackWork};
use super::init::Init;
use super::patches::Dense;
use crate::linalg::{Mat, PackedB, Real, Threads};
use rand::Rng;
use rand_distr::{Distribution, Uniform};
use std::ops::Range;

/// How the image's channels are split into towers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TowerSplit {
    /// One stack over every channel.
    #[default]
    One,
    /// Channels 0-2 (RGB) and channel 3 (depth) through separate stacks.
    RgbDepth,
}

/// An encoder as a scenario describes it, without its place in the parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct CnnSpec {
    /// The convolutions of every tower.
    pub convs: Vec<ConvSpec>,
    /// The towers.
    pub split: TowerSplit,
    /// Width of each tower's dense layer (with more than one tower; ReLU).
    pub tower_features: usize,
    /// The nonlinearity of the features `y_t`.
    pub activation: Activation,
}

/// One tower: a stack over a range of the image's channels.
#[derive(Clone, Debug, PartialEq)]
pub struct Tower {
    /// The channels it reads.
    pub channels: Range<usize>,
    /// Its convolutions and dense layer.
    pub stack: ConvStack,
}

/// The dense layer that joins the towers' concatenated features into `y_t`.
#[derive(Clone, Debug, PartialEq)]
pub struct Join {
    /// Width of the concatenation.
    pub inputs: usize,
    /// Offset of the `outputs x inputs` weights.
    pub weight_offset: usize,
    /// Offset of the biases.
    pub bias_offset: usize,
}

/// The encoder: its towers, and the join when there is more than one.
#[derive(Clone, Debug, PartialEq)]
pub struct Cnn {
    /// The image `[height, width, channels]`.
    pub image: [usize; 3],
    /// What it was laid out from.
    pub spec: CnnSpec,
    /// The towers, in channel order.
    pub towers: Vec<Tower>,
    /// The join (towers > 1).
    pub join: Option<Join>,
    /// Number of features `y_t`.
    pub outputs: usize,
    /// Where the encoder's parameters sit in the flat vector.
    pub params: Range<usize>,
}

impl Cnn {
    /// Lays the encoder out for `image` with `outputs` features and its parameters
    /// from `offset` on.
    pub fn new(
        image: [usize; 3],
        spec: &CnnSpec,
        outputs: usize,
        offset: usize,
    ) -> Result<Self, ShapeError> {
        let groups: Vec<Range<usize>> = match spec.split {
            TowerSplit::One => std::iter::once(0..image[2]).collect(),
            TowerSplit::RgbDepth if image[2] == 4 => vec![0..3, 3..4],
            TowerSplit::RgbDepth => {
                return Err(ShapeError(format!(
                    "RGB and depth towers need 4 channels, the image has {}",
                    image[2]
                )))
            }
        };
        let single = groups.len() == 1;
        let (width, activation) = if single {
            (outputs, spec.activation)
        } else {
            (spec.tower_features, Activation::Relu)
        };
        let mut at = offset;
        let mut towers = Vec::new();
        for channels in groups {
            let shape = [image[0], image[1], channels.len()];
            let stack = ConvStack::new(shape, &spec.convs, width, activation, at)?;
            at = stack.params.end;
            towers.push(Tower { channels, stack });
        }
        let join = (!single).then(|| {
            let inputs = towers.len() * width;
            let weight_offset = at;
            at += outputs * inputs;
            let bias_offset = at;
            at += outputs;
            Join {
                inputs,
                weight_offset,
                bias_offset,
            }
        });
        Ok(Cnn {
            image,
            spec: spec.clone(),
            towers,
            join,
            outputs,
            params: offset..at,
        })
    }

    /// Width of one input frame.
    pub fn input_dim(&self) -> usize {
        self.image.iter().product()
    }

    /// Multiply-adds of one frame's forward pass.
    pub fn macs(&self) -> usize {
        let towers: usize = self.towers.iter().map(|t| t.stack.macs()).sum();
        towers + self.join.as_ref().map_or(0, |j| j.inputs * self.outputs)
    }

    /// Multiply-adds of the first convolution of every tower (the bench's share).
    pub fn first_conv_macs(&self) -> usize {
        let first = |t: &Tower| t.stack.convs.first().map_or(0, |c| c.macs());
        self.towers.iter().map(first).sum()
    }

    /// Draws the encoder's parameters as `init` says: every tower's, then the join's.
    pub fn init_params<R: Real>(&self, params: &mut [R], init: Init, rng: &mut impl Rng) {
        for t in &self.towers {
            t.stack.init_params(params, init, rng);
        }
        if let Some(j) = &self.join {
            let end = match init {
                Init::FanIn => j.bias_offset + self.outputs,
                Init::Glorot => j.bias_offset,
            };
            let bound = init.bound(j.inputs, self.outputs);
            let u = Uniform::new_inclusive(-bound, bound).expect("finite bound");
            params[j.weight_offset..end]
                .iter_mut()
                .for_each(|w| *w = R::from_f64(u.sample(rng)));
        }
    }

    /// Floats a tape keeps per frame so that the backward pass need not run the
    /// encoder again: every tower's convolution outputs, and the towers' features.
    pub fn activations_len(&self) -> usize {
        let towers: usize = self.towers.iter().map(|t| t.stack.activations_len()).sum();
        towers + self.join.as_ref().map_or(0, |j| j.inputs)
    }

    /// Copies frame `j`'s activations from the last [`Cnn::forward`] into `out`.
    pub fn save_activations<R: Real>(&self, work: &CnnWork<R>, j: usize, out: &mut [R]) {
        let mut at = 0;
        for (t, w) in self.towers.iter().zip(&work.stacks) {
            let len = t.stack.activations_len();
            t.stack.save_activations(w, j, &mut out[at..at + len]);
            at += len;
        }
        if let Some(join) = &self.join {
            let k = join.inputs;
            out[at..at + k].copy_from_slice(&work.mid[j * k..(j + 1) * k]);
        }
    }

    /// Puts saved activations back as frame `j`'s, so that [`Cnn::backward`] can run
    /// as if [`Cnn::forward`] had just computed them.
    pub fn load_activations<R: Real>(&self, work: &mut CnnWork<R>, j: usize, saved: &[R]) {
        let mut at = 0;
        for (t, w) in self.towers.iter().zip(work.stacks.iter_mut()) {
            let len = t.stack.activations_len();
            t.stack.load_activations(w, j, &saved[at..at + len]);
            at += len;
        }
        if let Some(join) = &self.join {
            let k = join.inputs;
            work.mid[j * k..(j + 1) * k].copy_from_slice(&saved[at..at + k]);
        }
    }

    /// Scratch sized for `frames` frames at a time.
    pub fn workspace<R: Real>(&self, frames: usize) -> CnnWork<R> {
        let split = self.join.is_some();
        let per_tower = |f: &dyn Fn(&Tower) -> usize| -> Vec<Vec<R>> {
            self.towers
                .iter()
                .map(|t| {
                    if split {
                        vec![R::ZERO; frames * f(t)]
                    } else {
                        Vec::new()
                    }
                })
                .collect()
        };
        let width = self.join.as_ref().map_or(0, |j| j.inputs);
        CnnWork {
            stacks: self
                .towers
                .iter()
                .map(|t| t.stack.workspace(frames))
                .collect(),
            inputs: per_tower(&|t| t.stack.input_dim()),
            d_inputs: per_tower(&|t| t.stack.input_dim()),
            features: per_tower(&|t| t.stack.outputs),
            d_features: per_tower(&|t| t.stack.outputs),
            mid: vec![R::ZERO; frames * width],
            d_mid: vec![R::ZERO; frames * width],
            dz: vec![R::ZERO; if split { frames * self.outputs } else { 0 }],
            packed: None,
            threads: Threads::default(),
        }
    }

    /// Packs the weights of `params` into `work` once for the forward passes that
    /// follow; those passes must be given the same `params`.
    pub fn pack_weights<R: Real>(&self, params: &[R], work: &mut CnnWork<R>) {
        for (t, w) in self.towers.iter().zip(work.stacks.iter_mut()) {
            t.stack.pack_weights(params, w);
        }
        if let Some(j) = &self.join {
            let w = Mat::new(
                &params[j.weight_offset..j.bias_offset],
                self.outputs,
                j.inputs,
            );
            work.packed.get_or_insert_with(PackedB::default).pack(w.t());
        }
    }

    /// `features = encoder(frames)` for `n` frames (`n x input_dim` in, `n x outputs`
    /// out), keeping what the backward pass needs in `work`.
    pub fn forward<R: Real>(
        &self,
        params: &[R],
        frames: &[R],
        n: usize,
        work: &mut CnnWork<R>,
        features: &mut [R],
    ) {
        let Some(join) = &self.join else {
            return self.towers[0]
                .stack
                .forward(params, frames, n, &mut work.stacks[0], features);
        };
        assert_eq!(
            features.len(),
            n * self.outputs,
            "feature batch has the wrong size"
        );
        let mut col = 0;
        for (i, t) in self.towers.iter().enumerate() {
            let input = &mut work.inputs[i][..n * t.stack.input_dim()];
            gather(frames, self.image[2], &t.channels, input);
            let out = &mut work.features[i][..n * t.stack.outputs];
            t.stack.forward(params, input, n, &mut work.stacks[i], out);
            put_columns(
                out,
                t.stack.outputs,
                &mut work.mid[..n * join.inputs],
                join.inputs,
                col,
            );
            col += t.stack.outputs;
        }
        let mid = &work.mid[..n * join.inputs];
        self.join_layer(join).forward(
            &work.threads,
            params,
            mid,
            n,
            work.packed.as_ref(),
            features,
        );
    }

    /// The join as a dense layer.
    fn join_layer(&self, join: &Join) -> Dense {
        Dense {
            weights: join.weight_offset,
            inputs: join.inputs,
            outputs: self.outputs,
            activation: self.spec.activation,
        }
    }

    /// Backpropagates `d_features` through the encoder run by the last
    /// [`Cnn::forward`] on these `frames` with these `features`: adds the parameter
    /// gradient into `grad[self.params]` and, if asked, writes the gradient with
    /// respect to the frames.
    pub fn backward<R: Real>(
        &self,
        params: &[R],
        batch: Frames<'_, R>,
        work: &mut CnnWork<R>,
        grad: &mut [R],
        mut d_frames: Option<&mut [R]>,
    ) {
        let Frames {
            frames,
            features,
            d_features,
            n,
        } = batch;
        let Some(join) = &self.join else {
            return self.towers[0].stack.backward(
                params,
                batch,
                &mut work.stacks[0],
                grad,
                d_frames,
            );
        };
        let (k, o) = (join.inputs, self.outputs);
        let dz = &mut work.dz[..n * o];
        dz.copy_from_slice(d_features);
        let dense = self.join_layer(join);
        let threads = &work.threads;
        dense.backward_params(threads, &work.mid[..n * k], features, n, dz, grad);
        dense.backward_input(
            threads,
            params,
            &work.dz[..n * o],
            n,
            &mut work.d_mid[..n * k],
        );
        if let Some(df) = d_frames.as_deref_mut() {
            df.iter_mut().for_each(|v| *v = R::ZERO);
        }
        let mut col = 0;
        for (i, t) in self.towers.iter().enumerate() {
            let width = t.stack.outputs;
            let input = &mut work.inputs[i][..n * t.stack.input_dim()];
            gather(frames, self.image[2], &t.channels, input);
            let feats = &mut work.features[i][..n * width];
            take_columns(&work.mid[..n * k], k, col, width, feats);
            let d_feats = &mut work.d_features[i][..n * width];
            take_columns(&work.d_mid[..n * k], k, col, width, d_feats);
            let d_in = d_frames
                .is_some()
                .then(|| &mut work.d_inputs[i][..n * t.stack.input_dim()]);
            let wants = d_in.is_some();
            t.stack.backward(
                params,
                Frames {
                    frames: input,
                    features: feats,
                    d_features: d_feats,
                    n,
                },
                &mut work.stacks[i],
                grad,
                d_in,
            );
            if let (true, Some(df)) = (wants, d_frames.as_deref_mut()) {
                scatter(
                    &work.d_inputs[i][..n * t.stack.input_dim()],
                    self.image[2],
                    &t.channels,
                    df,
                );
            }
            col += width;
        }
    }
}

/// Channels `range` of every pixel of `frames` (`channels` per pixel), packed.
fn gather<R: Real>(frames: &[R], channels: usize, range: &Range<usize>, out: &mut [R]) {
    let c = range.len();
    for (px, o) in frames.chunks_exact(channels).zip(out.chunks_exact_mut(c)) {
        o.copy_from_slice(&px[range.clone()]);
    }
}

/// The inverse of [`gather`]: `part`'s channels added into channels `range` of `out`.
fn scatter<R: Real>(part: &[R], channels: usize, range: &Range<usize>, out: &mut [R]) {
    let c = range.len();
    for (p, o) in part.chunks_exact(c).zip(out.chunks_exact_mut(channels)) {
        o[range.clone()]
            .iter_mut()
            .zip(p)
            .for_each(|(o, &v)| *o += v);
    }
}

/// Writes the `n x width` block `src` into columns `col..col + width` of `dst`
/// (`n x stride`).
fn put_columns<R: Real>(src: &[R], width: usize, dst: &mut [R], stride: usize, col: usize) {
    for (s, d) in src.chunks_exact(width).zip(dst.chunks_exact_mut(stride)) {
        d[col..col + width].copy_from_slice(s);
    }
}

/// Reads columns `col..col + width` of `src` (`n x stride`) into `dst` (`n x width`).
fn take_columns<R: Real>(src: &[R], stride: usize, col: usize, width: usize, dst: &mut [R]) {
    for (s, d) in src.chunks_exact(stride).zip(dst.chunks_exact_mut(width)) {
        d.copy_from_slice(&s[col..col + width]);
    }
}

/// Scratch for [`Cnn::forward`] and [`Cnn::backward`] on up to `frames` frames.
pub struct CnnWork<R> {
    stacks: Vec<StackWork<R>>,
    // Per tower (empty with one tower): its channels, their gradient, its features
    // and their gradient.
    inputs: Vec<Vec<R>>,
    d_inputs: Vec<Vec<R>>,
    features: Vec<Vec<R>>,
    d_features: Vec<Vec<R>>,
    // The towers' features side by side (the join's input), and their gradient.
    mid: Vec<R>,
    d_mid: Vec<R>,
    dz: Vec<R>,
    packed: Option<PackedB<R>>,
    threads: Threads,
}

impl<R> CnnWork<R> {
    /// How many frames one call may take.
    pub fn frames(&self) -> usize {
        self.stacks[0].frames()
    }

    /// Lets the passes use `threads` (the results do not depend on how many).
    pub fn set_threads(&mut self, threads: Threads) {
        for s in &mut self.stacks {
            s.set_threads(threads.clone());
        }
        self.threads = threads;
    }
}
