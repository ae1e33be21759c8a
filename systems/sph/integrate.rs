//! The particles' part of stage Integrate: the same leapfrog as the FE nodes,
//! `v(n+1/2) = v(n-1/2) + a(n) (dt(n-1) + dt(n))/2`, `x(n+1) = x(n) + dt(n) (v(n+1/2) + xsph)`,
//! then periodic wrapping, the wall guard, the smoothing-length update and the energy
//! bookkeeping of the fluid bodies.

use bevy_ecs::prelude::*;
use glam::DVec3;

use super::boundaries::reflect_from_wall;
use super::workspace::SphWorkspace;
use crate::components::*;
use crate::counters::StageTimings;
use crate::resources::*;
use crate::solid::integrate::EnergyLedger;

type ParticleQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static ParticleSlot,
        &'static Acceleration,
        &'static Density,
        &'static mut Velocity,
        &'static mut Position,
        &'static mut SmoothingLength,
        &'static mut DissipatedEnergy,
    ),
    With<SphParticle>,
>;

/// Per-fluid sums of one step.
#[derive(Clone, Copy, Debug, Default)]
struct FluidSums {
    kinetic_before_j: f64,
    kinetic_after_j: f64,
    momentum: DVec3,
    max_speed_m_s: f64,
    fastest: Option<Entity>,
    heat_j: f64,
    external_j: f64,
    reflections: u64,
    first_non_finite: Option<Entity>,
}

/// The particle leapfrog.
#[allow(clippy::too_many_arguments)]
pub fn leapfrog(
    mut ws: ResMut<SphWorkspace>,
    clock: Res<SimClock>,
    mut failure: ResMut<Failure>,
    mut ledger: ResMut<EnergyLedger>,
    mut timings: ResMut<StageTimings>,
    mut particles: ParticleQuery,
    mut bodies: Query<(&mut BodySummary, &mut FluidSummary)>,
    mut heat_trapezoid: Local<Vec<(f64, f64)>>,
) {
    let ws = &mut *ws;
    let (dt, dt_avg) = (clock.dt_s, 0.5 * (clock.dt_prev_s + clock.dt_s));
    let mut sums = vec![FluidSums::default(); ws.fluids.len()];
    // Outlets book what a removed particle carried (kept only then).
    let kept = if ws.outlets.is_empty() {
        0
    } else {
        ws.particle_count()
    };
    ws.slot_kinetic_j.resize(kept, 0.0);
    let variable_h = ws.params.variable_smoothing;
    for (slot, acc, rho, mut v, mut x, mut h, mut heat) in particles.iter_mut() {
        let s = slot.0 as usize;
        let fi = ws.particle_fluid[s] as usize;
        let fluid = &ws.fluids[fi];
        let m = ws.slot_m[s];
        let sum = &mut sums[fi];
        let v_old = v.0;
        let v_new = v_old + acc.0 * dt_avg;
        let mut x_new = x.0 + dt * (v_new + ws.xsph[s]);
        for axis in &ws.boundaries.periodic {
            x_new[axis.axis] = axis.wrap(x_new[axis.axis]);
        }
        let mut v_final = v_new;
        for wall in &ws.boundaries.mirrors {
            if wall
                .bodies
                .as_ref()
                .is_none_or(|b| b.contains(&fluid.body.0))
                && reflect_from_wall(wall, &mut x_new, &mut v_final)
            {
                sum.reflections += 1;
            }
        }
        if !(x_new.is_finite() && v_final.is_finite()) && sum.first_non_finite.is_none() {
            sum.first_non_finite = Some(ws.particle_entity[s]);
        }
        let v_mean = 0.5 * (v_old + v_new);
        let (kinetic_before, kinetic_after) = (
            0.5 * m * v_old.length_squared(),
            0.5 * m * v_new.length_squared(),
        );
        sum.kinetic_before_j += kinetic_before;
        sum.kinetic_after_j += kinetic_after;
        if let Some(k) = ws.slot_kinetic_j.get_mut(s) {
            *k = 0.5 * (kinetic_before + kinetic_after);
        }
        sum.external_j += m * (acc.0 - ws.internal_acc[s]).dot(v_mean) * dt_avg;
        // The heat of the balance is the kinetic energy the dissipative forces remove, with
        // the same mid-step velocity as the kinetic energy (their pair-by-pair heating, used
        // for `DissipatedEnergy`, sums to the same at the semi-discrete level).
        sum.heat_j -= m * ws.dissipative_acc[s].dot(v_mean) * dt_avg;
        sum.momentum += m * v_final;
        let speed = v_final.length();
        if speed > sum.max_speed_m_s || sum.fastest.is_none() {
            sum.max_speed_m_s = speed;
            sum.fastest = Some(ws.particle_entity[s]);
        }
        heat.0 += ws.heat_rate[s] * dt_avg;
        v.0 = v_final;
        x.0 = x_new;
        if variable_h {
            h.0 = super::workspace::variable_smoothing_length(
                fluid.h0_m,
                fluid.material.density_kg_m3,
                rho.0,
            );
        }
    }

    if let Some((i, e)) = sums
        .iter()
        .enumerate()
        .find_map(|(i, s)| s.first_non_finite.map(|e| (i, e)))
    {
        let name = ws.fluids[i].name.clone();
        failure.raise(NumericalFailure {
            kind: FailureKind::NonFinite,
            step: clock.step,
            time_s: clock.time_s,
            entity: Some(e),
            body: Some(name.clone()),
            message: format!(
                "particle {e} of fluid '{name}' has a non-finite velocity or position"
            ),
        });
        return;
    }

    // Energies: kinetic as the mean of the half steps; heat, external and boundary work as
    // trapezoidal sums of the steps' inputs (see `EnergyLedger`).
    heat_trapezoid.resize(ws.fluids.len(), (0.0, 0.0));
    let mut external = 0.0;
    for (i, (f, s)) in ws.fluids.iter().zip(&sums).enumerate() {
        external += s.external_j;
        let (total, last) = &mut heat_trapezoid[i];
        *total += 0.5 * (*last + s.heat_j);
        *last = s.heat_j;
        if let Ok((mut body, mut fluid)) = bodies.get_mut(f.entity) {
            fluid.dissipated_energy_j = *total;
            fluid.wall_reflections += s.reflections;
            body.kinetic_energy_j = 0.5 * (s.kinetic_before_j + s.kinetic_after_j);
            body.internal_energy_j = fluid.compression_energy_j + *total;
            body.momentum = s.momentum;
            body.max_speed_m_s = s.max_speed_m_s;
            body.fastest_node = s.fastest;
        }
    }
    let boundary = ws.boundary_power_w * dt_avg;
    // The density diffusion's and the buffers' held density work are already the energy of
    // a whole density update; what the open boundaries brought in or took out is the
    // energy of the particles as they were booked.
    ledger.external_work_j += 0.5 * (ledger.last_fluid_external_j + external)
        + 0.5 * (ledger.last_fluid_boundary_j + boundary)
        + ws.diffusion_work_j
        + ws.held_density_work_j
        + ws.open_boundary_work_j;
    ledger.contact_work_j += 0.5 * (ledger.last_fluid_boundary_j + boundary);
    ledger.last_fluid_external_j = external;
    ledger.last_fluid_boundary_j = boundary;
    timings.counts.points_integrated += ws.particle_count() as u64;
}
