//! Row plumbing for batched passes: cutting a batch into the row shards that threads
//! compute, running one job per shard, and packing the rows of running episodes
//! into one block and back. Nothing here knows what the rows mean.

use super::Real;

/// Cuts `buf` into consecutive pieces of `rows[k] * width` elements.
pub fn split_rows<'a, R>(mut buf: &'a mut [R], starts: &[usize], width: usize) -> Vec<&'a mut [R]> {
    starts
        .windows(2)
        .map(|w| {
            let (piece, rest) = std::mem::take(&mut buf).split_at_mut((w[1] - w[0]) * width);
            buf = rest;
            piece
        })
        .collect()
}

/// Regroups one list of row pieces per layer into one list of layer pieces per shard.
pub fn by_shard<R>(per_layer: Vec<Vec<&mut [R]>>, shards: usize) -> Vec<Vec<&mut [R]>> {
    let mut out: Vec<Vec<&mut [R]>> = (0..shards)
        .map(|_| Vec::with_capacity(per_layer.len()))
        .collect();
    for layer in per_layer {
        for (k, piece) in layer.into_iter().enumerate() {
            out[k].push(piece);
        }
    }
    out
}

/// Runs `job(k, piece)` for every shard's piece: piece 0 on the calling thread, the
/// others on `pool` (all on the caller when there is no pool).
pub fn on_shards<T: Send>(
    pool: Option<&rayon::ThreadPool>,
    pieces: Vec<T>,
    job: impl Fn(usize, T) + Sync,
) {
    let mut pieces = pieces.into_iter().enumerate();
    let Some((_, first)) = pieces.next() else {
        return;
    };
    match pool {
        Some(pool) if pieces.len() > 0 => pool.in_place_scope(|scope| {
            let job = &job;
            for (k, piece) in pieces {
                scope.spawn(move |_| job(k, piece));
            }
            job(0, first);
        }),
        _ => {
            job(0, first);
            pieces.for_each(|(k, piece)| job(k, piece));
        }
    }
}

/// Consecutive pieces of `buf`, `rows x width` elements each, one per width.
pub fn split_consecutive<R>(
    mut buf: &mut [R],
    rows: usize,
    widths: impl Iterator<Item = usize>,
) -> Vec<&mut [R]> {
    widths
        .map(|width| {
            let (piece, rest) = std::mem::take(&mut buf).split_at_mut(rows * width);
            buf = rest;
            piece
        })
        .collect()
}

/// Indices of the live rows, in order.
pub fn live_rows(live: &[bool]) -> impl Iterator<Item = usize> + Clone + '_ {
    live.iter().enumerate().filter(|(_, &l)| l).map(|(r, _)| r)
}

/// Whether a block must be packed: its tape skips finished episodes and some are.
pub fn needs_packing(skip: bool, live: &[bool]) -> bool {
    skip && live.iter().any(|&l| !l)
}

/// Copies the packed rows of `packed` to the live rows of `full` (in order) and
/// zeroes the others.
pub fn unpack_rows<R: Real>(packed: &[R], live: &[bool], width: usize, full: &mut [R]) {
    let mut src = packed.chunks_exact(width);
    for (row, &l) in full.chunks_exact_mut(width).zip(live) {
        match l {
            true => row.copy_from_slice(src.next().expect("one packed row per live row")),
            false => row.fill(R::ZERO),
        }
    }
}

/// Copies the live rows of `full` (in order) into `packed`.
pub fn pack_rows<R: Real>(full: &[R], live: &[bool], width: usize, packed: &mut [R]) {
    let rows = full.chunks_exact(width).zip(live).filter(|(_, &l)| l);
    for (dst, (row, _)) in packed.chunks_exact_mut(width).zip(rows) {
        dst.copy_from_slice(row);
    }
}
