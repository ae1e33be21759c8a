//! Stage StressUpdate: one-point hex8 stress update, internal and hourglass forces, and
//! each element's stable time step.
//!
//! The element pass reads node positions and mid-step velocities and updates the element
//! components ([`Stress`], [`Strain`], [`ElementState`], [`HourglassForce`]) in place, each
//! element writing only its own slot; the assembly then sums corner forces node by node
//! (gather form, fixed order, no atomics) into [`Force`]. With the spawn layout the passes
//! run directly on the component columns; otherwise the components are gathered into the
//! workspace mirrors by slot and scattered back (see [`crate::solid`]).

use bevy_ecs::prelude::*;

use crate::components::*;
use crate::counters::StageTimings;
use crate::materials::MaterialTable;
use crate::resources::*;
use crate::solid::hex8::ElementFailure;
use crate::solid::{ElementColumns, ElementSums, SolidWorkspace};

type NodeQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static NodeSlot,
        &'static Position,
        &'static Velocity,
        &'static mut Force,
    ),
    With<FeNode>,
>;
type ElementQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static ElementSlot,
        &'static mut Stress,
        &'static mut Strain,
        &'static mut ElementState,
        &'static mut HourglassForce,
        &'static mut MaterialState,
    ),
>;

/// The StressUpdate system for hex8 solids.
#[allow(clippy::too_many_arguments)]
pub fn hex8_stress_update(
    mut ws: ResMut<SolidWorkspace>,
    materials: Res<MaterialTable>,
    clock: Res<SimClock>,
    mut limits: ResMut<TimeStepLimits>,
    mut failure: ResMut<Failure>,
    mut timings: ResMut<StageTimings>,
    mut nodes: NodeQuery,
    mut elements: ElementQuery,
    mut bodies: Query<(&Body, &mut BodySummary)>,
) {
    let ws = &mut *ws;
    let dt = clock.dt_prev_s;
    let (n, ne) = (ws.node_count(), ws.element_count());
    let nodes_dense = dense_columns!(nodes, n).is_some();
    let elements_dense = dense_columns!(elements, ne).is_some();

    let sums = if nodes_dense && elements_dense {
        // The columns are the slot arrays: run on them in place.
        let (_, x, v, mut force) = nodes.contiguous_iter_mut().unwrap().next().unwrap();
        let (_, mut stress, mut strain, mut state, mut hourglass, mut material) =
            elements.contiguous_iter_mut().unwrap().next().unwrap();
        let sums = ws.element_pass(
            &materials,
            dt,
            x,
            v,
            ElementColumns {
                stress: &mut stress,
                strain: &mut strain,
                state: &mut state,
                hourglass: &mut hourglass,
                material: &mut material,
            },
        );
        if sums.iter().all(|s| s.first_failure.is_none()) {
            ws.assemble_forces(&mut force);
        }
        sums
    } else {
        gathered_pass(ws, &materials, dt, &mut nodes, &mut elements)
    };

    if let Some(e) = sums.iter().filter_map(|s| s.first_failure).min() {
        raise_element_failure(ws, e as usize, &clock, &mut failure);
        return;
    }
    for (body, s) in ws.bodies.iter().zip(&sums) {
        if let Ok((_, mut summary)) = bodies.get_mut(body.entity) {
            summary.internal_energy_j = s.internal_energy_j;
            summary.hourglass_energy_j = s.hourglass_energy_j;
            summary.hourglass_mode_energy_j = s.hourglass_mode_energy_j;
            summary.min_time_step_s = s.min_dt.map_or(f64::INFINITY, |m| m.0);
            summary.plastic_work_j = s.plastic_work_j;
            summary.worst_hourglass_element = s
                .worst_hourglass
                .map(|(_, e)| ws.element_entity[e as usize]);
        }
        if let Some((dt_e, e)) = s.min_dt {
            limits.push(TimeStepLimit {
                stable_dt_s: dt_e,
                source: "hex8 element",
                entity: Some(ws.element_entity[e as usize]),
                body: Some(body.name.clone()),
                index: Some(e - body.elements.start),
            });
        }
    }
    timings.counts.elements_updated += ne as u64;
}

/// The general path: gather the components into the mirrors by slot, run the passes,
/// scatter the results back.
fn gathered_pass(
    ws: &mut SolidWorkspace,
    materials: &MaterialTable,
    dt: f64,
    nodes: &mut NodeQuery,
    elements: &mut ElementQuery,
) -> Vec<ElementSums> {
    let mut m = std::mem::take(&mut ws.mirrors);
    let (n, ne) = (ws.node_count(), ws.element_count());
    m.position.resize(n, Position::default());
    m.velocity.resize(n, Velocity::default());
    m.force.resize(n, Force::default());
    m.stress.resize(ne, Stress::default());
    m.strain.resize(ne, Strain::default());
    m.state.resize(ne, ElementState::default());
    m.hourglass.resize(ne, HourglassForce::default());
    m.material.resize(ne, MaterialState::default());
    for (slot, x, v, f) in nodes.iter() {
        let s = slot.0 as usize;
        m.position[s] = *x;
        m.velocity[s] = *v;
        m.force[s] = *f;
    }
    for (slot, stress, strain, state, hg, material) in elements.iter() {
        let e = slot.0 as usize;
        m.stress[e] = *stress;
        m.strain[e] = *strain;
        m.state[e] = *state;
        m.hourglass[e] = *hg;
        m.material[e] = *material;
    }
    let sums = ws.element_pass(
        materials,
        dt,
        &m.position,
        &m.velocity,
        ElementColumns {
            stress: &mut m.stress,
            strain: &mut m.strain,
            state: &mut m.state,
            hourglass: &mut m.hourglass,
            material: &mut m.material,
        },
    );
    if sums.iter().all(|s| s.first_failure.is_none()) {
        ws.assemble_forces(&mut m.force);
        for (slot, _, _, mut f) in nodes.iter_mut() {
            *f = m.force[slot.0 as usize];
        }
    }
    for (slot, mut stress, mut strain, mut state, mut hg, mut material) in elements.iter_mut() {
        let e = slot.0 as usize;
        *stress = m.stress[e];
        *strain = m.strain[e];
        *state = m.state[e];
        *hg = m.hourglass[e];
        *material = m.material[e];
    }
    ws.mirrors = m;
    sums
}

/// Reports the failure of element slot `e` (the lowest failing slot, so the message is the
/// same for any thread count).
fn raise_element_failure(ws: &SolidWorkspace, e: usize, clock: &SimClock, failure: &mut Failure) {
    let entity = ws.element_entity[e];
    let body = ws.bodies[ws.element_body[e] as usize].name.clone();
    let (kind, message) = match ws.failure[e].expect("a failing slot") {
        ElementFailure::Inverted { volume_m3 } => (
            FailureKind::InvertedElement,
            format!(
                "{} inverted: volume {volume_m3:.3e} m^3",
                ws.element_label(e)
            ),
        ),
        ElementFailure::NonFinite => (
            FailureKind::NonFinite,
            format!("{} produced a non-finite stress", ws.element_label(e)),
        ),
    };
    failure.raise(NumericalFailure {
        kind,
        step: clock.step,
        time_s: clock.time_s,
        entity: Some(entity),
        body: Some(body),
        message,
    });
}
