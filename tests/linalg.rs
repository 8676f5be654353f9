//! The packed-operand product against the GEMM it replaces.

use amr::linalg::{gemm, gemm_packed, Mat, PackedB, Real};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Values spread over six orders of magnitude and both signs, so that any change in
/// the order of the sums shows in the last bits.
fn values<R: Real>(rng: &mut StdRng, len: usize) -> Vec<R> {
    (0..len)
        .map(|_| {
            let x: f64 = rng.random_range(-1.0..1.0);
            R::from_f64(x * 10f64.powi(rng.random_range(-3..3)))
        })
        .collect()
}

/// `C = A B` through [`PackedB`] equals `gemm` bit for bit for `B` given row-major,
/// transposed and as a column range, `A` contiguous and as a column range, over
/// shapes around the kernel's tile (8 x 32) and k-block (256) edges, including
/// empty ones; on a CPU with AVX-512F or AVX2 + FMA the `f32` products run in the
/// packed kernel.
fn packed_matches<R: Real>(name: &str) {
    let mut rng = StdRng::seed_from_u64(5);
    let mut kernel_products = 0;
    for &m in &[0, 1, 7, 8, 9, 17, 125] {
        for &k in &[0, 1, 2, 31, 255, 256, 257, 369, 600] {
            for &n in &[1, 2, 15, 16, 17, 31, 32, 33, 300, 369] {
                let a_wide = values::<R>(&mut rng, m * (k + 3));
                let b_rows = values::<R>(&mut rng, k * n);
                let b_wide = values::<R>(&mut rng, k * (n + 5));
                let a_views = [
                    Mat::new(&a_wide[..m * k], m, k),
                    Mat::new(&a_wide, m, k + 3).columns(2..k + 2),
                ];
                let b_views = [
                    Mat::new(&b_rows, k, n),
                    Mat::new(&b_rows, n, k).t(),
                    Mat::new(&b_wide, k, n + 5).columns(3..n + 3),
                ];
                for (ai, &a) in a_views.iter().enumerate() {
                    for (bi, &b) in b_views.iter().enumerate() {
                        let mut want = vec![R::from_f64(7.0); m * n];
                        gemm(a, b, R::ZERO, &mut want);
                        let mut packed = PackedB::default();
                        packed.pack(b);
                        assert_eq!(packed.shape(), (k, n));
                        kernel_products += packed.uses_kernel() as usize;
                        let mut got = vec![R::from_f64(-3.0); m * n];
                        gemm_packed(a, &packed, &mut got);
                        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                            assert!(
                                g.to_f64().to_bits() == w.to_f64().to_bits(),
                                "{name}: {m}x{k}x{n}, A view {ai}, B view {bi}: element {i} is {g:?}, the GEMM gives {w:?}"
                            );
                        }
                    }
                }
            }
        }
    }
    eprintln!("{name}: {kernel_products} products in the packed kernel");
    #[cfg(target_arch = "x86_64")]
    if R::as_f32(&[R::ZERO]).is_some() && amr::linalg::packed::kernel_available() {
        assert!(kernel_products > 0, "the packed kernel was never used");
    }
}

#[test]
fn packed_products_match_the_gemm_bit_for_bit() {
    packed_matches::<f32>("f32");
    packed_matches::<f64>("f64");
}
