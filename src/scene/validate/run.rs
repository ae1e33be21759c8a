//! How the run goes: the scene's name and contact options, the time and stop rules, the
//! impact measurements, the output and the diagnostics.

use super::*;

/// The scene's name, and the contact options (friction, damping, penalty scale).
pub(super) fn check_name_and_contact(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    if scene.name.trim().is_empty() {
        c.fail(root.field("name"), "the scene needs a name");
    }
    let contact = root.field("contact");
    if !(scene.contact.friction >= 0.0 && scene.contact.friction.is_finite()) {
        c.fail(
            contact.field("friction"),
            format!(
                "the friction coefficient must be 0 or more, got {}",
                scene.contact.friction
            ),
        );
    }
    if !(0.0..=1.0).contains(&scene.contact.damping) {
        c.fail(
            contact.field("damping"),
            format!(
                "damping is a fraction of critical damping in [0, 1], got {}",
                scene.contact.damping
            ),
        );
    }
    if !(scene.contact.penalty_scale > 0.0 && scene.contact.penalty_scale < 4.0) {
        c.fail(
            contact.field("penalty_scale"),
            format!(
                "penalty_scale must lie in (0, 4) (above 4 the contact spring is unstable at the time step), got {}",
                scene.contact.penalty_scale
            ),
        );
    }
}

/// The end time, safety factor, fixed step, step limit and stop rules.
pub(super) fn check_time(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    let t = &scene.time;
    let tp = root.field("time");
    c.positive(tp.field("end_time"), "end time (s)", t.end_time);
    if !(t.safety_factor > 0.0 && t.safety_factor <= 1.0) {
        c.fail(
            tp.field("safety_factor"),
            format!(
                "time-step safety factor must lie in (0, 1], got {}",
                t.safety_factor
            ),
        );
    }
    if let Some(dt) = t.fixed_dt {
        c.positive(tp.field("fixed_dt"), "fixed time step (s)", dt);
    }
    if t.max_steps == Some(0) {
        c.fail(tp.field("max_steps"), "max_steps must be at least 1");
    }
    for (i, rule) in t.stop_when.iter().enumerate() {
        let p = tp.field("stop_when").index(i);
        match rule {
            StopRule::ContactEnded { body, with, delay } => {
                if !body_exists(scene, body) {
                    c.fail(p.field("body"), format!("unknown body '{body}'"));
                }
                if let Some(other) = with {
                    if !body_exists(scene, other) {
                        c.fail(p.field("with"), format!("unknown body '{other}'"));
                    } else if other == body {
                        c.fail(p.field("with"), "`with` must name another body than `body`");
                    }
                }
                c.non_negative(p.field("delay"), "delay (s)", *delay);
            }
            StopRule::ImpactOver {
                rebound_delay,
                window,
                tolerance,
            } => {
                if scene.impact.is_none() {
                    c.fail(
                        p.clone(),
                        "ImpactOver needs the scene's `impact` measurements",
                    );
                }
                c.non_negative(
                    p.field("rebound_delay"),
                    "rebound delay (s)",
                    *rebound_delay,
                );
                c.positive(p.field("window"), "settling window (s)", *window);
                c.positive(p.field("tolerance"), "settling tolerance", *tolerance);
            }
        }
    }
}

/// The impact measurements: two different solid bodies, a positive section bin.
pub(super) fn check_impact(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    if let Some(imp) = &scene.impact {
        let ip = root.field("impact");
        for (field, name) in [("projectile", &imp.projectile), ("target", &imp.target)] {
            check_solid_body(c, ip.field(field), name, scene);
        }
        if imp.projectile == imp.target {
            c.fail(
                ip.field("target"),
                "the target must be another body than the projectile",
            );
        }
        if let Some(b) = imp.section_bin {
            c.positive(ip.field("section_bin"), "section bin (m)", b);
        }
    }
}

/// The output: positive intervals, fronts of fluid bodies, wall pressure on known walls,
/// a log time scale MCAP can hold.
pub(super) fn check_output(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    let o = &scene.output;
    let op = root.field("output");
    for (name, v) in [
        ("stats_every", o.stats_every),
        ("snapshot_every", o.snapshot_every),
        ("flush_every", o.flush_every),
    ] {
        if v == 0 {
            c.fail(op.field(name), format!("{name} must be at least 1"));
        }
    }
    for (i, front) in o.fronts.iter().enumerate() {
        let is_fluid = scene
            .bodies
            .iter()
            .any(|b| b.name() == front.body && matches!(b, Body::Fluid(_)));
        if !is_fluid {
            c.fail(
                op.field("fronts").index(i).field("body"),
                format!("'{}' is not a fluid body of the scene", front.body),
            );
        }
    }
    let has_fluid = scene.bodies.iter().any(|b| matches!(b, Body::Fluid(_)));
    for (i, spec) in o.wall_pressure.iter().enumerate() {
        let wp = op.field("wall_pressure").index(i);
        if !scene.walls.iter().any(|w| w.name == spec.wall) {
            c.fail(
                wp.field("wall"),
                format!("'{}' is not a wall of the scene", spec.wall),
            );
        } else if !has_fluid {
            c.fail(
                wp.field("wall"),
                "wall pressure is the fluid's on the wall: the scene has no fluid body",
            );
        }
        c.positive(wp.field("bin"), "bin edge (m)", spec.bin);
    }
    if let Some(scale) = o.log_time_scale {
        c.positive(op.field("log_time_scale"), "log time scale", scale);
        if scale * scene.time.end_time * 1e9 > crate::record::MAX_LOG_TIME_NS {
            c.fail(
                op.field("log_time_scale"),
                format!(
                    "log time scale {scale:e} makes the end time {:e} s a log time past what MCAP holds (2^64 ns)",
                    scene.time.end_time
                ),
            );
        }
    }
}

/// The diagnostics' limits.
pub(super) fn check_diagnostics(c: &mut Checker, scene: &Scene) {
    let root = FieldPath::root();
    let d = &scene.diagnostics;
    let dp = root.field("diagnostics");
    c.positive(
        dp.field("energy_error_limit"),
        "energy error limit",
        d.energy_error_limit,
    );
    c.positive(
        dp.field("hourglass_ratio_limit"),
        "hourglass ratio limit",
        d.hourglass_ratio_limit,
    );
}
