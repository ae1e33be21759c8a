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
/// `core_rounding` in [0, 1) blends the inner cube toward a ball of its half-width: 0 keeps
/// the cube, whose corners reach `sqrt(3)` times its half-width from the centre and squeeze
/// the shell cells beside them (the smallest cells, which set an explicit run's time step);
/// a rounded core lets a larger core keep those cells open.
pub fn sphere(
    centre: DVec3,
    radius: f64,
    element_size: f64,
    core_fraction: f64,
    core_rounding: f64,
) -> HexMesh {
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
    let mut core = HexMesh::tensor_grid(&uniform, &uniform, &uniform);
    if core_rounding > 0.0 {
        for p in core.nodes.iter_mut() {
            *p = a * rounded(*p / a, core_rounding);
        }
    }
    mesh.append(&core);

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
                    let on_core = a * rounded(e_n + u * e_u + v * e_v, core_rounding);
                    let dir = equiangular_direction(e_n, u * e_u, v * e_v);
                    block.nodes.push((1.0 - t) * on_core + t * radius * dir);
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

/// The direction of the ball's surface point that the point `e_n + u + v` of a cube face
/// maps to (`e_n` the face's outward normal, `u` and `v` its in-face offsets, each along one
/// axis): the equiangular gnomonic map, each in-face coordinate `w` through `tan(pi w / 4)`.
fn equiangular_direction(e_n: DVec3, u: DVec3, v: DVec3) -> DVec3 {
    // Component-wise: u and v have one non-zero component each (their axes differ).
    let t = |w: DVec3| DVec3::new(w.x, w.y, w.z).map(|c| (FRAC_PI_4 * c).tan());
    // (The C1 Hertz figures moved from +4.25% to +57% peak force when the in-face
    // coordinate +-1 was taken as exactly 1 instead of tan(pi / 4), one ulp below: that
    // case's peak is sensitive to the last bit of the pole's neighbours. Kept as it was.)
    (e_n + t(u) + t(v)).normalize()
}

/// A point `q` of the cube `[-1, 1]^3` moved a fraction `rounding` of the way from the
/// cube's shell through it (half-width `s = max |q_i|`) to the ball of radius `s` along the
/// equiangular direction: nested cube shells become nested rounded cubes, so the map is one
/// to one, and on the cube's surface it agrees with the shell blocks' inner layer.
fn rounded(q: DVec3, rounding: f64) -> DVec3 {
    let s = q.abs().max_element();
    if rounding == 0.0 || s == 0.0 {
        return q;
    }
    // The face of the shell that q lies on: the axis of its largest component.
    let q = q / s;
    let axis = (0..3)
        .max_by(|&i, &j| q[i].abs().total_cmp(&q[j].abs()).then(j.cmp(&i)))
        .unwrap();
    let mut e_n = DVec3::ZERO;
    e_n[axis] = q[axis].signum();
    let (mut u, mut v) = (DVec3::ZERO, DVec3::ZERO);
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    u[i] = q[i];
    v[j] = q[j];
    s * ((1.0 - rounding) * q + rounding * equiangular_direction(e_n, u, v))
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
        let coarse = sphere(DVec3::ZERO, r, 0.25, 0.4, 0.0);
        let fine = sphere(DVec3::ZERO, r, 0.1, 0.4, 0.0);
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
    fn a_rounded_core_opens_the_smallest_cells_and_keeps_the_ball() {
        // The AWJ particle: 180 um ball at 20 um.
        let (r, h) = (90e-6, 20e-6);
        let cube = sphere(DVec3::ZERO, r, h, 0.4, 0.0);
        let round = sphere(DVec3::ZERO, r, h, 0.6, 0.6);
        let (qc, qr) = (cube.quality(), round.quality());
        // The shortest edge bounds the stable step: the rounded core's is about 1.4 times
        // longer (10.0 against 7.0 um in `kerf check`, whose stable step is 1.7 times).
        assert!(qr.min_edge_m > 1.25 * qc.min_edge_m, "{qc:?} {qr:?}");
        assert!(qr.min_jacobian_ratio > 0.25, "{qr:?}");
        // Same surface cells, so the same polyhedral volume deficit (within 0.2%).
        let exact = 4.0 / 3.0 * PI * r * r * r;
        assert!((round.volume() - cube.volume()).abs() < 2e-3 * exact);
        for f in round.exterior_faces() {
            for n in f {
                assert!((round.nodes[n as usize].length() - r).abs() < 1e-12 * r / 1e-6);
            }
        }
        let mut half = round.clone();
        half.retain_elements(|c| c.x > 0.0);
        assert!((half.volume() - round.volume() / 2.0).abs() < 1e-9 * exact);
    }

    #[test]
    fn even_cell_count_puts_nodes_on_the_symmetry_planes() {
        let m = sphere(DVec3::ZERO, 1.0, 0.3, 0.4, 0.0);
        let on_plane = m.nodes.iter().filter(|p| p.x.abs() < 1e-12).count();
        assert!(on_plane > 0);
        let mut half = m.clone();
        half.retain_elements(|c| c.x > 0.0);
        assert!((half.volume() - m.volume() / 2.0).abs() < 1e-12);
    }

    #[test]
    fn grading_refines_the_pole_and_keeps_the_ball() {
        let mut m = sphere(DVec3::ZERO, 1.0, 0.15, 0.4, 0.0);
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
