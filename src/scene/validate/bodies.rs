//! Bodies, their boundary conditions and loads, and the walls.

use super::*;

/// Every body: a unique name, a material of its kind, a valid mesh and element options
/// (fluid bodies in [`check_fluid_body`]).
pub(super) fn check_bodies(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    if scene.bodies.is_empty() {
        c.fail(root.field("bodies"), "the scene has no bodies");
    }
    let mut names = HashSet::new();
    for (i, body) in scene.bodies.iter().enumerate() {
        let p = root.field("bodies").index(i);
        if body.name().trim().is_empty() {
            c.fail(p.field("name"), "a body needs a name");
        } else if !names.insert(body.name()) {
            c.fail(
                p.field("name"),
                format!("two bodies are named '{}'", body.name()),
            );
        }
        let b = match body {
            Body::Solid(b) => b,
            Body::Fluid(f) => {
                check_fluid_body(c, p, f, scene);
                continue;
            }
        };
        if matches!(
            scene.materials.get(&b.material),
            Some(Material::Fluid { .. })
        ) {
            c.fail(
                p.field("material"),
                format!(
                    "'{}' is a fluid; a solid body needs a solid material",
                    b.material
                ),
            );
        }
        if !scene.materials.contains_key(&b.material) {
            unknown_material(c, p.field("material"), &b.material, scene);
        }
        c.finite3(p.field("velocity"), "velocity", b.velocity);
        check_mesh(c, p.field("mesh"), &b.mesh);
        let hg = p.field("hourglass");
        if !(b.hourglass.coefficient >= 0.0 && b.hourglass.coefficient <= 1.0) {
            c.fail(
                hg.field("coefficient"),
                format!(
                    "hourglass coefficient must lie in [0, 1], got {}",
                    b.hourglass.coefficient
                ),
            );
        }
        let bv = p.field("bulk_viscosity");
        c.non_negative(
            bv.field("linear"),
            "linear bulk viscosity",
            b.bulk_viscosity.linear,
        );
        c.non_negative(
            bv.field("quadratic"),
            "quadratic bulk viscosity",
            b.bulk_viscosity.quadratic,
        );
        if !(b.mass_scaling >= 1.0 && b.mass_scaling.is_finite()) {
            c.fail(
                p.field("mass_scaling"),
                format!("mass scaling must be at least 1, got {}", b.mass_scaling),
            );
        }
        if let Some(t) = b.held_until {
            c.positive(p.field("held_until"), "release time (s)", t);
            if let Some(rigid) = &b.rigid
                && rigid.angular_velocity != (0.0, 0.0, 0.0)
            {
                c.fail(
                    p.field("held_until"),
                    "a held body moves without turning until its release; give a spinning rigid body no held_until (or no angular_velocity)",
                );
            }
        }
        let ep = p.field("erosion");
        if let Some(f) = b.erosion.min_time_step {
            c.positive(ep.field("min_time_step"), "erosion time-step floor (s)", f);
        }
        if let Some(r) = b.erosion.min_jacobian_ratio
            && !(r > 0.0 && r < 1.0)
        {
            c.fail(
                ep.field("min_jacobian_ratio"),
                format!("the Jacobian-ratio limit must lie in (0, 1), got {r}"),
            );
        }
    }
}

/// Boundary conditions: on a solid, deformable body, in a valid region, finite.
pub(super) fn check_boundary_conditions(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    for (i, bc) in scene.boundary_conditions.iter().enumerate() {
        let p = root.field("boundary_conditions").index(i);
        if !body_exists(scene, &bc.body) {
            c.fail(p.field("body"), format!("unknown body '{}'", bc.body));
        } else if is_fluid(scene, &bc.body) {
            c.fail(
                p.field("body"),
                format!("'{}' is a fluid; boundary conditions apply to solid bodies (use walls or periodic axes for fluids)", bc.body),
            );
        } else if is_rigid(scene, &bc.body) {
            c.fail(
                p.field("body"),
                format!("'{}' is rigid: constrain it with its `rigid` fields (fixed_translation, rotation), not node boundary conditions", bc.body),
            );
        }
        check_region(c, p.field("region"), &bc.region);
        for (axis, dof) in [("x", bc.x), ("y", bc.y), ("z", bc.z)] {
            if let Dof::Velocity(v) | Dof::StrainRate(v) = dof
                && !v.is_finite()
            {
                c.fail(
                    p.field(axis),
                    format!("prescribed velocity must be finite, got {v}"),
                );
            }
        }
    }
}

/// Loads: on a solid body, finite, in a valid region.
pub(super) fn check_loads(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    for (i, load) in scene.loads.iter().enumerate() {
        let p = root.field("loads").index(i);
        if !body_exists(scene, &load.body) {
            c.fail(p.field("body"), format!("unknown body '{}'", load.body));
        } else if is_fluid(scene, &load.body) {
            c.fail(
                p.field("body"),
                format!(
                    "'{}' is a fluid; loads apply to solid bodies (use gravity for a body force)",
                    load.body
                ),
            );
        }
        c.finite3(p.field("force"), "force", load.force);
        check_region(c, p.field("region"), &load.region);
    }
}

/// Walls: unique names, a point and a non-zero normal, a stable penalty, known bodies,
/// parallel to the periodic axes.
pub(super) fn check_walls(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    let mut wall_names = HashSet::new();
    for (i, w) in scene.walls.iter().enumerate() {
        let p = root.field("walls").index(i);
        if !wall_names.insert(w.name.as_str()) {
            c.fail(p.field("name"), format!("two walls are named '{}'", w.name));
        }
        c.finite3(p.field("point"), "wall point", w.point);
        let n = components(w.normal);
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            c.fail(
                p.field("normal"),
                format!("wall normal must be a non-zero vector, got {:?}", w.normal),
            );
        }
        if let WallMethod::Penalty { scale } = w.method
            && !(scale > 0.0 && scale < 4.0)
        {
            c.fail(
                    p.field("method"),
                    format!(
                        "penalty scale must lie in (0, 4): k = scale m/dt^2 is unstable from 4 up, got {scale}"
                    ),
                );
        }
        for (j, b) in w.bodies.iter().enumerate() {
            if !body_exists(scene, b) {
                c.fail(p.field("bodies").index(j), format!("unknown body '{b}'"));
            }
        }
        // Fluid mirror images are built periodic copies first: walls must be normal to the
        // periodic axes.
        if len > 0.0 {
            for per in &scene.periodic {
                if (n[per.axis.index()] / len).abs() > 1e-9 {
                    c.fail(
                        p.field("normal"),
                        format!(
                            "wall normal {:?} has a component along the periodic axis {:?}; walls must be parallel to periodic axes",
                            w.normal, per.axis
                        ),
                    );
                }
            }
        }
    }
}
