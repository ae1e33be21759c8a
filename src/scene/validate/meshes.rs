//! Meshes and regions: sizes, element counts, cylinders and symmetry axes.

use super::*;

pub(super) fn check_region(c: &mut Checker, p: FieldPath, region: &Region) {
    if let Region::Box { min, max } = *region {
        c.finite3(p.field("min"), "region min", min);
        c.finite3(p.field("max"), "region max", max);
        if components(min)
            .iter()
            .zip(components(max))
            .any(|(a, b)| *a > b)
        {
            c.fail(
                p.field("max"),
                format!("region max {max:?} is below its min {min:?}"),
            );
        }
    }
}

/// Element size against the shape's size (the cell count) and the rotation of the prism
/// and polyhedron meshes.
pub(super) fn check_particle_mesh(
    c: &mut Checker,
    p: &FieldPath,
    element_size: f64,
    size: f64,
    rotation: &Option<crate::scene::schema::Rotation>,
) {
    if element_size > 0.0
        && size > 0.0
        && (size / element_size).powi(3) > MAX_ELEMENTS_PER_BODY / 80.0
    {
        c.fail(
            p.field("element_size"),
            format!("element size {element_size} is too small for a body {size} m across (over {MAX_ELEMENTS_PER_BODY:.0e} elements)"),
        );
    }
    if let Some(r) = rotation {
        let a = components(r.axis);
        if !(a.iter().map(|v| v * v).sum::<f64>() > 0.0 && a.iter().all(|v| v.is_finite())) {
            c.fail(
                p.field("rotation").field("axis"),
                "rotation axis must be a finite non-zero vector",
            );
        }
        if !r.angle_deg.is_finite() {
            c.fail(
                p.field("rotation").field("angle_deg"),
                "rotation angle must be finite",
            );
        }
    }
}

pub(super) fn check_mesh(c: &mut Checker, p: FieldPath, mesh: &Mesh) {
    match mesh {
        Mesh::Cylinder { .. } => check_cylinder(c, &p, mesh),
        Mesh::Box {
            min,
            max,
            element_size,
            refined,
            growth_ratio,
            coarsening,
        } => {
            c.finite3(p.field("min"), "box min", *min);
            if let crate::scene::schema::Coarsening::Nested { layers } = coarsening {
                if refined.is_none() {
                    c.fail(
                        p.field("coarsening"),
                        format!(
                            "Nested(layers: {layers}) coarsens away from a refined zone: give `refined`, or leave `coarsening` out"
                        ),
                    );
                } else if *layers == 0 {
                    c.fail(
                        p.field("coarsening").field("layers"),
                        "Nested needs at least 1 layer of cells per level".to_string(),
                    );
                }
            }
            c.finite3(p.field("max"), "box max", *max);
            let (lo, hi) = (components(*min), components(*max));
            if lo.iter().zip(hi).any(|(a, b)| *a >= b) {
                c.fail(
                    p.field("max"),
                    format!("box max {max:?} must exceed min {min:?} on every axis"),
                );
                return;
            }
            c.positive(p.field("element_size"), "element size (m)", *element_size);
            check_growth_ratio(c, &p, *growth_ratio);
            let mut fine = *element_size;
            if let Some(z) = refined {
                let zp = p.field("refined");
                check_refined_size(c, &zp, z.element_size);
                fine = z.element_size;
                if z.element_size > *element_size {
                    c.fail(
                        zp.field("element_size"),
                        format!(
                            "refined element size {} is larger than the block's {}",
                            z.element_size, element_size
                        ),
                    );
                }
                let (zlo, zhi) = (components(z.min), components(z.max));
                let tol = 1e-9 * lo.iter().zip(hi).map(|(a, b)| b - a).fold(0.0, f64::max);
                let outside = (0..3)
                    .any(|a| zlo[a] < lo[a] - tol || zhi[a] > hi[a] + tol || zlo[a] >= zhi[a]);
                if outside {
                    c.fail(
                        zp.clone(),
                        format!(
                            "refined zone {:?}..{:?} must be a non-empty box inside its block {:?}..{:?}",
                            z.min, z.max, min, max
                        ),
                    );
                }
            }
            if *element_size > 0.0 && fine > 0.0 {
                let cells: f64 = (0..3).map(|a| ((hi[a] - lo[a]) / fine).ceil()).product();
                if cells > MAX_ELEMENTS_PER_BODY {
                    c.fail(
                        p.field("element_size"),
                        format!(
                            "this box would have up to {cells:.3e} elements (limit {MAX_ELEMENTS_PER_BODY:.0e}); \
                             check the element size"
                        ),
                    );
                }
            }
        }
        Mesh::TrapezoidalPrism {
            centre,
            base_length,
            top_length,
            height,
            depth,
            element_size,
            rotation,
        } => {
            c.finite3(p.field("centre"), "centre", *centre);
            for (name, v) in [
                ("base_length", base_length),
                ("height", height),
                ("depth", depth),
                ("element_size", element_size),
            ] {
                c.positive(p.field(name), "length (m)", *v);
            }
            if !(*top_length > 0.0 && top_length <= base_length) {
                c.fail(
                    p.field("top_length"),
                    format!(
                        "top length must lie in (0, base_length = {base_length}], got {top_length}"
                    ),
                );
            }
            check_particle_mesh(
                c,
                &p,
                *element_size,
                base_length.max(*height).max(*depth),
                rotation,
            );
        }
        Mesh::TriangularPrism {
            centre,
            side,
            depth,
            element_size,
            rotation,
        } => {
            c.finite3(p.field("centre"), "centre", *centre);
            c.positive(p.field("side"), "side (m)", *side);
            c.positive(p.field("depth"), "depth (m)", *depth);
            c.positive(p.field("element_size"), "element size (m)", *element_size);
            check_particle_mesh(c, &p, *element_size, side.max(*depth), rotation);
        }
        Mesh::Icosahedron {
            centre,
            edge,
            element_size,
            rotation,
        } => {
            c.finite3(p.field("centre"), "centre", *centre);
            c.positive(p.field("edge"), "edge (m)", *edge);
            c.positive(p.field("element_size"), "element size (m)", *element_size);
            check_particle_mesh(c, &p, *element_size, *edge, rotation);
        }
        Mesh::Sphere {
            centre,
            radius,
            element_size,
            core_fraction,
            core_rounding,
            symmetry,
            refine_toward,
            ..
        } => {
            if let Some(g) = refine_toward {
                let gp = p.field("refine_toward");
                let d = components(g.direction);
                if !(d.iter().map(|v| v * v).sum::<f64>() > 0.0) {
                    c.fail(
                        gp.field("direction"),
                        "grading direction must be a non-zero vector",
                    );
                }
                if !(g.ratio > 0.0 && g.ratio <= 1.0) {
                    c.fail(
                        gp.field("ratio"),
                        format!("grading ratio must lie in (0, 1], got {}", g.ratio),
                    );
                }
            }
            c.finite3(p.field("centre"), "sphere centre", *centre);
            check_radius_and_cells(c, &p, *radius, *element_size);
            if !(*core_rounding >= 0.0 && *core_rounding <= 1.0) {
                c.fail(
                    p.field("core_rounding"),
                    format!("core rounding must lie in [0, 1], got {core_rounding}"),
                );
            }
            // The core's corners reach this fraction of the radius (sqrt 3 of the half-width
            // for the cube, the half-width itself for the fully rounded core); 0.95 leaves
            // the shell a layer at the corners.
            let reach = core_fraction * ((1.0 - core_rounding) * 3f64.sqrt() + core_rounding);
            if !(*core_fraction >= 0.1 && reach <= 0.953) {
                c.fail(
                    p.field("core_fraction"),
                    format!("core fraction must be at least 0.1 and the core's corners must stay inside the ball (at most 0.95 of the radius: 0.55 for a cube core), got {core_fraction}, corners at {reach:.3} of the radius"),
                );
            }
            check_symmetry_axes(c, &p, symmetry);
            if *radius > 0.0 && *element_size > 0.0 {
                let cells = crate::memory::sphere_cells(*radius, *element_size);
                if cells > MAX_ELEMENTS_PER_BODY {
                    c.fail(
                        p.field("element_size"),
                        format!("this sphere would have about {cells:.3e} elements; check the element size"),
                    );
                }
            }
        }
    }
}

pub(super) fn check_cylinder(c: &mut Checker, p: &FieldPath, mesh: &Mesh) {
    let Mesh::Cylinder {
        centre,
        radius,
        length,
        element_size,
        core_fraction,
        radial_growth,
        refined,
        growth_ratio,
        symmetry,
        ..
    } = mesh
    else {
        return;
    };
    c.finite3(p.field("centre"), "cylinder centre", *centre);
    c.positive(p.field("length"), "length (m)", *length);
    check_radius_and_cells(c, p, *radius, *element_size);
    // The inner square's corners reach sqrt 2 of its half-width: 0.65 leaves the shell
    // about a layer there.
    if !(*core_fraction >= 0.1 && *core_fraction <= 0.65) {
        c.fail(
            p.field("core_fraction"),
            format!("core fraction must lie in [0.1, 0.65] (the square's corners stay inside the circle), got {core_fraction}"),
        );
    }
    if !(*radial_growth >= 0.5 && *radial_growth <= 2.0) {
        c.fail(
            p.field("radial_growth"),
            format!("radial growth must lie in [0.5, 2], got {radial_growth}"),
        );
    }
    check_growth_ratio(c, p, *growth_ratio);
    let mut layer = *element_size;
    if let Some(z) = refined {
        let zp = p.field("refined");
        check_refined_size(c, &zp, z.element_size);
        layer = layer.min(z.element_size);
        let half = 0.5 * length;
        let tol = 1e-9 * length.abs();
        if !(z.from.is_finite() && z.to.is_finite())
            || z.from >= z.to
            || z.from < -half - tol
            || z.to > half + tol
        {
            c.fail(
                zp,
                format!(
                    "refined stretch {}..{} must be a non-empty part of the axis, -{half}..{half} from the centre",
                    z.from, z.to
                ),
            );
        }
    }
    check_symmetry_axes(c, p, symmetry);
    if *radius > 0.0 && *element_size > 0.0 && layer > 0.0 && *element_size < *radius {
        let mut cells = crate::scene::spawn::cylinder_cells(mesh).expect("a cylinder");
        cells.core_fraction = cells.core_fraction.clamp(0.1, 0.65);
        let cells = crate::mesh::section_cells(*radius, &cells) as f64 * (length / layer).ceil();
        if cells > MAX_ELEMENTS_PER_BODY {
            c.fail(
                p.field("element_size"),
                format!("this cylinder would have up to {cells:.3e} elements (limit {MAX_ELEMENTS_PER_BODY:.0e}); check the element size"),
            );
        }
    }
}

/// A round body's radius and cell size: both positive, the cells smaller than the radius.
pub(super) fn check_radius_and_cells(
    c: &mut Checker,
    p: &FieldPath,
    radius: f64,
    element_size: f64,
) {
    c.positive(p.field("radius"), "radius (m)", radius);
    c.positive(p.field("element_size"), "element size (m)", element_size);
    if radius > 0.0 && element_size >= radius {
        c.fail(
            p.field("element_size"),
            format!("element size {element_size} must be smaller than the radius {radius}"),
        );
    }
}

/// A refined zone's cell size, positive.
pub(super) fn check_refined_size(c: &mut Checker, zp: &FieldPath, element_size: f64) {
    c.positive(
        zp.field("element_size"),
        "refined element size (m)",
        element_size,
    );
}

/// A graded mesh's growth of cell size per cell, in [1, 2].
pub(super) fn check_growth_ratio(c: &mut Checker, p: &FieldPath, growth_ratio: f64) {
    if !(1.0..=2.0).contains(&growth_ratio) {
        c.fail(
            p.field("growth_ratio"),
            format!("growth ratio must lie in [1, 2], got {growth_ratio}"),
        );
    }
}

/// Each symmetry axis of a generator listed once.
pub(super) fn check_symmetry_axes(c: &mut Checker, p: &FieldPath, symmetry: &[Axis]) {
    let mut seen = HashSet::new();
    for (i, a) in symmetry.iter().enumerate() {
        if !seen.insert(a.index()) {
            c.fail(
                p.field("symmetry").index(i),
                format!("symmetry axis {a:?} is listed twice"),
            );
        }
    }
}
