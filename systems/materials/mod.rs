//! Solid material models: the [`SolidMaterial`] trait (the extension point for a new
//! constitutive law) and the table that maps an element's [`crate::components::MaterialId`]
//! to its model. Material constants come from scene files; no numbers live here.
//!
//! Models: [`LinearElastic`]; [`JohnsonCook`] strength with a [`MieGruneisen`] equation of
//! state and optional [`JohnsonCookDamage`].

mod elastic;
mod johnson_cook;
mod mie_gruneisen;

pub use elastic::LinearElastic;
pub use johnson_cook::{
    DamageEvolution, JohnsonCook, JohnsonCookDamage, NonPositiveFailureStrain, radial_return,
};
pub use mie_gruneisen::MieGruneisen;

use crate::components::MaterialState;
use crate::math::SymTensor;

/// What a material sees of one element for one update.
#[derive(Clone, Copy, Debug)]
pub struct MaterialInput {
    /// Rate of deformation `D = sym(grad v)` (1/s).
    pub rate_of_deformation: SymTensor,
    /// Time increment of the update (s).
    pub dt: f64,
    /// Current over initial volume, `J = V / V0`.
    pub relative_volume: f64,
    /// `J` at the start of the increment.
    pub relative_volume_old: f64,
    /// Current density (kg/m^3).
    pub density: f64,
    /// Bulk viscosity pressure of this increment (Pa, positive in compression): its work
    /// belongs in the internal energy.
    pub bulk_viscosity_pa: f64,
    /// The element's volume at the start of the run (m^3): its cube root is the length
    /// over which a softening material spreads its fracture energy (the crack band).
    pub initial_volume_m3: f64,
}

/// A constitutive law for solid elements.
///
/// The element has already rotated the old stress to the current configuration (Jaumann
/// rate), so `update` integrates the material's response to `D dt` in a non-rotating frame.
/// It also advances the internal energy: an equation of state makes pressure depend on
/// energy and energy on the pressure work, and only the material can close that loop.
/// Implementations must be pure functions of their inputs (they run in parallel, one
/// element per call).
pub trait SolidMaterial: Send + Sync + std::fmt::Debug {
    /// Model name, e.g. "elastic".
    fn model(&self) -> &'static str;
    /// Reference (initial) density (kg/m^3); gives the lumped nodal masses.
    fn reference_density(&self) -> f64;
    /// Advances the Cauchy stress (Pa, without bulk viscosity), the internal energy per unit
    /// initial volume `energy` (J/m^3, including the bulk viscosity's work) and the
    /// material state over `input.dt`.
    fn update(
        &self,
        stress: &mut SymTensor,
        energy: &mut f64,
        state: &mut MaterialState,
        input: &MaterialInput,
    );
    /// Current tangent bulk and shear moduli at the state reached: they set the stable time
    /// step, and through the dilatational wave speed the bulk viscosity and hourglass
    /// resistance.
    fn moduli(&self, stress: &SymTensor, input: &MaterialInput) -> Moduli;
    /// Whether `MaterialState::damage` evolves (and can erode elements).
    fn has_damage(&self) -> bool {
        false
    }
}

/// Isotropic tangent moduli (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moduli {
    /// Bulk modulus K (Pa).
    pub bulk_pa: f64,
    /// Shear modulus G (Pa).
    pub shear_pa: f64,
}

impl Moduli {
    /// P-wave modulus `K + 4G/3`.
    pub fn p_wave(&self) -> f64 {
        self.bulk_pa + 4.0 / 3.0 * self.shear_pa
    }

    /// Longitudinal (P-wave) speed `sqrt((K + 4G/3) / rho)` (m/s) at `density` (kg/m^3).
    pub fn wave_speed(&self, density: f64) -> f64 {
        (self.p_wave() / density).sqrt()
    }

    /// Largest eigenvalue of the isotropic stiffness as a map on symmetric strains:
    /// `3K` (volumetric) or `2G` (deviatoric).
    pub fn max_eigenvalue(&self) -> f64 {
        (3.0 * self.bulk_pa).max(2.0 * self.shear_pa)
    }
}

/// The scene's materials, indexed by [`crate::components::MaterialId`].
#[derive(bevy_ecs::resource::Resource, Debug, Default)]
pub struct MaterialTable {
    /// Material names, by id.
    pub names: Vec<String>,
    /// Material models, by id.
    pub models: Vec<Box<dyn SolidMaterial>>,
}

impl MaterialTable {
    /// Adds a material and returns its id.
    pub fn push(&mut self, name: impl Into<String>, model: Box<dyn SolidMaterial>) -> u16 {
        self.names.push(name.into());
        self.models.push(model);
        (self.models.len() - 1) as u16
    }

    /// The model of material `id` (panics on an id not pushed).
    pub fn get(&self, id: u16) -> &dyn SolidMaterial {
        self.models[id as usize].as_ref()
    }
}
