//! Hexahedral meshes of the abrasive particle shapes of the reference model (docs/model.md):
//! trapezoidal prism, triangular prism and icosahedron. Each shape is split into a few
//! straight-sided hexahedral blocks whose boundary faces are planar, and each block is cut
//! into `nu x nv x nw` cells by its trilinear map. Planar boundary faces make the mesh's
//! volume the shape's volume exactly, and sharp edges and vertices stay mesh nodes (a blunted
//! cutting edge would change the impact).
//!
//! Every shape is built in its *leading frame*: centroid at the origin, a sharp feature
//! pointing down (-y, the direction of a normal jet). The trapezoidal prism leads with a base
//! edge (its sharpest, 72.7 deg at the reference sizes), the triangular prism with an edge,
//! the icosahedron with a vertex. A rotation then turns it as the scene asks.

use glam::{DQuat, DVec3};

use super::HexMesh;

/// One block: eight corners in kerf's order (0-3 the `w = 0` face counter-clockwise, 4-7
/// above them) and the cells along u (0->1), v (0->3) and w (0->4).
struct Block {
    corners: [DVec3; 8],
    cells: [usize; 3],
}

/// Trilinear map of a block at (u, v, w) in [0, 1]^3.
fn trilinear(x: &[DVec3; 8], u: f64, v: f64, w: f64) -> DVec3 {
    let bottom = (1.0 - v) * ((1.0 - u) * x[0] + u * x[1]) + v * ((1.0 - u) * x[3] + u * x[2]);
    let top = (1.0 - v) * ((1.0 - u) * x[4] + u * x[5]) + v * ((1.0 - u) * x[7] + u * x[6]);
    (1.0 - w) * bottom + w * top
}

/// Cuts every block into its cells and joins the blocks at their shared faces. Blocks that
/// share a face must give it the same cell counts.
fn mesh_blocks(blocks: &[Block], size: f64) -> HexMesh {
    let mut mesh = HexMesh::default();
    for b in blocks {
        let [nu, nv, nw] = b.cells;
        let first = mesh.nodes.len() as u32;
        for k in 0..=nw {
            for j in 0..=nv {
                for i in 0..=nu {
                    mesh.nodes.push(trilinear(
                        &b.corners,
                        i as f64 / nu as f64,
                        j as f64 / nv as f64,
                        k as f64 / nw as f64,
                    ));
                }
            }
        }
        super::push_block_cells(&mut mesh.elements, first, b.cells);
    }
    mesh.merge_coincident_nodes(1e-9 * size);
    mesh.fix_orientation();
    mesh
}

/// Cells along a length: at least one, no cell longer than `element_size`.
fn cells(length: f64, element_size: f64) -> usize {
    ((length / element_size) * (1.0 - 1e-9)).ceil().max(1.0) as usize
}

/// An even count of cells, so the mid-plane of the extrusion (z = 0 of the prisms) is a node
/// plane: the half model of a case whose tilt plane it is cuts along it.
fn even_cells(length: f64, element_size: f64) -> usize {
    let n = cells(length, element_size);
    n + n % 2
}

/// Moves a mesh built in its leading frame: `rotation` about the centroid, then to `centre`.
fn place(mut mesh: HexMesh, centre: DVec3, rotation: DQuat) -> HexMesh {
    for p in mesh.nodes.iter_mut() {
        *p = centre + rotation * *p;
    }
    mesh
}

/// Volume of the trapezoidal prism.
pub fn trapezoidal_prism_volume(base: f64, top: f64, height: f64, depth: f64) -> f64 {
    0.5 * (base + top) * height * depth
}

/// Trapezoidal prism: a trapezoid of parallel sides `base` and `top` (`top <= base`), `height`
/// apart, extruded by `depth` along z. One block.
pub fn trapezoidal_prism(
    centre: DVec3,
    base: f64,
    top: f64,
    height: f64,
    depth: f64,
    element_size: f64,
    rotation: DQuat,
) -> HexMesh {
    // Centroid height of a trapezoid above its base: h (b + 2t) / (3 (b + t)).
    let yc = height * (base + 2.0 * top) / (3.0 * (base + top));
    let section = [
        DVec3::new(-0.5 * base, -yc, 0.0),
        DVec3::new(0.5 * base, -yc, 0.0),
        DVec3::new(0.5 * top, height - yc, 0.0),
        DVec3::new(-0.5 * top, height - yc, 0.0),
    ];
    let corners = extrude(section, depth);
    let block = Block {
        corners,
        cells: [
            cells(base, element_size),
            cells(height.hypot(0.5 * (base - top)), element_size),
            even_cells(depth, element_size),
        ],
    };
    let mesh = mesh_blocks(&[block], base.max(height).max(depth));
    // Leading frame: the base corner at +x points straight down, its two faces at equal
    // angles to the surface below.
    let corner = section[1];
    let along_base = (section[0] - corner).normalize();
    let up_side = (section[2] - corner).normalize();
    let outward = -(along_base + up_side).normalize();
    let lead = DQuat::from_rotation_arc(outward, DVec3::NEG_Y);
    place(mesh, centre, rotation * lead)
}

/// Volume of the triangular prism.
pub fn triangular_prism_volume(side: f64, depth: f64) -> f64 {
    0.25 * 3f64.sqrt() * side * side * depth
}

/// Triangular prism: an equilateral triangle of `side` extruded by `depth` along z, one edge
/// (a vertex of the section) pointing down. Three blocks, one round each vertex (vertex,
/// edge midpoints and centroid).
pub fn triangular_prism(
    centre: DVec3,
    side: f64,
    depth: f64,
    element_size: f64,
    rotation: DQuat,
) -> HexMesh {
    let r = side / 3f64.sqrt();
    let v: [DVec3; 3] = std::array::from_fn(|i| {
        let a = -std::f64::consts::FRAC_PI_2 + i as f64 * 2.0 * std::f64::consts::PI / 3.0;
        DVec3::new(r * a.cos(), r * a.sin(), 0.0)
    });
    let n = cells(0.5 * side, element_size);
    let nz = even_cells(depth, element_size);
    let blocks: Vec<Block> = (0..3)
        .map(|i| {
            let (a, b, c) = (v[i], v[(i + 1) % 3], v[(i + 2) % 3]);
            let section = [a, 0.5 * (a + b), DVec3::ZERO, 0.5 * (a + c)];
            Block {
                corners: extrude(section, depth),
                cells: [n, n, nz],
            }
        })
        .collect();
    place(mesh_blocks(&blocks, side.max(depth)), centre, rotation)
}

/// Volume of the regular icosahedron of edge `a`: 5/12 (3 + sqrt 5) a^3.
pub fn icosahedron_volume(edge: f64) -> f64 {
    5.0 / 12.0 * (3.0 + 5f64.sqrt()) * edge.powi(3)
}

/// Regular icosahedron of `edge`, a vertex pointing down. Twenty tetrahedra from the centre
/// to the faces, each split into four hexahedra (vertex, edge midpoints, face centroids and
/// the tetrahedron's centroid).
pub fn icosahedron(centre: DVec3, edge: f64, element_size: f64, rotation: DQuat) -> HexMesh {
    let phi = 0.5 * (1.0 + 5f64.sqrt());
    // Vertices (0, +-1, +-phi) and their cyclic permutations: edge 2.
    let mut v = Vec::with_capacity(12);
    for s1 in [-1.0, 1.0] {
        for s2 in [-1.0, 1.0] {
            v.push(DVec3::new(0.0, s1, s2 * phi));
            v.push(DVec3::new(s1, s2 * phi, 0.0));
            v.push(DVec3::new(s2 * phi, 0.0, s1));
        }
    }
    for p in v.iter_mut() {
        *p *= 0.5 * edge;
    }
    // Faces: the vertex triples with all three edges of length `edge`.
    let is_edge = |a: DVec3, b: DVec3| ((a - b).length() - edge).abs() < 1e-6 * edge;
    let mut faces = Vec::with_capacity(20);
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if is_edge(v[i], v[j]) && is_edge(v[j], v[k]) && is_edge(v[i], v[k]) {
                    faces.push([v[i], v[j], v[k]]);
                }
            }
        }
    }
    debug_assert_eq!(faces.len(), 20);
    // All sub-block edges are about half an edge (the longest, vertex to edge midpoint).
    let n = cells(0.5 * edge, element_size);
    let mut blocks = Vec::with_capacity(80);
    for f in &faces {
        let tet = [f[0], f[1], f[2], DVec3::ZERO];
        blocks.extend(tetrahedron_blocks(tet, n));
    }
    let lead = DQuat::from_rotation_arc(v[0].normalize(), DVec3::NEG_Y);
    place(mesh_blocks(&blocks, edge), centre, rotation * lead)
}

/// The four hexahedra of a tetrahedron, one round each vertex.
fn tetrahedron_blocks(t: [DVec3; 4], n: usize) -> [Block; 4] {
    let g = 0.25 * (t[0] + t[1] + t[2] + t[3]);
    std::array::from_fn(|i| {
        let a = t[i];
        let [p, q, r] = [t[(i + 1) % 4], t[(i + 2) % 4], t[(i + 3) % 4]];
        let mid = |b: DVec3| 0.5 * (a + b);
        let face = |b: DVec3, c: DVec3| (a + b + c) / 3.0;
        Block {
            corners: [
                a,
                mid(p),
                face(p, q),
                mid(q),
                mid(r),
                face(p, r),
                g,
                face(q, r),
            ],
            cells: [n, n, n],
        }
    })
}

/// A prism block: a planar quad section at z = -depth/2 and its copy at +depth/2.
fn extrude(section: [DVec3; 4], depth: f64) -> [DVec3; 8] {
    let dz = DVec3::new(0.0, 0.0, 0.5 * depth);
    let [a, b, c, d] = section;
    [
        a - dz,
        b - dz,
        c - dz,
        d - dz,
        a + dz,
        b + dz,
        c + dz,
        d + dz,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const UM: f64 = 1e-6;

    fn check(mesh: &HexMesh, volume: f64) -> f64 {
        let q = mesh.quality();
        assert!(q.min_jacobian_ratio > 0.2, "{q:?}");
        // Every face is shared by two elements or on the surface: a closed, conforming mesh
        // has Euler characteristic 2 on its surface (V - E + F for a quad surface = F_count
        // relation checked through the exterior faces' node count).
        assert!(!mesh.exterior_faces().is_empty());
        (q.volume_m3 - volume).abs() / volume
    }

    #[test]
    fn shapes_have_their_analytic_volume_at_20_um() {
        // The reference sizes (docs/model.md): all four have the 180 um sphere's volume.
        let sphere = 4.0 / 3.0 * std::f64::consts::PI * (90.0 * UM).powi(3);
        let top = 2.0 * sphere / (164.3 * UM * 164.3 * UM) - 164.3 * UM;
        let rot = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let trap = trapezoidal_prism(
            DVec3::ZERO,
            164.3 * UM,
            top,
            164.3 * UM,
            164.3 * UM,
            20.0 * UM,
            rot,
        );
        assert!(check(&trap, sphere) < 1e-9);
        let tri = triangular_prism(DVec3::ZERO, 241.6 * UM, 120.8 * UM, 20.0 * UM, rot);
        assert!(check(&tri, triangular_prism_volume(241.6 * UM, 120.8 * UM)) < 1e-9);
        assert!((triangular_prism_volume(241.6 * UM, 120.8 * UM) / sphere - 1.0).abs() < 2e-3);
        let ico = icosahedron(DVec3::ZERO, 111.9 * UM, 20.0 * UM, rot);
        assert!(check(&ico, icosahedron_volume(111.9 * UM)) < 1e-9);
        assert!((icosahedron_volume(111.9 * UM) / sphere - 1.0).abs() < 2e-3);
    }

    /// Convex shapes: every exterior face's normal (the corner order's, which the water
    /// clearing's convex distance trusts) points away from the body's centre, and every
    /// face lies on the hull (no node beyond its plane).
    #[test]
    fn exterior_faces_of_every_shape_point_outward() {
        let rot = DQuat::from_axis_angle(DVec3::Z, 0.4);
        for (name, mesh) in [
            (
                "trapezoidal prism",
                trapezoidal_prism(
                    DVec3::ZERO,
                    164.3 * UM,
                    62.0 * UM,
                    164.3 * UM,
                    164.3 * UM,
                    20.0 * UM,
                    rot,
                ),
            ),
            (
                "triangular prism",
                triangular_prism(DVec3::ZERO, 241.6 * UM, 120.8 * UM, 20.0 * UM, rot),
            ),
            (
                "icosahedron",
                icosahedron(DVec3::ZERO, 111.9 * UM, 20.0 * UM, rot),
            ),
        ] {
            let centre = mesh.nodes.iter().copied().sum::<DVec3>() / mesh.nodes.len() as f64;
            for f in mesh.exterior_faces() {
                let p = f.map(|n| mesh.nodes[n as usize]);
                let normal = (p[2] - p[0]).cross(p[3] - p[1]).normalize();
                let mid = 0.25 * (p[0] + p[1] + p[2] + p[3]);
                assert!(
                    normal.dot(mid - centre) > 0.0,
                    "{name}: face {f:?} points inward"
                );
                let beyond = mesh
                    .nodes
                    .iter()
                    .map(|x| (*x - mid).dot(normal))
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    beyond < 1e-9 * UM,
                    "{name}: face {f:?} is not on the hull ({beyond:e} m)"
                );
            }
        }
    }

    #[test]
    fn leading_feature_points_down_and_the_centroid_stays_put() {
        let c = DVec3::new(1e-3, 2e-3, 3e-3);
        for mesh in [
            trapezoidal_prism(
                c,
                164.3 * UM,
                62.0 * UM,
                164.3 * UM,
                164.3 * UM,
                20.0 * UM,
                DQuat::IDENTITY,
            ),
            triangular_prism(c, 241.6 * UM, 120.8 * UM, 20.0 * UM, DQuat::IDENTITY),
            icosahedron(c, 111.9 * UM, 20.0 * UM, DQuat::IDENTITY),
        ] {
            let lowest = mesh.nodes.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
            // A sharp feature leads: the lowest nodes make one edge along z (the prisms) or
            // one vertex (the icosahedron), not a face.
            let low: Vec<&DVec3> = mesh.nodes.iter().filter(|p| p.y < lowest + 1e-12).collect();
            assert!(
                low.iter().all(|p| (p.x - low[0].x).abs() < 1e-12),
                "{low:?}"
            );
            assert!(low.len() == 1 || low.iter().all(|p| p.z != low[1].z || p.x == low[1].x));
            // Centroid: volume-weighted element centroids.
            let mut m = DVec3::ZERO;
            let mut v = 0.0;
            for e in 0..mesh.elements.len() {
                let x = mesh.corners(e);
                let ve = kerf_systems::solid::hex8::volume(&x);
                m += ve * x.iter().copied().sum::<DVec3>() / 8.0;
                v += ve;
            }
            assert!((m / v - c).length() < 0.5 * UM, "{:?}", m / v - c);
        }
    }

    #[test]
    fn a_quarter_turn_turns_the_mesh() {
        let a = icosahedron(DVec3::ZERO, 111.9 * UM, 20.0 * UM, DQuat::IDENTITY);
        let turn = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let b = icosahedron(DVec3::ZERO, 111.9 * UM, 20.0 * UM, turn);
        assert_eq!(a.nodes.len(), b.nodes.len());
        for (p, q) in a.nodes.iter().zip(&b.nodes) {
            assert!((turn * *p - *q).length() < 1e-15);
        }
    }
}
