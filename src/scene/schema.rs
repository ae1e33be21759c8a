//! The RON scene schema. SI units throughout: m, s, kg, Pa, m/s. See `docs/scenes.md`.
//!
//! Defaults for numerical parameters come from the physics crate's own `Default`s, so each
//! number has one source of truth.

use std::collections::BTreeMap;

use kerf_systems::diagnostics::DiagnosticsConfig;
use kerf_systems::resources::TimeStepControl;
// The file format of these equals the physics types: deserialised directly.
pub use kerf_systems::contact::WallMethod;
use kerf_systems::materials::SolidMaterial;
pub use kerf_systems::materials::{
    JohnsonCook, JohnsonCookDamage as Damage, LinearElastic, MieGruneisen,
};
pub use kerf_systems::solid::hex8::{BulkViscosity, HourglassControl as Hourglass, HourglassForm};
use kerf_systems::sph::{FluidMaterial, SphParams};
use serde::{Deserialize, Serialize};

/// A point or vector, written `(x, y, z)`.
pub type Vec3 = (f64, f64, f64);

/// A whole scene file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The scene's name (in recordings and reports).
    pub name: String,
    #[serde(default)]
    /// What the scene is for, in words (optional).
    pub description: String,
    /// Named materials; bodies refer to them by name. A name given twice is an error (a
    /// map would keep the last silently).
    #[serde(deserialize_with = "unique_names")]
    pub materials: BTreeMap<String, Material>,
    /// The bodies, solids and fluids; their order is their `BodyId`.
    pub bodies: Vec<Body>,
    #[serde(default)]
    /// Kinematic conditions on solid nodes. Default none.
    pub boundary_conditions: Vec<BoundaryCondition>,
    #[serde(default)]
    /// Constant forces on solid nodes. Default none.
    pub loads: Vec<Load>,
    #[serde(default)]
    /// Rigid planar walls. Default none.
    pub walls: Vec<Wall>,
    /// Planes that take fluid particles out of the model (see [`Outlet`]). Default none.
    #[serde(default)]
    pub outlets: Vec<Outlet>,
    /// Uniform body-force acceleration on every node and particle (m/s^2), e.g.
    /// `(0, -9.81, 0)`. Default none.
    #[serde(default)]
    pub gravity: Vec3,
    /// Periodic axes of the fluid domain: what leaves through one face comes back through
    /// the other (SPH bodies only).
    #[serde(default)]
    pub periodic: Vec<Periodic>,
    /// Symmetry planes of the whole model (at most one per axis): see [`SymmetryPlane`].
    #[serde(default)]
    pub symmetry: Vec<SymmetryPlane>,
    /// SPH method choices (used when the scene has fluid bodies).
    #[serde(default)]
    pub sph: Sph,
    /// Contact between bodies (used when the scene has a solid and another body).
    #[serde(default)]
    pub contact: Contact,
    /// End time, time-step control and stop rules.
    pub time: Time,
    #[serde(default)]
    /// What is recorded, and how often.
    pub output: Output,
    #[serde(default)]
    /// When a run is stopped as numerically wrong.
    pub diagnostics: Diagnostics,
    /// Measure one body's impact on another (impact velocity, crater, rebound): see
    /// `docs/study.md`. Default none.
    #[serde(default)]
    pub impact: Option<ImpactSpec>,
}

/// The impact measurements: `projectile` strikes the top face (largest initial y) of
/// `target`, whose exterior faces there make the crater.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ImpactSpec {
    /// The striking body's name (a solid).
    pub projectile: String,
    /// The struck body's name (a solid).
    pub target: String,
    /// Width of the section through the impact point that gives the crater profile, and
    /// of its bins (m). Default: the target's smallest element edge.
    #[serde(default)]
    pub section_bin: Option<f64>,
}

/// A material model and its constants.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Material {
    /// Isotropic linear elasticity: `Elastic(density, youngs_modulus, poisson_ratio)`.
    Elastic(LinearElastic),
    /// Johnson-Cook strength (no thermal term) on an equation of state, with optional
    /// Johnson-Cook damage: `sigma_y = (A + B eps_p^n)(1 + C ln(rate/rate0))`. The fields
    /// are the model's own (`kerf_systems::materials::JohnsonCook`, units there).
    JohnsonCook(JohnsonCook),
    /// A fluid for SPH bodies: barotropic pressure law and Newtonian viscosity.
    Fluid {
        /// rho0 (kg/m^3), the density at zero pressure
        density: f64,
        /// Pressure law.
        eos: FluidEos,
        /// Dynamic viscosity (Pa s), default 0 (inviscid)
        #[serde(default)]
        viscosity: f64,
        /// Tension cut-off (Pa, at most 0): lower pressures are clamped to it. Default none.
        #[serde(default)]
        min_pressure: Option<f64>,
    },
}

impl Material {
    /// The solid model this material is (`None` for a fluid): the Elastic and Johnson-Cook
    /// files deserialise into the models themselves, so this only boxes them.
    pub fn solid_model(&self) -> Option<Box<dyn SolidMaterial>> {
        Some(match self {
            Material::Elastic(model) => Box::new(*model),
            Material::JohnsonCook(model) => Box::new(*model),
            Material::Fluid { .. } => return None,
        })
    }

    /// The fluid model this material is (`None` for a solid). The file's pressure laws
    /// name their constants for the user (`sound_speed`, `slope`); the model's are the
    /// equations' symbols, with units.
    pub fn fluid_model(&self) -> Option<FluidMaterial> {
        let Material::Fluid {
            density,
            eos,
            viscosity,
            min_pressure,
        } = self
        else {
            return None;
        };
        Some(FluidMaterial {
            density_kg_m3: *density,
            eos: match *eos {
                FluidEos::MieGruneisen {
                    sound_speed,
                    slope,
                    gruneisen,
                } => kerf_systems::sph::FluidEos::MieGruneisen(MieGruneisen {
                    c0_m_s: sound_speed,
                    s: slope,
                    gamma0: gruneisen,
                    a: 0.0,
                }),
                FluidEos::Tait {
                    sound_speed,
                    exponent,
                } => kerf_systems::sph::FluidEos::Tait {
                    c0_m_s: sound_speed,
                    gamma: exponent,
                },
            },
            viscosity_pa_s: *viscosity,
            min_pressure_pa: *min_pressure,
        })
    }
}

/// Pressure law of a fluid (pressure from density alone).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum FluidEos {
    /// Mie-Gruneisen on the linear Hugoniot `Us = C0 + S up`; the Gruneisen coefficient
    /// must be 0 (no energy dependence). Water of the reference model: C0 1450, S 0.
    MieGruneisen {
        /// C0 (m/s)
        sound_speed: f64,
        /// S (default 0)
        #[serde(default)]
        slope: f64,
        /// gamma0 (must be 0)
        #[serde(default)]
        gruneisen: f64,
    },
    /// Tait: `p = rho0 c0^2 / gamma ((rho/rho0)^gamma - 1)`, the weakly compressible choice
    /// for slow free-surface flows (c0 at least ten times the fastest flow speed).
    Tait {
        /// c0 (m/s)
        sound_speed: f64,
        /// gamma (default 7)
        #[serde(default = "default_tait_exponent")]
        exponent: f64,
    },
}

fn default_tait_exponent() -> f64 {
    7.0
}

/// A body of the scene.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum Body {
    /// A finite-element solid of 8-node hexahedra.
    Solid(SolidBody),
    /// An SPH fluid: particles on a cubic lattice filling a shape.
    Fluid(FluidBody),
}

impl Scene {
    /// The first fluid body and its material (`None` without a fluid body, or where its
    /// material is not in `materials`).
    pub fn first_fluid(&self) -> Option<(&FluidBody, &Material)> {
        let fluid = self.bodies.iter().find_map(|b| match b {
            Body::Fluid(f) => Some(f),
            Body::Solid(_) => None,
        })?;
        Some((fluid, self.materials.get(&fluid.material)?))
    }
}

impl Body {
    /// The body's name.
    pub fn name(&self) -> &str {
        match self {
            Body::Solid(b) => &b.name,
            Body::Fluid(b) => &b.name,
        }
    }

    /// The name of the body's material.
    pub fn material(&self) -> &str {
        match self {
            Body::Solid(b) => &b.material,
            Body::Fluid(b) => &b.material,
        }
    }

    /// Initial velocity (m/s).
    pub fn velocity(&self) -> Vec3 {
        match self {
            Body::Solid(b) => b.velocity,
            Body::Fluid(b) => b.velocity,
        }
    }
}

/// An SPH body. Particles sit on a cubic lattice of the given spacing (aligned with the
/// axes for a box, with the axis for a cylinder); each carries the mass `rho0 V / N` of an
/// equal share of the shape's volume V, so the body has the exact mass of its shape.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FluidBody {
    /// The body's name (unique in the scene).
    pub name: String,
    /// Name of a `Fluid` entry in `materials`.
    pub material: String,
    /// The shape the particles fill.
    pub shape: FluidShape,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Initial velocity of every particle (m/s).
    #[serde(default)]
    pub velocity: Vec3,
    /// Start in hydrostatic equilibrium under `gravity`: pressure `rho0 |g| depth` below the
    /// body's top (along -g), density from the EOS. Default: at rest pressure 0.
    #[serde(default)]
    pub hydrostatic: bool,
    /// Uniform initial pressure (Pa, default 0), added to the hydrostatic one: the particles
    /// start at the density the EOS gives for it, and their masses match that density. A
    /// negative value starts the body in tension (the tensile-instability test).
    #[serde(default)]
    pub pressure: f64,
    /// Keep only the positive side of the plane normal to each listed axis through the
    /// shape's centre (a box's centre, a cylinder's base point), and make that plane a
    /// free-slip mirror: a symmetry plane. A quarter jet with `[X, Z]` costs a quarter.
    #[serde(default)]
    pub symmetry: Vec<Axis>,
    /// Solid bodies (convex ones: the abrasive particle) to clear of water: particles closer
    /// than half a spacing to their hull, or inside it, are not spawned. Particle masses keep
    /// the lattice's share, so the water has its density around the solid.
    #[serde(default)]
    pub clear_around: Vec<String>,
    /// Feed the body through an inlet at its upstream end, so it flows steadily (see
    /// [`Inflow`]). Default none: the body is what it started as.
    #[serde(default)]
    pub inflow: Option<Inflow>,
}

/// An inlet at a fluid body's upstream face (the face its `velocity` leaves behind; the
/// shape must be a prism along the velocity: a cylinder whose axis is along it, or a box
/// with the velocity along one of its axes). The upstream `layers` lattice layers are a
/// buffer: they move at the body's velocity with its initial density, and a new layer is
/// made behind them each time they have moved one layer pitch; each layer joins the flow as
/// it crosses the inlet plane, `layers` pitches downstream of the upstream face. The buffer
/// must be at least a kernel support (2 h) deep.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Inflow {
    /// Buffer depth in lattice layers (default 4: covers the support `2 h` up to
    /// `h = 2 dx`).
    #[serde(default = "default_inflow_layers")]
    pub layers: u32,
}

fn default_inflow_layers() -> u32 {
    4
}

/// A plane past which fluid particles leave the model: those with
/// `(x - point) . normal > 0` are removed at the start of a step, their energy booked as
/// work done on the boundary. The water just upstream loses the support of what left, so
/// put an outlet where nothing of interest depends on it (where a spreading film leaves the
/// modelled zone).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Outlet {
    /// The outlet's name.
    pub name: String,
    /// A point of the plane (m).
    pub point: Vec3,
    /// Points out of the modelled domain.
    pub normal: Vec3,
}

/// Contact between bodies: every FE body's surface nodes against the other FE bodies'
/// faces (both ways), and SPH particles against FE faces. Penalty normal force, Coulomb
/// friction between solids (water-solid contact is frictionless).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Coulomb friction coefficient between solids (default 0; the reference model uses 0.1).
    #[serde(default)]
    pub friction: f64,
    /// Penalty scale `s` of the stiffness `k = s mu / dt^2` (`mu` the reduced mass of the
    /// node and the face): the contact pair oscillates at `omega dt = sqrt(s)`. In (0, 4),
    /// default 1.
    #[serde(default = "default_penalty_scale")]
    pub penalty_scale: f64,
    /// Normal viscous damping of each contact as a fraction of the pair's critical damping,
    /// in [0, 1] (default 0: elastic contact).
    #[serde(default)]
    pub damping: f64,
}

fn default_penalty_scale() -> f64 {
    1.0
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            friction: 0.0,
            penalty_scale: default_penalty_scale(),
            damping: 0.0,
        }
    }
}

/// Shapes an SPH body can fill.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum FluidShape {
    /// Axis-aligned box `[min, max]`; the spacing is adjusted per axis to fill it exactly.
    Box {
        /// Lower corner (m).
        min: Vec3,
        /// Upper corner (m).
        max: Vec3,
    },
    /// Solid cylinder from `base` along `axis` (any direction) for `length`, of `diameter`:
    /// the water jet. Layers normal to the axis, exactly `length / spacing` (rounded) of them.
    Cylinder {
        /// Centre of the base disc (m).
        base: Vec3,
        /// Direction of the axis (any length).
        axis: Vec3,
        /// Diameter (m).
        diameter: f64,
        /// Length along the axis (m).
        length: f64,
        /// An even number of lattice rows across the diameter, so that no particle lies on
        /// a plane through the axis along the rows (a half or quarter jet's symmetry
        /// planes). Default false: the count nearest `diameter / spacing`.
        #[serde(default)]
        even_rows: bool,
    },
}

/// One periodic axis of the fluid domain.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Periodic {
    /// The axis.
    pub axis: Axis,
    /// Lower end of the period (m).
    pub min: f64,
    /// Upper end of the period (m).
    pub max: f64,
}

/// SPH method choices; every field has a default.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sph {
    #[serde(default)]
    /// Smoothing kernel (default `Quadratic`).
    pub kernel: SphKernel,
    /// Initial smoothing length over the particle spacing.
    #[serde(default = "default_smoothing_ratio")]
    pub smoothing_ratio: f64,
    /// h follows the density in compression, `h = h0 (rho0/rho)^(1/3)` (never above h0), so
    /// the neighbour count stays about constant under compression (default true).
    #[serde(default = "default_true")]
    pub variable_smoothing: bool,
    #[serde(default)]
    /// Monaghan artificial viscosity and its switch.
    pub artificial_viscosity: ArtificialViscosity,
    /// delta-SPH density diffusion coefficient (typically 0.1). Default off.
    #[serde(default)]
    pub density_diffusion: Option<f64>,
    /// XSPH velocity smoothing coefficient (typically 0.5). Default off.
    #[serde(default)]
    pub xsph: Option<f64>,
    /// Monaghan artificial stress coefficient (typically 0.2), against the tensile
    /// instability. Default off.
    #[serde(default)]
    pub artificial_stress: Option<f64>,
    #[serde(default)]
    /// How density is computed (default `Continuity`).
    pub density: SphDensity,
    /// Courant number of the SPH time-step limits.
    #[serde(default = "default_courant")]
    pub courant: f64,
    /// Scale kernel gradients by the inverse of their first moment (Johnson and Beissel's
    /// normalization, scalar form), so pressure gradients and divergences are exact on the
    /// particle lattice (default true).
    #[serde(default = "default_true")]
    pub normalize_gradient: bool,
}

fn default_smoothing_ratio() -> f64 {
    SphParams::default().smoothing_ratio
}

fn default_courant() -> f64 {
    SphParams::default().courant
}

impl Default for Sph {
    fn default() -> Self {
        Self {
            kernel: SphKernel::default(),
            smoothing_ratio: default_smoothing_ratio(),
            variable_smoothing: true,
            artificial_viscosity: ArtificialViscosity::default(),
            density_diffusion: None,
            xsph: None,
            artificial_stress: None,
            density: SphDensity::default(),
            courant: default_courant(),
            normalize_gradient: true,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
/// The smoothing kernel of SPH bodies.
pub enum SphKernel {
    /// Johnson et al. (1996); stable in compression (the reference study's choice).
    #[default]
    Quadratic,
    /// Cubic B-spline, Monaghan and Lattanzio (1985).
    CubicSpline,
    /// Wendland (1995) C2.
    WendlandC2,
}

/// Monaghan (1992) artificial viscosity.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArtificialViscosity {
    /// The linear coefficient (the largest, with the switch).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// The quadratic coefficient (scaled with the particle's alpha, with the switch).
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// The Morris-Monaghan switch: each particle's alpha rises in compression and decays to
    /// `alpha_min` in smooth flow. Default on; `switch: None` keeps alpha constant.
    #[serde(default = "default_switch")]
    pub switch: Option<ViscositySwitch>,
}

/// Bounds and decay of the viscosity switch.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ViscositySwitch {
    /// The alpha of smooth flow (at most `alpha`).
    pub alpha_min: f64,
    /// alpha relaxes to alpha_min over `h / (decay c)`.
    #[serde(default = "default_decay")]
    pub decay: f64,
}

fn default_switch() -> Option<ViscositySwitch> {
    let d = SphParams::default();
    d.alpha_min.map(|alpha_min| ViscositySwitch {
        alpha_min,
        decay: d.alpha_decay,
    })
}

fn default_decay() -> f64 {
    SphParams::default().alpha_decay
}

fn default_alpha() -> f64 {
    SphParams::default().alpha
}

fn default_beta() -> f64 {
    SphParams::default().beta
}

impl Default for ArtificialViscosity {
    fn default() -> Self {
        Self {
            alpha: default_alpha(),
            beta: default_beta(),
            switch: default_switch(),
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
/// How SPH density is computed.
pub enum SphDensity {
    /// The continuity equation (works with free surfaces).
    #[default]
    Continuity,
    /// Kernel summation each step (flows without free surfaces only).
    Summation,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
/// A finite-element solid of 8-node hexahedra, deformable or rigid.
pub struct SolidBody {
    /// The body's name (unique in the scene).
    pub name: String,
    /// Name of an entry in `materials`.
    pub material: String,
    /// The mesh generator and its dimensions.
    pub mesh: Mesh,
    /// Initial velocity of every node (m/s).
    #[serde(default)]
    pub velocity: Vec3,
    #[serde(default)]
    /// Hourglass control (default stiffness form, coefficient 0.1).
    pub hourglass: Hourglass,
    #[serde(default)]
    /// Bulk viscosity (defaults 0.06 linear, 1.2 quadratic).
    pub bulk_viscosity: BulkViscosity,
    /// When elements are deleted.
    #[serde(default)]
    pub erosion: Erosion,
    /// Factor on the nodal masses, for quasi-static runs only (default 1: none).
    #[serde(default = "default_mass_scaling")]
    pub mass_scaling: f64,
    /// Move the body as one rigid body: its mesh gives its shape, mass and inertia, its
    /// faces stay contact and water-image surfaces, but it does not deform and sets no time
    /// step. Default none (a deformable body). See `docs/scenes.md`.
    #[serde(default)]
    pub rigid: Option<Rigid>,
    /// Hold the body on its initial velocity until this time (s), then release it: until
    /// then it moves as one piece at `velocity` whatever the forces on it, its elements are
    /// not updated and set no time step (so a held particle does not hold the step of the
    /// rest of the scene down). Default none (free from the start). The AWJ case's jet
    /// run-up uses it.
    #[serde(default)]
    pub held_until: Option<f64>,
}

/// A rigid body's constraints and initial spin. The mesh's own symmetry planes (and the
/// scene's) add theirs: translation held along each plane's normal, rotation only about it.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Rigid {
    /// Axes along which the centre of mass is held at rest (its initial velocity there must
    /// be 0).
    #[serde(default)]
    pub fixed_translation: Vec<Axis>,
    /// How the body may turn (default `Free`).
    #[serde(default)]
    pub rotation: RigidRotation,
    /// Initial angular velocity about the centre of mass (rad/s, world axes).
    #[serde(default)]
    pub angular_velocity: Vec3,
}

/// The rotational freedom of a rigid body.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
pub enum RigidRotation {
    /// Three rotational degrees of freedom.
    #[default]
    Free,
    /// Only about the axis through the centre of mass parallel to this one.
    About(Axis),
    /// No rotation.
    Fixed,
}

/// A symmetry plane of the whole scene, `x[axis] = at`: only its positive side is
/// modelled. Solid meshes are cut there (the plane must run along element faces), nodes on
/// it are held in its normal direction, faces on it are no contact or water-image surface,
/// fluids are cut and mirrored there, and every reported figure is for the whole model.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SymmetryPlane {
    /// The axis normal to the plane.
    pub axis: Axis,
    /// Position of the plane along `axis` (m).
    #[serde(default)]
    pub at: f64,
}

fn default_mass_scaling() -> f64 {
    1.0
}

/// Element deletion criteria of a body.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Erosion {
    /// Delete an element when its damage reaches 1 (materials with damage).
    #[serde(default = "default_true")]
    pub damage: bool,
    /// Delete an element that turns inside out instead of stopping the run.
    #[serde(default)]
    pub inverted: bool,
    /// Delete an element whose stable time step falls below this (s).
    #[serde(default)]
    pub min_time_step: Option<f64>,
    /// Delete an element whose corner-Jacobian ratio falls below this.
    #[serde(default)]
    pub min_jacobian_ratio: Option<f64>,
}

fn default_true() -> bool {
    true
}

impl Default for Erosion {
    fn default() -> Self {
        Self {
            damage: true,
            inverted: false,
            min_time_step: None,
            min_jacobian_ratio: None,
        }
    }
}

/// Mesh generators.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum Mesh {
    /// Axis-aligned box `[min, max]` of cells no larger than `element_size`, optionally with
    /// a refined zone of smaller cells, grown geometrically by `growth_ratio` per cell
    /// between the two.
    Box {
        /// Lower corner (m).
        min: Vec3,
        /// Upper corner (m).
        max: Vec3,
        /// Largest cell edge (m).
        element_size: f64,
        #[serde(default)]
        /// A zone of smaller cells. Default none.
        refined: Option<RefinedZone>,
        #[serde(default = "default_growth_ratio")]
        /// Growth of the cell size per cell away from the refined zone (default 1.2).
        growth_ratio: f64,
        #[serde(default)]
        /// How the cells coarsen away from the refined zone. Default `Tensor`.
        coarsening: Coarsening,
    },
    /// Ball meshed by the cube-to-sphere O-grid, cells about `element_size` at the surface.
    Sphere {
        /// Centre (m).
        centre: Vec3,
        /// Radius (m).
        radius: f64,
        /// Cell edge at the surface (m).
        element_size: f64,
        /// Inner cube half-width over the radius.
        #[serde(default = "default_core_fraction")]
        core_fraction: f64,
        /// How far (0 to 1) the inner cube is rounded toward a ball: 0 (the default) keeps
        /// the cube. Rounding opens the shell cells beside the cube's corners, the smallest
        /// of the mesh, which set the stable time step (see `kerf check`).
        #[serde(default)]
        core_rounding: f64,
        /// Keep only the positive side of the plane through the centre normal to each listed
        /// axis, and fix the normal motion of the nodes on that plane (a symmetry plane).
        #[serde(default)]
        symmetry: Vec<Axis>,
        /// Grade the mesh toward the surface point in this direction (e.g. the first contact).
        #[serde(default)]
        refine_toward: Option<PoleGrading>,
        /// Scale the mesh about its centre so its volume (and mass) is the ball's: the
        /// flat-faced hexahedra inscribed in the sphere miss about `3 h^2 / (8 R^2)` of it
        /// (1.7% for a 180 um ball at 20 um). The surface nodes then lie a third of that
        /// (0.6%) outside the radius. Off by default (the Hertz references use the radius).
        #[serde(default)]
        equal_volume: bool,
    },
    /// Circular cylinder (a rod, a Taylor bar) of `radius` and `length` along `axis`,
    /// centred at `centre`: a square-to-circle O-grid in the section, cells about
    /// `element_size` along the circumference, extruded along the axis in layers of
    /// `element_size`, smaller in an optional `refined` stretch.
    Cylinder {
        /// Centre (m).
        centre: Vec3,
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
        /// The axis.
        axis: Axis,
        /// Cell edge along the circumference and the axis (m).
        element_size: f64,
        /// The section's inner square half-width over the radius.
        #[serde(default = "default_cylinder_core_fraction")]
        core_fraction: f64,
        /// Each shell layer's thickness over the one inside it, from the inner square out:
        /// 1 (the default) keeps them even, below 1 thins them toward the surface.
        #[serde(default = "default_radial_growth")]
        radial_growth: f64,
        /// A stretch of the axis meshed with smaller layers.
        #[serde(default)]
        refined: Option<AxialZone>,
        /// Growth of the layer length per layer outside the refined stretch.
        #[serde(default = "default_growth_ratio")]
        growth_ratio: f64,
        /// Keep only the positive side of the plane through the centre normal to each listed
        /// axis, and fix the normal motion of the nodes on that plane (a symmetry plane).
        #[serde(default)]
        symmetry: Vec<Axis>,
    },
    /// Prism of trapezoidal section (parallel sides `base_length` and `top_length`,
    /// `height` apart) and `depth` along z, centroid at `centre`. Built leading with a base
    /// edge (pointing -y), then turned by `rotation`.
    TrapezoidalPrism {
        /// Centroid (m).
        centre: Vec3,
        /// The longer parallel side (m).
        base_length: f64,
        /// The shorter parallel side (m).
        top_length: f64,
        /// Distance between the parallel sides (m).
        height: f64,
        /// Extent along z (m).
        depth: f64,
        /// Cell edge (m).
        element_size: f64,
        #[serde(default)]
        /// Turn after building. Default none.
        rotation: Option<Rotation>,
    },
    /// Prism of equilateral triangular section (`side`) and `depth` along z, centroid at
    /// `centre`. Built leading with an edge (pointing -y), then turned by `rotation`.
    TriangularPrism {
        /// Centroid (m).
        centre: Vec3,
        /// Side of the triangle (m).
        side: f64,
        /// Extent along z (m).
        depth: f64,
        /// Cell edge (m).
        element_size: f64,
        #[serde(default)]
        /// Turn after building. Default none.
        rotation: Option<Rotation>,
    },
    /// Regular icosahedron of `edge`, centred at `centre`. Built leading with a vertex
    /// (pointing -y), then turned by `rotation`.
    Icosahedron {
        /// Centre (m).
        centre: Vec3,
        /// Edge length (m).
        edge: f64,
        /// Cell edge (m).
        element_size: f64,
        #[serde(default)]
        /// Turn after building. Default none.
        rotation: Option<Rotation>,
    },
}

/// A stretch of a cylinder's axis, `from` and `to` measured along the axis from the centre
/// (m), meshed with layers of `element_size` (m).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AxialZone {
    /// Start of the stretch along the axis from the centre (m).
    pub from: f64,
    /// End of the stretch (m).
    pub to: f64,
    /// Layer length in the stretch (m).
    pub element_size: f64,
}

fn default_cylinder_core_fraction() -> f64 {
    0.5
}

fn default_radial_growth() -> f64 {
    1.0
}

/// A rotation by `angle_deg` degrees about `axis` (right-handed), about the body's centroid.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Rotation {
    /// The axis (any length).
    pub axis: Vec3,
    /// The angle (degrees).
    pub angle_deg: f64,
}

impl Rotation {
    /// The rotation as a quaternion.
    pub fn quat(&self) -> glam::DQuat {
        glam::DQuat::from_axis_angle(
            glam::DVec3::from(self.axis).normalize(),
            self.angle_deg.to_radians(),
        )
    }
}

/// Tangential grading of a sphere mesh toward one pole.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PoleGrading {
    /// From the centre toward the refined pole.
    pub direction: Vec3,
    /// Cell size at the pole over the nominal `element_size` (0 < ratio <= 1).
    pub ratio: f64,
}

fn default_growth_ratio() -> f64 {
    1.2
}

fn default_core_fraction() -> f64 {
    0.4
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// A box of a box mesh meshed with smaller cells.
pub struct RefinedZone {
    /// Lower corner (m).
    pub min: Vec3,
    /// Upper corner (m).
    pub max: Vec3,
    /// Largest cell edge inside it (m).
    pub element_size: f64,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
/// How a box's cells coarsen away from its refined zone.
pub enum Coarsening {
    /// A tensor grid: along each axis the cells grow by `growth_ratio` per cell away from the
    /// zone, so the zone's fine spacing along one axis runs through the whole box along the
    /// others (every cell a box, every node shared).
    #[default]
    Tensor,
    /// Nested blocks of cubes, each twice the size of the block inside it (`layers` cells
    /// thick, at least 1), coarse along all three axes at once, then growing by
    /// `growth_ratio` to `element_size`. The fine nodes on a coarser block's faces are tied
    /// to them (hanging nodes, kerf_systems::solid::tied). The zone is rounded to whole
    /// cells: a multiple of 4 across an axis where the box extends beyond it on both sides,
    /// 2 where on one side. Keep the zone's edges away from where the body erodes: a tied
    /// interface never becomes surface.
    Nested {
        /// Cells per level (default 3).
        #[serde(default = "default_nested_layers")]
        layers: u32,
    },
}

fn default_nested_layers() -> u32 {
    3
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
/// A coordinate axis.
pub enum Axis {
    /// x.
    X,
    /// y (up in the AWJ scenes: the jet comes down along -y).
    Y,
    /// z.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// A kinematic boundary condition on the nodes of `body` inside `region` (initial
/// positions).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryCondition {
    /// The solid body's name.
    pub body: String,
    /// Which of its nodes.
    pub region: Region,
    #[serde(default)]
    /// Condition along x (default free).
    pub x: Dof,
    #[serde(default)]
    /// Condition along y (default free).
    pub y: Dof,
    #[serde(default)]
    /// Condition along z (default free).
    pub z: Dof,
}

/// A constant external force (N) on `body`, shared equally by its nodes in `region`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// The solid body's name.
    pub body: String,
    /// Which of its nodes share the force.
    pub region: Region,
    /// Total force (N).
    pub force: Vec3,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// Which nodes of a body.
pub enum Region {
    /// Every node.
    All,
    /// Nodes with initial position inside `[min, max]` (inclusive, with a tolerance of a
    /// millionth of the body size).
    Box {
        /// Lower corner (m).
        min: Vec3,
        /// Upper corner (m).
        max: Vec3,
    },
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Default)]
/// A condition on one translational degree of freedom.
pub enum Dof {
    #[default]
    /// Not prescribed.
    Free,
    /// Held at rest.
    Fixed,
    /// Prescribed velocity (m/s).
    Velocity(f64),
    /// Prescribed velocity proportional to the node's current coordinate on this axis,
    /// `v = rate x` (1/s): a homogeneous stretch at constant true strain rate about the
    /// plane through the origin.
    StrainRate(f64),
}

/// An infinite rigid plane; `normal` points to the side where bodies are. Solids meet it by
/// `method`; fluids meet it as a mirror plane with the `slip` condition.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// The wall's name.
    pub name: String,
    /// A point of the plane (m).
    pub point: Vec3,
    /// Normal, pointing to the side the bodies are on (any length).
    pub normal: Vec3,
    #[serde(default)]
    /// How solids are stopped: `Kinematic` (default) or `Penalty(scale: ..)`.
    pub method: WallMethod,
    /// Bodies it acts on (empty: all).
    #[serde(default)]
    pub bodies: Vec<String>,
    /// Tangential condition for fluids (default free slip: frictionless).
    #[serde(default)]
    pub slip: Slip,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
/// The tangential condition of a wall on fluids.
pub enum Slip {
    /// Frictionless: the fluid slides along the wall.
    #[default]
    Free,
    /// The fluid sticks to the wall (velocity zero there).
    NoSlip,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
/// End time, time-step control and stop rules.
pub struct Time {
    /// s
    pub end_time: f64,
    #[serde(default = "default_safety_factor")]
    /// Fraction of the smallest stable step used, in (0, 1] (default 0.9).
    pub safety_factor: f64,
    /// A fixed time step (s) instead of the adaptive stable one.
    #[serde(default)]
    pub fixed_dt: Option<f64>,
    /// Run a fixed step above the stable limit anyway (it is reported; the energy check
    /// will usually stop the run).
    #[serde(default)]
    pub allow_unstable_dt: bool,
    #[serde(default)]
    /// Stop after this many steps. Default none.
    pub max_steps: Option<u64>,
    /// Rules that end the run before `end_time`.
    #[serde(default)]
    pub stop_when: Vec<StopRule>,
}

fn default_safety_factor() -> f64 {
    TimeStepControl::default().safety_factor
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// A rule that ends the run before `end_time`.
pub enum StopRule {
    /// Stop `delay` seconds after `body` has lost contact with every wall it touched, or,
    /// with `with`, with that other body (after touching it).
    ContactEnded {
        /// The body whose contact is watched.
        body: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        /// The other body (default: the walls).
        with: Option<String>,
        /// Time to go on after the contact ended (s).
        delay: f64,
    },
    /// With `impact` measurements: stop once the projectile has rebounded (out of contact
    /// with the target for `rebound_delay` s, moving away) or, after first contact, its
    /// kinetic energy has changed by less than `tolerance` (of its impact kinetic energy)
    /// over the last `window` s while it is not moving into the target (-y) with more than
    /// `tolerance` of that energy. A projectile moving away when the run ends has rebounded.
    ImpactOver {
        /// Time out of contact, moving away, that counts as a rebound (s).
        rebound_delay: f64,
        /// Length of the window the kinetic energy must be steady over (s).
        window: f64,
        /// The relative change of kinetic energy that counts as steady.
        tolerance: f64,
    },
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
/// What is recorded, where and how often; every field has a default.
pub struct Output {
    /// MCAP file (relative paths are relative to the working directory). Default:
    /// `runs/<scene file stem>.mcap`. The command line's `--out` wins over both.
    #[serde(default)]
    pub file: Option<String>,
    /// Write `/stats` every this many steps.
    #[serde(default = "default_stats_every")]
    pub stats_every: u64,
    /// Write snapshots (nodes, elements, surface) every this many steps.
    #[serde(default = "default_snapshot_every")]
    pub snapshot_every: u64,
    /// Close the current MCAP chunk and flush to disk every this many steps, so a killed run
    /// keeps what came before.
    #[serde(default = "default_flush_every")]
    pub flush_every: u64,
    /// Channels to record (default: all).
    #[serde(default = "all_channels")]
    pub channels: Vec<Channel>,
    /// Field that colours the `/surface` triangles.
    #[serde(default)]
    pub surface_field: SurfaceField,
    /// MCAP log time per simulated time (s/s): log times are whole nanoseconds, so a run of
    /// 1e-10 s steps needs a scale to keep every step distinct. Default: the power of ten
    /// that makes the run last 10 to 100 s of log time (a 2 us AWJ run: 1e7). Messages
    /// keep the exact simulated time in their own fields; the recording's metadata says the
    /// scale (`log_time_scale`), and kerf's reader divides it out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_time_scale: Option<f64>,
    /// Fluid fronts to measure into `/stats` (`fluids[].front_m`): for each, the furthest
    /// point along +`axis` of the body's largest connected body of particles (particles
    /// linked closer than the kernel's support `2 h0`, so spray that has left the bulk is
    /// not the front), plus half a spacing (the particle's own extent).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fronts: Vec<FrontSpec>,
    /// Walls whose water pressure is binned into `/stats` (`walls[].pressure`): the normal
    /// force of the wall's images on the fluid, in square bins of edge `bin` (m) on the
    /// wall, over the bin's area.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wall_pressure: Vec<WallPressureSpec>,
}

/// A wall whose pressure is binned: `(wall: "plate", bin: 50e-6)`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallPressureSpec {
    /// The wall's name.
    pub wall: String,
    /// Bin edge (m).
    pub bin: f64,
}

/// A fluid front to measure: `(body: "column", axis: X)`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrontSpec {
    /// The fluid body's name.
    pub body: String,
    /// The axis the front advances along (+ direction).
    pub axis: Axis,
}

fn default_stats_every() -> u64 {
    1
}

fn default_snapshot_every() -> u64 {
    100
}

fn default_flush_every() -> u64 {
    200
}

fn all_channels() -> Vec<Channel> {
    vec![
        Channel::Stats,
        Channel::Events,
        Channel::Mesh,
        Channel::Nodes,
        Channel::Elements,
        Channel::Surface,
        Channel::Particles,
    ]
}

impl Default for Output {
    fn default() -> Self {
        Self {
            file: None,
            stats_every: default_stats_every(),
            snapshot_every: default_snapshot_every(),
            flush_every: default_flush_every(),
            channels: all_channels(),
            surface_field: SurfaceField::default(),
            log_time_scale: None,
            fronts: Vec::new(),
            wall_pressure: Vec::new(),
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Hash)]
/// A recording channel.
pub enum Channel {
    /// `/stats`: energies, time step, per-body and per-wall figures (kerf.Stats, JSON).
    Stats,
    /// `/events`: contact, warnings, failures (kerf.Event, JSON).
    Events,
    /// `/mesh/<body>`: connectivity and initial positions once at the start (kerf.Mesh).
    Mesh,
    /// `/nodes/<body>`: node positions and velocities (foxglove.PointCloud).
    Nodes,
    /// `/elements/<body>`: element centroid fields (foxglove.PointCloud).
    Elements,
    /// `/surface/<body>`: exterior faces coloured by a field (foxglove.SceneUpdate).
    Surface,
    /// `/particles/<body>`: SPH particle positions, velocities, pressure and density
    /// (foxglove.PointCloud).
    Particles,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
/// The field that colours the `/surface` triangles (the default is `VonMises`).
pub enum SurfaceField {
    #[default]
    /// Von Mises stress (Pa).
    VonMises,
    /// Pressure, positive in compression (Pa).
    Pressure,
    /// Equivalent plastic strain.
    PlasticStrain,
    /// Johnson-Cook damage (0 to 1).
    Damage,
    /// Node speed (m/s).
    Speed,
    /// Node displacement from the start (m).
    Displacement,
    /// The water's pressure on the surface (Pa): the reactions of the fluid's images across
    /// the faces, per node over its share of the wetted area (0 where no water is).
    WaterPressure,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// When a run is stopped or warned about as numerically wrong.
pub struct Diagnostics {
    #[serde(default = "default_energy_error_limit")]
    /// Largest accepted relative energy balance error before the run stops (default 0.05).
    pub energy_error_limit: f64,
    #[serde(default = "default_hourglass_ratio_limit")]
    /// Hourglass energy over the body's peak internal energy above which a body is flagged (default 0.1).
    pub hourglass_ratio_limit: f64,
    #[serde(default)]
    /// Stop the run when a body is flagged for hourglassing, instead of warning (default false).
    pub stop_on_hourglass: bool,
}

fn default_energy_error_limit() -> f64 {
    DiagnosticsConfig::default().energy_error_limit
}

fn default_hourglass_ratio_limit() -> f64 {
    DiagnosticsConfig::default().hourglass_ratio_limit
}

impl Default for Diagnostics {
    fn default() -> Self {
        Self {
            energy_error_limit: default_energy_error_limit(),
            hourglass_ratio_limit: default_hourglass_ratio_limit(),
            stop_on_hourglass: false,
        }
    }
}

/// A map of named entries that refuses a name given twice, where a plain map keeps the
/// last one and the run then fails far from the cause.
pub fn unique_names<'de, D, V>(deserializer: D) -> Result<BTreeMap<String, V>, D::Error>
where
    D: serde::Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct Names<V>(std::marker::PhantomData<V>);
    impl<'de, V: Deserialize<'de>> serde::de::Visitor<'de> for Names<V> {
        type Value = BTreeMap<String, V>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a map of names to entries")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some(name) = map.next_key::<String>()? {
                if out.contains_key(&name) {
                    return Err(serde::de::Error::custom(format!(
                        "the name \"{name}\" is given twice; each entry needs its own name"
                    )));
                }
                let value = map.next_value()?;
                out.insert(name, value);
            }
            Ok(out)
        }
    }
    deserializer.deserialize_map(Names(std::marker::PhantomData))
}
