//! Stage NeighbourGrid for SPH: a uniform cell grid with cells half a kernel support
//! (h_max) wide, rebuilt every step; the points of a cell are contiguous in memory (the
//! particle data are gathered in this cell order every step).
//!
//! Points are sorted by their cell's key (the cell coordinates linearized x fastest, over
//! the bounding box); occupied cells are listed in key order with the range of their points.
//! A query visits, row by row (a row: the cells of one y and z), only the cells that the
//! ball of one support around the point reaches: rows farther than a support are skipped
//! and each row is trimmed to the ball's chord. With half-support cells that tests about
//! 2.6 candidates per neighbour, against 6.6 for the 27 cells of one support around the
//! point's own (the classic search).
//!
//! While the key space is at most [`DENSE_CELLS_PER_POINT`] cells per point, a dense array
//! gives each key's first point, so a row's points are one range found with two loads.
//! Beyond that (a splash spread over a region a thousand times the fluid's volume) the
//! grid stays sparse: an open-addressing hash table finds occupied cells from their keys,
//! and memory is spent on the particles only, not on the empty space.

use glam::DVec3;
use rayon::prelude::*;

/// Points sorted by cell.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    pub(crate) origin: DVec3,
    pub(crate) cell_m: f64,
    /// The support the grid was built for, in cells (2, unless a huge extent made the
    /// cells larger), and that rounded up: the widest offset of a row from a point's cell.
    reach_cells: f64,
    window: u64,
    /// Cells along each axis of the bounding box (the key space).
    pub dims: [u64; 3],
    /// Occupied cells in key order: their keys, and the points of cell c are
    /// `order[cell_start[c]..cell_start[c+1]]` (indices of the input).
    pub cell_keys: Vec<u64>,
    pub(crate) cell_start: Vec<u32>,
    /// Sorted position k -> input index.
    pub order: Vec<u32>,
    /// Hash table: slot -> cell index + 1 (0: empty); length a power of two. Empty while
    /// the dense array is in use.
    table: Vec<u32>,
    /// Dense: key -> first sorted position of that key or a larger one (length: the key
    /// space plus one). Empty when the key space is too large.
    dense_start: Vec<u32>,
    /// Scratch: (key, input index) pairs.
    keyed: Vec<(u64, u32)>,
}

/// Largest number of cells along one axis: keys must fit in 63 bits.
const MAX_CELLS_PER_AXIS: f64 = 1_048_576.0;

/// Cells per kernel support.
const CELLS_PER_SUPPORT: f64 = 2.0;

/// The dense cell array is used while the key space has at most this many cells per point
/// (plus a few thousand): 4 bytes each, so at most 64 bytes per point.
pub const DENSE_CELLS_PER_POINT: u64 = 16;

#[inline]
fn hash(key: u64, mask: usize) -> usize {
    // Fibonacci hashing: spreads consecutive keys over the table.
    (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 20) as usize & mask
}

impl CellGrid {
    /// Sorts `points` into cells at least `support` wide.
    pub fn build(points: &[DVec3], support: f64) -> Self {
        let mut grid = CellGrid::default();
        grid.rebuild(points, support);
        grid
    }

    pub(crate) fn rebuild(&mut self, points: &[DVec3], support: f64) {
        let n = points.len();
        self.order.clear();
        self.cell_keys.clear();
        self.cell_start.clear();
        self.cell_start.push(0);
        self.dims = [1, 1, 1];
        self.cell_m = support.max(1e-300) / CELLS_PER_SUPPORT;
        self.reach_cells = CELLS_PER_SUPPORT;
        self.window = CELLS_PER_SUPPORT as u64;
        self.dense_start.clear();
        if n == 0 {
            self.table.clear();
            return;
        }
        // (The smallest and largest coordinates are the same for any grouping.)
        let empty = || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        let (lo, hi) = points
            .par_iter()
            .with_min_len(crate::parallel::MIN_ROWS_PER_TASK)
            .fold(empty, |(lo, hi), p| (lo.min(*p), hi.max(*p)))
            .reduce(empty, |(lo, hi), (l, h)| (lo.min(l), hi.max(h)));
        let extent = hi - lo;
        let mut cell = self.cell_m;
        while extent.max_element() / cell >= MAX_CELLS_PER_AXIS {
            cell *= 2.0;
        }
        self.origin = lo;
        self.cell_m = cell;
        self.reach_cells = support.max(1e-300) / cell;
        self.window = self.reach_cells.ceil() as u64;
        self.dims = [
            (extent.x / cell) as u64 + 1,
            (extent.y / cell) as u64 + 1,
            (extent.z / cell) as u64 + 1,
        ];
        let mut keyed = std::mem::take(&mut self.keyed);
        keyed.clear();
        let grid = &*self;
        keyed.par_extend(
            points
                .par_iter()
                .enumerate()
                .with_min_len(crate::parallel::MIN_ROWS_PER_TASK)
                .map(|(i, p)| (grid.key_of(*p), i as u32)),
        );
        // (key, index) pairs are unique: the order is the same for any sort and thread count.
        keyed.par_sort_unstable();
        self.order.extend(keyed.iter().map(|&(_, i)| i));
        let mut last = u64::MAX;
        for (k, &(key, _)) in keyed.iter().enumerate() {
            if key != last {
                if !self.cell_keys.is_empty() {
                    self.cell_start.push(k as u32);
                }
                self.cell_keys.push(key);
                last = key;
            }
        }
        self.cell_start.push(n as u32);
        let key_space = self.dims[0] * self.dims[1] * self.dims[2];
        if key_space <= DENSE_CELLS_PER_POINT * n as u64 + 4096 {
            self.dense_start.resize(key_space as usize + 1, 0);
            // In parallel blocks of keys: each block finds its first point by bisection,
            // then walks the points forward.
            const KEYS_PER_BLOCK: usize = 4096;
            self.dense_start
                .par_chunks_mut(KEYS_PER_BLOCK)
                .enumerate()
                .for_each(|(b, starts)| {
                    let first_key = (b * KEYS_PER_BLOCK) as u64;
                    let mut k = keyed.partition_point(|&(key, _)| key < first_key);
                    for (j, start) in starts.iter_mut().enumerate() {
                        let key = first_key + j as u64;
                        while k < n && keyed[k].0 < key {
                            k += 1;
                        }
                        *start = k as u32;
                    }
                });
            self.keyed = keyed;
            self.table.clear();
            return;
        }
        self.keyed = keyed;
        // The hash table, at most half full.
        let size = (2 * self.cell_keys.len()).next_power_of_two().max(16);
        self.table.clear();
        self.table.resize(size, 0);
        let mask = size - 1;
        for (c, &key) in self.cell_keys.iter().enumerate() {
            let mut h = hash(key, mask);
            while self.table[h] != 0 {
                h = (h + 1) & mask;
            }
            self.table[h] = c as u32 + 1;
        }
    }

    /// Integer cell coordinates of a point (clamped to the bounding box).
    #[inline]
    pub fn cell_coords(&self, p: DVec3) -> [u64; 3] {
        let d = (p - self.origin) / self.cell_m;
        [
            (d.x.max(0.0) as u64).min(self.dims[0] - 1),
            (d.y.max(0.0) as u64).min(self.dims[1] - 1),
            (d.z.max(0.0) as u64).min(self.dims[2] - 1),
        ]
    }

    #[inline]
    fn key_of(&self, p: DVec3) -> u64 {
        let [x, y, z] = self.cell_coords(p);
        x + self.dims[0] * (y + self.dims[1] * z)
    }

    /// The occupied cell with this key, if any.
    #[inline]
    fn find(&self, key: u64) -> Option<usize> {
        let mask = self.table.len() - 1;
        let mut h = hash(key, mask);
        loop {
            let c = self.table[h];
            if c == 0 {
                return None;
            }
            if self.cell_keys[c as usize - 1] == key {
                return Some(c as usize - 1);
            }
            h = (h + 1) & mask;
        }
    }

    /// Whether queries use the dense cell array (else the hash table).
    pub fn is_dense(&self) -> bool {
        !self.dense_start.is_empty()
    }

    /// Number of occupied cells.
    pub fn cell_count(&self) -> usize {
        self.cell_keys.len()
    }

    /// Calls `f(k)` for every sorted position k whose cell the ball of one support (the
    /// `support` of `rebuild`) around `p` reaches: every point within a support of
    /// `p`, and some farther ones (the caller tests the distance).
    #[inline]
    pub fn for_each_within(&self, p: DVec3, mut f: impl FnMut(usize)) {
        if self.order.is_empty() {
            return;
        }
        let [nx, ny, nz] = self.dims;
        let [_, y, z] = self.cell_coords(p);
        // The point in cell units; the reach a hair wide, so that rounding in these units
        // never drops a point that the caller's test in metres keeps.
        let u = (p - self.origin) / self.cell_m;
        let reach = self.reach_cells * (1.0 + 1e-9);
        let w = self.window;
        // Distance (cell units) from coordinate `c` to the slab of cell `i`.
        let gap = |c: f64, i: u64| (i as f64 - c).max(c - (i + 1) as f64).max(0.0);
        for cz in z.saturating_sub(w)..=(z + w).min(nz - 1) {
            let dz = gap(u.z, cz);
            if dz >= reach {
                continue;
            }
            for cy in y.saturating_sub(w)..=(y + w).min(ny - 1) {
                let dy = gap(u.y, cy);
                let d2 = dy * dy + dz * dz;
                if d2 >= reach * reach {
                    continue;
                }
                // The ball's chord along this row.
                let chord = (reach * reach - d2).sqrt();
                // (Truncation of a non-negative value is its floor, without a libm call on
                // the baseline x86-64 target.)
                let x0 = (u.x - chord).max(0.0) as u64;
                let x1 = ((u.x + chord).max(0.0) as u64).min(nx - 1);
                if x0 > x1 {
                    continue;
                }
                let row = nx * (cy + ny * cz);
                let (start, end) = if self.dense_start.is_empty() {
                    // The occupied cells of x0..=x1 in one row are consecutive in key
                    // order: their points form one range, from the first found to the last.
                    let mut first = None;
                    let mut last = 0;
                    for cx in x0..=x1 {
                        if let Some(c) = self.find(row + cx) {
                            first.get_or_insert(c);
                            last = c;
                        }
                    }
                    match first {
                        Some(first) => (
                            self.cell_start[first] as usize,
                            self.cell_start[last + 1] as usize,
                        ),
                        None => continue,
                    }
                } else {
                    (
                        self.dense_start[(row + x0) as usize] as usize,
                        self.dense_start[(row + x1 + 1) as usize] as usize,
                    )
                };
                for k in start..end {
                    f(k);
                }
            }
        }
    }
}

/// Particles per chunk of the neighbour lists and of the pair passes: fixed, so the work
/// split (and every sum) is the same for any thread count.
pub const LIST_CHUNK: usize = 256;

/// Fewest chunks a parallel task takes: small fluids run on one thread, without waking the
/// others (which costs more than their share of the work).
pub const MIN_CHUNKS_PER_TASK: usize = 8;

/// Neighbour lists of the particles in sorted (cell) order, built in fixed chunks of
/// [`LIST_CHUNK`] particles. Particles `a` and `b` are neighbours when
/// `|x_a - x_b| < 2 h_ab = h_a + h_b` (the support of the kernel at the mean smoothing
/// length, the same test both ways, so the lists are symmetric).
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    pub(crate) chunks: Vec<ListChunk>,
}

/// Lists of one chunk: the neighbours of its particle `i` are
/// `neighbours[start[i]..start[i + 1]]` (sorted positions).
#[derive(Clone, Debug, Default)]
pub struct ListChunk {
    pub(crate) start: Vec<u32>,
    pub(crate) neighbours: Vec<u32>,
}

impl NeighbourLists {
    /// Neighbours of sorted position `k`.
    #[inline]
    pub fn of(&self, k: usize) -> &[u32] {
        let c = &self.chunks[k / LIST_CHUNK];
        let i = k % LIST_CHUNK;
        &c.neighbours[c.start[i] as usize..c.start[i + 1] as usize]
    }

    /// Total number of pairs over all lists (each pair counted from both sides).
    pub fn pair_count(&self) -> u64 {
        self.chunks.iter().map(|c| c.neighbours.len() as u64).sum()
    }

    /// Rebuilds the lists of the particles with `wants_list(k)` (the others get empty lists:
    /// ghosts need none) from the grid and the sorted positions and smoothing lengths.
    pub fn build(
        &mut self,
        grid: &CellGrid,
        x: &[DVec3],
        h: &[f64],
        wants_list: impl Fn(usize) -> bool + Sync,
    ) {
        let n = x.len();
        let chunks = n.div_ceil(LIST_CHUNK);
        self.chunks.resize_with(chunks, ListChunk::default);
        self.chunks
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNKS_PER_TASK)
            .for_each(|(c, chunk)| {
                chunk.start.clear();
                chunk.neighbours.clear();
                let lo = c * LIST_CHUNK;
                let hi = (lo + LIST_CHUNK).min(n);
                for k in lo..hi {
                    chunk.start.push(chunk.neighbours.len() as u32);
                    if !wants_list(k) {
                        continue;
                    }
                    let (xa, ha) = (x[k], h[k]);
                    grid.for_each_within(xa, |m| {
                        let s = ha + h[m];
                        if m != k && (x[m] - xa).length_squared() < s * s {
                            chunk.neighbours.push(m as u32);
                        }
                    });
                }
                chunk.start.push(chunk.neighbours.len() as u32);
            });
    }
}

/// Neighbours of every point within `radius(i, j)` (brute force, O(n^2)): the reference of
/// the grid search in tests.
pub fn brute_force_neighbours(
    points: &[DVec3],
    radius: impl Fn(usize, usize) -> f64,
) -> Vec<Vec<u32>> {
    (0..points.len())
        .map(|i| {
            (0..points.len())
                .filter(|&j| j != i && (points[i] - points[j]).length() < radius(i, j))
                .map(|j| j as u32)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic scatter of points with clusters and an outlier.
    fn points(n: usize, seed: u64) -> Vec<DVec3> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64) / ((1u64 << 53) as f64)
        };
        let mut p: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(next(), 0.5 * next(), 0.2 * next()))
            .collect();
        // A dense cluster and a far outlier.
        for q in p.iter_mut().take(n / 10) {
            *q = DVec3::new(0.3, 0.2, 0.1) + 0.01 * DVec3::new(next(), next(), next());
        }
        p[n - 1] = DVec3::new(40.0, -3.0, 7.0);
        p
    }

    /// Property: for many random point sets and radii, the grid finds exactly the brute
    /// force neighbour sets.
    #[test]
    fn grid_and_brute_force_agree() {
        for seed in 1..12u64 {
            let pts = points(400, seed);
            let h: Vec<f64> = (0..pts.len())
                .map(|i| 0.02 + 0.03 * ((i * 7919) % 13) as f64 / 13.0)
                .collect();
            let radius = |i: usize, j: usize| 2.0 * 0.5 * (h[i] + h[j]);
            let expected = brute_force_neighbours(&pts, radius);
            let support = 2.0 * h.iter().cloned().fold(0.0, f64::max);
            let grid = CellGrid::build(&pts, support);
            for &i in grid.order.iter() {
                let i = i as usize;
                let mut found = Vec::new();
                grid.for_each_within(pts[i], |m| {
                    let j = grid.order[m] as usize;
                    if j != i && (pts[i] - pts[j]).length() < radius(i, j) {
                        found.push(j as u32);
                    }
                });
                found.sort_unstable();
                assert_eq!(found, expected[i], "seed {seed} point {i}");
            }
        }
    }

    /// Property: the chunked neighbour lists over sorted positions are the brute-force sets.
    #[test]
    fn neighbour_lists_match_brute_force() {
        for seed in 20..26u64 {
            let pts = points(900, seed);
            let h: Vec<f64> = (0..pts.len())
                .map(|i| 0.015 + 0.02 * ((i * 31) % 7) as f64 / 7.0)
                .collect();
            let expected = brute_force_neighbours(&pts, |i, j| h[i] + h[j]);
            let support = 2.0 * h.iter().cloned().fold(0.0, f64::max);
            let grid = CellGrid::build(&pts, support);
            let xs: Vec<DVec3> = grid.order.iter().map(|&i| pts[i as usize]).collect();
            let hs: Vec<f64> = grid.order.iter().map(|&i| h[i as usize]).collect();
            let mut lists = NeighbourLists::default();
            lists.build(&grid, &xs, &hs, |_| true);
            for (k, &i) in grid.order.iter().enumerate() {
                let mut found: Vec<u32> = lists
                    .of(k)
                    .iter()
                    .map(|&m| grid.order[m as usize])
                    .collect();
                found.sort_unstable();
                assert_eq!(found, expected[i as usize], "seed {seed} point {i}");
            }
        }
    }

    /// The dense path (no outlier: a compact key space), and how tight the search is: on a
    /// lattice with the jet's 56 neighbours (h = 1.2 dx), the query visits fewer than 3
    /// candidates per neighbour (the 27 cells of one support visit 6.6).
    #[test]
    fn dense_grid_agrees_with_brute_force_and_visits_few_candidates() {
        let pts: Vec<DVec3> = points(900, 5).into_iter().take(899).collect();
        let h: Vec<f64> = (0..pts.len())
            .map(|i| 0.02 + 0.02 * ((i * 31) % 7) as f64 / 7.0)
            .collect();
        let expected = brute_force_neighbours(&pts, |i, j| h[i] + h[j]);
        let support = 2.0 * h.iter().cloned().fold(0.0, f64::max);
        let grid = CellGrid::build(&pts, support);
        assert!(grid.is_dense());
        for (i, p) in pts.iter().enumerate() {
            let mut found = Vec::new();
            grid.for_each_within(*p, |m| {
                let j = grid.order[m] as usize;
                if j != i && (*p - pts[j]).length() < h[i] + h[j] {
                    found.push(j as u32);
                }
            });
            found.sort_unstable();
            assert_eq!(found, expected[i], "point {i}");
        }

        let (n, dx) = (24, 1.0);
        let lattice: Vec<DVec3> = (0..n * n * n)
            .map(|i| DVec3::new((i % n) as f64, ((i / n) % n) as f64, (i / (n * n)) as f64) * dx)
            .collect();
        let support = 2.0 * 1.2 * dx;
        let grid = CellGrid::build(&lattice, support);
        let (mut candidates, mut neighbours) = (0usize, 0usize);
        let interior = |p: DVec3| p.min_element() > 3.0 && p.max_element() < (n - 4) as f64;
        for p in lattice.iter().filter(|p| interior(**p)) {
            grid.for_each_within(*p, |m| {
                candidates += 1;
                let d = (lattice[grid.order[m] as usize] - *p).length();
                if d > 0.0 && d < support {
                    neighbours += 1;
                }
            });
        }
        let per_neighbour = candidates as f64 / neighbours as f64;
        assert!(per_neighbour < 3.0, "{per_neighbour}");
    }

    #[test]
    fn cells_are_at_least_the_support_and_points_are_grouped() {
        let pts = points(1000, 99);
        let grid = CellGrid::build(&pts, 0.05);
        assert!(grid.cell_m >= 0.05 / CELLS_PER_SUPPORT);
        // Sorted by cell: the keys of the sorted points never decrease.
        let keys: Vec<u64> = grid
            .order
            .iter()
            .map(|&i| grid.key_of(pts[i as usize]))
            .collect();
        assert!(keys.windows(2).all(|w| w[0] <= w[1]));
        // Sparse: the far outlier does not fill the space between with cells.
        assert!(grid.cell_count() <= pts.len());
        for (c, w) in grid.cell_keys.windows(2).enumerate() {
            assert!(w[0] < w[1], "cell {c}");
        }
        let mut seen = grid.order.clone();
        seen.sort_unstable();
        assert!(seen.iter().enumerate().all(|(i, &j)| i as u32 == j));
    }
}
