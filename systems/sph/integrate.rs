//! The particles' part of stage Integrate: the same leapfrog as the FE nodes,
//! `v(n+1/2) = v(n-1/2) + a(n) (dt(n-1) + dt(n))/2`, `x(n+1) = x(n) + dt(n) (v(n+1/2) + xsph)`,
//! then periodic wrapping, the wall guard, the smoothing-length update and the energy
//! bookkeeping of the fluid bodies.

use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

use super::boundaries::reflect_from_wall;
use super::workspace::SphWorkspace;
use crate::components::*;
use crate::counters::StageTimings;
use crate::parallel::REDUCE_CHUNK;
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

impl FluidSums {
    /// The sums of `self`'s particles followed by `next`'s (the fastest is the first
    /// particle of the largest speed, as in one sequential pass).
    fn then(mut self, next: &FluidSums) -> FluidSums {
        self.kinetic_before_j += next.kinetic_before_j;
        self.kinetic_after_j += next.kinetic_after_j;
        self.momentum += next.momentum;
        if next.fastest.is_some()
            && (next.max_speed_m_s > self.max_speed_m_s || self.fastest.is_none())
        {
            self.max_speed_m_s = next.max_speed_m_s;
            self.fastest = next.fastest;
        }
        self.heat_j += next.heat_j;
        self.external_j += next.external_j;
        self.reflections += next.reflections;
        self.first_non_finite = self.first_non_finite.or(next.first_non_finite);
        self
    }
}

/// One particle's step: what it reads and the components it writes.
struct ParticleStep<'a> {
    acc: DVec3,
    rho: f64,
    v: &'a mut DVec3,
    x: &'a mut DVec3,
    h: &'a mut f64,
    heat: &'a mut f64,
}

/// The leapfrog of the particle in `slot`, its sums added to `sums` (per fluid); returns
/// its kinetic energy (the mean of the half steps').
fn advance(
    ws: &SphWorkspace,
    slot: usize,
    (dt, dt_avg): (f64, f64),
    p: ParticleStep,
    sums: &mut [FluidSums],
) -> f64 {
    let fi = ws.particle_fluid[slot] as usize;
    let fluid = &ws.fluids[fi];
    let m = ws.slot_m[slot];
    let sum = &mut sums[fi];
    let v_old = *p.v;
    let v_new = v_old + p.acc * dt_avg;
    let mut x_new = *p.x + dt * (v_new + ws.xsph[slot]);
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
        sum.first_non_finite = Some(ws.particle_entity[slot]);
    }
    let v_mean = 0.5 * (v_old + v_new);
    let (kinetic_before, kinetic_after) = (
        0.5 * m * v_old.length_squared(),
        0.5 * m * v_new.length_squared(),
    );
    sum.kinetic_before_j += kinetic_before;
    sum.kinetic_after_j += kinetic_after;
    sum.external_j += m * (p.acc - ws.internal_acc[slot]).dot(v_mean) * dt_avg;
    // The heat of the balance is the kinetic energy the dissipative forces remove, with
    // the same mid-step velocity as the kinetic energy (their pair-by-pair heating, used
    // for `DissipatedEnergy`, sums to the same at the semi-discrete level).
    sum.heat_j -= m * ws.dissipative_acc[slot].dot(v_mean) * dt_avg;
    sum.momentum += m * v_final;
    let speed = v_final.length();
    if speed > sum.max_speed_m_s || sum.fastest.is_none() {
        sum.max_speed_m_s = speed;
        sum.fastest = Some(ws.particle_entity[slot]);
    }
    *p.heat += ws.heat_rate[slot] * dt_avg;
    *p.v = v_final;
    *p.x = x_new;
    if ws.params.variable_smoothing {
        *p.h = super::workspace::variable_smoothing_length(
            fluid.h0_m,
            fluid.material.density_kg_m3,
            p.rho,
        );
    }
    0.5 * (kinetic_before + kinetic_after)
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
    let steps = (clock.dt_s, 0.5 * (clock.dt_prev_s + clock.dt_s));
    let fluids = ws.fluids.len();
    let n = ws.particle_count();
    // Outlets book what a removed particle carried (kept only then).
    let kept = if ws.outlets.is_empty() { 0 } else { n };
    let mut slot_kinetic = std::mem::take(&mut ws.slot_kinetic_j);
    slot_kinetic.resize(kept, 0.0);
    let dense = kept == 0 && dense_columns!(particles, n).is_some();
    let ws_ref = &*ws;
    let sums = if dense {
        // One table in slot order: fixed chunks of the columns in parallel, their sums
        // combined in chunk order.
        let (_, acc, rho, mut v, mut x, mut h, mut heat) =
            particles.contiguous_iter_mut().unwrap().next().unwrap();
        let chunk_sums: Vec<Vec<FluidSums>> = v
            .par_chunks_mut(REDUCE_CHUNK)
            .zip(x.par_chunks_mut(REDUCE_CHUNK))
            .zip(h.par_chunks_mut(REDUCE_CHUNK))
            .zip(heat.par_chunks_mut(REDUCE_CHUNK))
            .enumerate()
            .map(|(c, (((v, x), h), heat))| {
                let mut sums = vec![FluidSums::default(); fluids];
                let lo = c * REDUCE_CHUNK;
                for (i, (((v, x), h), heat)) in v.iter_mut().zip(x).zip(h).zip(heat).enumerate() {
                    let slot = lo + i;
                    let step = ParticleStep {
                        acc: acc[slot].0,
                        rho: rho[slot].0,
                        v: &mut v.0,
                        x: &mut x.0,
                        h: &mut h.0,
                        heat: &mut heat.0,
                    };
                    advance(ws_ref, slot, steps, step, &mut sums);
                }
                sums
            })
            .collect();
        chunk_sums
            .iter()
            .fold(vec![FluidSums::default(); fluids], |all, chunk| {
                all.iter().zip(chunk).map(|(a, b)| a.then(b)).collect()
            })
    } else {
        let mut sums = vec![FluidSums::default(); fluids];
        for (slot, acc, rho, mut v, mut x, mut h, mut heat) in particles.iter_mut() {
            let s = slot.0 as usize;
            let step = ParticleStep {
                acc: acc.0,
                rho: rho.0,
                v: &mut v.0,
                x: &mut x.0,
                h: &mut h.0,
                heat: &mut heat.0,
            };
            let kinetic = advance(ws_ref, s, steps, step, &mut sums);
            if let Some(k) = slot_kinetic.get_mut(s) {
                *k = kinetic;
            }
        }
        sums
    };
    ws.slot_kinetic_j = slot_kinetic;
    let dt_avg = steps.1;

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
