//! Box with a refined zone that coarsens 2:1 in all three directions: nested blocks of
//! uniform cubes, each twice the size of the block it surrounds, joined by tied nodes
//! ([`TiedNode`]), then one last block that grows to the coarse size out to the boundary.
//!
//! A tensor grid ([`super::graded_box`]) carries the zone's fine spacing along each axis out
//! to the boundary: the reference plate had 532,800 elements for a 239,400-element zone
//! (the nested mesh: 271,684).
//! Here a cell away from the zone is coarse along all three axes at once.
//!
//! Layout along each axis, in units of the fine cell `h` (the "lattice", origin at the zone's
//! low end): block 0 is the zone, `[0, n0]`; block k (k >= 1) takes every other node of block
//! k-1 and extends it by `layers` (or `layers + 1`) cells of `2^k h` on each side where the box
//! goes on beyond the zone (an interior side); the last block does the same with cells growing
//! by `growth` from `2^K h` to `coarse` and ends on the boundary. A side where the zone
//! touches the boundary (the top face of a plate) is not extended. The counts are kept even
//! (a multiple of 4 across an axis extended on both sides, so that the zone's centre plane is
//! a node plane of every block and a symmetry cut there is exact), which rounds the zone to
//! whole fine cells of exactly `h` (to a multiple of `2^K` cells across an axis it spans).

use std::collections::HashMap;

use glam::DVec3;
use kerf_systems::solid::TiedNode;

use super::graded_box::grown_sizes;
use super::{CELL_CORNERS, HexMesh};

/// Keys of the last block's grown nodes, far from any lattice index (which are below 2^31).
const GROWN_KEY: i64 = 1 << 40;

/// One axis: the lattice, the uniform blocks' ranges and the last block's nodes.
#[derive(Debug)]
struct AxisPlan {
    /// Lattice origin (the zone's low end) and the fine cell (m).
    origin: f64,
    h: f64,
    /// Block k's range in lattice units, for the uniform blocks 0..K.
    ranges: Vec<(i64, i64)>,
    /// The last block's nodes: (key, coordinate), increasing.
    last: Vec<(i64, f64)>,
    /// Whether the box goes on beyond the zone below and above it.
    interior: (bool, bool),
}

impl AxisPlan {
    fn coordinate(&self, key: i64) -> f64 {
        if key.abs() < GROWN_KEY {
            return self.origin + key as f64 * self.h;
        }
        self.last
            .iter()
            .find(|(k, _)| *k == key)
            .map_or(f64::NAN, |&(_, x)| x)
    }

    /// The keys of block `b`'s nodes along this axis.
    fn keys(&self, b: usize) -> Vec<i64> {
        if b < self.ranges.len() {
            let (lo, hi) = self.ranges[b];
            let step = 1i64 << b;
            (0..=(hi - lo) / step).map(|j| lo + j * step).collect()
        } else {
            self.last.iter().map(|&(k, _)| k).collect()
        }
    }
}

/// How many uniform blocks (the zone included) fit inside `[lo, hi]` along every axis, at
/// most `max_blocks`: each block's extension must leave at least one of its own cells before
/// the boundary on every interior side.
fn uniform_blocks(
    axes: &[(f64, f64, f64, f64); 3],
    fine: f64,
    layers: i64,
    max_blocks: usize,
) -> usize {
    let mut blocks = 1;
    'grow: while blocks < max_blocks {
        let k = blocks as i32;
        for &(lo, hi, zlo, zhi) in axes {
            // The block's reach beyond the zone on each side, in the worst case of the
            // parity rule (one extra cell per level).
            let reach: f64 = (1..=k)
                .map(|j| (layers + 1) as f64 * fine * 2f64.powi(j))
                .sum();
            let room = 2f64.powi(k) * fine;
            let tol = 1e-9 * fine;
            if zlo - lo > tol && zlo - reach - room < lo - tol {
                break 'grow;
            }
            if hi - zhi > tol && zhi + reach + room > hi + tol {
                break 'grow;
            }
        }
        blocks += 1;
    }
    blocks
}

/// Plans one axis: the zone `[zlo, zhi]` in `[lo, hi]`, `blocks` uniform blocks.
#[allow(clippy::too_many_arguments)]
fn plan_axis(
    lo: f64,
    hi: f64,
    zlo: f64,
    zhi: f64,
    fine: f64,
    coarse: f64,
    growth: f64,
    layers: i64,
    blocks: usize,
) -> AxisPlan {
    let tol = 1e-9 * fine;
    let interior = (zlo - lo > tol, hi - zhi > tol);
    // The zone's cell count: a multiple of 4 (both sides extended), 2 (one side) or
    // 2^blocks (none: the zone spans the axis, its cells are then fitted to it).
    let multiple = match interior {
        (true, true) => 4,
        (true, false) | (false, true) => 2,
        (false, false) => 1i64 << blocks,
    };
    let mut n0 = (((zhi - zlo) / fine / multiple as f64).round() as i64).max(1) * multiple;
    if interior == (true, true) {
        // Rounded up, a centred zone must still fit inside the box.
        let room = 2.0 * (0.5 * (zlo + zhi) - lo).min(hi - 0.5 * (zlo + zhi)) / fine;
        let fits = ((room / multiple as f64 + 1e-9).floor() as i64).max(1) * multiple;
        n0 = n0.min(fits);
    }
    let (origin, h) = match interior {
        (true, true) => (0.5 * (zlo + zhi) - 0.5 * n0 as f64 * fine, fine),
        (true, false) => (hi - n0 as f64 * fine, fine),
        (false, true) => (lo, fine),
        (false, false) => (lo, (hi - lo) / n0 as f64),
    };
    let mut ranges = vec![(0i64, n0)];
    for k in 1..blocks {
        let (plo, phi) = ranges[k - 1];
        let step = 1i64 << k;
        let inner = (phi - plo) / step;
        // The layer count of each side, `layers` or one more, so that the next block can
        // take every other node (even count) and, extended on both sides, keeps the centre a
        // node plane (a multiple of 4).
        let t = match interior {
            (true, true) => {
                if (inner / 2 + layers) % 2 == 0 {
                    layers
                } else {
                    layers + 1
                }
            }
            (true, false) | (false, true) => {
                if (inner + layers) % 2 == 0 {
                    layers
                } else {
                    layers + 1
                }
            }
            (false, false) => 0,
        };
        let (tlo, thi) = (
            if interior.0 { t } else { 0 },
            if interior.1 { t } else { 0 },
        );
        ranges.push((plo - tlo * step, phi + thi * step));
    }
    // The last block: every other node of the last uniform block, then cells growing to
    // the boundary.
    let (plo, phi) = *ranges.last().expect("the zone");
    let step = 1i64 << blocks;
    let cell = step as f64 * h;
    let span = hi - lo;
    let mut last: Vec<(i64, f64)> = Vec::new();
    let below = grown_sizes(origin + plo as f64 * h - lo, cell, growth, coarse, span);
    let mut x = origin + plo as f64 * h;
    for (j, s) in below.iter().enumerate() {
        x -= s;
        let at = if j + 1 == below.len() { lo } else { x };
        last.push((-GROWN_KEY - j as i64, at));
    }
    last.reverse();
    for j in 0..=(phi - plo) / step {
        let key = plo + j * step;
        last.push((key, origin + key as f64 * h));
    }
    let above = grown_sizes(hi - (origin + phi as f64 * h), cell, growth, coarse, span);
    let mut x = origin + phi as f64 * h;
    for (j, s) in above.iter().enumerate() {
        x += s;
        let at = if j + 1 == above.len() { hi } else { x };
        last.push((GROWN_KEY + j as i64, at));
    }
    AxisPlan {
        origin,
        h,
        ranges,
        last,
        interior,
    }
}

/// Box `[min, max]` with cells of `fine` size in `zone` (`(zone_min, zone_max)`, rounded to
/// whole cells as the module says), coarsening 2:1 across `layers` cells per level (one at
/// least) while the cells stay within `coarse`, then growing by `growth` per cell to
/// `coarse`. Without room for one coarser level it is the zone's lattice grown to the
/// boundary.
pub fn nested_box(
    min: DVec3,
    max: DVec3,
    coarse: f64,
    zone: (DVec3, DVec3),
    fine: f64,
    growth: f64,
    layers: u32,
) -> HexMesh {
    let layers = layers.max(1) as i64;
    let (zmin, zmax) = (zone.0.max(min), zone.1.min(max));
    let axes: [(f64, f64, f64, f64); 3] =
        std::array::from_fn(|a| (min[a], max[a], zmin[a], zmax[a]));
    // Uniform blocks while a cell of the next level is no larger than `coarse`.
    let max_blocks = ((coarse / fine).log2() + 1e-9).floor().max(0.0) as usize;
    let blocks = uniform_blocks(&axes, fine, layers, max_blocks.max(1));
    let plan: [AxisPlan; 3] = std::array::from_fn(|a| {
        let (lo, hi, zlo, zhi) = axes[a];
        plan_axis(lo, hi, zlo, zhi, fine, coarse, growth, layers, blocks)
    });

    let mut mesh = HexMesh::default();
    let mut ids: HashMap<[i64; 3], u32> = HashMap::new();
    let mut node = |key: [i64; 3], mesh: &mut HexMesh| -> u32 {
        *ids.entry(key).or_insert_with(|| {
            mesh.nodes.push(DVec3::new(
                plan[0].coordinate(key[0]),
                plan[1].coordinate(key[1]),
                plan[2].coordinate(key[2]),
            ));
            mesh.nodes.len() as u32 - 1
        })
    };
    for b in 0..=blocks {
        let keys: [Vec<i64>; 3] = std::array::from_fn(|a| plan[a].keys(b));
        // The hole: block b-1's range on every axis.
        let inside_hole = |cell: [(i64, i64); 3]| {
            b > 0
                && (0..3).all(|a| {
                    let (lo, hi) = plan[a].ranges[b - 1];
                    cell[a].0 >= lo && cell[a].1 <= hi && cell[a].1.abs() < GROWN_KEY
                })
        };
        for k in keys[2].windows(2) {
            for j in keys[1].windows(2) {
                for i in keys[0].windows(2) {
                    if inside_hole([(i[0], i[1]), (j[0], j[1]), (k[0], k[1])]) {
                        continue;
                    }
                    let conn = CELL_CORNERS.map(|[a, b, c]| node([i[a], j[b], k[c]], &mut mesh));
                    mesh.elements.push(conn);
                }
            }
        }
    }

    // Ties: the nodes of block b-1 on an interior side of its boundary that are not nodes of
    // block b (odd along one axis: on a coarse edge; along two: at a coarse face's centre).
    for b in 1..=blocks {
        let step = 1i64 << (b - 1);
        let keys: [Vec<i64>; 3] = std::array::from_fn(|a| plan[a].keys(b - 1));
        for &k in &keys[2] {
            for &j in &keys[1] {
                for &i in &keys[0] {
                    let key = [i, j, k];
                    let on_interior_side = (0..3).any(|a| {
                        let (lo, hi) = plan[a].ranges[b - 1];
                        (key[a] == lo && plan[a].interior.0) || (key[a] == hi && plan[a].interior.1)
                    });
                    if !on_interior_side {
                        continue;
                    }
                    let odd: Vec<usize> = (0..3)
                        .filter(|&a| ((key[a] - plan[a].ranges[b - 1].0) / step) % 2 != 0)
                        .collect();
                    if odd.is_empty() {
                        continue;
                    }
                    let mut masters = [0u32; 4];
                    let count = 1usize << odd.len();
                    for (m, slot) in masters.iter_mut().enumerate().take(count) {
                        let mut at = key;
                        for (bit, &a) in odd.iter().enumerate() {
                            at[a] += if (m >> bit) & 1 == 0 { -step } else { step };
                        }
                        *slot = ids[&at];
                    }
                    let tie = TiedNode {
                        node: ids[&key],
                        masters,
                        count: count as u8,
                    };
                    // Exactly on the masters' mean, as the constraint will hold it.
                    mesh.nodes[tie.node as usize] = tie.mean_of(|m| mesh.nodes[m]);
                    mesh.ties.push(tie);
                }
            }
        }
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use kerf_systems::solid::hex8;

    fn plate() -> HexMesh {
        // The reference plate at 60 um: 4.5 x 1.25 x 3.5 mm, zone 2.5 x 0.5 x 1.5 mm.
        nested_box(
            DVec3::new(-2.25e-3, -1.25e-3, -1.75e-3),
            DVec3::new(2.25e-3, 0.0, 1.75e-3),
            0.75e-3,
            (
                DVec3::new(-1.25e-3, -0.5e-3, -0.75e-3),
                DVec3::new(1.25e-3, 0.0, 0.75e-3),
            ),
            60e-6,
            1.2,
            3,
        )
    }

    #[test]
    fn fills_the_box_with_rectangular_cells_that_coarsen_in_all_directions() {
        let m = plate();
        assert!((m.volume() - 4.5e-3 * 1.25e-3 * 3.5e-3).abs() < 1e-9 * m.volume());
        let q = m.quality();
        assert!((q.min_jacobian_ratio - 1.0).abs() < 1e-9);
        assert!(q.max_aspect_ratio < 2.5, "{}", q.max_aspect_ratio);
        // The zone's cells: 40 x 8 x 24 (41.7, 8.3 and 25 rounded to multiples of 4, 2 and 4).
        let fine = (0..m.elements.len())
            .filter(|&e| (hex8::volume(&m.corners(e)) - 60e-6f64.powi(3)).abs() < 1e-25)
            .count();
        assert_eq!(fine, 40 * 8 * 24);
        let graded = crate::mesh::graded_box(
            DVec3::new(-2.25e-3, -1.25e-3, -1.75e-3),
            DVec3::new(2.25e-3, 0.0, 1.75e-3),
            0.75e-3,
            Some((
                DVec3::new(-1.2e-3, -0.48e-3, -0.72e-3),
                DVec3::new(1.2e-3, 0.0, 0.72e-3),
                60e-6,
            )),
            1.2,
        );
        assert!(
            m.elements.len() * 10 < graded.elements.len() * 7,
            "{} against {}",
            m.elements.len(),
            graded.elements.len()
        );
    }

    #[test]
    fn tied_nodes_sit_on_their_masters_mean_and_masters_are_never_tied() {
        let m = plate();
        assert!(!m.ties.is_empty());
        let tied: std::collections::HashSet<u32> = m.ties.iter().map(|t| t.node).collect();
        for t in &m.ties {
            assert!(t.masters().iter().all(|n| !tied.contains(n)));
            let mean = t.mean_of(|n| m.nodes[n]);
            assert!((m.nodes[t.node as usize] - mean).length() < 1e-18);
            // The masters span an edge or a face of one coarse element.
            let spread = t
                .masters()
                .iter()
                .map(|&n| (m.nodes[n as usize] - mean).length())
                .fold(0.0, f64::max);
            assert!(spread > 0.0);
        }
    }

    /// The surface is the box's: its faces cover the box's area exactly once, and no face of
    /// a tied interface shows.
    #[test]
    fn the_exterior_is_the_box_and_nothing_inside() {
        let m = plate();
        let faces = m.exterior_faces();
        let area: f64 = faces
            .iter()
            .map(|f| {
                let p = f.map(|n| m.nodes[n as usize]);
                0.5 * (p[2] - p[0]).cross(p[3] - p[1]).length()
            })
            .sum();
        let (a, b, c) = (4.5e-3, 1.25e-3, 3.5e-3);
        let box_area = 2.0 * (a * b + b * c + a * c);
        assert!(
            (area - box_area).abs() < 1e-9 * box_area,
            "{area} vs {box_area}"
        );
        let tol = 1e-12;
        for f in &faces {
            let p = f.map(|n| m.nodes[n as usize]);
            let on_boundary = (0..3).any(|axis| {
                let lo = [-2.25e-3, -1.25e-3, -1.75e-3][axis];
                let hi = [2.25e-3, 0.0, 1.75e-3][axis];
                p.iter().all(|q| (q[axis] - lo).abs() < tol)
                    || p.iter().all(|q| (q[axis] - hi).abs() < tol)
            });
            assert!(on_boundary, "{p:?}");
        }
    }

    /// The zone's centre planes are node planes, so the quarter cut keeps every tie whole.
    #[test]
    fn a_cut_at_the_centre_keeps_every_tie() {
        let mut m = plate();
        let kept = |p: DVec3| p.x >= 0.0 && p.z >= 0.0;
        let ties = m
            .ties
            .iter()
            .filter(|t| kept(m.nodes[t.node as usize]))
            .count();
        crate::scene::spawn::cut_at_plane(&mut m, 0, 0.0, 1e-12).unwrap();
        crate::scene::spawn::cut_at_plane(&mut m, 2, 0.0, 1e-12).unwrap();
        assert_eq!(m.ties.len(), ties);
        let tied: std::collections::HashSet<u32> = m.ties.iter().map(|t| t.node).collect();
        for t in &m.ties {
            assert!(t.masters().iter().all(|n| !tied.contains(n)));
            assert!((m.nodes[t.node as usize] - t.mean_of(|n| m.nodes[n])).length() < 1e-18);
        }
    }
}
