//! Vectorisable `f32` activations for the training network.
//!
//! libm's `tanhf` and `expf` are scalar calls (11-15 ns and ~4 ns here); a paper-config
//! epoch evaluates 13 M tanh and 7 M ELU, which made the activations a fifth of the
//! forward pass. These branch-free forms let the compiler emit 8-wide AVX2 code.
//! They use plain multiplies and adds (no FMA), so SSE2 and AVX2 give the same bits.
//! Accuracy against `f64`, measured by tests/fastmath.rs (which holds expm1 and ELU to
//! 2 ulp, tanh to 3, bounds derived there): expm1 1.5 ulp, ELU 0.8, tanh 2.2.

const LOG2_E: f32 = std::f32::consts::LOG2_E;
// ln 2 split so that `n * LN2_HI` (9 significant bits) is exact for every |n| <= 128
// (Cody and Waite).
const LN2_HI: f32 = 355.0 / 512.0;
const LN2_LO: f32 = -2.121_944_4e-4;
// Adding 1.5 * 2^23 rounds an f32 of magnitude < 2^22 to the nearest integer, which
// then sits in the low mantissa bits.
const ROUNDER: f32 = 12_582_912.0;

/// `e^x - 1`, accurate also for small `|x|`; inputs are clamped to [-87, 88].
#[inline(always)]
pub fn expm1(x: f32) -> f32 {
    let x = if x < -87.0 { -87.0 } else { x };
    let x = if x > 88.0 { 88.0 } else { x };
    let shifted = x * LOG2_E + ROUNDER;
    let n = shifted - ROUNDER;
    let n_int = shifted.to_bits() as i32 - ROUNDER.to_bits() as i32;
    // x = n ln2 + r with |r| <= ln2 / 2.
    let r = (x - n * LN2_HI) - n * LN2_LO;
    // e^r - 1 by its Taylor series to r^7 (truncation error < 6e-9 on |r| <= 0.35).
    let q = 1.0 / 2.0
        + r * (1.0 / 6.0
            + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))));
    let p = r + r * r * q;
    // e^x - 1 = 2^n (p + 1) - 1; for n = 0 this is p itself, so no cancellation.
    let scale = f32::from_bits(((n_int + 127) << 23) as u32);
    scale * p + (scale - 1.0)
}

/// Hyperbolic tangent as `t / (t + 2)` with `t = e^{2|x|} - 1`; exactly ±1 beyond |x| = 9.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    let a = x.abs();
    let a = if a > 9.0 { 9.0 } else { a };
    let t = expm1(a + a);
    (t / (t + 2.0)).copysign(x)
}

/// `x` for `x > 0`, `e^x - 1` otherwise.
#[inline(always)]
pub fn elu(x: f32) -> f32 {
    let e = expm1(x);
    if x > 0.0 {
        x
    } else {
        e
    }
}

macro_rules! slice_kernel {
    ($(#[$doc:meta])* $name:ident, $avx2:ident, $f:path) => {
        $(#[$doc])*
        pub fn $name(xs: &mut [f32]) {
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                unsafe { $avx2(xs) };
                return;
            }
            xs.iter_mut().for_each(|v| *v = $f(*v));
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn $avx2(xs: &mut [f32]) {
            xs.iter_mut().for_each(|v| *v = $f(*v));
        }
    };
}

slice_kernel!(
    /// `x <- tanh(x)` for every element.
    tanh_in_place,
    tanh_avx2,
    tanh
);
slice_kernel!(
    /// `x <- elu(x)` for every element.
    elu_in_place,
    elu_avx2,
    elu
);
