//! The product figures of `amr bench`: the arithmetic of one update and the f32
//! product peak at a layer's shape, one thread or every core at once.

use super::secs;
use crate::linalg::{gemm, gemm_packed, Mat, PackedB};
use std::time::Instant;

/// Floating-point operations of one dense update (every row computed): forward
/// `2 B T sum(in out)`; backward the weight gradients (as much again) and the input
/// gradients, which for the first layer cover only the memory half of its input
/// (full BPTT; one-step truncation would skip that too).
pub fn update_flops(
    arch: &crate::policy::Architecture,
    batch: usize,
    horizon: usize,
) -> (f64, f64) {
    let rows = (batch * horizon) as f64;
    let macs = arch.macs_per_step() as f64 * rows;
    let first_obs_part = (arch.layers[0].outputs * arch.obs_dim) as f64 * rows;
    (2.0 * macs, 2.0 * (2.0 * macs - first_obs_part))
}

/// Which product [`gemm_peak`] times.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Product {
    /// matrixmultiply's GEMM, packing both operands on every call.
    Gemm,
    /// [`gemm_packed`] with the right operand packed once beforehand, as the layers use it.
    Packed,
}

/// Peak f32 product rate at a layer's shape (`m x k @ k x n`) with `threads` threads
/// multiplying at once, each its own matrices: the best of many short trials (on a
/// shared machine one can be disturbed), each timed from a common start to the last
/// thread's finish. Two vCPUs may share one core's vector units, so two threads are
/// not twice one.
pub(super) fn gemm_peak(
    product: Product,
    m: usize,
    k: usize,
    n: usize,
    threads: usize,
    reps: usize,
) -> f64 {
    let barrier = std::sync::Barrier::new(threads);
    let mut best = 0.0f64;
    for _ in 0..reps.max(10) {
        let start = std::sync::Mutex::new(None::<Instant>);
        std::thread::scope(|scope| {
            for _ in 0..threads {
                scope.spawn(|| {
                    let a = vec![0.5f32; m * k];
                    let b = vec![0.25f32; k * n];
                    let mut c = vec![0.0f32; m * n];
                    let mut packed = PackedB::default();
                    if product == Product::Packed {
                        packed.pack(Mat::new(&b, n, k).t());
                    }
                    let multiply = |c: &mut [f32]| match product {
                        Product::Gemm => gemm(Mat::new(&a, m, k), Mat::new(&b, n, k).t(), 0.0, c),
                        Product::Packed => gemm_packed(Mat::new(&a, m, k), &packed, c),
                    };
                    multiply(&mut c);
                    barrier.wait();
                    start
                        .lock()
                        .expect("timer")
                        .get_or_insert_with(Instant::now);
                    for _ in 0..20 {
                        multiply(&mut c);
                    }
                });
            }
        });
        let took = start
            .lock()
            .expect("timer")
            .map_or(f64::INFINITY, |t| secs(t.elapsed()));
        best = best.max(threads as f64 * 20.0 * 2.0 * (m * k * n) as f64 / took / 1e9);
    }
    best
}
