//! The convolution's data movement: each output pixel's patch laid out as a row
//! (im2col), its transpose (col2im) scattering patch gradients back onto the image,
//! and the column sums that give a bias gradient.

use crate::linalg::Real;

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

/// Each output pixel's `kernel x kernel x channels` patch as one row.
pub(super) fn im2col<R: Real>(c: Geometry, input: &[R], n: usize, cols: &mut [R]) {
    let [h, w, ch] = c.input;
    let [oh, ow, _] = c.output;
    let (k, s) = (c.kernel, c.stride);
    let run = k * ch;
    let mut rows = cols.chunks_exact_mut(c.patch());
    for f in 0..n {
        let img = &input[f * h * w * ch..(f + 1) * h * w * ch];
        for oy in 0..oh {
            for ox in 0..ow {
                let row = rows.next().expect("sized by the caller");
                for ky in 0..k {
                    let at = ((oy * s + ky) * w + ox * s) * ch;
                    row[ky * run..(ky + 1) * run].copy_from_slice(&img[at..at + run]);
                }
            }
        }
    }
}

/// Adds each patch row back onto the pixels it came from (im2col's transpose).
pub(super) fn col2im<R: Real>(c: Geometry, cols: &[R], n: usize, out: &mut [R]) {
    let [h, w, ch] = c.input;
    let [oh, ow, _] = c.output;
    let (k, s) = (c.kernel, c.stride);
    let run = k * ch;
    let mut rows = cols.chunks_exact(c.patch());
    for f in 0..n {
        let img = &mut out[f * h * w * ch..(f + 1) * h * w * ch];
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
}
