//! Hexahedral ball by the cube-to-sphere "O-grid": an inner cube of `n^3` cells and six
//! shell blocks of `n x n x m` cells that blend each inner-cube face into a patch of the
//! sphere. The sphere side of each block uses the equiangular gnomonic map (direction
//! `normalize(e_n + tan(pi u/4) e_u + tan(pi v/4) e_v)`), which spreads surface cells far
//! more evenly than normalising a uniform cube grid, and keeps the worst (cube-corner)
//! elements well shaped. With `n` even the planes through the centre along each axis are
//! mesh planes, so the ball can be cut into symmetric halves or quarters.

use std::f64::consts::FRAC_PI_4;

use glam::DVec3;

use super::HexMesh;

/// Ball of `radius` at `centre`, cells about `element_size` across at the surface.
/// `core_fraction` is the inner cube's half-width over the radius (0.4 is a good default).
pub fn sphere(centre: DVec3, radius: f64, element_size: f64, core_fraction: f64) -> HexMesh {
    // Cells per cube edge: the surface arc of one face is pi R / 2. Even, for symmetry.
    let n = ((std::f64::consts::FRAC_PI_2 * radius / element_size).round() as usize).max(2);
    let n = n + n % 2;
    let a = core_fraction * radius;
    // Shell layers: about as thick as the mean of the inner and surface cell sizes.
    let mean_cell = 0.5 * (2.0 * a / n as f64 + std::f64::consts::FRAC_PI_2 * radius / n as f64);
    let m = (((radius - a) / mean_cell).round() as usize).max(1);

    let mut mesh = HexMesh::default();
    let uniform: Vec<f64> = (0..=n)
        .map(|i| -a + 2.0 * a * i as f64 / n as f64)
        .collect();
    mesh.append(&HexMesh::tensor_grid(&uniform, &uniform, &uniform));

    // Each face: outward normal and an in-plane pair with e_u x e_v = e_n.
    let frames = [
        (DVec3::X, DVec3::Y, DVec3::Z),
        (DVec3::NEG_X, DVec3::Z, DVec3::Y),
        (DVec3::Y, DVec3::Z, DVec3::X),
        (DVec3::NEG_Y, DVec3::X, DVec3::Z),
        (DVec3::Z, DVec3::X, DVec3::Y),
        (DVec3::NEG_Z, DVec3::Y, DVec3::X),
    ];
    for (e_n, e_u, e_v) in frames {
        let mut block = HexMesh::default();
        for k in 0..=m {
            let t = k as f64 / m as f64;
            for j in 0..=n {
                for i in 0..=n {
                    let u = -1.0 + 2.0 * i as f64 / n as f64;
                    let v = -1.0 + 2.0 * j as f64 / n as f64;
                    let on_cube = a * (e_n + u * e_u + v * e_v);
                    let dir = (e_n + (FRAC_PI_4 * u).tan() * e_u + (FRAC_PI_4 * v).tan() * e_v)
                        .normalize();
                    block.nodes.push((1.0 - t) * on_cube + t * radius * dir);
                }
            }
        }
        super::push_block_cells(&mut block.elements, 0, [n, n, m]);
        mesh.append(&block);
    }
    mesh.merge_coincident_nodes(1e-9 * radius);
    mesh.fix_orientation();
    for p in mesh.nodes.iter_mut() {
        *p += centre;
    }
    mesh
}

/// Grades a ball mesh (centred at `centre`) toward the surface point in direction `pole`:
/// each node keeps its distance from the centre and its azimuth about the pole axis, and its
/// polar angle from the pole moves from `theta` to `theta (s + (1 - s) theta / pi)`. Cells
/// near the pole shrink tangentially by `s`, those at the far side grow by up to `2 - s`.
/// The map takes the ball onto itself, smoothly and one to one for `0 < s <= 1`, and keeps
/// every plane through the pole axis (so symmetry cuts still apply).
pub fn grade_toward(mesh: &mut HexMesh, centre: DVec3, pole: DVec3, s: f64) {
    let d = pole.normalize();
    for p in mesh.nodes.iter_mut() {
        let r = *p - centre;
        let len = r.length();
        if len == 0.0 {
            continue;
        }
        let u = r / len;
        let cos_t = u.dot(d).clamp(-1.0, 1.0);
        let perp = u - cos_t * d;
        let sin_t = perp.length();
        if sin_t < 1e-12 {
            continue;
        }
        let theta = cos_t.acos();
        let mapped = theta * (s + (1.0 - s) * theta / std::f64::consts::PI);
        let e = perp / sin_t;
        *p = centre + len * (mapped.cos() * d + mapped.sin() * e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn sphere_volume_converges_and_elements_are_valid() {
        let r = 1.0;
        let exact = 4.0 / 3.0 * PI * r * r * r;
        let coarse = sphere(DVec3::ZERO, r, 0.25, 0.4);
        let fine = sphere(DVec3::ZERO, r, 0.1, 0.4);
        let ec = (coarse.volume() - exact).abs() / exact;
        let ef = (fine.volume() - exact).abs() / exact;
        // Polyhedral approximation of a curved surface: error falls as h^2.
        assert!(ef < ec / 3.0, "{ec} {ef}");
        assert!(ef < 0.01, "{ef}");
        let q = fine.quality();
        assert!(q.min_jacobian_ratio > 0.3, "{q:?}");
        // A closed surface: every node on it lies on the sphere.
        for f in fine.exterior_faces() {
            for n in f {
                assert!((fine.nodes[n as usize].length() - r).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn even_cell_count_puts_nodes_on_the_symmetry_planes() {
        let m = sphere(DVec3::ZERO, 1.0, 0.3, 0.4);
        let on_plane = m.nodes.iter().filter(|p| p.x.abs() < 1e-12).count();
        assert!(on_plane > 0);
        let mut half = m.clone();
        half.retain_elements(|c| c.x > 0.0);
        assert!((half.volume() - m.volume() / 2.0).abs() < 1e-12);
    }

    #[test]
    fn grading_refines_the_pole_and_keeps_the_ball() {
        let mut m = sphere(DVec3::ZERO, 1.0, 0.15, 0.4);
        let before = m.volume();
        grade_toward(&mut m, DVec3::ZERO, DVec3::NEG_Y, 0.4);
        assert!(m.quality().min_jacobian_ratio > 0.2);
        assert!((m.volume() - before).abs() < 0.02 * before);
        // Surface edges near the pole are about 0.4 of those at the equator.
        let faces = m.exterior_faces();
        let edge = |f: &[u32; 4]| (m.nodes[f[0] as usize] - m.nodes[f[1] as usize]).length();
        let near: Vec<f64> = faces
            .iter()
            .filter(|f| m.nodes[f[0] as usize].y < -0.99)
            .map(edge)
            .collect();
        let equator: Vec<f64> = faces
            .iter()
            .filter(|f| m.nodes[f[0] as usize].y.abs() < 0.05)
            .map(edge)
            .collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let ratio = mean(&near) / mean(&equator);
        assert!(ratio > 0.3 && ratio < 0.55, "{ratio}");
    }
}
