//! One product on several threads: its output cut into blocks of rows, or of
//! columns, that threads compute apart. Every element's sum runs over `k` in the
//! same order whichever block holds it (the GEMM and the packed kernel both sum each
//! `KC`-long block of `k` in one chain and add the blocks in order), so a product is
//! bit-identical for any thread count; nothing here splits a sum.

use super::rows::{on_shards, split_rows};
use super::{gemm, gemm_packed, Mat, PackedB, Real};
use std::ops::Range;
use std::sync::Arc;

/// Below this many multiply-adds per thread (about 0.1 ms of work) a product stays on
/// fewer threads: waking a pool thread and waiting for it cost more than they saved
/// on the 64 x 64 encoder's rollout step (`amr bench --part vision`).
const MIN_MACS_PER_THREAD: usize = 1 << 22;

/// The threads a pass may use: the caller, plus a pool's workers.
#[derive(Clone, Default)]
pub struct Threads {
    pool: Option<Arc<rayon::ThreadPool>>,
}

impl Threads {
    /// The caller and `pool`'s workers (the caller alone without a pool).
    pub fn new(pool: Option<Arc<rayon::ThreadPool>>) -> Self {
        Threads { pool }
    }

    /// How many threads, the caller included.
    pub fn count(&self) -> usize {
        self.pool
            .as_ref()
            .map_or(1, |p| p.current_num_threads() + 1)
    }

    /// `0..len` cut into near-equal consecutive ranges, one per thread, but no more
    /// than `macs` (the whole job's multiply-adds) is worth and none empty.
    pub fn ranges(&self, len: usize, macs: usize) -> Vec<Range<usize>> {
        let parts = self.count().min(macs / MIN_MACS_PER_THREAD).min(len).max(1);
        (0..parts)
            .map(|k| k * len / parts..(k + 1) * len / parts)
            .collect()
    }

    /// Runs `job(k, piece)` for every piece, piece 0 on the caller.
    pub fn run<T: Send>(&self, pieces: Vec<T>, job: impl Fn(usize, T) + Sync) {
        on_shards(self.pool.as_deref(), pieces, job);
    }
}

/// Where consecutive `ranges` start, and where the last ends.
pub fn starts(ranges: &[Range<usize>]) -> Vec<usize> {
    let mut s: Vec<usize> = ranges.iter().map(|r| r.start).collect();
    s.push(ranges.last().map_or(0, |r| r.end));
    s
}

/// Runs `job(rows, c_rows)` on consecutive row blocks of `c` (`m x n`), one per
/// thread, as many as `macs` is worth; one block: on the caller, with no hand-off.
fn on_row_blocks<R: Real>(
    threads: &Threads,
    (m, n, macs): (usize, usize, usize),
    c: &mut [R],
    job: impl Fn(Range<usize>, &mut [R]) + Sync,
) {
    let ranges = threads.ranges(m, macs);
    if ranges.len() == 1 {
        return job(0..m, c);
    }
    let pieces = split_rows(c, &starts(&ranges), n);
    threads.run(ranges.into_iter().zip(pieces).collect(), |_, (r, c)| {
        job(r, c)
    });
}

/// `C <- A B + beta C` with `A`'s (untransposed) rows cut among the threads.
pub fn gemm_rows<R: Real>(threads: &Threads, a: Mat<R>, b: Mat<R>, beta: R, c: &mut [R]) {
    let ((m, k), n) = (a.shape(), b.shape().1);
    on_row_blocks(threads, (m, n, m * k * n), c, |r, c| {
        gemm(a.rows(r), b, beta, c)
    });
}

/// `C <- A B` with `B` packed and `A`'s (untransposed) rows cut among the threads.
pub fn gemm_packed_rows<R: Real>(threads: &Threads, a: Mat<R>, b: &PackedB<R>, c: &mut [R]) {
    let ((m, k), n) = (a.shape(), b.shape().1);
    on_row_blocks(threads, (m, n, m * k * n), c, |r, c| {
        gemm_packed(a.rows(r), b, c)
    });
}

/// The columns `ranges` of the row-major `c` (`width` wide), each as its own
/// row-major block: what a thread accumulates into apart from the others.
pub fn column_blocks<R: Real>(c: &[R], width: usize, ranges: &[Range<usize>]) -> Vec<Vec<R>> {
    ranges
        .iter()
        .map(|r| {
            let mut block = Vec::with_capacity(c.len() / width.max(1) * r.len());
            c.chunks_exact(width)
                .for_each(|row| block.extend_from_slice(&row[r.clone()]));
            block
        })
        .collect()
}

/// Writes [`column_blocks`]'s blocks back into their columns of `c`.
pub fn put_column_blocks<R: Real>(
    c: &mut [R],
    width: usize,
    ranges: &[Range<usize>],
    blocks: &[Vec<R>],
) {
    for (r, block) in ranges.iter().zip(blocks) {
        for (row, src) in c.chunks_exact_mut(width).zip(block.chunks_exact(r.len())) {
            row[r.clone()].copy_from_slice(src);
        }
    }
}

/// `C <- A B + beta C` with `B`'s (untransposed) columns cut among the threads: for a
/// weight gradient `dZ^T X`, whose long inner dimension must not be split. Each
/// thread's block of `C` is computed in a copy (with `beta`, as in place), then
/// written back: the same arithmetic on the same values.
pub fn gemm_columns<R: Real>(threads: &Threads, a: Mat<R>, b: Mat<R>, beta: R, c: &mut [R]) {
    let ((m, k), n) = (a.shape(), b.shape().1);
    let ranges = threads.ranges(n, m * k * n);
    if ranges.len() == 1 {
        return gemm(a, b, beta, c);
    }
    assert_eq!(c.len(), m * n, "output buffer has the wrong length");
    let mut blocks = column_blocks(c, n, &ranges);
    let pieces = ranges.iter().cloned().zip(blocks.iter_mut()).collect();
    threads.run(pieces, |_, (r, block): (Range<usize>, &mut Vec<R>)| {
        gemm(a, b.columns(r), beta, block)
    });
    put_column_blocks(c, n, &ranges, &blocks);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn pool(threads: usize) -> Threads {
        Threads::new((threads > 1).then(|| {
            Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads - 1)
                    .build()
                    .expect("a pool"),
            )
        }))
    }

    fn random(len: usize, rng: &mut impl Rng) -> Vec<f32> {
        (0..len).map(|_| rng.random_range(-1.0..1.0)).collect()
    }

    // Shapes of the 128 x 128 encoder's products: a long inner dimension (more than
    // one k-block) and row counts that are not multiples of any tile.
    #[test]
    fn split_products_equal_the_whole_product_bit_for_bit() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let (m, k, n) = (1923, 300, 64);
        let a = random(m * k, &mut rng);
        let b = random(k * n, &mut rng);
        let c0 = random(m * n, &mut rng);
        let (am, bm) = (Mat::new(&a, m, k), Mat::new(&b, k, n));
        let mut packed = PackedB::default();
        packed.pack(bm);
        let mut whole = c0.clone();
        gemm(am, bm, 1.0, &mut whole);
        let mut whole_packed = vec![0.0; m * n];
        gemm_packed(am, &packed, &mut whole_packed);
        // dW = dZ^T X: 64 x 300 from 1923 rows.
        let dz = random(m * n, &mut rng);
        let g0 = random(n * k, &mut rng);
        let mut whole_grad = g0.clone();
        gemm(Mat::new(&dz, m, n).t(), am, 1.0, &mut whole_grad);
        for t in [1, 2, 3] {
            let threads = pool(t);
            let mut c = c0.clone();
            gemm_rows(&threads, am, bm, 1.0, &mut c);
            assert_eq!(c, whole, "{t} threads, rows");
            let mut c = vec![0.0; m * n];
            gemm_packed_rows(&threads, am, &packed, &mut c);
            assert_eq!(c, whole_packed, "{t} threads, packed rows");
            let mut g = g0.clone();
            gemm_columns(&threads, Mat::new(&dz, m, n).t(), am, 1.0, &mut g);
            assert_eq!(g, whole_grad, "{t} threads, columns");
        }
    }

    #[test]
    fn small_jobs_stay_on_one_thread_and_ranges_cover_everything() {
        let threads = pool(2);
        assert_eq!(threads.ranges(10, 100), vec![0..10]);
        assert_eq!(threads.ranges(10, MIN_MACS_PER_THREAD + 1), vec![0..10]);
        assert_eq!(threads.ranges(5, 1 << 30), vec![0..2, 2..5]);
        assert_eq!(threads.ranges(1, 1 << 30), vec![0..1]);
        assert_eq!(starts(&threads.ranges(7, 1 << 30)), vec![0, 3, 7]);
    }
}
