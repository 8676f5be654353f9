//! Best-of-7 GFLOP/s of matrixmultiply and gemm for the products of one AMR-PG update.

use std::time::Instant;

/// Shortest mean time per call over `reps` runs of `iters` calls, after one warm-up call.
fn best_time(reps: usize, iters: usize, mut f: impl FnMut()) -> f64 {
    f();
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_secs_f64() / iters as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// `C (m x n, row-major) = A (m x k) B (k x n)` with the given operand strides.
#[allow(clippy::too_many_arguments)]
fn row(name: &str, m: usize, k: usize, n: usize, rsa: isize, csa: isize, rsb: isize, csb: isize) {
    let a = vec![0.5f32; m * k];
    let b = vec![0.25f32; k * n];
    let mut c = vec![0.0f32; m * n];
    let cp = c.as_mut_ptr();
    let flop = 2.0 * (m * k * n) as f64;
    let iters = ((0.3e9 / flop) as usize).max(2);
    // SAFETY (all three): the strides describe `a` and `b` exactly, `c` is m x n row-major.
    let mm = best_time(7, iters, || unsafe {
        matrixmultiply::sgemm(
            m, k, n, 1.0, a.as_ptr(), rsa, csa, b.as_ptr(), rsb, csb, 0.0, cp, n as isize, 1,
        )
    });
    let with = |par| {
        best_time(7, iters, || unsafe {
            gemm::gemm(
                m, n, k, cp, 1, n as isize, false, a.as_ptr(), csa, rsa, b.as_ptr(), csb, rsb,
                0.0f32, 1.0f32, false, false, false, par,
            )
        })
    };
    let (g1, g2) = (with(gemm::Parallelism::None), with(gemm::Parallelism::Rayon(2)));
    let rate = |t: f64| flop / t / 1e9;
    println!(
        "| {name} | {m}x{k}x{n} | {:.1} | {:.1} | {:.1} |",
        rate(mm),
        rate(g1),
        rate(g2)
    );
}

fn main() {
    let (b, i, o, rows) = (250usize, 369usize, 369usize, 80 * 250);
    println!("| product, operand layout | m x k x n | matrixmultiply, 1 thread | gemm, 1 thread | gemm, 2 threads |");
    println!("|---|---|---|---|---|");
    row("forward `X W^T`, `W^T` cached row-major (what amr does)", b, i, o, i as isize, 1, o as isize, 1);
    row("forward `X W^T`, `W^T` as a transposed view", b, i, o, i as isize, 1, 1, i as isize);
    row("BPTT input gradient `dZ W`", b, o, i, o as isize, 1, i as isize, 1);
    row("weight gradient `dZ^T X` over 80 x 250 rows", o, rows, i, 1, o as isize, i as isize, 1);
}
