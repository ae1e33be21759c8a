//! Contact surfaces of the FE bodies: their exterior quads (kept current by erosion in
//! [`crate::solid::erosion::ExteriorFaces`]), the closest point on a quad, and a broad phase on a
//! uniform grid. Plain functions and data, testable without a World.
//!
//! A quad is split into four triangles around its centroid (the centroid standing for the
//! mean of the four corners), so a warped face is still a closed, continuous surface and the
//! closest point has barycentric weights on the four corners that sum to one: the weights
//! that spread a contact force onto the face's nodes (momentum-conserving by construction).

use glam::DVec3;
use rayon::prelude::*;

/// One exterior face: four node slots (counter-clockwise seen from outside), its body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// Node slots of the corners.
    pub nodes: [u32; 4],
    /// Index of the body the face belongs to.
    pub body: u16,
}

/// The point of a face closest to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestPoint {
    /// The closest point (m).
    pub point: DVec3,
    /// Weights of the four corners (sum 1, all >= 0).
    pub weights: [f64; 4],
    /// Outward unit normal of the triangle the point lies on.
    pub normal: DVec3,
    /// Signed distance along `normal` (negative: behind the face, inside the body).
    pub gap: f64,
    /// Whether the query point projects inside the triangle (not onto an edge from outside).
    pub inside: bool,
}

/// Closest point on triangle `(a, b, c)` to `p` as barycentric weights (Ericson,
/// "Real-Time Collision Detection", 5.1.5), and whether the projection is interior.
pub fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> ([f64; 3], bool) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ([1.0, 0.0, 0.0], false);
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return ([0.0, 1.0, 0.0], false);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return ([1.0 - v, v, 0.0], false);
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return ([0.0, 0.0, 1.0], false);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return ([1.0 - w, 0.0, w], false);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return ([0.0, 1.0 - w, w], false);
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    ([1.0 - v - w, v, w], true)
}

/// Closest point of the quad `x` (corners counter-clockwise from outside) to `p`.
pub fn closest_on_quad(p: DVec3, x: [DVec3; 4]) -> ClosestPoint {
    let centre = quad_centre(&x);
    let mut best: Option<(f64, ClosestPoint)> = None;
    for t in 0..4 {
        let (i, j) = (t, (t + 1) % 4);
        let (w, inside) = closest_on_triangle(p, x[i], x[j], centre);
        let point = w[0] * x[i] + w[1] * x[j] + w[2] * centre;
        let normal = quad_triangle_normal(&x, centre, i, j);
        let d2 = (p - point).length_squared();
        if best.as_ref().is_none_or(|(b, _)| d2 < *b) {
            let mut weights = [0.25 * w[2]; 4];
            weights[i] += w[0];
            weights[j] += w[1];
            best = Some((
                d2,
                ClosestPoint {
                    point,
                    weights,
                    normal,
                    gap: (p - point).dot(normal),
                    inside,
                },
            ));
        }
    }
    best.expect("four triangles").1
}

/// Where on a quad's outer boundary a closest point lies: the features between faces, where
/// a face's own normal cannot say whether a point is outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BoundaryFeature {
    /// On the edge from corner `i` to the next corner `j` (counter-clockwise).
    Edge(usize, usize),
    /// On corner `i`.
    Corner(usize),
}

impl BoundaryFeature {
    /// The feature of a closest point from its corner weights: one corner weighted (a
    /// corner), two neighbouring corners (an edge), or `None` for a point on the face (the
    /// centroid spreads a quarter of its weight on every corner, so a point off the outer
    /// boundary weighs all four; [`closest_on_triangle`] returns exact zeros on the boundary).
    pub fn of(w: &[f64; 4]) -> Option<Self> {
        let mut set = (0..4).filter(|&i| w[i] != 0.0);
        match (set.next(), set.next(), set.next()) {
            (Some(i), None, _) => Some(Self::Corner(i)),
            (Some(0), Some(3), None) => Some(Self::Edge(3, 0)),
            (Some(i), Some(j), None) => Some(Self::Edge(i, j)),
            _ => None,
        }
    }

    /// The feature's pseudo-normal (Baerentzen and Aanaes 2005, IEEE TVCG 11(3)): for an
    /// edge the sum of the normals of the triangles on it, for a corner the normals of the
    /// triangles at it weighted by their angles there, over the `candidates` faces that hold
    /// it (`corners(face)`: its node slots and corner positions). For a closed surface the
    /// sign of `(p - c) . n` is the sign of the distance of `p` from its nearest point `c`,
    /// which neither face's own normal gives at a sharp edge. `nodes` are the node slots of
    /// the face the closest point lies on; the faces around the feature must be among the
    /// candidates (a broad phase with a margin of at least the point's distance holds them).
    pub fn pseudo_normal(
        self,
        nodes: [u32; 4],
        candidates: &[u32],
        corners: impl Fn(u32) -> ([u32; 4], [DVec3; 4]),
    ) -> DVec3 {
        let mut sum = DVec3::ZERO;
        for &g in candidates {
            let (ids, x) = corners(g);
            match self {
                Self::Edge(i, j) => {
                    let (a, b) = (nodes[i], nodes[j]);
                    for k in 0..4 {
                        let l = (k + 1) % 4;
                        if (ids[k], ids[l]) == (a, b) || (ids[k], ids[l]) == (b, a) {
                            sum += quad_triangle_normal(&x, quad_centre(&x), k, l);
                        }
                    }
                }
                Self::Corner(i) => {
                    let Some(k) = ids.iter().position(|&n| n == nodes[i]) else {
                        continue;
                    };
                    let centre = quad_centre(&x);
                    let (next, prev) = ((k + 1) % 4, (k + 3) % 4);
                    for (a, b, other) in [(k, next, next), (prev, k, prev)] {
                        let angle = (x[other] - x[k]).angle_between(centre - x[k]);
                        sum += angle * quad_triangle_normal(&x, centre, a, b);
                    }
                }
            }
        }
        sum
    }
}

/// The mean of a quad's corners, the apex of the triangles [`closest_on_quad`] splits it into.
fn quad_centre(x: &[DVec3; 4]) -> DVec3 {
    0.25 * (x[0] + x[1] + x[2] + x[3])
}

/// Unit normal of a quad's triangle from corner `i` to corner `j` and the quad's `centre`.
fn quad_triangle_normal(x: &[DVec3; 4], centre: DVec3, i: usize, j: usize) -> DVec3 {
    (x[j] - x[i]).cross(centre - x[i]).normalize_or_zero()
}

/// Centre and radius of a sphere around each face: a cheap lower bound on the distance
/// from a point, to skip faces farther than the nearest found so far.
pub fn bounding_spheres(faces: &[Face], x: &[DVec3]) -> Vec<(DVec3, f64)> {
    faces
        .iter()
        .map(|f| {
            let c = f.nodes.map(|n| x[n as usize]);
            let centre = 0.25 * (c[0] + c[1] + c[2] + c[3]);
            let r = c.iter().map(|p| (*p - centre).length()).fold(0.0, f64::max);
            (centre, r)
        })
        .collect()
}

/// Broad phase: faces binned on a uniform grid by their bounding boxes grown by a margin.
/// Queries return candidates in face order, so results do not depend on threads.
///
/// Rebuilt every step, so built flat, by a counting sort: a dense array of cells over the
/// grown boxes' bounding box gives each cell the range of its faces in one array (a hash
/// map of a vector of faces per cell cost 25 ms a step for the 33,000 faces of the
/// reference AWJ case).
#[derive(Clone, Debug, Default)]
pub struct FaceGrid {
    cell_m: f64,
    /// Cell coordinates of the array's first cell, and cells along each axis.
    origin: [i64; 3],
    dims: [i64; 3],
    /// The faces of cell c are `faces[start[c]..start[c + 1]]`, in face order.
    start: Vec<u32>,
    faces: Vec<u32>,
}

/// Most cells the dense array may have per binned (cell, face) pair, plus a few thousand:
/// beyond that (bodies flown far apart) the cells are made larger.
const CELLS_PER_ENTRY: i64 = 8;

/// `floor(v)` as an integer, without a libm call on the baseline x86-64 target.
#[inline]
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v { t - 1 } else { t }
}

impl FaceGrid {
    /// Bins `faces` (corner positions from `x` by slot), each box grown by `margin(face)`.
    pub fn build(faces: &[Face], x: &[DVec3], margin: impl Fn(usize) -> f64 + Sync) -> Self {
        let boxes: Vec<(DVec3, DVec3)> = faces
            .par_iter()
            .enumerate()
            .with_min_len(1024)
            .map(|(f, face)| {
                let (mut lo, mut hi) =
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
                for n in face.nodes {
                    lo = lo.min(x[n as usize]);
                    hi = hi.max(x[n as usize]);
                }
                let m = DVec3::splat(margin(f));
                (lo - m, hi + m)
            })
            .collect();
        if boxes.is_empty() {
            return Self::default();
        }
        // Cells as large as the median grown face: a query tests the faces of one cell, so
        // the few large faces of a graded mesh (binned into several cells each) must not set
        // the size for all (with the largest face's size the Hertz run spent 60% of its step
        // in contact).
        let mut extents: Vec<f64> = boxes
            .iter()
            .map(|(lo, hi)| (*hi - *lo).max_element())
            .collect();
        let mid = extents.len() / 2;
        let mut cell_m = extents
            .select_nth_unstable_by(mid, f64::total_cmp)
            .1
            .max(1e-12);
        let (lo, hi) = boxes.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), b| (lo.min(b.0), hi.max(b.1)),
        );
        // Each box's cell range at the chosen size, found once: the sizing test counts the
        // (cell, face) entries from the same ranges the binning then walks.
        let (origin, dims, ranges) = loop {
            let origin = [0, 1, 2].map(|a| floor_i64(lo[a] / cell_m));
            let dims = [0, 1, 2].map(|a| floor_i64(hi[a] / cell_m) - origin[a] + 1);
            let ranges: Vec<([i64; 3], [i64; 3])> = boxes
                .iter()
                .map(|(lo, hi)| {
                    (
                        [0, 1, 2].map(|a| floor_i64(lo[a] / cell_m)),
                        [0, 1, 2].map(|a| floor_i64(hi[a] / cell_m)),
                    )
                })
                .collect();
            let entries: i64 = ranges
                .iter()
                .map(|(a, b)| (0..3).map(|i| b[i] - a[i] + 1).product::<i64>())
                .sum();
            let cells = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
            if cells <= CELLS_PER_ENTRY * entries + 4096 {
                break (origin, dims, ranges);
            }
            cell_m *= 2.0;
        };
        let index = move |i: i64, j: i64, k: i64| {
            ((i - origin[0]) + dims[0] * ((j - origin[1]) + dims[1] * (k - origin[2]))) as usize
        };
        let cells_in = |&(a, b): &([i64; 3], [i64; 3])| {
            (a[2]..=b[2]).flat_map(move |k| {
                (a[1]..=b[1]).flat_map(move |j| (a[0]..=b[0]).map(move |i| index(i, j, k)))
            })
        };
        let cells = (dims[0] * dims[1] * dims[2]) as usize;
        let mut start = vec![0u32; cells + 1];
        for c in ranges.iter().flat_map(cells_in) {
            start[c + 1] += 1;
        }
        for c in 0..cells {
            start[c + 1] += start[c];
        }
        let mut cursor = start.clone();
        let mut binned = vec![0u32; start[cells] as usize];
        for (f, r) in ranges.iter().enumerate() {
            for c in cells_in(r) {
                binned[cursor[c] as usize] = f as u32;
                cursor[c] += 1;
            }
        }
        Self {
            cell_m,
            origin,
            dims,
            start,
            faces: binned,
        }
    }

    /// Faces whose grown box may contain `p`.
    pub fn candidates(&self, p: DVec3) -> &[u32] {
        if self.faces.is_empty() {
            return &[];
        }
        let c = [0, 1, 2].map(|a| floor_i64(p[a] / self.cell_m) - self.origin[a]);
        if (0..3).any(|a| c[a] < 0 || c[a] >= self.dims[a]) {
            return &[];
        }
        let i = (c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])) as usize;
        &self.faces[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_quad() -> [DVec3; 4] {
        // Counter-clockwise seen from +z: outward normal +z.
        [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ]
    }

    #[test]
    fn closest_point_of_a_flat_quad_and_its_weights() {
        let q = unit_quad();
        let c = closest_on_quad(DVec3::new(0.3, 0.6, -0.2), q);
        assert!((c.point - DVec3::new(0.3, 0.6, 0.0)).length() < 1e-14);
        assert!((c.gap + 0.2).abs() < 1e-14 && c.inside);
        assert!((c.normal - DVec3::Z).length() < 1e-14);
        let sum: f64 = c.weights.iter().sum();
        assert!((sum - 1.0).abs() < 1e-14 && c.weights.iter().all(|w| *w >= 0.0));
        // The weights reproduce the point (so forces spread with them keep their moment).
        let back: DVec3 = (0..4).map(|i| c.weights[i] * q[i]).sum();
        assert!((back - c.point).length() < 1e-14);
        // Off the edge: clamped to it, not inside.
        let e = closest_on_quad(DVec3::new(1.5, 0.5, 0.1), q);
        assert!((e.point - DVec3::new(1.0, 0.5, 0.0)).length() < 1e-14 && !e.inside);
    }

    #[test]
    fn grid_candidates_include_every_face_near_a_point() {
        let x: Vec<DVec3> = (0..11)
            .flat_map(|i| (0..11).map(move |j| DVec3::new(i as f64, j as f64, 0.0)))
            .collect();
        let faces: Vec<Face> = (0..10)
            .flat_map(|i| (0..10).map(move |j| (i, j)))
            .map(|(i, j)| Face {
                nodes: [
                    i * 11 + j,
                    (i + 1) * 11 + j,
                    (i + 1) * 11 + j + 1,
                    i * 11 + j + 1,
                ]
                .map(|n| n as u32),
                body: 0,
            })
            .collect();
        let grid = FaceGrid::build(&faces, &x, |_| 0.25);
        let p = DVec3::new(3.9, 5.1, 0.2);
        let cand = grid.candidates(p);
        for (f, face) in faces.iter().enumerate() {
            let c = closest_on_quad(p, face.nodes.map(|n| x[n as usize]));
            if (c.point - p).length() < 0.25 {
                assert!(cand.contains(&(f as u32)), "face {f} missing");
            }
        }
    }

    /// The unit cube as one hexahedron: its corners in the isoparametric order and its
    /// faces as the element's ([`crate::solid::hex8::FACES`], outward).
    fn unit_cube() -> (Vec<DVec3>, Vec<[u32; 4]>) {
        let x = [
            (0, 0, 0),
            (1, 0, 0),
            (1, 1, 0),
            (0, 1, 0),
            (0, 0, 1),
            (1, 0, 1),
            (1, 1, 1),
            (0, 1, 1),
        ]
        .map(|(a, b, c)| DVec3::new(a as f64, b as f64, c as f64))
        .to_vec();
        let faces = crate::solid::hex8::FACES
            .map(|f| f.map(|i| i as u32))
            .to_vec();
        (x, faces)
    }

    /// Beside a cube's edge and corner the nearest point lies on the edge or corner, and the
    /// pseudo-normal says the point is outside.
    #[test]
    fn the_pseudo_normal_tells_the_side_at_an_edge_and_a_corner() {
        let (x, faces) = unit_cube();
        let all: Vec<u32> = (0..faces.len() as u32).collect();
        let corners = |g: u32| {
            let f = faces[g as usize];
            (f, f.map(|n| x[n as usize]))
        };
        let nearest = |p: DVec3| {
            let mut best: Option<(f64, usize, ClosestPoint)> = None;
            for (g, f) in faces.iter().enumerate() {
                let c = closest_on_quad(p, f.map(|n| x[n as usize]));
                let d2 = (p - c.point).length_squared();
                if best.as_ref().is_none_or(|b| d2 < b.0) {
                    best = Some((d2, g, c));
                }
            }
            best.unwrap()
        };
        let side = |p: DVec3| {
            let (_, g, c) = nearest(p);
            let feature = BoundaryFeature::of(&c.weights);
            let n = feature.map(|f| f.pseudo_normal(faces[g], &all, corners));
            (feature, n.map(|n| (p - c.point).dot(n) > 0.0))
        };
        // Beside the edge x = 1, z = 1, and beside the corner (1, 1, 1).
        let (edge, outside) = side(DVec3::new(1.2, 0.5, 1.1));
        assert!(matches!(edge, Some(BoundaryFeature::Edge(..))) && outside == Some(true));
        let (corner, outside) = side(DVec3::new(1.3, 1.3, 1.05));
        assert!(matches!(corner, Some(BoundaryFeature::Corner(_))) && outside == Some(true));
        // On a face: no feature (the face's own normal decides).
        assert_eq!(side(DVec3::new(0.5, 0.5, 1.2)).0, None);
    }
}
