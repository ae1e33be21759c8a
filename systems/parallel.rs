//! Parallel loops that give the same bits for any thread count.
//!
//! Loops write only their own output slot (gather form). Floating-point reductions are
//! split into fixed-size chunks, each summed sequentially, and the chunk results combined
//! in chunk order, so the grouping of additions never depends on how rayon schedules work.

use rayon::prelude::*;

/// Chunk length of [`chunked_reduce`]: independent of the thread count by design.
pub const REDUCE_CHUNK: usize = 2048;

/// Fewest rows a task of [`gather`] takes: a copy of fewer is not worth waking a thread.
pub const MIN_ROWS_PER_TASK: usize = 4096;

/// `dst[i] = value(i)` for every row, in parallel (each task writes its own rows, so the
/// result is the same for any thread count).
pub fn gather<T: Send>(dst: &mut [T], value: impl Fn(usize) -> T + Sync) {
    dst.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_ROWS_PER_TASK)
        .for_each(|(i, d)| *d = value(i));
}

/// Deterministic map-reduce over `range`: `map(i)` for each index, combined with `combine`
/// sequentially inside fixed chunks and then across chunks in order.
pub fn chunked_reduce<T, M, C>(range: std::ops::Range<usize>, identity: T, map: M, combine: C) -> T
where
    T: Send + Sync + Clone,
    M: Fn(usize) -> T + Sync,
    C: Fn(T, T) -> T + Sync,
{
    let start = range.start;
    let len = range.end.saturating_sub(start);
    let chunks = len.div_ceil(REDUCE_CHUNK);
    let partial: Vec<T> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let lo = start + c * REDUCE_CHUNK;
            let hi = (lo + REDUCE_CHUNK).min(start + len);
            let mut acc = identity.clone();
            for i in lo..hi {
                acc = combine(acc, map(i));
            }
            acc
        })
        .collect();
    partial.into_iter().fold(identity, &combine)
}

/// Deterministic sum of `f(i)` over `range`.
pub fn chunked_sum(range: std::ops::Range<usize>, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    chunked_reduce(range, 0.0, f, |a, b| a + b)
}

/// Smallest `f(i)` over `range` with its index (lowest index on ties), or `None` if empty.
pub fn argmin(
    range: std::ops::Range<usize>,
    f: impl Fn(usize) -> f64 + Sync,
) -> Option<(usize, f64)> {
    chunked_reduce(
        range,
        None,
        |i| Some((i, f(i))),
        |a: Option<(usize, f64)>, b| match (a, b) {
            (None, x) | (x, None) => x,
            (Some(a), Some(b)) => Some(if b.1 < a.1 || (b.1 == a.1 && b.0 < a.0) {
                b
            } else {
                a
            }),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reductions_do_not_depend_on_thread_count() {
        let f = |i: usize| ((i as f64) * 0.37).sin() * 1e-3 + 1.0 / (1.0 + i as f64);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| chunked_sum(0..100_000, f));
        let b = two.install(|| chunked_sum(0..100_000, f));
        assert_eq!(a.to_bits(), b.to_bits());
        let m = two.install(|| argmin(3..50_000, |i| ((i as f64) * 0.1).cos()));
        let (i, v) = m.unwrap();
        assert!((3..50_000).all(|j| ((j as f64) * 0.1).cos() >= v));
        assert!(i >= 3);
    }
}
