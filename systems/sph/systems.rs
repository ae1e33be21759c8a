//! The ECS systems of the SPH stages NeighbourGrid and KernelSums: gather the particle
//! components, run the plain functions of [`super::neighbour_grid`] and
//! [`super::kernel_sums`] on the workspace arrays, and write the results back.

use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

use super::kernel_sums::{density_pass, force_pass};
use super::workspace::{DensityMethod, SphWorkspace};
use crate::components::*;
use crate::parallel::{argmin, chunked_reduce, chunked_sum, gather};
use crate::resources::*;

type GatherQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static ParticleSlot,
        &'static Position,
        &'static Velocity,
        &'static Mass,
        &'static SmoothingLength,
        &'static Density,
        &'static ViscosityAlpha,
    ),
    With<SphParticle>,
>;

/// Stage NeighbourGrid: gathers positions, velocities, masses, smoothing lengths and
/// densities, builds the boundary ghosts, sorts by cell and builds the neighbour lists.
pub fn neighbour_grid(mut ws: ResMut<SphWorkspace>, particles: GatherQuery) {
    let ws = &mut *ws;
    let n = ws.particle_count();
    ws.slot_x.resize(n, DVec3::ZERO);
    ws.slot_v.resize(n, DVec3::ZERO);
    ws.slot_m.resize(n, 0.0);
    ws.slot_h.resize(n, 0.0);
    ws.slot_rho.resize(n, 0.0);
    ws.slot_alpha.resize(n, 0.0);
    if let Some((_, x, v, m, h, rho, alpha)) = dense_columns!(particles, n) {
        // One table in slot order (no particle removed): its columns are copied in parallel.
        gather(&mut ws.slot_x, |i| x[i].0);
        gather(&mut ws.slot_v, |i| v[i].0);
        gather(&mut ws.slot_m, |i| m[i].0);
        gather(&mut ws.slot_h, |i| h[i].0);
        gather(&mut ws.slot_rho, |i| rho[i].0);
        gather(&mut ws.slot_alpha, |i| alpha[i].0);
    } else {
        for (slot, x, v, m, h, rho, alpha) in particles.iter() {
            let s = slot.0 as usize;
            ws.slot_x[s] = x.0;
            ws.slot_v[s] = v.0;
            ws.slot_m[s] = m.0;
            ws.slot_h[s] = h.0;
            ws.slot_rho[s] = rho.0;
            ws.slot_alpha[s] = alpha.0;
        }
    }
    ws.sort_and_list();
}

type WriteBackQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static ParticleSlot,
        &'static mut Density,
        &'static mut Pressure,
        &'static mut DensityRate,
        &'static mut Acceleration,
        &'static mut ViscosityAlpha,
    ),
    With<SphParticle>,
>;

/// Stage KernelSums: density (continuity or summation), pressure, and the force pass;
/// writes Density, Pressure, DensityRate and Acceleration (SPH plus gravity), pushes the
/// SPH time-step limits and updates the fluid summaries.
#[allow(clippy::too_many_arguments)]
pub fn kernel_sums(
    mut ws: ResMut<SphWorkspace>,
    clock: Res<SimClock>,
    gravity: Option<Res<Gravity>>,
    mut failure: ResMut<Failure>,
    mut limits: ResMut<TimeStepLimits>,
    mut events: ResMut<EventLog>,
    mut particles: WriteBackQuery,
    mut summaries: Query<&mut FluidSummary>,
    mut warned: Local<Vec<bool>>,
) {
    let ws = &mut *ws;
    let g = gravity.map_or(DVec3::ZERO, |g| g.0);
    let n = ws.particle_count();
    let params = super::kernel_sums::PairParams {
        density_dt_s: clock.dt_prev_s,
        ..ws.pair_params()
    };
    let kernel = ws.params.kernel;
    let wall_chains = ws.wall_chains();
    crate::with_kernel!(kernel, k => density_pass(k, &ws.sorted, &ws.lists, &params, &wall_chains, &mut ws.density_out));
    if ws.params.normalize_gradient {
        if !ws.grad_scale_ready {
            // First step: the factors of the initial configuration, then the real pass.
            ws.update_gradient_scale(true);
            crate::with_kernel!(kernel, k => density_pass(k, &ws.sorted, &ws.lists, &params, &wall_chains, &mut ws.density_out));
        }
        ws.update_gradient_scale(false);
    }

    // Density and pressure of the real particles.
    let dt_prev = clock.dt_prev_s;
    // In parallel by slot into kept buffers (gather form), then stored by sorted position.
    let mut cavitation = std::mem::take(&mut ws.cavitation_density);
    cavitation.clear();
    cavitation.extend(ws.fluids.iter().map(|f| f.material.cavitation_density()));
    let mut eos = std::mem::take(&mut ws.eos_scratch);
    eos.resize(n, [0.0; 4]);
    let ws_ref = &*ws;
    eos.par_iter_mut()
        .enumerate()
        .with_min_len(1024)
        .for_each(|(slot, e)| *e = equation_of_state(ws_ref, slot, dt_prev, &cavitation));
    ws.cavitation_density = cavitation;
    ws.diffusion_work_j = if ws.params.density_diffusion > 0.0 {
        let ws_ref = &*ws;
        crate::parallel::chunked_sum(0..n, |slot| {
            let k = ws_ref.rank[slot] as usize;
            let [rho, p, ..] = eos[slot];
            let rho_old = ws_ref.sorted.rho[k];
            let material = &ws_ref.fluids[ws_ref.particle_fluid[slot] as usize].material;
            let old = material.pressure(rho_old) / (rho_old * rho_old);
            let mean = 0.5 * (old + p / (rho * rho));
            ws_ref.slot_m[slot] * mean * ws_ref.density_out[k].diffusion_rate * dt_prev
        })
    } else {
        0.0
    };
    // The work of holding the inlet buffers' density: what the pair sums would have put
    // into their compression energy, m (p/rho^2) drho/dt dt, taken out by the constraint.
    ws.held_density_work_j = if ws.inflows.is_empty() {
        0.0
    } else {
        let ws_ref = &*ws;
        -crate::parallel::chunked_sum(0..n, |slot| {
            if !ws_ref.is_held(slot) {
                return 0.0;
            }
            let k = ws_ref.rank[slot] as usize;
            let [rho, p, ..] = eos[slot];
            ws_ref.slot_m[slot] * p / (rho * rho) * ws_ref.density_out[k].rate * dt_prev
        })
    };
    let bad = eos
        .par_iter()
        .with_min_len(crate::parallel::MIN_ROWS_PER_TASK)
        .position_first(|&[rho, p, ..]| !(rho > 0.0 && p.is_finite()));
    ws.store_equation_of_state(&eos, g);
    ws.eos_scratch = eos;
    if let Some(slot) = bad {
        let k = ws.rank[slot] as usize;
        let f = ws.fluid_of_slot(slot);
        failure.raise(NumericalFailure {
            kind: FailureKind::NonFinite,
            step: clock.step,
            time_s: clock.time_s,
            entity: Some(ws.particle_entity[slot]),
            body: Some(f.name.clone()),
            message: format!(
                "particle {} of fluid '{}' (slot {slot}) has density {:.4e} kg/m^3 and pressure {:.4e} Pa at {:?} m",
                ws.particle_entity[slot],
                f.name,
                ws.sorted.rho[k],
                ws.sorted.p[k],
                ws.sorted.x[k].to_array()
            ),
        });
        return;
    }

    let fluids = ws.fluids.len();
    ws.chunk_forces = crate::with_kernel!(kernel, k => force_pass(
        k,
        &ws.sorted,
        &ws.lists,
        &params,
        &wall_chains,
        fluids,
        &mut ws.force_out
    ));
    let wall_count = ws.wall_count;
    let body_count = ws.fluid_of_body.len();
    ws.collect_wall_forces(wall_count, body_count);
    ws.collect_fe_forces();
    if !ws.wall_pressure.is_empty() {
        let masks: Vec<u32> = ws
            .ghost_builder
            .chains
            .iter()
            .map(|c| c.mirror_mask)
            .collect();
        super::wall_pressure::bin_wall_pressure(
            &mut ws.wall_pressure,
            &ws.chunk_forces,
            &ws.sorted.x,
            &ws.sorted.chain,
            &masks,
            &ws.boundaries.mirrors,
        );
    }

    // Results by slot, and back to the components.
    ws.internal_acc.resize(n, DVec3::ZERO);
    ws.dissipative_acc.resize(n, DVec3::ZERO);
    ws.heat_rate.resize(n, 0.0);
    ws.xsph.resize(n, DVec3::ZERO);
    let (rank, force_out) = (&ws.rank, &ws.force_out);
    ws.internal_acc
        .par_iter_mut()
        .zip(ws.dissipative_acc.par_iter_mut())
        .zip(ws.heat_rate.par_iter_mut())
        .zip(ws.xsph.par_iter_mut())
        .enumerate()
        .with_min_len(1024)
        .for_each(|(slot, (((acc, dissipative), heat), xsph))| {
            let o = &force_out[rank[slot] as usize];
            *acc = o.acc;
            *dissipative = o.dissipative_acc;
            *heat = o.heat_rate;
            *xsph = o.xsph;
        });
    // An inlet's buffer moves at the fed water's velocity: its own acceleration, density
    // change and XSPH correction are discarded (its SPH acceleration stays in
    // `internal_acc`: the constraint's work is booked from it).
    if !ws.inflows.is_empty() {
        for slot in 0..n {
            if ws.is_held(slot) {
                ws.xsph[slot] = DVec3::ZERO;
            }
        }
    }
    ws.boundary_power_w = chunked_sum(0..n, |slot| force_out[rank[slot] as usize].boundary_power_w);
    // What a particle's components take from this step, by slot.
    let results = |s: usize| {
        let k = ws.rank[s] as usize;
        let (rate, acc) = if ws.is_held(s) {
            (0.0, DVec3::ZERO)
        } else {
            (ws.density_out[k].rate, ws.internal_acc[s] + g)
        };
        (
            ws.sorted.rho[k],
            ws.sorted.p[k],
            rate,
            acc,
            ws.sorted.alpha[k],
        )
    };
    if dense_columns!(particles, n).is_some() {
        // One table in slot order: the columns are written in parallel, each row by itself.
        let (_, mut rho, mut p, mut rate, mut acc, mut alpha) =
            particles.contiguous_iter_mut().unwrap().next().unwrap();
        rho.par_iter_mut()
            .zip(p.par_iter_mut())
            .zip(rate.par_iter_mut())
            .zip(acc.par_iter_mut())
            .zip(alpha.par_iter_mut())
            .enumerate()
            .with_min_len(crate::parallel::MIN_ROWS_PER_TASK)
            .for_each(|(s, ((((rho, p), rate), acc), alpha))| {
                (rho.0, p.0, rate.0, acc.0, alpha.0) = results(s);
            });
    } else {
        for (slot, mut rho, mut p, mut rate, mut acc, mut alpha) in particles.iter_mut() {
            (rho.0, p.0, rate.0, acc.0, alpha.0) = results(slot.0 as usize);
        }
    }

    // Time-step limits: acoustic (with the artificial-viscosity signal speed, Monaghan
    // 1992), force, and viscous diffusion.
    let courant = ws.params.courant;
    let sorted = &ws.sorted;
    let rank = &ws.rank;
    let force_out = &ws.force_out;
    let acoustic = argmin(0..n, |slot| {
        let k = rank[slot] as usize;
        courant * sorted.h[k] / (sorted.c[k] + sorted.v[k].length() + force_out[k].mu_max)
    });
    let force = argmin(0..n, |slot| {
        if ws.is_held(slot) {
            return f64::INFINITY;
        }
        let k = rank[slot] as usize;
        let a = (force_out[k].acc + g).length();
        if a > 0.0 {
            courant * (sorted.h[k] / a).sqrt()
        } else {
            f64::INFINITY
        }
    });
    let viscous = argmin(0..n, |slot| {
        let k = rank[slot] as usize;
        if sorted.mu[k] > 0.0 {
            0.125 * sorted.h[k] * sorted.h[k] * sorted.rho[k] / sorted.mu[k]
        } else {
            f64::INFINITY
        }
    });
    for (found, source) in [
        (acoustic, "SPH acoustic limit of particle"),
        (force, "SPH force limit of particle"),
        (viscous, "SPH viscous limit of particle"),
    ] {
        if let Some((slot, dt)) = found
            && dt.is_finite()
        {
            limits.push(TimeStepLimit {
                stable_dt_s: dt,
                source,
                entity: Some(ws.particle_entity[slot]),
                body: Some(ws.fluid_of_slot(slot).name.clone()),
                index: Some(slot as u32 - ws.fluid_of_slot(slot).particles.start),
            });
        }
    }

    // Summaries.
    warned.resize(ws.fluids.len(), false);
    let ratio = ws.params.clumping_distance_ratio;
    for (i, f) in ws.fluids.iter().enumerate() {
        let range = f.particles.start as usize..f.particles.end as usize;
        let count = range.len().max(1) as f64;
        let mut s = FluidSummary {
            particles: range.len() as u64,
            max_pressure_pa: f64::NEG_INFINITY,
            min_pressure_pa: f64::INFINITY,
            neighbours_min: u32::MAX,
            ..Default::default()
        };
        let rho0 = f.material.density_kg_m3;
        let rho_cut = ws.cavitation_density[i];
        // In parallel, combined in fixed chunks (the same sums for any thread count).
        let one = |slot: usize| {
            let k = ws.rank[slot] as usize;
            let (rho, p, m) = (ws.sorted.rho[k], ws.sorted.p[k], ws.sorted.m[k]);
            let c = ws.lists.of(k).len() as u32;
            // The local spacing: the initial one, shrunk where the fluid is compressed (an
            // expanding spray is not a clump).
            let spacing = f.spacing_m * super::workspace::compression_scale(rho0, rho);
            FluidSums {
                max_density_error: (rho / rho0 - 1.0).abs(),
                max_pressure_pa: p,
                min_pressure_pa: p,
                neighbours_min: c,
                neighbours_max: c,
                neighbours: c as u64,
                clumped: (ws.density_out[k].nearest_m < ratio * spacing) as usize,
                compression_energy_j: m * f.material.compression_energy_with_cut(rho, rho_cut),
            }
        };
        let sums = chunked_reduce(range.clone(), FluidSums::EMPTY, one, FluidSums::combine);
        s.max_density_error = sums.max_density_error;
        s.max_pressure_pa = sums.max_pressure_pa;
        s.min_pressure_pa = sums.min_pressure_pa;
        s.neighbours_min = sums.neighbours_min;
        s.neighbours_max = sums.neighbours_max;
        s.compression_energy_j = sums.compression_energy_j;
        let (neighbours, clumped) = (sums.neighbours, sums.clumped);
        s.neighbours_mean = neighbours as f64 / count;
        s.clumped_fraction = clumped as f64 / count;
        if range.is_empty() {
            s.neighbours_min = 0;
            s.max_pressure_pa = 0.0;
            s.min_pressure_pa = 0.0;
        }
        if s.clumped_fraction > ws.params.clumping_fraction_limit && !warned[i] {
            warned[i] = true;
            events.push(
                SimEvent::new(
                    &clock,
                    "tensile_instability_warning",
                    format!(
                        "fluid '{}': {:.1}% of the particles have a neighbour closer than {:.2} of their spacing \
                         (particle clumping, the SPH tensile instability; min pressure {:.3e} Pa). \
                         Remedies: artificial_stress (Monaghan 2000), or a tension cut-off (min_pressure) where the liquid may cavitate",
                        f.name,
                        100.0 * s.clumped_fraction,
                        ratio,
                        s.min_pressure_pa
                    ),
                )
                .body(f.name.clone())
                .value(s.clumped_fraction),
            );
        }
        if let Ok(mut summary) = summaries.get_mut(f.entity) {
            s.dissipated_energy_j = summary.dissipated_energy_j;
            s.wall_reflections = summary.wall_reflections;
            *summary = s;
        }
    }
}

/// Density (continuity update or summation), pressure, sound speed and viscosity switch of
/// the particle in `slot` after this step's density pass; `cavitation[fluid]` is the
/// density floor of each fluid.
fn equation_of_state(ws: &SphWorkspace, slot: usize, dt_prev: f64, cavitation: &[f64]) -> [f64; 4] {
    let k = ws.rank[slot] as usize;
    let out = &ws.density_out[k];
    // The SPH continuity rate is a sum over neighbours, not proportional to rho_a: the
    // update is linear (its density change is exactly what the pressure work of the
    // force pass assumes). Only where that would halve the density in one step (a
    // particle flying off into a spray) does it switch to d(ln rho)/dt = rho_dot/rho,
    // which keeps the density positive.
    //
    // Below the tension cut-off's density the pressure no longer changes, and the
    // continuity density is held there (the liquid cavitates: the particles part, their
    // volumes m/rho do not grow). Left free, a particle in an opening gap (water under a
    // rising particle) fell from 1000 to 1 kg/m^3 in a few steps and its p/rho^2 forces
    // flung the solid's nodes at 1e5 m/s. (Summation densities cannot run away: each
    // keeps its own kernel term.)
    let fluid = ws.particle_fluid[slot] as usize;
    let rho = match (ws.held_by(slot), ws.params.density) {
        // An inlet's buffer keeps the fed water's density.
        (Some(inflow), _) => inflow.density_kg_m3,
        (None, DensityMethod::Continuity) => {
            let rho_old = ws.sorted.rho[k];
            let linear = rho_old + dt_prev * out.rate;
            let rho = if linear > 0.5 * rho_old {
                linear
            } else {
                rho_old * (dt_prev * out.rate / rho_old).exp()
            };
            rho.max(cavitation[fluid])
        }
        (None, DensityMethod::Summation) => out.sum,
    };
    let material = &ws.fluids[fluid].material;
    let p = material.pressure(rho);
    let c = material.sound_speed(rho);
    let s = &ws.sorted;
    let alpha = match ws.params.alpha_min {
        Some(alpha_min) => super::kernel_sums::viscosity_switch(
            s.alpha[k],
            out.rate / rho,
            alpha_min,
            ws.params.alpha,
            ws.params.alpha_decay,
            s.h[k],
            c,
            dt_prev,
        ),
        None => s.alpha[k],
    };
    [rho, p, c, alpha]
}

/// One fluid's summary sums over its particles (see [`FluidSummary`]).
#[derive(Clone, Copy, Debug)]
struct FluidSums {
    max_density_error: f64,
    max_pressure_pa: f64,
    min_pressure_pa: f64,
    neighbours_min: u32,
    neighbours_max: u32,
    neighbours: u64,
    clumped: usize,
    compression_energy_j: f64,
}

impl FluidSums {
    const EMPTY: FluidSums = FluidSums {
        max_density_error: 0.0,
        max_pressure_pa: f64::NEG_INFINITY,
        min_pressure_pa: f64::INFINITY,
        neighbours_min: u32::MAX,
        neighbours_max: 0,
        neighbours: 0,
        clumped: 0,
        compression_energy_j: 0.0,
    };

    fn combine(a: FluidSums, b: FluidSums) -> FluidSums {
        FluidSums {
            max_density_error: a.max_density_error.max(b.max_density_error),
            max_pressure_pa: a.max_pressure_pa.max(b.max_pressure_pa),
            min_pressure_pa: a.min_pressure_pa.min(b.min_pressure_pa),
            neighbours_min: a.neighbours_min.min(b.neighbours_min),
            neighbours_max: a.neighbours_max.max(b.neighbours_max),
            neighbours: a.neighbours + b.neighbours,
            clumped: a.clumped + b.clumped,
            compression_energy_j: a.compression_energy_j + b.compression_energy_j,
        }
    }
}
