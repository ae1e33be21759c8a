//! Hexahedral meshes: the [`HexMesh`] container, its quality measures and exterior faces,
//! and the generators (graded box, sphere, cylinder, polyhedra); and the particle lattices that fill SPH bodies.

mod cylinder;
mod graded_box;
mod lattice;
mod nested_box;
mod polyhedron;
mod sphere;

pub use cylinder::{CylinderCells, cylinder, section_cells, section_nodes};
pub use graded_box::{graded_axis, graded_box};
pub use lattice::{ParticleLattice, box_lattice, cylinder_lattice};
pub use nested_box::nested_box;
pub use polyhedron::{
    icosahedron, icosahedron_volume, trapezoidal_prism, trapezoidal_prism_volume, triangular_prism,
    triangular_prism_volume,
};
pub use sphere::{grade_toward, sphere};

use std::collections::HashMap;

use glam::DVec3;
use kerf_systems::solid::{TiedFaces, TiedNode, hex8};

/// Nodes within this height of the lowest count as tied for lowest (m): round-off of the
/// mesh generators, far below any element size.
const LOWEST_TIE_M: f64 = 1e-12;

/// The point of a body that leads it downward: at the lowest node height, at the centroid
/// (in x and z) of the nodes tied for lowest. A sharp edge along z leads the prisms; taking
/// the first of its nodes in mesh order (an end of the edge) put the predicted impact point,
/// and the plate centred on it, half the prism's depth off its mirror plane z = 0, so the
/// half model's plate was no longer cut along element faces. For one lowest node (the
/// sphere, the icosahedron's vertex) it is that node.
pub fn leading_point(nodes: &[DVec3]) -> DVec3 {
    let y = nodes.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    let tied: Vec<DVec3> = nodes
        .iter()
        .copied()
        .filter(|p| p.y <= y + LOWEST_TIE_M)
        .collect();
    if tied.is_empty() {
        return DVec3::ZERO;
    }
    let mean = tied.iter().copied().sum::<DVec3>() / tied.len() as f64;
    DVec3::new(mean.x, y, mean.z)
}

/// A hexahedral mesh: node positions and 8-node elements in kerf's corner order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HexMesh {
    /// Node positions (m).
    pub nodes: Vec<DVec3>,
    /// Element corners as node indices, in the [`Hex8`](kerf_systems::components::Hex8) order.
    pub elements: Vec<[u32; 8]>,
    /// Nodes tied to coarser faces where the mesh coarsens 2:1 ([`nested_box`]); empty for
    /// a conforming mesh.
    pub ties: Vec<TiedNode>,
}

/// Element quality summary of a mesh (what `kerf check` prints).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MeshQuality {
    /// Smallest corner-Jacobian ratio (1 = parallelepiped; <= 0 = inverted corner).
    pub min_jacobian_ratio: f64,
    pub(crate) mean_jacobian_ratio: f64,
    /// The element with the smallest ratio.
    pub worst_element: usize,
    /// Largest ratio of longest to shortest edge within one element.
    pub max_aspect_ratio: f64,
    pub(crate) min_edge_m: f64,
    pub(crate) max_edge_m: f64,
    pub(crate) volume_m3: f64,
}

/// The 12 edges of a hexahedron by local node index.
const EDGES: [[usize; 2]; 12] = [
    [0, 1],
    [1, 2],
    [2, 3],
    [3, 0],
    [4, 5],
    [5, 6],
    [6, 7],
    [7, 4],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

impl HexMesh {
    /// The corner positions of `element`.
    pub fn corners(&self, element: usize) -> [DVec3; 8] {
        self.elements[element].map(|n| self.nodes[n as usize])
    }

    /// Scales the mesh about `centre` so its volume is `volume` (shapes unchanged).
    pub fn scale_to_volume(&mut self, centre: DVec3, volume: f64) {
        let s = (volume / self.volume()).cbrt();
        for p in self.nodes.iter_mut() {
            *p = centre + s * (*p - centre);
        }
    }

    pub(crate) fn volume(&self) -> f64 {
        (0..self.elements.len())
            .map(|e| hex8::volume(&self.corners(e)))
            .sum()
    }

    pub(crate) fn quality(&self) -> MeshQuality {
        let mut q = MeshQuality {
            min_jacobian_ratio: f64::INFINITY,
            mean_jacobian_ratio: 0.0,
            worst_element: 0,
            max_aspect_ratio: 0.0,
            min_edge_m: f64::INFINITY,
            max_edge_m: 0.0,
            volume_m3: 0.0,
        };
        for e in 0..self.elements.len() {
            let x = self.corners(e);
            let r = hex8::jacobian_ratio(&x);
            q.mean_jacobian_ratio += r;
            if r < q.min_jacobian_ratio {
                q.min_jacobian_ratio = r;
                q.worst_element = e;
            }
            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
            for [a, b] in EDGES {
                let l = (x[a] - x[b]).length();
                lo = lo.min(l);
                hi = hi.max(l);
            }
            q.min_edge_m = q.min_edge_m.min(lo);
            q.max_edge_m = q.max_edge_m.max(hi);
            q.max_aspect_ratio = q.max_aspect_ratio.max(hi / lo);
            q.volume_m3 += hex8::volume(&x);
        }
        if !self.elements.is_empty() {
            q.mean_jacobian_ratio /= self.elements.len() as f64;
        }
        q
    }

    /// Faces that belong to exactly one element and not to a tied interface, oriented with
    /// outward normals, sorted.
    /// A face is interior when another element around its lowest-numbered node holds all
    /// four of its nodes; going through the node-to-element incidence keeps the memory at
    /// one index per element corner, where a map of all faces would take several times the
    /// mesh.
    pub fn exterior_faces(&self) -> Vec<[u32; 4]> {
        let mut offsets = vec![0u32; self.nodes.len() + 1];
        for conn in &self.elements {
            for &n in conn {
                offsets[n as usize + 1] += 1;
            }
        }
        for i in 0..self.nodes.len() {
            offsets[i + 1] += offsets[i];
        }
        let mut cursor = offsets.clone();
        let mut around = vec![0u32; self.elements.len() * 8];
        for (e, conn) in self.elements.iter().enumerate() {
            for &n in conn {
                around[cursor[n as usize] as usize] = e as u32;
                cursor[n as usize] += 1;
            }
        }
        let tied = TiedFaces::new(&self.ties);
        let mut faces = Vec::new();
        for (e, conn) in self.elements.iter().enumerate() {
            for f in hex8::FACES {
                let face = f.map(|i| conn[i]);
                let lowest = *face.iter().min().expect("four nodes");
                let range =
                    offsets[lowest as usize] as usize..offsets[lowest as usize + 1] as usize;
                let shared = around[range].iter().any(|&other| {
                    other as usize != e
                        && face
                            .iter()
                            .all(|n| self.elements[other as usize].contains(n))
                });
                if !shared && !tied.hides(face) {
                    faces.push(face);
                }
            }
        }
        faces.sort_unstable();
        faces
    }

    /// Reorders corners of elements with negative volume into their mirror order, so every
    /// element has a positive Jacobian.
    pub fn fix_orientation(&mut self) {
        for e in 0..self.elements.len() {
            if hex8::volume(&self.corners(e)) < 0.0 {
                let c = self.elements[e];
                self.elements[e] = [c[0], c[3], c[2], c[1], c[4], c[7], c[6], c[5]];
            }
        }
    }

    /// Merges nodes closer than `tolerance` (keeps the first), renumbering elements.
    pub fn merge_coincident_nodes(&mut self, tolerance: f64) {
        let cell = |p: DVec3| -> [i64; 3] {
            [
                (p.x / tolerance).floor() as i64,
                (p.y / tolerance).floor() as i64,
                (p.z / tolerance).floor() as i64,
            ]
        };
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let mut remap = vec![0u32; self.nodes.len()];
        let mut kept: Vec<DVec3> = Vec::with_capacity(self.nodes.len());
        for (i, &p) in self.nodes.iter().enumerate() {
            let c = cell(p);
            let mut found = None;
            'search: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                            for &k in list {
                                if (kept[k as usize] - p).length() <= tolerance {
                                    found = Some(k);
                                    break 'search;
                                }
                            }
                        }
                    }
                }
            }
            remap[i] = match found {
                Some(k) => k,
                None => {
                    let k = kept.len() as u32;
                    kept.push(p);
                    grid.entry(c).or_default().push(k);
                    k
                }
            };
        }
        self.nodes = kept;
        for conn in self.elements.iter_mut() {
            *conn = conn.map(|n| remap[n as usize]);
        }
        for t in self.ties.iter_mut() {
            *t = t
                .remapped(|n| Some(remap[n as usize]))
                .expect("every node maps");
        }
    }

    /// Keeps the elements for which `keep(centroid)` holds and drops unused nodes.
    pub fn retain_elements(&mut self, keep: impl Fn(DVec3) -> bool) {
        self.elements.retain(|conn| {
            let c = conn.iter().map(|&n| self.nodes[n as usize]).sum::<DVec3>() / 8.0;
            keep(c)
        });
        let mut used = vec![u32::MAX; self.nodes.len()];
        let mut nodes = Vec::new();
        for conn in self.elements.iter_mut() {
            for n in conn.iter_mut() {
                if used[*n as usize] == u32::MAX {
                    used[*n as usize] = nodes.len() as u32;
                    nodes.push(self.nodes[*n as usize]);
                }
                *n = used[*n as usize];
            }
        }
        self.nodes = nodes;
        // A tie whose node is gone goes with it; one whose master is gone (a cut through a
        // coarse face) cannot be kept: its node is then a free corner of the fine side.
        self.ties = self
            .ties
            .iter()
            .filter_map(|t| t.remapped(|n| Some(used[n as usize]).filter(|&k| k != u32::MAX)))
            .collect();
    }

    /// Appends another mesh's nodes, elements and ties (no merging).
    pub fn append(&mut self, other: &HexMesh) {
        let base = self.nodes.len() as u32;
        self.nodes.extend_from_slice(&other.nodes);
        self.elements
            .extend(other.elements.iter().map(|c| c.map(|n| n + base)));
        self.ties.extend(other.ties.iter().map(|t| t.shifted(base)));
    }

    /// Structured mesh of the tensor grid `xs x ys x zs` (coordinates along each axis).
    pub fn tensor_grid(xs: &[f64], ys: &[f64], zs: &[f64]) -> Self {
        let (nx, ny, nz) = (xs.len(), ys.len(), zs.len());
        let mut nodes = Vec::with_capacity(nx * ny * nz);
        for &z in zs {
            for &y in ys {
                for &x in xs {
                    nodes.push(DVec3::new(x, y, z));
                }
            }
        }
        let mut elements = Vec::with_capacity((nx - 1) * (ny - 1) * (nz - 1));
        push_block_cells(&mut elements, 0, [nx - 1, ny - 1, nz - 1]);
        Self {
            nodes,
            elements,
            ties: Vec::new(),
        }
    }
}

/// The corners of a structured cell as offsets (i, j, k) from its lowest corner, in kerf's
/// corner order ([`Hex8`](kerf_systems::components::Hex8)): the bottom face counter-clockwise
/// seen from above (+k), then the top face.
pub(crate) const CELL_CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// Appends the cells of a structured block of `cells` (along i, j, k) whose nodes are
/// numbered `first + i + (ni + 1) (j + (nj + 1) k)`, in kerf's corner order.
pub(crate) fn push_block_cells(elements: &mut Vec<[u32; 8]>, first: u32, cells: [usize; 3]) {
    let [ni, nj, nk] = cells;
    let id = |i: usize, j: usize, k: usize| first + (i + (ni + 1) * (j + (nj + 1) * k)) as u32;
    for k in 0..nk {
        for j in 0..nj {
            for i in 0..ni {
                elements.push(CELL_CORNERS.map(|[a, b, c]| id(i + a, j + b, k + c)));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_cube_grid_has_the_right_faces_and_quality() {
        let axis = [0.0, 0.5, 1.0];
        let m = HexMesh::tensor_grid(&axis, &axis, &axis);
        assert_eq!(m.elements.len(), 8);
        assert_eq!(m.exterior_faces().len(), 24);
        let q = m.quality();
        assert!((q.volume_m3 - 1.0).abs() < 1e-14);
        assert!((q.min_jacobian_ratio - 1.0).abs() < 1e-14);
        assert!((q.max_aspect_ratio - 1.0).abs() < 1e-14);
    }

    #[test]
    fn exterior_faces_point_outward() {
        let axis = [0.0, 1.0];
        let m = HexMesh::tensor_grid(&axis, &axis, &axis);
        let centre = DVec3::splat(0.5);
        for f in m.exterior_faces() {
            let p = f.map(|n| m.nodes[n as usize]);
            let normal = (p[2] - p[0]).cross(p[3] - p[1]);
            let mid = (p[0] + p[1] + p[2] + p[3]) / 4.0;
            assert!(normal.dot(mid - centre) > 0.0);
        }
    }

    #[test]
    fn merging_joins_two_touching_blocks() {
        let a = HexMesh::tensor_grid(&[0.0, 1.0], &[0.0, 1.0], &[0.0, 1.0]);
        let b = HexMesh::tensor_grid(&[1.0, 2.0], &[0.0, 1.0], &[0.0, 1.0]);
        let mut m = a.clone();
        m.append(&b);
        m.merge_coincident_nodes(1e-9);
        assert_eq!(m.nodes.len(), 12);
        assert_eq!(m.exterior_faces().len(), 10);
    }
}
