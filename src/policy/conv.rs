//! A stack of valid convolutions with ReLU, then one dense layer: the whole encoder
//! in front of the cell, or one tower of it ([`super::cnn`]). Images are height x width x channels
//! (channels innermost), so a convolution is one product: every output pixel's patch
//! laid out as a row (im2col) times the filters, and its backward pass is two more
//! products and a scatter of the patch gradients back onto the image (col2im).
//!
//! Training runs the forward pass once per step on the batch's frames during the
//! rollout; the tape keeps each frame's convolution outputs (about 45 k floats at
//! 128 x 128), and [`ConvStack::backward`] runs over every recorded frame in chunks after the
//! time loop.
//!
//! Both passes split each product's output among the workspace's threads (rows of
//! pixels, or the weight gradient's columns), never a sum, so the encoder gives the
//! same bits on any number of threads: a training step has only a few frames, and the
//! parallelism has to come from inside them.

use super::activation::Activation;
use super::init::Init;
use super::patches::{col2im, column_sums, im2col, im2col_on, weight_gradient, Dense, Geometry};
use crate::linalg::rows::split_rows;
use crate::linalg::split::{gemm_columns, gemm_rows, starts};
use crate::linalg::{gemm, gemm_packed, Mat, PackedB, Real, Threads};
use rand::Rng;
use rand_distr::{Distribution, Uniform};

/// A batch of `n` frames through an encoder, as its backward pass reads it: the
/// input, the features the forward pass gave and the gradient coming back to them.
#[derive(Clone, Copy, Debug)]
pub struct Frames<'a, R> {
    /// The input, `n x input_dim`.
    pub frames: &'a [R],
    /// The forward pass's output, `n x outputs`.
    pub features: &'a [R],
    /// `dL/dfeatures`, `n x outputs`.
    pub d_features: &'a [R],
    /// Frames in the batch.
    pub n: usize,
}

/// One convolution as a scenario describes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConvSpec {
    /// Number of filters (output channels).
    pub filters: usize,
    /// Kernel side in pixels.
    pub kernel: usize,
    /// Stride in pixels.
    pub stride: usize,
}

/// One convolution layer placed on its input and in the parameter vector.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConvLayer {
    /// Its description.
    pub spec: ConvSpec,
    /// Input `[height, width, channels]`.
    pub input: [usize; 3],
    /// Output `[height, width, filters]`.
    pub output: [usize; 3],
    /// Offset of the `filters x (kernel * kernel * channels)` weights.
    pub weight_offset: usize,
    /// Offset of the `filters` biases.
    pub bias_offset: usize,
}

impl ConvLayer {
    fn geometry(&self) -> Geometry {
        Geometry {
            input: self.input,
            output: self.output,
            kernel: self.spec.kernel,
            stride: self.spec.stride,
        }
    }

    pub(super) fn patch(&self) -> usize {
        self.spec.kernel * self.spec.kernel * self.input[2]
    }

    fn pixels(&self) -> usize {
        self.output[0] * self.output[1]
    }

    /// Multiply-adds of one frame's forward pass.
    pub fn macs(&self) -> usize {
        self.pixels() * self.patch() * self.spec.filters
    }
}

/// Convolutions, then a dense layer to `outputs` features.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvStack {
    /// The image `[height, width, channels]`.
    pub image: [usize; 3],
    /// The convolutions, in order.
    pub convs: Vec<ConvLayer>,
    /// Width of the dense layer's input (the last convolution's output, flattened).
    pub flat: usize,
    /// Number of features `y_t`.
    pub outputs: usize,
    /// The dense layer's nonlinearity.
    pub activation: Activation,
    /// Offset of the dense layer's `outputs x flat` weights.
    pub fc_weight_offset: usize,
    /// Offset of its biases.
    pub fc_bias_offset: usize,
    /// Where the encoder's parameters sit in the flat vector.
    pub params: std::ops::Range<usize>,
}

/// Why a stack of convolutions does not fit an image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShapeError(pub String);

impl ConvStack {
    /// Lays the encoder out for `image` with its parameters from `offset` on.
    pub fn new(
        image: [usize; 3],
        convs: &[ConvSpec],
        outputs: usize,
        activation: Activation,
        offset: usize,
    ) -> Result<Self, ShapeError> {
        let mut at = offset;
        let mut shape = image;
        let mut layers = Vec::new();
        for (i, &spec) in convs.iter().enumerate() {
            if spec.kernel == 0 || spec.stride == 0 || spec.filters == 0 {
                return Err(ShapeError(format!(
                    "convolution {i}: filters, kernel and stride must be at least 1"
                )));
            }
            if shape[0] < spec.kernel || shape[1] < spec.kernel {
                return Err(ShapeError(format!(
                    "convolution {i}: a {k}x{k} kernel does not fit its {h}x{w} input",
                    k = spec.kernel,
                    h = shape[0],
                    w = shape[1]
                )));
            }
            let out = [
                (shape[0] - spec.kernel) / spec.stride + 1,
                (shape[1] - spec.kernel) / spec.stride + 1,
                spec.filters,
            ];
            let weight_offset = at;
            at += spec.filters * spec.kernel * spec.kernel * shape[2];
            let bias_offset = at;
            at += spec.filters;
            layers.push(ConvLayer {
                spec,
                input: shape,
                output: out,
                weight_offset,
                bias_offset,
            });
            shape = out;
        }
        let flat = shape[0] * shape[1] * shape[2];
        let fc_weight_offset = at;
        at += outputs * flat;
        let fc_bias_offset = at;
        at += outputs;
        Ok(ConvStack {
            image,
            convs: layers,
            flat,
            outputs,
            activation,
            fc_weight_offset,
            fc_bias_offset,
            params: offset..at,
        })
    }

    /// Width of one input frame.
    pub fn input_dim(&self) -> usize {
        self.image.iter().product()
    }

    /// Multiply-adds of one frame's forward pass.
    pub fn macs(&self) -> usize {
        self.convs.iter().map(ConvLayer::macs).sum::<usize>() + self.flat * self.outputs
    }

    /// Draws the stack's parameters into `params[self.params]` as `init` says (by
    /// default U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weights and biases, as the dense
    /// layers; Glorot leaves the biases 0).
    pub fn init_params<R: Real>(&self, params: &mut [R], init: Init, rng: &mut impl Rng) {
        let with_bias = init == Init::FanIn;
        let mut fill = |weights: usize, biases: usize, len: usize, bound: f64| {
            let u = Uniform::new_inclusive(-bound, bound).expect("finite bound");
            let end = if with_bias { biases + len } else { biases };
            params[weights..end]
                .iter_mut()
                .for_each(|w| *w = R::from_f64(u.sample(rng)));
        };
        for c in &self.convs {
            let k2 = c.spec.kernel * c.spec.kernel;
            let bound = init.bound(c.patch(), k2 * c.spec.filters);
            fill(c.weight_offset, c.bias_offset, c.spec.filters, bound);
        }
        let bound = init.bound(self.flat, self.outputs);
        fill(
            self.fc_weight_offset,
            self.fc_bias_offset,
            self.outputs,
            bound,
        );
    }

    /// Floats of every convolution's output for one frame (what a tape keeps per frame
    /// so that the backward pass need not run the convolutions again).
    pub fn activations_len(&self) -> usize {
        self.convs
            .iter()
            .map(|c| c.output.iter().product::<usize>())
            .sum()
    }

    /// Copies frame `j`'s convolution outputs from the last [`ConvStack::forward`] into `out`
    /// (`activations_len` floats).
    pub fn save_activations<R: Real>(&self, work: &StackWork<R>, j: usize, out: &mut [R]) {
        let mut at = 0;
        for (c, a) in self.convs.iter().zip(&work.acts) {
            let len = c.output.iter().product::<usize>();
            out[at..at + len].copy_from_slice(&a[j * len..(j + 1) * len]);
            at += len;
        }
    }

    /// Puts saved convolution outputs back as frame `j`'s, so that [`ConvStack::backward`]
    /// can run as if [`ConvStack::forward`] had just computed them.
    pub fn load_activations<R: Real>(&self, work: &mut StackWork<R>, j: usize, saved: &[R]) {
        let mut at = 0;
        for (c, a) in self.convs.iter().zip(work.acts.iter_mut()) {
            let len = c.output.iter().product::<usize>();
            a[j * len..(j + 1) * len].copy_from_slice(&saved[at..at + len]);
            at += len;
        }
    }

    /// Scratch sized for `frames` frames at a time.
    pub fn workspace<R: Real>(&self, frames: usize) -> StackWork<R> {
        StackWork {
            frames,
            cols: vec![
                R::ZERO;
                frames
                    * self
                        .convs
                        .iter()
                        .map(|c| c.pixels() * c.patch())
                        .max()
                        .unwrap_or(0)
            ],
            acts: self
                .convs
                .iter()
                .map(|c| vec![R::ZERO; frames * c.output.iter().product::<usize>()])
                .collect(),
            grad_a: vec![R::ZERO; frames * self.max_activation()],
            grad_b: vec![R::ZERO; frames * self.max_activation()],
            packed: Vec::new(),
            threads: Threads::default(),
        }
    }

    /// Packs the weights of `params` into `work` once for the forward passes that
    /// follow (a rollout runs the encoder on a few frames per step, and packing the
    /// dense layer's weights cost more than its product); those passes must be given
    /// the same `params`. The products are the same bit for bit either way.
    pub fn pack_weights<R: Real>(&self, params: &[R], work: &mut StackWork<R>) {
        let layers = self.convs.len() + 1;
        work.packed.resize_with(layers, PackedB::default);
        for (c, packed) in self.convs.iter().zip(&mut work.packed) {
            let w = Mat::new(
                &params[c.weight_offset..c.bias_offset],
                c.spec.filters,
                c.patch(),
            );
            packed.pack(w.t());
        }
        let fc = Mat::new(
            &params[self.fc_weight_offset..self.fc_bias_offset],
            self.outputs,
            self.flat,
        );
        work.packed[layers - 1].pack(fc.t());
    }

    fn max_activation(&self) -> usize {
        self.convs
            .iter()
            .map(|c| {
                c.input
                    .iter()
                    .product::<usize>()
                    .max(c.output.iter().product())
            })
            .max()
            .unwrap_or(0)
            .max(self.flat)
            .max(self.outputs)
    }

    /// `features = encoder(frames)` for `n` frames (`n x input_dim` in, `n x outputs`
    /// out), keeping every convolution's output in `work`.
    pub fn forward<R: Real>(
        &self,
        params: &[R],
        frames: &[R],
        n: usize,
        work: &mut StackWork<R>,
        features: &mut [R],
    ) {
        assert!(n <= work.frames, "more frames than the workspace holds");
        assert_eq!(
            frames.len(),
            n * self.input_dim(),
            "frame batch has the wrong size"
        );
        assert_eq!(
            features.len(),
            n * self.outputs,
            "feature batch has the wrong size"
        );
        let StackWork {
            cols,
            acts,
            packed,
            threads,
            ..
        } = work;
        for (i, c) in self.convs.iter().enumerate() {
            let (before, rest) = acts.split_at_mut(i);
            let input: &[R] = if i == 0 {
                frames
            } else {
                &before[i - 1][..n * c.input.iter().product::<usize>()]
            };
            // Each thread lays out, multiplies and rectifies its own rows of pixels.
            let rows = n * c.pixels();
            let ranges = threads.ranges(rows, c.macs() * n);
            let at = starts(&ranges);
            let cols = split_rows(&mut cols[..rows * c.patch()], &at, c.patch());
            let outs = split_rows(&mut rest[0][..rows * c.spec.filters], &at, c.spec.filters);
            let w = Mat::new(
                &params[c.weight_offset..c.bias_offset],
                c.spec.filters,
                c.patch(),
            );
            let bias = &params[c.bias_offset..c.bias_offset + c.spec.filters];
            let packed = packed.get(i);
            let pieces = ranges.into_iter().zip(cols).zip(outs).collect();
            threads.run(pieces, |_, ((r, cols), out)| {
                let len = r.len();
                im2col(c.geometry(), input, r, cols);
                let a = Mat::new(&*cols, len, c.patch());
                match packed {
                    Some(w) => gemm_packed(a, w, out),
                    None => gemm(a, w.t(), R::ZERO, out),
                }
                for row in out.chunks_exact_mut(c.spec.filters) {
                    for (o, &b) in row.iter_mut().zip(bias) {
                        let v = *o + b;
                        *o = if v > R::ZERO { v } else { R::ZERO };
                    }
                }
            });
        }
        let last: &[R] = match acts.last() {
            Some(a) => &a[..n * self.flat],
            None => frames,
        };
        let packed = packed.get(self.convs.len());
        self.fc()
            .forward(threads, params, last, n, packed, features);
    }

    /// The dense layer after the convolutions.
    fn fc(&self) -> Dense {
        Dense {
            weights: self.fc_weight_offset,
            inputs: self.flat,
            outputs: self.outputs,
            activation: self.activation,
        }
    }

    /// Backpropagates `d_features` (`n x outputs`, the gradient with respect to the
    /// features) through the encoder run by the last [`ConvStack::forward`] on these `frames`
    /// with these `features`: adds the parameter gradient into `grad[self.params]`
    /// and, if asked, writes the gradient with respect to the frames.
    pub fn backward<R: Real>(
        &self,
        params: &[R],
        batch: Frames<'_, R>,
        work: &mut StackWork<R>,
        grad: &mut [R],
        d_frames: Option<&mut [R]>,
    ) {
        let Frames {
            frames,
            features,
            d_features,
            n,
        } = batch;
        let StackWork {
            cols,
            acts,
            grad_a,
            grad_b,
            threads,
            ..
        } = work;
        // dz of the dense layer, in grad_a.
        let dz = &mut grad_a[..n * self.outputs];
        dz.copy_from_slice(d_features);
        let last: &[R] = match acts.last() {
            Some(a) => &a[..n * self.flat],
            None => frames,
        };
        let fc = self.fc();
        fc.backward_params(threads, last, features, n, dz, grad);
        let dz = &grad_a[..n * self.outputs];
        let want_input = d_frames.is_some();
        if self.convs.is_empty() {
            if let Some(df) = d_frames {
                fc.backward_input(threads, params, dz, n, df);
            }
            return;
        }
        // d(last activation) into grad_b.
        fc.backward_input(threads, params, dz, n, &mut grad_b[..n * self.flat]);
        let mut d_frames = d_frames;
        for i in (0..self.convs.len()).rev() {
            let c = &self.convs[i];
            let out_len = n * c.output.iter().product::<usize>();
            let in_len = n * c.input.iter().product::<usize>();
            // The upstream gradient is in grad_b; mask it by ReLU into dz (grad_b, in place).
            let act = &acts[i][..out_len];
            let dz = &mut grad_b[..out_len];
            dz.iter_mut().zip(act).for_each(|(d, &a)| {
                if a <= R::ZERO {
                    *d = R::ZERO;
                }
            });
            let input: &[R] = if i == 0 {
                frames
            } else {
                &acts[i - 1][..in_len]
            };
            let rows = n * c.pixels();
            let (gw, gb) = grad[c.weight_offset..c.bias_offset + c.spec.filters]
                .split_at_mut(c.spec.filters * c.patch());
            if i == 0 && !want_input {
                // Training's first layer needs its weight gradient only: its patches
                // (the largest, 31 MB for 32 frames at 128 x 128) are laid out in
                // blocks that stay in each thread's cache instead of going to memory.
                let dz = &grad_b[..out_len];
                weight_gradient(threads, c.geometry(), input, dz, rows, gw);
                column_sums(dz, c.spec.filters, gb);
                break;
            }
            let colbuf = &mut cols[..rows * c.patch()];
            im2col_on(threads, c.geometry(), input, n, colbuf);
            let dzm = Mat::new(&grad_b[..out_len], rows, c.spec.filters);
            let colm = Mat::new(&*colbuf, rows, c.patch());
            gemm_columns(threads, dzm.t(), colm, R::ONE, gw);
            column_sums(&grad_b[..out_len], c.spec.filters, gb);
            // dcols = dz W, then scattered back onto the input's gradient.
            let w = Mat::new(
                &params[c.weight_offset..c.bias_offset],
                c.spec.filters,
                c.patch(),
            );
            gemm_rows(threads, dzm, w, R::ZERO, colbuf);
            let target: &mut [R] = if i == 0 {
                d_frames.as_deref_mut().expect("asked for")
            } else {
                &mut grad_a[..in_len]
            };
            col2im(threads, c.geometry(), colbuf, n, target);
            if i > 0 {
                std::mem::swap(grad_a, grad_b);
            }
        }
    }
}

/// Scratch for [`ConvStack::forward`] and [`ConvStack::backward`] on up to `frames` frames.
pub struct StackWork<R> {
    frames: usize,
    cols: Vec<R>,
    acts: Vec<Vec<R>>,
    grad_a: Vec<R>,
    grad_b: Vec<R>,
    /// Weights packed by [`ConvStack::pack_weights`] (convolutions, then the dense layer);
    /// empty: every product packs its own.
    packed: Vec<PackedB<R>>,
    /// The threads the passes split their products among.
    threads: Threads,
}

impl<R> StackWork<R> {
    /// How many frames one call may take.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Lets the passes use `threads` (the results do not depend on how many).
    pub fn set_threads(&mut self, threads: Threads) {
        self.threads = threads;
    }
}
