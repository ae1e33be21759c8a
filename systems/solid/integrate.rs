//! Stage Integrate: explicit central differences (leapfrog) for FE nodes with boundary
//! conditions (the formulas are on [`SolidWorkspace::node_pass`]) and the kinetic energy and
//! external work of the step; [`crate::clock::advance_clock`] runs after every integrator
//! (the SPH one is [`crate::sph::integrate`]).

use bevy_ecs::prelude::*;

use crate::components::*;
use crate::counters::StageTimings;
use crate::resources::*;
use crate::solid::{NodeColumns, NodeSums, SolidWorkspace};

/// Cumulative energy terms that are not stored in any element (J).
///
/// Each step's node pass gives, per force, the energy it put in over
/// [t(n-1/2), t(n+1/2)] (the leapfrog's exact kinetic-energy counterpart); the works here are
/// the trapezoidal means of successive steps, `W(n) = W(n-1) + (P(n-1) + P(n))/2`, which
/// centres them on t(n) like the elements' internal energy and the kinetic energy
/// `(KE(n-1/2) + KE(n+1/2))/2` of [`BodySummary`].
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct EnergyLedger {
    /// Work done on the nodes by every force except the element forces: walls, contact,
    /// prescribed-velocity reactions and user forces.
    pub external_work_j: f64,
    /// The part of `external_work_j` done by walls and contact.
    pub contact_work_j: f64,
    /// The previous step's energy inputs, for the trapezoidal mean.
    pub last_external_power_j: f64,
    pub(crate) last_contact_power_j: f64,
    /// The same for SPH particles: body forces, and the wall images' power.
    pub last_fluid_external_j: f64,
    pub(crate) last_fluid_boundary_j: f64,
}

type NodeQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static NodeSlot,
        &'static Mass,
        &'static Constraint,
        &'static mut Force,
        &'static mut Velocity,
        &'static mut Position,
    ),
    With<FeNode>,
>;

/// The central-difference update of all FE nodes.
#[allow(clippy::too_many_arguments)]
pub fn central_difference(
    mut ws: ResMut<SolidWorkspace>,
    clock: Res<SimClock>,
    mut failure: ResMut<Failure>,
    mut ledger: ResMut<EnergyLedger>,
    mut timings: ResMut<StageTimings>,
    mut nodes: NodeQuery,
    mut bodies: Query<&mut BodySummary>,
) {
    let ws = &mut *ws;
    let n = ws.node_count();
    let (dt, dt_prev) = (clock.dt_s, clock.dt_prev_s);
    let dense = dense_columns!(nodes, n).is_some();
    let sums: Vec<NodeSums> = if dense {
        let (_, mass, constraint, mut force, mut velocity, mut position) =
            nodes.contiguous_iter_mut().unwrap().next().unwrap();
        ws.node_pass(
            dt,
            dt_prev,
            NodeColumns {
                mass,
                constraint,
                force: &mut force,
                velocity: &mut velocity,
                position: &mut position,
            },
        )
    } else {
        let mut m = std::mem::take(&mut ws.mirrors);
        m.mass.resize(n, Mass::default());
        m.constraint.resize(n, Constraint::default());
        m.force.resize(n, Force::default());
        m.velocity.resize(n, Velocity::default());
        m.position.resize(n, Position::default());
        for (slot, mass, c, f, v, x) in nodes.iter() {
            let s = slot.0 as usize;
            (
                m.mass[s],
                m.constraint[s],
                m.force[s],
                m.velocity[s],
                m.position[s],
            ) = (*mass, *c, *f, *v, *x);
        }
        let sums = ws.node_pass(
            dt,
            dt_prev,
            NodeColumns {
                mass: &m.mass,
                constraint: &m.constraint,
                force: &mut m.force,
                velocity: &mut m.velocity,
                position: &mut m.position,
            },
        );
        for (slot, _, _, _, mut v, mut x) in nodes.iter_mut() {
            let s = slot.0 as usize;
            (*v, *x) = (m.velocity[s], m.position[s]);
        }
        ws.mirrors = m;
        sums
    };

    if let Some(i) = sums.iter().filter_map(|s| s.first_non_finite).min() {
        let i = i as usize;
        let entity = ws.node_entity[i];
        let body = ws.bodies[ws.node_body[i] as usize].name.clone();
        failure.raise(NumericalFailure {
            kind: FailureKind::NonFinite,
            step: clock.step,
            time_s: clock.time_s,
            entity: Some(entity),
            body: Some(body.clone()),
            message: format!("{} has a non-finite velocity or position", ws.node_label(i)),
        });
        return;
    }

    let external: f64 = sums.iter().map(|s| s.external_power_j).sum();
    let contact: f64 = sums.iter().map(|s| s.contact_power_j).sum();
    ledger.external_work_j += 0.5 * (ledger.last_external_power_j + external);
    ledger.contact_work_j += 0.5 * (ledger.last_contact_power_j + contact);
    ledger.last_external_power_j = external;
    ledger.last_contact_power_j = contact;
    for (body, s) in ws.bodies.iter().zip(&sums) {
        if let Ok(mut summary) = bodies.get_mut(body.entity) {
            summary.kinetic_energy_j = 0.5 * (s.kinetic_before_j + s.kinetic_after_j);
            summary.momentum = s.momentum;
            summary.angular_momentum = s.angular_momentum;
            summary.max_speed_m_s = s.max_speed_m_s;
            summary.fastest_node = s.fastest.map(|i| ws.node_entity[i as usize]);
        }
    }
    timings.counts.points_integrated += n as u64;
}
