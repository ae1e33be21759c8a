//! Rigid planar walls acting on FE nodes.
//!
//! Two enforcement methods:
//! - **Kinematic** (the "stonewall" of DYNA3D): a node whose predicted motion this step
//!   would cross the plane gets exactly the force that lands it on the plane at the end of
//!   the step. No penetration and no contact compliance; it removes the normal kinetic
//!   energy of each arriving node (a perfectly plastic node impact), which vanishes with
//!   mesh refinement. The prediction uses the forces accumulated before this stage.
//! - **Penalty**: a normal spring on each penetrating node, `f = k g`, with
//!   `k = scale * m_node / dt^2`. Tying k to the node mass and the step keeps the spring's
//!   frequency `sqrt(k/m) = sqrt(scale)/dt` inside the central-difference limit 2/dt for
//!   `scale < 4`; default scale 0.5 leaves room for the element's own stiffness. Elastic and
//!   energy-conserving (the spring energy is returned), at the price of some penetration.
//!
//! Walls are frictionless. Each wall reports its total force, contact node count, and the
//! begin and end of contact per body as events. SPH fluids meet walls as mirror planes
//! ([`crate::sph::boundaries`]); their force is added to the wall's here.

use bevy_ecs::prelude::*;
use glam::DVec3;

use crate::components::*;
use crate::counters::StageTimings;
use crate::resources::*;
use crate::solid::SolidWorkspace;
use crate::{Method, StagePart};

/// How a wall enforces non-penetration; also a scene wall's `method`.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub enum WallMethod {
    /// The default: the wall stops the nodes that would cross it (their normal velocity
    /// and the force into it removed).
    #[default]
    Kinematic,
    /// A penalty spring `k = scale m / dt^2` on the nodes past it (0 < scale < 4).
    Penalty {
        /// The spring's scale `s` in `k = s m / dt^2` (0 < s < 4).
        scale: f64,
    },
}

/// An infinite rigid plane through `point` with unit `normal` pointing to the free side.
#[derive(Clone, Debug)]
pub struct RigidWall {
    /// The wall's name in the scene.
    pub name: String,
    /// A point of the plane (m).
    pub point: DVec3,
    /// Unit normal, pointing to the side the nodes stay on.
    pub normal: DVec3,
    /// How the wall stops the nodes.
    pub method: WallMethod,
    /// Bodies the wall acts on (`None`: all).
    pub bodies: Option<Vec<BodyId>>,
    /// Total force exerted by the wall on the nodes this step (N).
    pub force_n: DVec3,
    /// Nodes pushed this step.
    pub nodes_in_contact: u32,
    /// Largest penetration this step (m), penalty walls only.
    pub max_penetration_m: f64,
    /// Spring energy currently stored (J), penalty walls only.
    pub stored_energy_j: f64,
    /// Per body (indexed by `BodyId`): whether the body touched the wall this step, and the
    /// time its current or last contact began and ended.
    pub contact: Vec<WallContact>,
}

/// Steps without any node touching before a contact counts as ended: nodes of a penalty
/// contact can bounce off and back for a step or two while the body is still pressing.
pub const CONTACT_END_STEPS: u32 = 5;

/// Contact bookkeeping of one body against one wall.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallContact {
    /// Some node touched this step.
    pub touching: bool,
    /// In contact (touching, or touched within the last [`CONTACT_END_STEPS`] steps).
    pub active: bool,
    /// First contact ever (s).
    pub first_begin_s: Option<f64>,
    /// Start of the current or last contact (s).
    pub begin_s: Option<f64>,
    /// End (last touching step) of the last contact, once it has ended (s).
    pub end_s: Option<f64>,
    last_touch_s: f64,
    untouched_steps: u32,
    /// Largest total normal force seen so far (N).
    pub peak_force_n: f64,
    /// Normal force this step (N).
    pub force_n: f64,
}

impl RigidWall {
    /// A wall acting on all bodies; the normal is normalised here.
    pub fn new(name: impl Into<String>, point: DVec3, normal: DVec3, method: WallMethod) -> Self {
        Self {
            name: name.into(),
            point,
            normal: normal.normalize(),
            method,
            bodies: None,
            force_n: DVec3::ZERO,
            nodes_in_contact: 0,
            max_penetration_m: 0.0,
            stored_energy_j: 0.0,
            contact: Vec::new(),
        }
    }

    /// Signed distance of `x` from the plane (negative: behind the wall).
    pub fn gap(&self, x: DVec3) -> f64 {
        (x - self.point).dot(self.normal)
    }

    fn acts_on(&self, body: BodyId) -> bool {
        self.bodies.as_ref().is_none_or(|b| b.contains(&body))
    }
}

/// The scene's rigid walls.
#[derive(Resource, Clone, Debug, Default)]
pub struct Walls {
    /// The walls, in the scene's order.
    pub walls: Vec<RigidWall>,
}

/// Kinematic wall force on one node: the normal force that makes the node arrive on the
/// plane at the end of the step, or zero if its predicted motion stays clear.
/// `gap` is the current distance, `v_normal_predicted` the normal velocity the node would
/// have after this step without the wall.
pub fn kinematic_normal_force(
    gap: f64,
    v_normal_predicted: f64,
    mass: f64,
    dt: f64,
    dt_avg: f64,
) -> f64 {
    let predicted_gap = gap + dt * v_normal_predicted;
    if predicted_gap >= 0.0 || dt <= 0.0 || dt_avg <= 0.0 {
        return 0.0;
    }
    // Land exactly on the plane: v_target = -gap/dt, so the impulse is m (v_target - v_pred).
    let v_target = -gap / dt;
    mass * (v_target - v_normal_predicted) / dt_avg
}

/// Penalty wall force on one node: `k * penetration`, `k = scale m / dt^2`.
pub fn penalty_normal_force(gap: f64, mass: f64, dt: f64, scale: f64) -> f64 {
    if gap >= 0.0 || dt <= 0.0 {
        return 0.0;
    }
    scale * mass / (dt * dt) * (-gap)
}

/// Rigid planar walls, last in the Contact stage.
pub const METHOD: Method = Method {
    name: "walls",
    needed: |world| world.contains_resource::<Walls>(),
    add_systems: |_, schedule| {
        schedule.add_systems(rigid_walls.in_set(StagePart::Walls));
    },
};

type WallNodes<'w, 's> = Query<
    'w,
    's,
    (
        &'static NodeSlot,
        &'static BodyId,
        &'static Position,
        &'static Velocity,
        &'static Mass,
        &'static mut Force,
    ),
    With<FeNode>,
>;

/// The Contact-stage system for rigid walls.
#[allow(clippy::too_many_arguments)]
pub fn rigid_walls(
    mut walls: ResMut<Walls>,
    clock: Res<SimClock>,
    mut ws: ResMut<SolidWorkspace>,
    mut events: ResMut<EventLog>,
    mut timings: ResMut<StageTimings>,
    mut nodes: WallNodes,
    bodies: Query<&Body>,
    fluid: Option<Res<crate::sph::SphWorkspace>>,
) {
    let dt = clock.dt_s;
    let dt_avg = 0.5 * (clock.dt_prev_s + dt);
    let body_count = bodies.iter().count();
    for wall in walls.walls.iter_mut() {
        wall.contact.resize(body_count, WallContact::default());
        wall.force_n = DVec3::ZERO;
        wall.nodes_in_contact = 0;
        wall.max_penetration_m = 0.0;
        wall.stored_energy_j = 0.0;
        for c in wall.contact.iter_mut() {
            c.force_n = 0.0;
        }
    }
    for (slot, body, x, v, m, mut force) in nodes.iter_mut() {
        if m.0 <= 0.0 {
            // A tied node (solid::tied) has no mass of its own to stop: it moves with its
            // masters, which meet the wall themselves.
            continue;
        }
        for wall in walls.walls.iter_mut() {
            if !wall.acts_on(*body) {
                continue;
            }
            timings.counts.contact_points += 1;
            let gap = wall.gap(x.0);
            let fn_ = match wall.method {
                WallMethod::Kinematic => {
                    let v_pred = v.0 + force.0 * (dt_avg / m.0);
                    kinematic_normal_force(gap, v_pred.dot(wall.normal), m.0, dt, dt_avg)
                }
                WallMethod::Penalty { scale } => {
                    let f = penalty_normal_force(gap, m.0, dt, scale);
                    if f > 0.0 {
                        let k = scale * m.0 / (dt * dt);
                        wall.stored_energy_j += 0.5 * k * gap * gap;
                        wall.max_penetration_m = wall.max_penetration_m.max(-gap);
                    }
                    f
                }
            };
            if fn_ > 0.0 {
                let f = fn_ * wall.normal;
                force.0 += f;
                wall.force_n += f;
                wall.nodes_in_contact += 1;
                timings.counts.contacts += 1;
                let c = &mut wall.contact[body.0 as usize];
                c.force_n += fn_;
                ws.contact_force[slot.0 as usize] += f;
            }
        }
    }
    // Fluids press on walls through their mirror images (computed in KernelSums).
    if let Some(fluid) = fluid.as_deref() {
        for (w, wall) in walls.walls.iter_mut().enumerate() {
            if let Some(f) = fluid.wall_force_n.get(w) {
                wall.force_n += *f;
            }
            for (m, mirror) in fluid.boundaries.mirrors.iter().enumerate() {
                if mirror.wall == Some(w) {
                    wall.nodes_in_contact += fluid.wall_particles.get(m).copied().unwrap_or(0);
                }
            }
            if let Some(by_body) = fluid.wall_body_normal_force_n.get(w) {
                for (c, f) in wall.contact.iter_mut().zip(by_body) {
                    c.force_n += *f;
                }
            }
        }
    }
    // Contact begin/end per body.
    for wall in walls.walls.iter_mut() {
        for body in bodies.iter() {
            let c = &mut wall.contact[body.id.0 as usize];
            c.touching = c.force_n > 0.0;
            c.peak_force_n = c.peak_force_n.max(c.force_n);
            if c.touching {
                c.last_touch_s = clock.time_s;
                c.untouched_steps = 0;
                if !c.active {
                    c.active = true;
                    c.begin_s = Some(clock.time_s);
                    c.first_begin_s.get_or_insert(clock.time_s);
                    c.end_s = None;
                    events.push(
                        SimEvent::new(
                            &clock,
                            "contact_begin",
                            format!("body '{}' touches wall '{}'", body.name, wall.name),
                        )
                        .body(body.name.clone()),
                    );
                }
            } else if c.active {
                c.untouched_steps += 1;
                if c.untouched_steps >= CONTACT_END_STEPS {
                    c.active = false;
                    c.end_s = Some(c.last_touch_s);
                    let duration = c.last_touch_s - c.begin_s.unwrap_or(c.last_touch_s);
                    events.push(
                        SimEvent::new(
                            &clock,
                            "contact_end",
                            format!(
                                "body '{}' left wall '{}' at {:.6e} s after {duration:.4e} s of contact",
                                body.name, wall.name, c.last_touch_s
                            ),
                        )
                        .body(body.name.clone())
                        .value(duration),
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinematic_force_lands_the_node_on_the_plane() {
        // A node 1 mm above the wall moving at -2 m/s with dt 1 ms would end 1 mm behind it.
        let (gap, v, m, dt) = (1e-3, -2.0, 0.5, 1e-3);
        let f = kinematic_normal_force(gap, v, m, dt, dt);
        let v_new = v + f * dt / m;
        assert!((gap + dt * v_new).abs() < 1e-15);
        // Clear of the wall: no force.
        assert_eq!(kinematic_normal_force(gap, -0.5, m, dt, dt), 0.0);
    }

    #[test]
    fn penalty_force_pushes_out_only() {
        assert_eq!(penalty_normal_force(1e-6, 1.0, 1e-6, 0.5), 0.0);
        assert!(penalty_normal_force(-1e-9, 1.0, 1e-6, 0.5) > 0.0);
    }
}
