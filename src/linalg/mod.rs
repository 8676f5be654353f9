//! The float type the network is generic over, the GEMM every layer uses, and the
//! same product with a right operand packed once ([`packed`]).
//!
//! Training runs in `f32`; the gradient checks run the very same code in `f64`.

pub mod packed;
pub mod rows;
pub mod split;
pub use packed::{gemm_packed, PackedB};
pub use split::Threads;

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A floating-point type the policy can be computed in (`f32` or `f64`).
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;
    /// Converts from `f64` (rounding for `f32`).
    fn from_f64(x: f64) -> Self;
    /// Converts to `f64` exactly.
    fn to_f64(self) -> f64;
    /// e^x.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// `x <- tanh(x)` over a slice; `f32` uses the vectorised form of [`crate::fastmath`].
    fn tanh_in_place(xs: &mut [Self]) {
        xs.iter_mut().for_each(|v| *v = v.tanh());
    }
    /// `x <- x` for `x > 0`, `e^x - 1` otherwise, over a slice (vectorised for `f32`).
    fn elu_in_place(xs: &mut [Self]) {
        xs.iter_mut().for_each(|v| {
            if *v <= Self::ZERO {
                *v = v.exp() - Self::ONE;
            }
        });
    }
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// True unless NaN or infinite.
    fn is_finite(self) -> bool;
    /// The slice as `f32`, if this type is `f32` (the packed kernel's type).
    fn as_f32(xs: &[Self]) -> Option<&[f32]> {
        let _ = xs;
        None
    }
    /// The mutable slice as `f32`, if this type is `f32`.
    fn as_f32_mut(xs: &mut [Self]) -> Option<&mut [f32]> {
        let _ = xs;
        None
    }
    /// matrixmultiply's GEMM for this type.
    const GEMM_RAW: GemmRaw<Self>;
}

/// `C <- alpha * A B + beta * C` with arbitrary strides: `(m, k, n, alpha, a, rsa,
/// csa, b, rsb, csb, beta, c, rsc, csc)`, matrixmultiply's signature.
///
/// # Safety
/// The pointers and strides must describe matrices of the stated shapes inside live
/// allocations, and `c` must not alias `a` or `b`.
pub type GemmRaw<T> = unsafe fn(
    usize,
    usize,
    usize,
    T,
    *const T,
    isize,
    isize,
    *const T,
    isize,
    isize,
    T,
    *mut T,
    isize,
    isize,
);

macro_rules! impl_real {
    ($t:ty, $gemm:path $(, $kernels:item)*) => {
        impl Real for $t {
            $($kernels)*
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn exp(self) -> Self {
                <$t>::exp(self)
            }
            #[inline]
            fn ln(self) -> Self {
                <$t>::ln(self)
            }
            #[inline]
            fn tanh(self) -> Self {
                <$t>::tanh(self)
            }
            #[inline]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            const GEMM_RAW: GemmRaw<Self> = $gemm;
        }
    };
}

// Training runs in f32 with the fast activations; the f64 gradient checks keep libm's.
impl_real!(
    f32,
    matrixmultiply::sgemm,
    fn tanh_in_place(xs: &mut [f32]) {
        crate::fastmath::tanh_in_place(xs)
    },
    fn elu_in_place(xs: &mut [f32]) {
        crate::fastmath::elu_in_place(xs)
    },
    fn as_f32(xs: &[f32]) -> Option<&[f32]> {
        Some(xs)
    },
    fn as_f32_mut(xs: &mut [f32]) -> Option<&mut [f32]> {
        Some(xs)
    }
);
impl_real!(f64, matrixmultiply::dgemm);

/// A row-major matrix view: `rows x cols` with row stride `stride`, optionally transposed.
#[derive(Clone, Copy)]
pub struct Mat<'a, R> {
    data: &'a [R],
    rows: usize,
    cols: usize,
    stride: usize,
    transposed: bool,
}

impl<'a, R: Real> Mat<'a, R> {
    /// Views `data` as a row-major `rows x cols` matrix.
    pub fn new(data: &'a [R], rows: usize, cols: usize) -> Self {
        assert_eq!(
            data.len(),
            rows * cols,
            "matrix buffer has the wrong length"
        );
        Mat {
            data,
            rows,
            cols,
            stride: cols,
            transposed: false,
        }
    }

    /// The columns `range` of an untransposed matrix, at no cost.
    pub fn columns(self, range: std::ops::Range<usize>) -> Self {
        assert!(!self.transposed, "columns of a transposed view");
        assert!(
            range.start <= range.end && range.end <= self.cols,
            "column range out of bounds"
        );
        Mat {
            // A matrix without rows has no data to offset into.
            data: &self.data[range.start.min(self.data.len())..],
            cols: range.len(),
            ..self
        }
    }

    /// The rows `range` of an untransposed matrix, at no cost.
    pub fn rows(self, range: std::ops::Range<usize>) -> Self {
        assert!(!self.transposed, "rows of a transposed view");
        assert!(
            range.start <= range.end && range.end <= self.rows,
            "row range out of bounds"
        );
        let start = (range.start * self.stride).min(self.data.len());
        let end = match range.len() {
            0 => start,
            len => start + (len - 1) * self.stride + self.cols,
        };
        Mat {
            data: &self.data[start..end],
            rows: range.len(),
            ..self
        }
    }

    /// The transpose, at no cost.
    pub fn t(self) -> Self {
        Mat {
            transposed: !self.transposed,
            ..self
        }
    }

    fn shape(&self) -> (usize, usize) {
        if self.transposed {
            (self.cols, self.rows)
        } else {
            (self.rows, self.cols)
        }
    }

    fn strides(&self) -> (isize, isize) {
        if self.transposed {
            (1, self.stride as isize)
        } else {
            (self.stride as isize, 1)
        }
    }
}

/// `C <- A B + beta * C`, where `C` is a row-major buffer of the product's shape.
pub fn gemm<R: Real>(a: Mat<R>, b: Mat<R>, beta: R, c: &mut [R]) {
    let (m, k) = a.shape();
    let (k2, n) = b.shape();
    assert_eq!(k, k2, "inner dimensions differ");
    assert_eq!(c.len(), m * n, "output buffer has the wrong length");
    if m == 0 || n == 0 {
        return;
    }
    let (rsa, csa) = a.strides();
    let (rsb, csb) = b.strides();
    // SAFETY: every view's last element, `(rows - 1) * stride + cols - 1`, lies inside
    // its slice (checked by `new` and `columns`), and `c` is a unique borrow of the
    // product's size, so it cannot alias `a` or `b`.
    unsafe {
        (R::GEMM_RAW)(
            m,
            k,
            n,
            R::ONE,
            a.data.as_ptr(),
            rsa,
            csa,
            b.data.as_ptr(),
            rsb,
            csb,
            beta,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

/// Index of the first largest element (0 for an empty slice): the greedy action of a
/// categorical head, the memory state of a one-hot-like `m_t`.
pub fn argmax<R: PartialOrd + Copy>(v: &[R]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}
