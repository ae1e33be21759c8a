//! The SPH workspace: what kerf knows about the fluid bodies, and the dense arrays the
//! stages gather the particle components into.
//!
//! Each step the NeighbourGrid stage copies the particle columns (by [`ParticleSlot`](crate::components::ParticleSlot)) into
//! slot arrays, adds the boundary ghosts, sorts real particles and ghosts together by cell
//! (counting sort) and gathers every array in that order, so the pair loops read memory in
//! order; then it builds the neighbour lists. The KernelSums stage runs the pair passes on
//! the sorted arrays and writes density, pressure and acceleration back to the components.
//! The ECS stays the source of truth: nothing here survives a step except configuration and
//! the slot arrays of this step's results that Integrate needs.

use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

use super::boundaries::{FluidBoundaries, Ghost, GhostBuilder};
use super::eos::FluidMaterial;
use super::kernel_sums::{ChunkForces, DensityOut, ForceOut, PairParams, ParticleArrays};
use super::kernels::Kernel;
use super::neighbour_grid::{CellGrid, NeighbourLists};
use crate::components::BodyId;
use crate::counters::SphCounters;
use crate::parallel::gather;

/// How density is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DensityMethod {
    /// Integrate the continuity equation (works with free surfaces; the default).
    #[default]
    Continuity,
    /// `rho = sum m W` each step (only for flows without free surfaces: particles near a
    /// surface have too few neighbours and come out too light).
    Summation,
}

/// Variable smoothing length: `h = h0 (rho0/rho)^(1/3)` in compression, so the neighbour
/// count stays about constant as the jet compresses at the stagnation zone; never above
/// `h0`. Expanding spray would otherwise grow h without bound, and with it the grid's one
/// cell size: in the jet-on-plate run the spray thins to 1% of rho0, h grew 4.6 times and
/// the neighbour search took three quarters of the step.
pub fn variable_smoothing_length(h0_m: f64, rho0: f64, rho: f64) -> f64 {
    h0_m * compression_scale(rho0, rho)
}

/// `(rho0 / max(rho, rho0))^(1/3)`: the factor by which compression shrinks a length, 1
/// where the fluid is not compressed (or `rho` is not a number). The cube root is taken
/// only for compressed particles: it is a slow library call, and most of a jet is at
/// about its rest density.
#[inline]
pub fn compression_scale(rho0: f64, rho: f64) -> f64 {
    if rho > rho0 { (rho0 / rho).cbrt() } else { 1.0 }
}

/// The scene's SPH method choices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphParams {
    /// The smoothing kernel.
    pub kernel: Kernel,
    /// Initial smoothing length over the initial particle spacing.
    pub smoothing_ratio: f64,
    /// `h = h0 (rho0/max(rho, rho0))^(1/3)` each step (keeps the neighbour count as the
    /// fluid compresses, see [`variable_smoothing_length`]); otherwise h stays h0.
    pub variable_smoothing: bool,
    /// Monaghan artificial viscosity (the largest alpha, and beta).
    pub alpha: f64,
    /// Monaghan's beta.
    pub beta: f64,
    /// With the viscosity switch: the alpha of smooth flow, and the decay constant
    /// ([`super::kernel_sums::viscosity_switch`]). `None`: alpha is constant.
    pub alpha_min: Option<f64>,
    /// The viscosity switch's decay time in units of h/c: alpha relaxes over `alpha_decay h / c`.
    pub alpha_decay: f64,
    /// delta-SPH density diffusion coefficient (0: off; 0.1 is the usual value).
    pub density_diffusion: f64,
    /// XSPH coefficient (0: off; 0.5 is usual).
    pub xsph: f64,
    /// Monaghan artificial stress epsilon (0: off; 0.2 is usual).
    pub artificial_stress: f64,
    /// How density is computed: continuity or summation.
    pub density: DensityMethod,
    /// Courant number of the acoustic and force time-step limits.
    pub courant: f64,
    /// A particle counts as clumped when its nearest neighbour is closer than this fraction
    /// of its local spacing `(m/rho)^(1/3)`.
    pub clumping_distance_ratio: f64,
    /// Fraction of clumped particles above which a tensile-instability warning is raised.
    pub clumping_fraction_limit: f64,
    /// Scale kernel gradients by the inverse of their lattice moment (see
    /// [`super::kernel_sums`]).
    pub normalize_gradient: bool,
}

impl Default for SphParams {
    fn default() -> Self {
        Self {
            kernel: Kernel::Quadratic,
            smoothing_ratio: 1.2,
            variable_smoothing: true,
            alpha: 1.0,
            beta: 2.0,
            alpha_min: Some(0.05),
            alpha_decay: 0.2,
            density_diffusion: 0.0,
            xsph: 0.0,
            artificial_stress: 0.0,
            density: DensityMethod::Continuity,
            courant: 0.25,
            clumping_distance_ratio: 0.5,
            clumping_fraction_limit: 0.02,
            normalize_gradient: true,
        }
    }
}

/// One fluid body.
#[derive(Clone, Debug)]
pub struct FluidBody {
    /// The body's name in the scene.
    pub name: String,
    /// The body's index in the scene.
    pub body: BodyId,
    /// The body's entity (carries `Body`, `BodySummary`, `FluidSummary`).
    pub entity: Entity,
    /// Density, pressure law, viscosity and tension cut-off.
    pub material: FluidMaterial,
    /// Initial particle spacing (m) and smoothing length (m).
    pub spacing_m: f64,
    /// Initial smoothing length (m).
    pub h0_m: f64,
    /// Slot range of its particles.
    pub particles: std::ops::Range<u32>,
}

/// The SPH stages' shared state.
#[derive(Resource, Debug, Default)]
pub struct SphWorkspace {
    /// The scene's SPH method choices.
    pub params: SphParams,
    /// The fluid bodies.
    pub fluids: Vec<FluidBody>,
    /// Fluid index of each scene body (`None` for solids), by `BodyId`.
    pub fluid_of_body: Vec<Option<u16>>,
    /// Walls, symmetry planes and periodic axes the fluid sees.
    pub boundaries: FluidBoundaries,
    /// By slot.
    pub particle_entity: Vec<Entity>,
    /// By slot: the particle's fluid index.
    pub particle_fluid: Vec<u16>,

    // This step, by slot.
    /// Positions (m).
    pub slot_x: Vec<DVec3>,
    /// Velocities (m/s).
    pub slot_v: Vec<DVec3>,
    /// Masses (kg).
    pub slot_m: Vec<f64>,
    /// Smoothing lengths (m).
    pub slot_h: Vec<f64>,
    /// Densities (kg/m^3).
    pub slot_rho: Vec<f64>,
    /// Artificial-viscosity coefficients alpha.
    pub slot_alpha: Vec<f64>,
    /// Gradient normalization factors from the last density pass (kept between steps).
    pub slot_grad_scale: Vec<f64>,
    /// Whether `slot_grad_scale` has been computed (it is from the second step on).
    pub grad_scale_ready: bool,
    /// Sorted position of each slot.
    pub rank: Vec<u32>,
    /// SPH acceleration (without gravity and user terms), heating rate and XSPH correction.
    pub internal_acc: Vec<DVec3>,
    /// Viscous part of the SPH acceleration (m/s^2).
    pub dissipative_acc: Vec<DVec3>,
    /// Heating rate (W/kg).
    pub heat_rate: Vec<f64>,
    /// XSPH velocity correction (m/s).
    pub xsph: Vec<DVec3>,

    // This step, sorted.
    /// Ghosts of walls, symmetry and periodic planes.
    pub ghosts: Vec<Ghost>,
    /// Their positions (m).
    pub ghost_positions: Vec<DVec3>,
    /// Makes the ghosts (its chains kept between steps).
    pub ghost_builder: GhostBuilder,
    /// The slot each sorted position's particle data come from (a ghost's source; kept to
    /// avoid allocating every step).
    pub slot_of_sorted: Vec<u32>,
    /// Cell grid of the neighbour search.
    pub grid: CellGrid,
    /// Neighbour lists of the sorted particles.
    pub lists: NeighbourLists,
    /// Particles and ghosts in sorted order.
    pub sorted: ParticleArrays,
    /// Density pass results, by sorted position.
    pub density_out: Vec<DensityOut>,
    /// Per-step scratch of the kernel-sums stage, kept to avoid allocating every step: each
    /// slot's density, pressure, sound speed and viscosity switch, and each fluid's
    /// cavitation density.
    pub eos_scratch: Vec<[f64; 4]>,
    /// Cavitation density of each fluid (kg/m^3).
    pub cavitation_density: Vec<f64>,
    /// Force pass results, by sorted position.
    pub force_out: Vec<ForceOut>,
    /// Per-chunk reactions on walls and FE faces of the force pass, summed in chunk order.
    pub chunk_forces: Vec<ChunkForces>,

    /// Force of each wall on the fluid this step (N), by wall index, and per wall the
    /// normal force by body (positive: pushing the fluid away).
    pub wall_force_n: Vec<DVec3>,
    /// Per wall, the normal force by body (N).
    pub wall_body_normal_force_n: Vec<Vec<f64>>,
    /// Particles with a wall ghost this step, per wall.
    pub wall_particles: Vec<u32>,
    /// Power of the wall images on the fluid this step (W).
    pub boundary_power_w: f64,
    /// Energy the delta-SPH density diffusion put into the compression energy over the
    /// last density update (J): `sum_a m_a (p_a / rho_a^2) (drho_a/dt)_diffusion dt`, with
    /// `p / rho^2` the mean of the update's two ends (the compression energy's own
    /// derivative, `de/drho = p / rho^2`).
    pub diffusion_work_j: f64,
    /// Pair and particle counts of the SPH stages.
    pub counters: SphCounters,
    /// FE faces the fluid meets as mirrors this step (empty without solids).
    pub fe_faces: Vec<super::fe_mirror::FeFace>,
    /// This step's images across FE faces, and their forces on the fluid (N).
    pub fe_ghosts: Vec<super::fe_mirror::FeGhost>,
    /// Force of each FE-face image on the fluid (N), by image.
    pub fe_ghost_force_n: Vec<DVec3>,
    /// Chain of the FE-face images (0 until there are FE faces).
    pub fe_chain: u16,
    /// Walls whose pressure is binned each step (`output.wall_pressure`).
    pub wall_pressure: Vec<super::wall_pressure::WallPressure>,
    /// The scene's rigid walls (their forces on the fluid are kept by wall index).
    pub wall_count: usize,
    /// Inlets and outlets ([`super::open_boundaries`]); by slot, the inlet holding each
    /// particle ([`super::open_boundaries::FREE`] for the free ones).
    pub inflows: Vec<super::open_boundaries::Inflow>,
    /// The outlets.
    pub outlets: Vec<super::open_boundaries::Outlet>,
    /// By slot: the inlet holding the particle, or [`FREE`](super::open_boundaries::FREE).
    pub particle_inflow: Vec<u16>,
    /// Each particle's kinetic energy in the last step's balance (J, by slot; kept with
    /// outlets, to book what a removed particle takes out).
    pub slot_kinetic_j: Vec<f64>,
    /// Energy the inlets and outlets brought in this step (J; created less removed
    /// particles' energy), and the work of the constraint holding the buffers' density
    /// over the last density update (J).
    pub open_boundary_work_j: f64,
    /// Work of the constraint holding the buffers' density over the last density update (J).
    pub held_density_work_j: f64,
}

impl SphWorkspace {
    /// Number of particles (slots).
    pub fn particle_count(&self) -> usize {
        self.particle_entity.len()
    }

    /// Whether inlets or outlets change the particle set.
    pub fn has_open_boundaries(&self) -> bool {
        !self.inflows.is_empty() || !self.outlets.is_empty()
    }

    /// Whether an inlet's buffer holds this particle.
    #[inline]
    pub fn is_held(&self, slot: usize) -> bool {
        self.particle_inflow
            .get(slot)
            .is_some_and(|&i| i != super::open_boundaries::FREE)
    }

    /// The inlet holding this particle, if any.
    #[inline]
    pub fn held_by(&self, slot: usize) -> Option<&super::open_boundaries::Inflow> {
        match self.particle_inflow.get(slot) {
            Some(&i) if i != super::open_boundaries::FREE => Some(&self.inflows[i as usize]),
            _ => None,
        }
    }

    pub(crate) fn fluid_of_slot(&self, slot: usize) -> &FluidBody {
        &self.fluids[self.particle_fluid[slot] as usize]
    }

    /// The method constants of the pair passes.
    pub fn pair_params(&self) -> PairParams {
        let p = &self.params;
        PairParams {
            alpha: p.alpha,
            beta: p.beta,
            delta: p.density_diffusion,
            delta_sound_speed_m_s: self
                .fluids
                .iter()
                .map(|f| f.material.reference_sound_speed())
                .fold(0.0, f64::max),
            artificial_stress: p.artificial_stress,
            spacing_over_h: 1.0 / p.smoothing_ratio,
            xsph: p.xsph,
            viscous: self.fluids.iter().any(|f| f.material.viscosity_pa_s > 0.0),
            summation: p.density == DensityMethod::Summation,
            density_dt_s: 0.0,
            fe_chain: self.fe_chain,
            wall_pairs: !self.wall_pressure.is_empty(),
        }
    }

    /// Builds ghosts, sorts everything by cell and builds the neighbour lists, from the slot
    /// arrays `slot_x, slot_v, slot_m, slot_h, slot_rho` (filled by the caller).
    pub fn sort_and_list(&mut self) {
        let n = self.particle_count();
        self.slot_grad_scale.resize(n, 1.0);
        let h_max = self
            .slot_h
            .par_iter()
            .with_min_len(crate::parallel::MIN_ROWS_PER_TASK)
            .cloned()
            .reduce(|| 0.0, f64::max);
        let support = 2.0 * h_max;
        let fluid_body: Vec<u16> = self.fluids.iter().map(|f| f.body.0).collect();
        let particle_fluid = &self.particle_fluid;
        self.ghost_builder.build(
            &self.boundaries,
            &self.slot_x,
            |slot| fluid_body[particle_fluid[slot] as usize],
            support,
            &mut self.ghosts,
            &mut self.ghost_positions,
        );
        // Images across the FE faces, each particle in its nearest face.
        self.fe_ghosts = if self.fe_faces.is_empty() {
            Vec::new()
        } else {
            self.fe_chain = self.ghost_builder.fe_chain();
            super::fe_mirror::images(&self.fe_faces, &self.slot_x, &self.slot_v, support)
        };
        if !self.fe_ghosts.is_empty() {
            // Images of the images across the symmetry planes and periodic faces.
            let positions: Vec<DVec3> = self.fe_ghosts.iter().map(|g| g.position).collect();
            let (mut corner, mut corner_x) = (Vec::new(), Vec::new());
            let sources: Vec<u32> = self.fe_ghosts.iter().map(|g| g.source).collect();
            self.ghost_builder.build(
                &self.boundaries,
                &positions,
                |i| fluid_body[particle_fluid[sources[i] as usize] as usize],
                support,
                &mut corner,
                &mut corner_x,
            );
            let direct = self.fe_ghosts.len();
            for (c, x) in corner.iter().zip(corner_x) {
                let base = self.fe_ghosts[c.source as usize];
                let chain = &self.ghost_builder.chains[c.chain as usize];
                self.fe_ghosts.push(super::fe_mirror::FeGhost {
                    position: x,
                    velocity: chain.velocity.apply(base.velocity),
                    reaction_map: chain.velocity.m.inverse(),
                    ..base
                });
            }
            debug_assert!(self.fe_ghosts.len() >= direct);
        }
        for g in self.fe_ghosts.iter_mut() {
            g.ghost = self.ghosts.len() as u32;
            self.ghosts.push(Ghost {
                source: g.source,
                chain: self.fe_chain,
            });
            self.ghost_positions.push(g.position);
        }
        // Real particles then ghosts, sorted together.
        let mut all = std::mem::take(&mut self.ghost_positions);
        let ng = all.len();
        all.splice(0..0, self.slot_x.iter().copied());
        self.grid.rebuild(&all, support);
        all.drain(0..n);
        self.ghost_positions = all;

        let total = n + ng;
        self.sorted.resize(total);
        self.rank.resize(n, 0);
        let mut ghost_rank = vec![0u32; ng];
        for (k, &e) in self.grid.order.iter().enumerate() {
            let e = e as usize;
            if e < n {
                self.rank[e] = k as u32;
            } else {
                ghost_rank[e - n] = k as u32;
            }
        }
        // Gathered into sorted order in parallel, each sorted slot written by its own task
        // (it was a serial scatter by slot).
        let fe_offset = self.ghosts.len() - self.fe_ghosts.len();
        let src = Sources {
            order: &self.grid.order,
            n,
            ghosts: &self.ghosts,
        };
        let viscosity: Vec<f64> = self
            .fluids
            .iter()
            .map(|f| f.material.viscosity_pa_s)
            .collect();
        let (slot_x, slot_v) = (&self.slot_x, &self.slot_v);
        let (ghost_x, chains) = (&self.ghost_positions, &self.ghost_builder.chains);
        let (fe_ghosts, fe_chain) = (&self.fe_ghosts, self.fe_chain);
        let particle_fluid = &self.particle_fluid;
        let s = &mut self.sorted;
        gather(&mut s.x, |k| match src.of(k) {
            Source::Real(slot) => slot_x[slot],
            Source::Ghost(g) => ghost_x[g],
        });
        gather(&mut s.v, |k| match src.of(k) {
            Source::Real(slot) => slot_v[slot],
            Source::Ghost(g) => {
                let ghost = &src.ghosts[g];
                if fe_chain != 0 && ghost.chain == fe_chain {
                    fe_ghosts[g - fe_offset].velocity
                } else {
                    chains[ghost.chain as usize]
                        .velocity
                        .apply(slot_v[ghost.source as usize])
                }
            }
        });
        gather(&mut s.chain, |k| match src.of(k) {
            Source::Real(_) => 0,
            Source::Ghost(g) => src.ghosts[g].chain,
        });
        // The slot each sorted position takes its particle data from (a ghost's source),
        // resolved once for the gathers below.
        let mut slot_of = std::mem::take(&mut self.slot_of_sorted);
        slot_of.resize(total, 0);
        gather(&mut slot_of, |k| src.slot(k) as u32);
        let slot = |k: usize| slot_of[k] as usize;
        gather(&mut s.m, |k| self.slot_m[slot(k)]);
        gather(&mut s.h, |k| self.slot_h[slot(k)]);
        gather(&mut s.rho, |k| self.slot_rho[slot(k)]);
        gather(&mut s.mu, |k| viscosity[particle_fluid[slot(k)] as usize]);
        gather(&mut s.grad_scale, |k| self.slot_grad_scale[slot(k)]);
        gather(&mut s.alpha, |k| self.slot_alpha[slot(k)]);
        gather(&mut s.fluid, |k| particle_fluid[slot(k)]);
        let rank = &self.rank;
        gather(&mut s.source, |k| rank[slot(k)]);
        self.slot_of_sorted = slot_of;
        self.wall_particles.clear();
        self.wall_particles.resize(self.boundaries.mirrors.len(), 0);
        for g in &self.ghosts {
            let mask = self.ghost_builder.chains[g.chain as usize].mirror_mask;
            let w = mask.trailing_zeros() as usize;
            if mask.count_ones() == 1 && w < self.wall_particles.len() {
                self.wall_particles[w] += 1;
            }
        }
        for g in self.fe_ghosts.iter_mut() {
            g.sorted = ghost_rank[g.ghost as usize];
        }
        let chain = &self.sorted.chain;
        self.lists
            .build(&self.grid, &self.sorted.x, &self.sorted.h, |k| {
                chain[k] == 0
            });
        self.counters = SphCounters {
            particles: n as u64,
            ghosts: ng as u64,
            pair_interactions: self.lists.pair_count(),
            cells: self.grid.cell_count() as u64,
        };
    }

    /// Stores each real particle's new density, pressure, sound speed and viscosity
    /// coefficient (`eos[slot]`, from the equation of state) at its sorted position, and
    /// copies them to its ghosts, with the hydrostatic increment of the body force
    /// `gravity` for wall images. In gather form: every sorted position reads its source,
    /// in parallel.
    pub fn store_equation_of_state(&mut self, eos: &[[f64; 4]], gravity: DVec3) {
        let s = &mut self.sorted;
        let (x, chain, source) = (&s.x, &s.chain, &s.source);
        let (slot_of, chains) = (&self.slot_of_sorted, &self.ghost_builder.chains);
        s.rho
            .par_iter_mut()
            .zip(s.p.par_iter_mut())
            .zip(s.c.par_iter_mut())
            .zip(s.alpha.par_iter_mut())
            .zip(s.p_over_rho2.par_iter_mut())
            .enumerate()
            .with_min_len(crate::parallel::MIN_ROWS_PER_TASK)
            .for_each(|(k, ((((rho, p), c), alpha), p_over_rho2))| {
                [*rho, *p, *c, *alpha] = eos[slot_of[k] as usize];
                let ghost = &chains[chain[k] as usize];
                if chain[k] != 0 && gravity != DVec3::ZERO && !ghost.is_periodic_only() {
                    let src = source[k] as usize;
                    let dx = x[k] - (x[src] + ghost.periodic_shift);
                    let dp = *rho * gravity.dot(dx);
                    *p += dp;
                    *rho += dp / (*c * *c);
                }
                *p_over_rho2 = *p / (*rho * *rho);
            });
    }

    /// Sets the gradient normalization factors from the density pass just run: by slot for
    /// the next step, and (`now`) in the sorted arrays for this one.
    pub fn update_gradient_scale(&mut self, now: bool) {
        let n = self.particle_count();
        self.slot_grad_scale.resize(n, 1.0);
        let (rank, density_out) = (&self.rank, &self.density_out);
        gather(&mut self.slot_grad_scale, |slot| {
            super::kernel_sums::gradient_scale(density_out[rank[slot] as usize].gradient_moment)
        });
        self.grad_scale_ready = true;
        if now {
            let (slot_of, scale) = (&self.slot_of_sorted, &self.slot_grad_scale);
            gather(&mut self.sorted.grad_scale, |k| scale[slot_of[k] as usize]);
        }
    }

    /// Whether each ghost chain images a wall.
    pub fn wall_chains(&self) -> Vec<bool> {
        self.ghost_builder
            .chains
            .iter()
            .map(|c| c.mirror_mask != 0)
            .collect()
    }

    /// Sums the chunks' forces of the FE-face images on the fluid, per image.
    pub fn collect_fe_forces(&mut self) {
        self.fe_ghost_force_n.clear();
        self.fe_ghost_force_n
            .resize(self.fe_ghosts.len(), DVec3::ZERO);
        if self.fe_ghosts.is_empty() {
            return;
        }
        let mut index = std::collections::HashMap::with_capacity(self.fe_ghosts.len());
        for (i, g) in self.fe_ghosts.iter().enumerate() {
            index.insert(g.sorted, i);
        }
        for c in &self.chunk_forces {
            for (k, _, f) in &c.fe {
                if let Some(&i) = index.get(k) {
                    self.fe_ghost_force_n[i] += *f;
                }
            }
        }
    }

    /// Sums the chunks' ghost forces into the force of each wall on the fluid: each chain's
    /// force on the particles, projected on the normal of every wall it mirrors in (a corner
    /// image pushes on both walls); a single-wall image also gives the wall its tangential
    /// (viscous) part. Per body, the normal components.
    pub fn collect_wall_forces(&mut self, walls: usize, bodies: usize) {
        self.wall_force_n.clear();
        self.wall_force_n.resize(walls, DVec3::ZERO);
        self.wall_body_normal_force_n.resize(walls, Vec::new());
        for w in self.wall_body_normal_force_n.iter_mut() {
            w.clear();
            w.resize(bodies, 0.0);
        }
        let chains = self.ghost_builder.chains.len();
        let mut by_chain = vec![DVec3::ZERO; chains * self.fluids.len()];
        for c in &self.chunk_forces {
            for (i, f) in c.by_chain.iter().enumerate() {
                by_chain[i] += *f;
            }
        }
        for (i, f) in by_chain.iter().enumerate() {
            let (fluid, chain) = (i / chains, &self.ghost_builder.chains[i % chains]);
            if chain.mirror_mask == 0 || *f == DVec3::ZERO {
                continue;
            }
            let body = self.fluids[fluid].body.0 as usize;
            let single = chain.mirror_mask.count_ones() == 1;
            for (m, mirror) in self.boundaries.mirrors.iter().enumerate() {
                if chain.mirror_mask & (1 << m) == 0 {
                    continue;
                }
                let Some(wall) = mirror.wall else {
                    continue;
                };
                let normal = f.dot(mirror.normal);
                self.wall_force_n[wall] += if single { *f } else { normal * mirror.normal };
                if body < bodies {
                    self.wall_body_normal_force_n[wall][body] += normal;
                }
            }
        }
    }
}

/// Where a sorted position's data come from: a real particle's slot or a ghost's index.
enum Source {
    Real(usize),
    Ghost(usize),
}

/// The sort's order read back: sorted position -> real slot or ghost.
struct Sources<'a> {
    order: &'a [u32],
    n: usize,
    ghosts: &'a [Ghost],
}

impl Sources<'_> {
    #[inline]
    fn of(&self, k: usize) -> Source {
        let e = self.order[k] as usize;
        if e < self.n {
            Source::Real(e)
        } else {
            Source::Ghost(e - self.n)
        }
    }

    /// The real particle's slot (a ghost's source).
    #[inline]
    fn slot(&self, k: usize) -> usize {
        match self.of(k) {
            Source::Real(slot) => slot,
            Source::Ghost(g) => self.ghosts[g].source as usize,
        }
    }
}
