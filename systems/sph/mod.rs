//! SPH fluids: weakly compressible smoothed particle hydrodynamics with a barotropic EOS.
//!
//! One file per method or stage:
//! - [`kernels`]: the smoothing kernels (quadratic, cubic spline, Wendland C2) and the
//!   [`kernels::SmoothingKernel`] trait the pair loops are generic over.
//! - [`eos`]: pressure laws (linear Us-Up Mie-Gruneisen, Tait) and [`eos::FluidMaterial`].
//! - [`boundaries`]: walls as mirror planes and periodic axes, through ghost particles.
//! - [`neighbour_grid`]: stage NeighbourGrid, the cell grid (counting sort) and the
//!   neighbour lists.
//! - [`kernel_sums`]: stage KernelSums, the continuity and momentum pair sums as plain
//!   functions on slices.
//! - [`integrate`]: the particles' part of stage Integrate (leapfrog, same scheme as the FE
//!   nodes: `v(n+1/2) = v(n-1/2) + a(n) dt`, `x(n+1) = x(n) + v(n+1/2) dt`).
//! - [`open_boundaries`]: inlets (buffer zones that feed particles) and outlets (planes that
//!   remove them), at the start of NeighbourGrid.
//! - [`wall_pressure`]: the pressure of the water on a wall, binned on the wall from the
//!   forces of its image pairs.
//! - [`workspace`]: the fluid bodies, method choices, and the dense arrays of one step.
//! - [`systems`]: the ECS systems of NeighbourGrid and KernelSums.
//!
//! The order within a step: at step n the particles have x(n), v(n-1/2) and rho(n-1). The
//! density pass integrates rho over the previous interval with v(n-1/2) (like the FE stress
//! update), the EOS gives p(n), the force pass gives a(n), and Integrate moves the
//! particles. Smoothing lengths follow the density of the previous step (one step of lag,
//! harmless for a numerical parameter), so the neighbour lists built at the start of the
//! step serve both passes.

pub mod boundaries;
pub mod eos;
pub mod fe_mirror;
pub mod integrate;
pub mod kernel_sums;
pub mod kernels;
pub mod neighbour_grid;
pub mod open_boundaries;
pub mod systems;
pub mod wall_pressure;
pub mod workspace;

use bevy_ecs::prelude::*;

pub use eos::{FluidEos, FluidMaterial};
pub use kernels::{Kernel, SmoothingKernel};
pub use workspace::{DensityMethod, FluidBody, SphParams, SphWorkspace};

use crate::{Method, SimSet, StagePart};

/// SPH fluids: the neighbour grid, the kernel sums and the particles' integrator, and the
/// inlets and outlets in a scene that has them (first in NeighbourGrid: the particle set is
/// then fixed for the step).
pub const METHOD: Method = Method {
    name: "sph",
    needed: |world| {
        world
            .get_resource::<SphWorkspace>()
            .is_some_and(|s| s.particle_count() > 0)
    },
    add_systems: |world, schedule| {
        schedule.add_systems((
            systems::neighbour_grid.in_set(StagePart::FluidNeighbours),
            systems::kernel_sums.in_set(SimSet::KernelSums),
            integrate::leapfrog.in_set(StagePart::FluidMotion),
        ));
        if world.resource::<SphWorkspace>().has_open_boundaries() {
            schedule
                .add_systems(open_boundaries::open_boundaries.in_set(StagePart::OpenBoundaries));
        }
    },
};
