//! ECS components: what an FE node, an FE element, an SPH particle and a body carry.
//!
//! Every component lives in table storage (bevy's default), so each is a dense column per
//! archetype. The components are the source of truth that user systems see; the physics
//! stages gather the columns they need into dense slot-indexed arrays
//! ([`crate::solid::SolidWorkspace`], [`crate::sph::SphWorkspace`]), compute, and write
//! their results back before the stage ends.

use bevy_ecs::prelude::*;
use glam::DVec3;

use crate::math::SymTensor;

/// Index of a body in the scene (the order of `bodies` in the scene file).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct BodyId(pub u16);

/// A body: one entity per scene body, holding its name and bookkeeping.
#[derive(Component, Clone, Debug)]
pub struct Body {
    /// The body's index (its place in the scene's `bodies`).
    pub id: BodyId,
    /// The body's name in the scene.
    pub name: String,
    /// Dense slot ranges of the body's nodes and elements (FE solids) or particles (SPH
    /// fluids); the ranges a body does not have are empty.
    pub nodes: std::ops::Range<u32>,
    /// Dense slot range of the body's elements.
    pub elements: std::ops::Range<u32>,
    /// Dense slot range of the body's particles.
    pub particles: std::ops::Range<u32>,
}

/// Per-body summary written each step by the stages (energies in J, momentum in kg m/s).
#[derive(Component, Clone, Debug, Default)]
pub struct BodySummary {
    /// Total mass (kg).
    pub mass_kg: f64,
    /// Kinetic energy (J).
    pub kinetic_energy_j: f64,
    /// Internal (strain, plastic and compression) energy of the live elements or particles (J).
    pub internal_energy_j: f64,
    /// Work of the hourglass-control forces (J).
    pub hourglass_energy_j: f64,
    /// Kinetic energy carried by the hourglass velocity modes (a diagnostic that works with
    /// hourglass control off, when the hourglass forces and their work are zero).
    pub hourglass_mode_energy_j: f64,
    /// Linear momentum (kg m/s).
    pub momentum: DVec3,
    /// A rigid body's angular momentum about its centre of mass (kg m^2/s); zero for
    /// deformable bodies and fluids.
    pub angular_momentum: DVec3,
    /// Largest node or particle speed (m/s).
    pub max_speed_m_s: f64,
    /// The node (or particle) moving fastest (where an instability shows first).
    pub fastest_node: Option<Entity>,
    /// Smallest stable time step of the body's elements this step (s).
    pub min_time_step_s: f64,
    /// The element with the most kinetic energy in hourglass modes.
    pub worst_hourglass_element: Option<Entity>,
    /// Plastic work of the live elements (J).
    pub plastic_work_j: f64,
    /// Elements deleted so far, their initial volume (m^3, the eroded volume) and the
    /// internal plus hourglass energy they carried off (J).
    pub eroded_elements: u64,
    /// Initial volume of the deleted elements (m^3).
    pub eroded_volume_m3: f64,
    /// Internal plus hourglass energy the deleted elements carried off (J).
    pub eroded_energy_j: f64,
    /// The deleted elements by cause (their counts and volumes add up to the two above).
    pub eroded_by_cause: crate::solid::ErodedByCause,
}

impl BodySummary {
    /// Mass-weighted (centre of mass) velocity.
    pub fn velocity(&self) -> DVec3 {
        if self.mass_kg > 0.0 {
            self.momentum / self.mass_kg
        } else {
            DVec3::ZERO
        }
    }
}

// ---------------------------------------------------------------------------------------
// FE nodes
// ---------------------------------------------------------------------------------------

/// Marks an FE node entity.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct FeNode;

/// Dense slot of a node in [`crate::solid::SolidWorkspace`] arrays; stable between
/// structural changes.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeSlot(pub u32);

/// Current position (m).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Position(pub DVec3);

/// Initial position (m), kept for displacements and region selection.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct InitialPosition(pub DVec3);

/// Velocity (m/s). After the Integrate stage of step n this is `v(n+1/2)`, the
/// central-difference mid-step velocity.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Velocity(pub DVec3);

/// Lumped nodal mass (kg).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Mass(pub f64);

/// Total force on a node for the current step (N). Cleared at the start of each step;
/// every stage *adds* its contribution (StressUpdate: internal and hourglass forces,
/// Contact: wall and contact forces, user systems: whatever they model). Integrate reads
/// the sum. Forces added after the Contact stage are not seen by kinematic wall
/// constraints, which need the other forces to predict the motion.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Force(pub DVec3);

/// Kinematic condition of one translational degree of freedom.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Dof {
    #[default]
    /// Not prescribed: the node moves under its forces.
    Free,
    /// Prescribed velocity (m/s); `Velocity(0.0)` is a fixed degree of freedom.
    Velocity(f64),
    /// Prescribed velocity `rate * x` from the node's current coordinate (1/s): constant
    /// true strain rate about the plane through the origin.
    StrainRate(f64),
}

/// Boundary condition of a node, per axis x, y, z.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Constraint(pub [Dof; 3]);

impl Constraint {
    /// True when no axis is prescribed.
    pub fn is_free(&self) -> bool {
        self.0.iter().all(|d| *d == Dof::Free)
    }
}

// ---------------------------------------------------------------------------------------
// FE elements
// ---------------------------------------------------------------------------------------

/// An 8-node hexahedron: its node entities, ordered as the isoparametric corners
/// (-1,-1,-1), (1,-1,-1), (1,1,-1), (-1,1,-1), then the same at zeta = +1.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Hex8 {
    /// The corner node entities, in the isoparametric order above.
    pub nodes: [Entity; 8],
}

/// Dense slot of an element in [`crate::solid::SolidWorkspace`] arrays.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ElementSlot(pub u32);

/// Index of the element's material in [`crate::materials::MaterialTable`].
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct MaterialId(pub u16);

/// Cauchy stress at the element's single integration point (Pa), excluding the bulk
/// viscosity pressure (which is reported separately in [`ElementState`]).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Stress(pub SymTensor);

/// Accumulated strain: the time integral of the rate of deformation, rotated with the
/// material (the logarithmic strain for rotation-free stretching). Dimensionless.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Strain(pub SymTensor);

/// Element volumes, energies and time-step limit.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct ElementState {
    /// Volume at the start of the run (m^3).
    pub initial_volume_m3: f64,
    /// Current volume (m^3).
    pub volume_m3: f64,
    /// Internal energy: stress work including bulk viscosity (J).
    pub internal_energy_j: f64,
    /// Work done by the hourglass forces (J).
    pub hourglass_energy_j: f64,
    /// Bulk viscosity pressure of the last update (Pa, positive in compression).
    pub bulk_viscosity_pa: f64,
    /// This element's stable time step (s), before the safety factor.
    pub stable_time_step_s: f64,
    /// Kinetic energy in the element's hourglass velocity modes (J), a diagnostic.
    pub hourglass_mode_energy_j: f64,
    /// Deleted by erosion: the element no longer contributes forces; its other fields keep
    /// their values at deletion.
    pub eroded: bool,
}

/// State of the element's material: equivalent plastic strain, plastic strain rate (1/s),
/// damage (the element erodes at 1), the damage-initiation indicator of a softening
/// material, and plastic work per unit initial volume (J/m^3). Zero for elastic materials.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct MaterialState {
    /// Equivalent (von Mises) plastic strain accumulated so far.
    pub equivalent_plastic_strain: f64,
    /// Equivalent plastic strain rate of the last step (1/s).
    pub plastic_strain_rate: f64,
    /// Damage, 0 (intact) to 1 (the element erodes). Without damage evolution it is the
    /// Johnson-Cook indicator `sum d eps_p / eps_f`; with evolution it is the softening
    /// `omega` that scales the stress by `1 - omega` after initiation.
    pub damage: f64,
    /// With damage evolution: the Johnson-Cook indicator `sum d eps_p / eps_f`; the
    /// softening starts when it reaches 1. Zero otherwise.
    pub damage_initiation: f64,
    /// Plastic work per unit initial volume so far (J/m^3).
    pub plastic_work_j_m3: f64,
}

/// Generalised hourglass forces of the stiffness form (N), one vector per hourglass mode.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct HourglassForce(pub [DVec3; 4]);

// ---------------------------------------------------------------------------------------
// SPH particles
// ---------------------------------------------------------------------------------------

/// Marks an SPH particle entity. A particle also carries [`ParticleSlot`], [`BodyId`],
/// [`Position`], [`Velocity`], [`Mass`] and the components below.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct SphParticle;

/// Dense slot of a particle in [`crate::sph::SphWorkspace`] arrays (spawn order).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParticleSlot(pub u32);

/// Mass density (kg/m^3) at the current step.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Density(pub f64);

/// Pressure from the fluid's equation of state (Pa, positive in compression).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Pressure(pub f64);

/// Smoothing length h (m); the kernel support is 2h.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct SmoothingLength(pub f64);

/// Acceleration of a particle this step (m/s^2). The KernelSums stage *sets* it to the SPH
/// pressure and viscous acceleration plus gravity; later systems (the Contact stage, user
/// body forces) *add* to it; Integrate reads the sum, like [`Force`] for FE nodes.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Acceleration(pub DVec3);

/// The particle's own artificial-viscosity coefficient alpha: constant (the scene's) without
/// the viscosity switch; with it, raised by compression and decaying in smooth flow
/// (Morris and Monaghan 1997).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct ViscosityAlpha(pub f64);

/// Rate of change of density from the continuity equation this step (kg/m^3/s).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct DensityRate(pub f64);

/// Energy per unit mass turned into heat by artificial and physical viscosity so far
/// (J/kg). The fluid's reversible compression energy is a function of density alone (the
/// EOS is barotropic) and is not stored.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct DissipatedEnergy(pub f64);

/// Per-fluid-body figures written each step by the SPH stages.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct FluidSummary {
    /// Live particles of the body.
    pub particles: u64,
    /// Largest |rho/rho0 - 1| over the body's particles.
    pub max_density_error: f64,
    /// Largest particle pressure (Pa).
    pub max_pressure_pa: f64,
    /// Smallest particle pressure (Pa; negative in tension).
    pub min_pressure_pa: f64,
    /// Neighbours per particle (within the kernel support, ghosts included).
    pub neighbours_min: u32,
    /// Mean neighbours per particle.
    pub neighbours_mean: f64,
    /// Most neighbours of any particle.
    pub neighbours_max: u32,
    /// Fraction of particles whose nearest neighbour is closer than the clumping distance
    /// (a fraction of the local spacing `(m/rho)^(1/3)`): the signature of the tensile
    /// instability.
    pub clumped_fraction: f64,
    /// Compression energy `sum m e(rho)` (J) and viscous heat (J); their sum is the body's
    /// internal energy in [`BodySummary`].
    pub compression_energy_j: f64,
    /// Heat from artificial and physical viscosity (J).
    pub dissipated_energy_j: f64,
    /// Particles put back in front of a wall they had crossed (since the start).
    pub wall_reflections: u64,
}

/// The components an FE node is spawned with (the memory estimate prices the same type).
pub type NodeBundle = (
    FeNode,
    NodeSlot,
    BodyId,
    Position,
    InitialPosition,
    Velocity,
    Mass,
    Force,
    Constraint,
);

/// The components a hex8 element is spawned with (the memory estimate prices the same
/// type).
pub type ElementBundle = (
    Hex8,
    ElementSlot,
    BodyId,
    MaterialId,
    Stress,
    Strain,
    HourglassForce,
    ElementState,
    MaterialState,
);

/// Whether `slots` is exactly `0, 1, 2, ...`: a query's rows in slot order, so that its
/// component columns can stand for the workspace's slot arrays (the stages then run on
/// them in place, or copy them in parallel).
pub fn in_slot_order(slots: impl ExactSizeIterator<Item = u32>) -> bool {
    slots.enumerate().all(|(i, s)| s as usize == i)
}

/// The read-only component columns of `query` when its rows are `n` rows of one table in
/// slot order (the query's first item the slot component), else `None` (the caller then
/// gathers row by row through the slots).
macro_rules! dense_columns {
    ($query:expr, $n:expr) => {
        $query.contiguous_iter().ok().and_then(|mut tables| {
            let first = tables.next()?;
            (first.0.len() == $n
                && tables.next().is_none()
                && $crate::components::in_slot_order(first.0.iter().map(|s| s.0)))
            .then_some(first)
        })
    };
}
pub(crate) use dense_columns;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slot_order_check() {
        assert!(in_slot_order([0u32, 1, 2].into_iter()));
        assert!(!in_slot_order([1u32, 0, 2].into_iter()));
    }
}
