//! Products `C = A B` whose right operand is packed once and reused.
//!
//! A layer's weights are the same at every step of an epoch, but a GEMM packs both
//! operands on every call, and for the small blocks of live rows the weight matrix is
//! the larger one: matrixmultiply's packing took 15 % of a one-thread maze profile
//! (`perf record`, 40 epochs of maze-quick), 3 % with this. [`PackedB`] packs the
//! weights once per episode batch into column panels that our kernel reads directly.
//!
//! The kernel computes every element exactly as matrixmultiply does on a CPU with
//! fused multiply-add: one multiply-add chain over each `KC`-long block of `k`,
//! starting from zero, and the blocks' sums added to `C` in order. So switching to it
//! changes no bit of any result, which `packed_products_match_the_gemm_bit_for_bit`
//! checks. It needs AVX-512F, or AVX2 with FMA (the same sums on 8-wide vectors, in
//! tiles of 6 rows by 16 columns); on other CPUs, in `f64`, and for outputs narrower
//! than a panel's half, [`gemm_packed`] calls the GEMM on a plain copy instead.

use super::{gemm, Mat, Real};

/// Columns per panel: two AVX-512 vectors of `f32`.
const NR: usize = 32;
/// Rows of `C` per kernel call (16 accumulators of the 32 vector registers).
const MR: usize = 8;
/// matrixmultiply's k-block (`S_KC`): the length of each multiply-add chain.
const KC: usize = 256;

/// A right operand `B` (`k x n`), packed for many products.
pub struct PackedB<R> {
    k: usize,
    n: usize,
    /// `B` row-major, for the GEMM fallback.
    plain: Vec<R>,
    /// Panel `p` holds columns `p NR ..` of every row of `B`, `NR` per row,
    /// zero-padded; empty when the fallback is used.
    panels: Vec<f32>,
}

impl<R: Real> Default for PackedB<R> {
    fn default() -> Self {
        PackedB {
            k: 0,
            n: 0,
            plain: Vec::new(),
            panels: Vec::new(),
        }
    }
}

impl<R: Real> PackedB<R> {
    /// Packs `b` (any view), reusing this operand's buffers.
    pub fn pack(&mut self, b: Mat<R>) {
        let (k, n) = b.shape();
        let (rs, cs) = b.strides();
        let at = |i: usize, j: usize| b.data[i * rs as usize + j * cs as usize];
        self.k = k;
        self.n = n;
        self.plain.clear();
        self.plain.reserve(k * n);
        for i in 0..k {
            match cs {
                1 => self
                    .plain
                    .extend_from_slice(&b.data[i * rs as usize..][..n]),
                _ => self.plain.extend((0..n).map(|j| at(i, j))),
            }
        }
        self.panels.clear();
        if !(R::as_f32(&self.plain).is_some() && kernel_available() && n >= NR / 2 && k > 0) {
            return;
        }
        let plain = R::as_f32(&self.plain).expect("checked above");
        let panels = n.div_ceil(NR);
        self.panels.resize(panels * k * NR, 0.0);
        for (p, panel) in self.panels.chunks_exact_mut(k * NR).enumerate() {
            let cols = p * NR..(p * NR + NR).min(n);
            for (row, dst) in panel.chunks_exact_mut(NR).enumerate() {
                dst[..cols.len()].copy_from_slice(&plain[row * n..][cols.clone()]);
            }
        }
    }

    /// `(k, n)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.k, self.n)
    }

    /// Whether products with this operand run in the packed kernel (not the fallback).
    pub fn uses_kernel(&self) -> bool {
        !self.panels.is_empty()
    }
}

/// Which packed kernel this CPU runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// AVX-512F: tiles of 8 rows by 32 columns.
    Avx512,
    /// AVX2 with FMA: tiles of 6 rows by 16 columns.
    Avx2,
}

/// The packed kernel this CPU runs, if any (detected once).
pub fn kernel() -> Option<Kernel> {
    #[cfg(target_arch = "x86_64")]
    {
        static KERNEL: std::sync::OnceLock<Option<Kernel>> = std::sync::OnceLock::new();
        *KERNEL.get_or_init(|| {
            if std::arch::is_x86_feature_detected!("avx512f") {
                Some(Kernel::Avx512)
            } else if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                Some(Kernel::Avx2)
            } else {
                None
            }
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        None
    }
}

/// Whether this CPU runs a packed kernel.
pub fn kernel_available() -> bool {
    kernel().is_some()
}

/// `C <- A B`, with `A` an untransposed view and `C` row-major of the product's shape.
pub fn gemm_packed<R: Real>(a: Mat<R>, b: &PackedB<R>, c: &mut [R]) {
    let (m, k) = a.shape();
    assert_eq!(k, b.k, "inner dimensions differ");
    assert_eq!(c.len(), m * b.n, "output buffer has the wrong length");
    let a32 = R::as_f32(a.data).filter(|_| !a.transposed && !b.panels.is_empty());
    match (a32, R::as_f32_mut(c)) {
        #[cfg(target_arch = "x86_64")]
        (Some(a32), Some(c32)) => {
            if m == 0 {
                return;
            }
            // SAFETY: the panels exist only where a kernel's features were detected;
            // `a32` holds `m` rows of stride `a.stride` with `k` valid entries each
            // (checked by `Mat`), `c32` is `m x n`, and the panels hold
            // `ceil(n / NR) * k * NR`.
            unsafe {
                match kernel() {
                    Some(Kernel::Avx512) => avx512::gemm(m, k, b.n, a32, a.stride, &b.panels, c32),
                    Some(Kernel::Avx2) => avx2::gemm(m, k, b.n, a32, a.stride, &b.panels, c32),
                    None => unreachable!("panels are packed only where a kernel runs"),
                }
            }
        }
        _ => gemm(a, Mat::new(&b.plain, b.k, b.n), R::ZERO, c),
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{KC, MR, NR};
    use std::arch::x86_64::*;

    /// `C (m x n) = A (m x k, row stride lda) B`, `B` in panels.
    ///
    /// # Safety
    /// AVX-512F must be available, and the slices must have the shapes stated.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn gemm(
        m: usize,
        k: usize,
        n: usize,
        a: &[f32],
        lda: usize,
        panels: &[f32],
        c: &mut [f32],
    ) {
        if k == 0 {
            c.fill(0.0);
            return;
        }
        debug_assert!(a.len() >= (m - 1) * lda + k);
        debug_assert_eq!(panels.len(), n.div_ceil(NR) * k * NR);
        let (a, c) = (a.as_ptr(), c.as_mut_ptr());
        // Panel by panel: each part of `B` (the weights, not in cache from one step to
        // the next) is read once per product, and `A` (the smaller operand for these
        // blocks) is re-read from cache. Row tiles outermost measured no different in
        // the bench's epoch; this order needs less from the cache.
        for p in 0..n.div_ceil(NR) {
            let cols = (n - p * NR).min(NR);
            let panel = panels.as_ptr().add(p * k * NR);
            let mut i = 0;
            while i < m {
                let rows = (m - i).min(MR);
                let (a, c) = (a.add(i * lda), c.add(i * n + p * NR));
                macro_rules! tile {
                    ($($r:literal)*) => {
                        match rows {
                            $($r => tile::<$r>(k, a, lda, panel, c, n, cols),)*
                            _ => unreachable!(),
                        }
                    };
                }
                tile!(1 2 3 4 5 6 7 8);
                i += rows;
            }
        }
    }

    /// `R x cols` of `C` from `R` rows of `A` and one panel: per `KC`-block of `k` a
    /// fused multiply-add chain from zero, stored (first block) or added to `C`.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn tile<const R: usize>(
        k: usize,
        a: *const f32,
        lda: usize,
        panel: *const f32,
        c: *mut f32,
        ldc: usize,
        cols: usize,
    ) {
        let low = (1u32 << cols.min(16)) - 1;
        let high = (1u32 << cols.saturating_sub(16)) - 1;
        let masks = [low as __mmask16, high as __mmask16];
        let mut k0 = 0;
        while k0 < k {
            let k1 = (k0 + KC).min(k);
            let mut acc = [[_mm512_setzero_ps(); 2]; R];
            for kk in k0..k1 {
                let b0 = _mm512_loadu_ps(panel.add(kk * NR));
                let b1 = _mm512_loadu_ps(panel.add(kk * NR + 16));
                for (r, acc) in acc.iter_mut().enumerate() {
                    let av = _mm512_set1_ps(*a.add(r * lda + kk));
                    acc[0] = _mm512_fmadd_ps(av, b0, acc[0]);
                    acc[1] = _mm512_fmadd_ps(av, b1, acc[1]);
                }
            }
            for (r, acc) in acc.iter().enumerate() {
                for (h, (&v, &mask)) in acc.iter().zip(&masks).enumerate() {
                    // Past the end only where the mask is empty, so never dereferenced there.
                    let dst = c.wrapping_add(r * ldc + 16 * h);
                    let v = match k0 {
                        0 => v,
                        _ => _mm512_add_ps(_mm512_maskz_loadu_ps(mask, dst), v),
                    };
                    _mm512_mask_storeu_ps(dst, mask, v);
                }
            }
            k0 = k1;
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{KC, NR};
    use std::arch::x86_64::*;

    /// Rows of `C` per tile: 6 rows x 2 vectors = 12 accumulators of the 16 registers.
    const MR: usize = 6;
    /// Columns per tile: half a panel, two 8-wide vectors.
    const HALF: usize = NR / 2;

    /// `C (m x n) = A (m x k, row stride lda) B`, `B` in panels.
    ///
    /// # Safety
    /// AVX2 and FMA must be available, and the slices must have the shapes stated.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn gemm(
        m: usize,
        k: usize,
        n: usize,
        a: &[f32],
        lda: usize,
        panels: &[f32],
        c: &mut [f32],
    ) {
        if k == 0 {
            c.fill(0.0);
            return;
        }
        debug_assert!(a.len() >= (m - 1) * lda + k);
        debug_assert_eq!(panels.len(), n.div_ceil(NR) * k * NR);
        let (a, c) = (a.as_ptr(), c.as_mut_ptr());
        for p in 0..n.div_ceil(NR) {
            let panel = panels.as_ptr().add(p * k * NR);
            for h in 0..2 {
                let first = p * NR + h * HALF;
                if first >= n {
                    break;
                }
                let cols = (n - first).min(HALF);
                let mut i = 0;
                while i < m {
                    let rows = (m - i).min(MR);
                    let (a, c) = (a.add(i * lda), c.add(i * n + first));
                    let half = panel.add(h * HALF);
                    macro_rules! tile {
                        ($($r:literal)*) => {
                            match rows {
                                $($r => tile::<$r>(k, a, lda, half, c, n, cols),)*
                                _ => unreachable!(),
                            }
                        };
                    }
                    tile!(1 2 3 4 5 6);
                    i += rows;
                }
            }
        }
    }

    /// `R x cols` of `C` from `R` rows of `A` and half a panel: per `KC`-block of `k` a
    /// fused multiply-add chain from zero, then stored (first block: plus zero, as the
    /// GEMM's `alpha AB + 0` turns a negative zero positive) or added to `C`.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn tile<const R: usize>(
        k: usize,
        a: *const f32,
        lda: usize,
        half: *const f32,
        c: *mut f32,
        ldc: usize,
        cols: usize,
    ) {
        let mut k0 = 0;
        while k0 < k {
            let k1 = (k0 + KC).min(k);
            let mut acc = [[_mm256_setzero_ps(); 2]; R];
            for kk in k0..k1 {
                let b0 = _mm256_loadu_ps(half.add(kk * NR));
                let b1 = _mm256_loadu_ps(half.add(kk * NR + 8));
                for (r, acc) in acc.iter_mut().enumerate() {
                    let av = _mm256_set1_ps(*a.add(r * lda + kk));
                    acc[0] = _mm256_fmadd_ps(av, b0, acc[0]);
                    acc[1] = _mm256_fmadd_ps(av, b1, acc[1]);
                }
            }
            for (r, acc) in acc.iter().enumerate() {
                let row = c.add(r * ldc);
                for (v8, &v) in acc.iter().enumerate() {
                    let at = 8 * v8;
                    if at >= cols {
                        break;
                    }
                    let dst = row.add(at);
                    let live = (cols - at).min(8);
                    if live == 8 {
                        let base = match k0 {
                            0 => _mm256_setzero_ps(),
                            _ => _mm256_loadu_ps(dst),
                        };
                        _mm256_storeu_ps(dst, _mm256_add_ps(base, v));
                    } else {
                        let mut lanes = [0.0f32; 8];
                        _mm256_storeu_ps(lanes.as_mut_ptr(), v);
                        for (j, &x) in lanes.iter().take(live).enumerate() {
                            let base = match k0 {
                                0 => 0.0,
                                _ => *dst.add(j),
                            };
                            *dst.add(j) = base + x;
                        }
                    }
                }
            }
            k0 = k1;
        }
    }
}
