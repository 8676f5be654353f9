//! The convolution's data movement: each output pixel's patch laid out as a row
//! (im2col), its transpose (col2im) scattering patch gradients back onto the image,
//! and the column sums that give a bias gradient.

use crate::linalg::rows::split_rows;
use crate::linalg::split::{
    column_blocks, gemm_columns, gemm_packed_rows, gemm_rows, put_column_blocks, starts,
};
use crate::linalg::{gemm, Mat, PackedB, Real, Threads};
use std::ops::Range;

/// Where the patches lie: image `[height, width, channels]`, output
/// `[height, width, filters]`, square kernel and stride.
#[derive(Clone, Copy, Debug)]
pub(super) struct Geometry {
    pub(super) input: [usize; 3],
    pub(super) output: [usize; 3],
    pub(super) kernel: usize,
    pub(super) stride: usize,
}

impl Geometry {
    /// Floats per patch row.
    fn patch(&self) -> usize {
        self.kernel * self.kernel * self.input[2]
    }
}

/// Adds every row of the row-major `m` (`cols` wide) into `out`: a bias gradient.
pub(super) fn column_sums<R: Real>(m: &[R], cols: usize, out: &mut [R]) {
    for row in m.chunks_exact(cols) {
        out.iter_mut().zip(row).for_each(|(o, &v)| *o += v);
    }
}

/// Each output pixel's `kernel x kernel x channels` patch as one row, for the output
/// rows `rows` of `n` frames (row `q` is frame `q / pixels`, pixel `q % pixels`).
pub(super) fn im2col<R: Real>(c: Geometry, input: &[R], rows: Range<usize>, cols: &mut [R]) {
    im2col_columns(c, input, rows, 0..c.patch(), cols);
}

/// [`im2col`] of every output row of `n` frames, the rows cut among `threads`.
pub(super) fn im2col_on<R: Real>(
    threads: &Threads,
    c: Geometry,
    input: &[R],
    n: usize,
    cols: &mut [R],
) {
    let rows = n * c.output[0] * c.output[1];
    let ranges = threads.ranges(rows, rows * c.patch());
    let pieces = split_rows(cols, &starts(&ranges), c.patch());
    threads.run(ranges.into_iter().zip(pieces).collect(), |_, (r, cols)| {
        im2col(c, input, r, cols)
    });
}

/// Rows per block of [`weight_gradient`]: a multiple of the GEMM's k-block (`KC` =
/// 256), so that adding block after block into the gradient adds the same k-block
/// sums in the same order as one product over every row (the bits are the same).
const GRADIENT_BLOCK_ROWS: usize = 8 * 256;

/// `gw += dZ^T cols(input)` for the `rows` output rows of a convolution (`dz` is
/// `rows x filters`), without laying every patch out at once: each thread takes a
/// range of the patch's columns and, block by block of rows, lays out only those
/// columns and multiplies them, so the patches never leave its cache.
pub(super) fn weight_gradient<R: Real>(
    threads: &Threads,
    c: Geometry,
    input: &[R],
    dz: &[R],
    rows: usize,
    gw: &mut [R],
) {
    let (patch, filters) = (c.patch(), c.output[2]);
    let ranges = threads.ranges(patch, rows * patch * filters);
    let mut blocks = column_blocks(gw, patch, &ranges);
    let pieces = ranges.iter().cloned().zip(blocks.iter_mut()).collect();
    threads.run(pieces, |_, (cr, g): (Range<usize>, &mut Vec<R>)| {
        let mut cols = vec![R::ZERO; GRADIENT_BLOCK_ROWS.min(rows) * cr.len()];
        for r0 in (0..rows).step_by(GRADIENT_BLOCK_ROWS) {
            let r1 = (r0 + GRADIENT_BLOCK_ROWS).min(rows);
            let cols = &mut cols[..(r1 - r0) * cr.len()];
            im2col_columns(c, input, r0..r1, cr.clone(), cols);
            let dzm = Mat::new(&dz[r0 * filters..r1 * filters], r1 - r0, filters);
            gemm(dzm.t(), Mat::new(cols, r1 - r0, cr.len()), R::ONE, g);
        }
    });
    put_column_blocks(gw, patch, &ranges, &blocks);
}

/// The columns `columns` of [`im2col`]'s rows `rows` (`rows.len() x columns.len()`).
fn im2col_columns<R: Real>(
    c: Geometry,
    input: &[R],
    rows: Range<usize>,
    columns: Range<usize>,
    cols: &mut [R],
) {
    let [h, w, ch] = c.input;
    let [oh, ow, _] = c.output;
    let (k, s) = (c.kernel, c.stride);
    let run = k * ch;
    let pixels = oh * ow;
    // The kernel rows the columns touch, and the part of each.
    let parts: Vec<(usize, Range<usize>)> = (columns.start / run..columns.end.div_ceil(run))
        .map(|ky| {
            let from = columns.start.max(ky * run) - ky * run;
            let to = columns.end.min((ky + 1) * run) - ky * run;
            (ky, from..to)
        })
        .collect();
    for (q, row) in rows.zip(cols.chunks_exact_mut(columns.len())) {
        let (f, p) = (q / pixels, q % pixels);
        let (oy, ox) = (p / ow, p % ow);
        let img = &input[f * h * w * ch..(f + 1) * h * w * ch];
        let mut at_out = 0;
        for (ky, part) in &parts {
            let at = ((oy * s + ky) * w + ox * s) * ch;
            row[at_out..at_out + part.len()].copy_from_slice(&img[at + part.start..at + part.end]);
            at_out += part.len();
        }
    }
}

/// Adds each patch row back onto the pixels it came from (im2col's transpose),
/// overwriting `out` (`n` frames): frames are disjoint, so they are cut among
/// `threads`, each frame's sums in one order.
pub(super) fn col2im<R: Real>(threads: &Threads, c: Geometry, cols: &[R], n: usize, out: &mut [R]) {
    let [h, w, ch] = c.input;
    let [oh, ow, _] = c.output;
    let (k, s) = (c.kernel, c.stride);
    let run = k * ch;
    let (frame_in, frame_rows) = (h * w * ch, oh * ow * c.patch());
    let ranges = threads.ranges(n, n * frame_rows);
    let pieces = split_rows(out, &starts(&ranges), frame_in);
    threads.run(ranges.into_iter().zip(pieces).collect(), |_, (r, out)| {
        out.fill(R::ZERO);
        let cols = &cols[r.start * frame_rows..r.end * frame_rows];
        for (img, frame) in out
            .chunks_exact_mut(frame_in)
            .zip(cols.chunks_exact(frame_rows))
        {
            let mut rows = frame.chunks_exact(c.patch());
            for oy in 0..oh {
                for ox in 0..ow {
                    let row = rows.next().expect("sized by the caller");
                    for ky in 0..k {
                        let at = ((oy * s + ky) * w + ox * s) * ch;
                        img[at..at + run]
                            .iter_mut()
                            .zip(&row[ky * run..(ky + 1) * run])
                            .for_each(|(o, &v)| *o += v);
                    }
                }
            }
        }
    });
}

/// A dense layer `y = f(x W^T + b)` whose `outputs x inputs` weights start at
/// `weights` in a parameter vector, its biases right after: the encoder's last layer
/// and the towers' join.
#[derive(Clone, Copy, Debug)]
pub(super) struct Dense {
    pub(super) weights: usize,
    pub(super) inputs: usize,
    pub(super) outputs: usize,
    pub(super) activation: super::activation::Activation,
}

impl Dense {
    fn biases(&self) -> usize {
        self.weights + self.outputs * self.inputs
    }

    /// `out = f(x W^T + b)` for the `n` rows of `x`, with `packed` weights if given.
    pub(super) fn forward<R: Real>(
        &self,
        threads: &Threads,
        params: &[R],
        x: &[R],
        n: usize,
        packed: Option<&PackedB<R>>,
        out: &mut [R],
    ) {
        let a = Mat::new(x, n, self.inputs);
        match packed {
            Some(w) => gemm_packed_rows(threads, a, w, out),
            None => gemm_rows(threads, a, self.weight_mat(params).t(), R::ZERO, out),
        }
        let bias = &params[self.biases()..self.biases() + self.outputs];
        for row in out.chunks_exact_mut(self.outputs) {
            row.iter_mut().zip(bias).for_each(|(o, &b)| *o += b);
            self.activation.apply_elementwise(row);
        }
    }

    /// Turns `dz` (the gradient with respect to the outputs `y`) into that of the
    /// pre-activations, and adds the weight and bias gradients into `grad`.
    pub(super) fn backward_params<R: Real>(
        &self,
        threads: &Threads,
        x: &[R],
        y: &[R],
        n: usize,
        dz: &mut [R],
        grad: &mut [R],
    ) {
        self.activation.backward_elementwise(y, dz);
        let dzm = Mat::new(&*dz, n, self.outputs);
        let (gw, gb) = grad[self.weights..self.biases() + self.outputs]
            .split_at_mut(self.outputs * self.inputs);
        gemm_columns(threads, dzm.t(), Mat::new(x, n, self.inputs), R::ONE, gw);
        column_sums(dz, self.outputs, gb);
    }

    /// `dx = dz W`, from the `dz` that [`Dense::backward_params`] left.
    pub(super) fn backward_input<R: Real>(
        &self,
        threads: &Threads,
        params: &[R],
        dz: &[R],
        n: usize,
        dx: &mut [R],
    ) {
        let dzm = Mat::new(dz, n, self.outputs);
        gemm_rows(threads, dzm, self.weight_mat(params), R::ZERO, dx);
    }

    fn weight_mat<'p, R: Real>(&self, params: &'p [R]) -> Mat<'p, R> {
        Mat::new(
            &params[self.weights..self.biases()],
            self.outputs,
            self.inputs,
        )
    }
}
