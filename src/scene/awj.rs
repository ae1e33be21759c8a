//! The abrasive-waterjet single-particle case (`AwjCase(..)` scene files): what an AWJ
//! engineer says - pump pressure, momentum-loss coefficient, abrasive load ratio, impact
//! angle, the particle's place in the jet, traverse speed - expanded into an ordinary
//! [`Scene`] of a workpiece, an abrasive particle and a water jet (docs/model.md).
//!
//! Frame: the impact point of a normal jet is the origin of the workpiece's top face
//! (`y = 0`), x is the traverse direction, y vertical. The jet axis lies in the x-y plane,
//! tilted from the surface by the impact angle theta: its flow direction is
//! `u = (cos theta, -sin theta, 0)`, so a tilted jet flows toward +x ("leans" toward +x).
//! **Radial position** `R_p` is measured from the jet axis along `e_r = (sin theta, cos theta, 0)`,
//! perpendicular to the axis in the plane of the tilt: positive `R_p` is on the +x side, the
//! side toward which the tilted jet leans; negative on the other. **Vertical distance** `d`
//! is the vertical gap between the particle's lowest point and the top face.
//!
//! Speeds: Bernoulli `v_w = phi sqrt(2 P / rho_w)`; momentum transfer
//! `v_a = (r^2 - 1.57 r + 0.8861) v_w` (r the abrasive-to-water mass-flow ratio).
//!
//! What is modelled (no more than the case needs):
//! - the workpiece is a graded box: `element_size` only in the impact zone, centred under
//!   the particle's straight path, growing by `growth_ratio` per cell to `coarse_element_size`;
//! - the jet is trimmed to the water that can act on the impact zone within the run's
//!   maximum time `T` (see [`trimmed_jet_length`]); no jet: no SPH stages at all;
//! - `resolution_scale` multiplies every element size and the particle spacing, for quick
//!   looks (3 gives 60 um elements).

use std::collections::BTreeMap;

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::locate::FieldPath;
use super::schema::*;
use kerf_systems::resources::TimeStepControl;

use super::locate::Issue;
use super::validate::Checker;

/// An `AwjCase(..)` file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AwjCase {
    /// The case's name (the expanded scene's).
    pub name: String,
    #[serde(default)]
    /// What the case is, in words (optional).
    pub description: String,
    /// Named materials (a name given twice is an error).
    #[serde(deserialize_with = "super::schema::unique_names")]
    pub materials: BTreeMap<String, Material>,
    /// The plate that is cut.
    pub workpiece: Workpiece,
    /// The garnet particle.
    pub abrasive: Abrasive,
    /// The water jet; leave out (or `None`) for the particle alone.
    #[serde(default)]
    pub jet: Option<Jet>,
    /// The water jet's speed.
    pub jet_speed: JetSpeed,
    /// The particle's speed.
    pub abrasive_speed: AbrasiveSpeed,
    /// Impact angle theta between the jet axis and the surface (deg, 90 = normal).
    #[serde(default = "default_angle")]
    pub impact_angle_deg: f64,
    /// Vertical gap between the particle's lowest point and the top face (m).
    pub vertical_distance: f64,
    /// Offset of the particle from the jet axis (m), sign as in the module docs.
    #[serde(default)]
    pub radial_position: f64,
    /// Speed of the workpiece along +x (m/s): its bottom face is driven at it.
    #[serde(default)]
    pub traverse_speed: f64,
    /// Abrasive-workpiece contact (the reference uses friction 0.1).
    #[serde(default)]
    pub contact: Contact,
    /// How much of the model to compute: the default `Auto` takes the largest symmetry the
    /// case allows (see [`AwjSymmetry`]); `kerf check` says which and why.
    #[serde(default)]
    pub symmetry: AwjSymmetry,
    /// Factor on every element size and the particle spacing (1: as written).
    #[serde(default = "default_scale")]
    pub resolution_scale: f64,
    #[serde(default)]
    /// Run length and the stop rule.
    pub time: AwjTime,
    #[serde(default)]
    /// SPH method choices for the jet.
    pub sph: Sph,
    #[serde(default)]
    /// What is recorded (the expansion adds the impact measurements).
    pub output: Output,
    #[serde(default)]
    /// When a run is stopped as numerically wrong.
    pub diagnostics: Diagnostics,
}

fn default_angle() -> f64 {
    90.0
}

fn default_scale() -> f64 {
    1.0
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
/// The workpiece: a graded box of hexahedra under the particle's path.
pub struct Workpiece {
    /// Name of an entry in `materials` (Johnson-Cook for the reference plate).
    pub material: String,
    /// Box size along x, y (depth below the top face) and z (m).
    pub size: Vec3,
    /// The refined impact zone at the top face, centred under the particle's path (m).
    pub impact_zone: Vec3,
    /// Element size in the impact zone (m).
    pub element_size: f64,
    /// Largest element size outside it (m).
    pub coarse_element_size: f64,
    #[serde(default = "default_growth")]
    /// Growth of the element size per element away from the impact zone (default 1.2).
    pub growth_ratio: f64,
    #[serde(default)]
    /// How the cells coarsen away from the impact zone: `Tensor` (default, the grid graded
    /// per axis) or `Nested(layers: 3)` (2:1 blocks coarse along all three axes, with tied
    /// nodes; docs/model.md "Plate mesh").
    pub coarsening: Coarsening,
    #[serde(default)]
    /// Hourglass control of the plate.
    pub hourglass: Hourglass,
    #[serde(default)]
    /// When the plate's elements are deleted.
    pub erosion: Erosion,
}

fn default_growth() -> f64 {
    1.2
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
/// The abrasive particle.
pub struct Abrasive {
    /// Name of an entry in `materials`.
    pub material: String,
    /// The particle's shape and size.
    pub shape: Shape,
    /// Element size (m).
    pub element_size: f64,
    /// Diameter of the sphere whose volume the shapes take where a size is left out (the
    /// abrasive mesh size: #80 is 180 um).
    #[serde(default = "default_nominal")]
    pub nominal_diameter: f64,
    /// Turn of the shape's leading frame (before it tilts with the jet). Default none.
    #[serde(default)]
    pub rotation: Option<Rotation>,
    #[serde(default)]
    /// Hourglass control of the particle.
    pub hourglass: Hourglass,
    /// Model the particle as a rigid body (its mesh gives shape, mass and inertia; it does
    /// not deform and does not limit the time step). Default false: elastic.
    #[serde(default)]
    pub rigid: bool,
}

/// The part of an AWJ case that is computed. Every figure kerf reports is for the whole
/// physical model either way.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
pub enum AwjSymmetry {
    /// The largest of the three below that the case allows.
    #[default]
    Auto,
    /// The whole model.
    None,
    /// The half on the +z side of the plane of the jet's tilt (z through the impact
    /// point): any angle, radial position and traverse, for a particle shape symmetric
    /// about that plane.
    Half,
    /// The quarter with x and z positive: a normal jet (90 deg), the particle on its axis
    /// (R_p 0), no traverse, a shape symmetric about both planes.
    Quarter,
}

fn default_nominal() -> f64 {
    180e-6
}

/// The particle shapes of docs/model.md. Each leads with a sharp feature (see `mesh::polyhedron`).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// Diameter default: the nominal diameter.
    Sphere {
        #[serde(default)]
        /// Diameter (m).
        diameter: Option<f64>,
    },
    /// Top length default: the one that gives the nominal sphere's volume.
    TrapezoidalPrism {
        /// The leading parallel side (m).
        base_length: f64,
        /// Distance between the parallel sides (m).
        height: f64,
        /// Extent along z (m).
        depth: f64,
        #[serde(default)]
        /// The other parallel side (m).
        top_length: Option<f64>,
    },
    /// An equilateral triangular prism leading with an edge.
    TriangularPrism {
        /// Side of the triangle (m).
        side: f64,
        /// Extent along z (m).
        depth: f64,
    },
    /// A regular icosahedron leading with a vertex.
    Icosahedron {
        /// Edge length (m).
        edge: f64,
    },
}

impl Shape {
    /// The shape's name in case names, tables and legends.
    pub fn label(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::TrapezoidalPrism { .. } => "trapezoidal",
            Shape::TriangularPrism { .. } => "triangular",
            Shape::Icosahedron { .. } => "icosahedral",
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
/// The water jet: a column of SPH water around the particle, along the jet axis.
pub struct Jet {
    /// Name of a `Fluid` material.
    pub material: String,
    /// m
    pub diameter: f64,
    /// Length of the jet behind its front (m); the front starts half a spacing above the
    /// top face, so the stagnation zone forms from the start.
    pub length: f64,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Trim the jet to the water that can act within the maximum time (default true).
    #[serde(default = "default_true")]
    pub trim: bool,
    /// Feed the jet through an inlet at its upstream end (a buffer of 4 lattice layers,
    /// see the scene field `inflow`), so water keeps arriving however long the run: a
    /// steady jet instead of a finite column. Default false.
    #[serde(default)]
    pub steady: bool,
    /// Run-up (s): how long the jet flows onto the plate before the particle is free
    /// (default 0: released at the start). The particle starts `v_p T` farther up its path
    /// and is carried at its speed `v_p` (held: it does not deform, does not slow and sets no
    /// time step) until it reaches its place at the distance d at time `T`; the jet's
    /// start-up shock, made where its front meets the plate at t = 0, has then passed it and
    /// the stagnation flow has had `T` to form (docs/accuracy.md, "the jet's start-up
    /// shock"). The maximum time grows by `T`, and the jet's length by `v_w T` (the water
    /// that flows onto the plate meanwhile).
    #[serde(default)]
    pub run_up: f64,
}

fn default_true() -> bool {
    true
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// How the jet speed is set.
pub enum JetSpeed {
    /// `v_w = phi sqrt(2 P / rho_w)`: pump pressure P (Pa), momentum-loss coefficient phi.
    Bernoulli {
        /// Pump pressure P (Pa).
        pump_pressure: f64,
        /// Momentum-loss coefficient phi (dimensionless, below 1).
        momentum_loss: f64,
    },
    /// m/s
    Given(f64),
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// How the particle speed is set.
pub enum AbrasiveSpeed {
    /// `v_a = (r^2 - 1.57 r + 0.8861) v_w`, r the abrasive-to-water mass-flow ratio.
    MomentumTransfer {
        /// Abrasive-to-water mass-flow ratio r.
        load_ratio: f64,
    },
    /// m/s
    Given(f64),
}

/// Run length and the stop rule.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AwjTime {
    /// Maximum simulated time (s). Default: 1.5 times the time to reach the surface along
    /// the path at the abrasive speed, plus 0.5 us for the contact.
    #[serde(default)]
    pub max_time: Option<f64>,
    /// Rebound: out of contact this long, moving away (s).
    #[serde(default = "default_rebound_delay")]
    pub rebound_delay: f64,
    /// Settled: kinetic energy within `settle_tolerance` of the impact kinetic energy over
    /// this window after contact (s).
    #[serde(default = "default_settle_window")]
    pub settle_window: f64,
    #[serde(default = "default_settle_tolerance")]
    /// Relative change of kinetic energy that counts as settled (default 0.01).
    pub settle_tolerance: f64,
    /// Stop after this many steps (timing samples). Default none.
    #[serde(default)]
    pub max_steps: Option<u64>,
}

fn default_rebound_delay() -> f64 {
    20e-9
}

fn default_settle_window() -> f64 {
    50e-9
}

fn default_settle_tolerance() -> f64 {
    0.01
}

impl Default for AwjTime {
    fn default() -> Self {
        Self {
            max_time: None,
            rebound_delay: default_rebound_delay(),
            settle_window: default_settle_window(),
            settle_tolerance: default_settle_tolerance(),
            max_steps: None,
        }
    }
}

/// Bernoulli jet speed (m/s).
pub fn bernoulli_speed(pump_pressure_pa: f64, momentum_loss: f64, water_density: f64) -> f64 {
    momentum_loss * (2.0 * pump_pressure_pa / water_density).sqrt()
}

/// Momentum-transfer abrasive speed (m/s).
pub fn momentum_transfer_speed(load_ratio: f64, jet_speed: f64) -> f64 {
    (load_ratio * load_ratio - 1.57 * load_ratio + 0.8861) * jet_speed
}

/// The jet length that can act on the impact zone within `max_time`: a disturbance made at
/// the front at t = 0 runs up the jet at `c0 - v` (lab frame) and meets water that started
/// `l` behind the front at `l / c0`; the release from a free tail there runs back down at
/// `c0 + v` and reaches the front at `2 l / (c0 + v)`. Water further back than
/// `l = T (c0 + v) / 2` cannot change anything at the front before `T`; water moving at `v`
/// from that far back does not reach it either (`v < (c0 + v) / 2` as `v < c0`).
pub fn trimmed_jet_length(max_time: f64, jet_speed: f64, sound_speed: f64) -> f64 {
    0.5 * max_time * (sound_speed + jet_speed)
}

/// The values an AWJ case derives (what `kerf check` prints).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Derived {
    /// Jet speed (m/s).
    pub jet_speed_m_s: f64,
    /// Particle speed (m/s).
    pub abrasive_speed_m_s: f64,
    /// Path from the particle's lowest point to the top face along the jet (m).
    pub path_length_m: f64,
    /// Time for the particle to reach the top face along its path at its speed (s).
    pub time_to_contact_s: f64,
    /// The run's end time (s).
    pub max_time_s: f64,
    /// The particle's initial centre (m).
    pub particle_centre_m: DVec3,
    /// Where the straight path meets the top face (the centre of the impact zone).
    pub predicted_impact_m: DVec3,
    /// The particle mesh's volume (m^3).
    pub particle_volume_m3: f64,
    /// Volume of the nominal sphere (m^3).
    pub nominal_volume_m3: f64,
    /// Jet length modelled and the trim rule's length (m).
    pub jet_length_m: Option<f64>,
    /// The trim rule's jet length (m; `None` without a jet).
    pub jet_trim_length_m: Option<f64>,
    /// A trapezoidal prism's top length, given or derived (m).
    pub top_length_m: Option<f64>,
    /// The symmetry planes modelled and why (the whole model: none).
    pub symmetry: Vec<SymmetryPlane>,
    /// Why those planes (or why none).
    pub symmetry_reason: String,
}

/// Whether the node set of `mesh` is its own mirror image in the plane `x[axis] = at`, to
/// `tol` (m).
fn mirror_symmetric(mesh: &crate::mesh::HexMesh, tol: f64, axis: usize, at: f64) -> bool {
    let key = |p: DVec3| (p / tol).round().as_i64vec3();
    let nodes: std::collections::HashSet<_> = mesh.nodes.iter().map(|p| key(*p)).collect();
    mesh.nodes.iter().all(|p| {
        let mut m = *p;
        m[axis] = 2.0 * at - m[axis];
        let k = key(m);
        // Rounding may put a mirrored point in the next cell.
        (-1..=1).any(|dx| {
            (-1..=1)
                .any(|dy| (-1..=1).any(|dz| nodes.contains(&(k + glam::I64Vec3::new(dx, dy, dz)))))
        })
    })
}

/// A vector as the scene file writes it.
fn tuple(v: DVec3) -> Vec3 {
    (v.x, v.y, v.z)
}

impl AwjCase {
    /// Density and sound speed of the water: the jet's material, or (no jet) the file's
    /// first fluid, which Bernoulli still needs.
    pub fn water(&self) -> Option<(f64, f64)> {
        let fluid = |m: &Material| match m {
            Material::Fluid { density, eos, .. } => Some((
                *density,
                match eos {
                    FluidEos::MieGruneisen { sound_speed, .. }
                    | FluidEos::Tait { sound_speed, .. } => *sound_speed,
                },
            )),
            _ => None,
        };
        match &self.jet {
            Some(jet) => self.materials.get(&jet.material).and_then(fluid),
            None => self.materials.values().find_map(fluid),
        }
    }

    /// Problems with the case's own fields (the expanded scene is validated as a scene).
    pub fn validate(&self) -> Vec<Issue> {
        let mut c = Checker::default();
        self.check_workpiece(&mut c);
        self.check_abrasive(&mut c);
        self.check_speeds(&mut c);
        self.check_placement(&mut c);
        self.check_time(&mut c);
        self.check_symmetry(&mut c);
        c.issues
    }

    /// A material of this file that a solid can be made of.
    fn check_solid_material(&self, c: &mut Checker, path: FieldPath, name: &str) {
        let solid = matches!(
            self.materials.get(name),
            Some(Material::Elastic(_) | Material::JohnsonCook(_))
        );
        if !solid {
            c.fail(
                path,
                format!("'{name}' is not a solid material of this file"),
            );
        }
    }

    /// The workpiece: a solid material, positive sizes, an impact zone inside it.
    fn check_workpiece(&self, c: &mut Checker) {
        let root = FieldPath::root();
        let w = &self.workpiece;
        let wp = root.field("workpiece");
        self.check_solid_material(c, wp.field("material"), &w.material);
        let (size, zone) = (DVec3::from(w.size), DVec3::from(w.impact_zone));
        if !(size.min_element() > 0.0 && size.is_finite()) {
            c.fail(
                wp.field("size"),
                format!(
                    "workpiece size must be positive on every axis, got {:?}",
                    w.size
                ),
            );
        }
        if !(zone.min_element() > 0.0 && zone.cmple(size).all()) {
            c.fail(
                wp.field("impact_zone"),
                format!(
                    "the impact zone {:?} must be positive and fit in the workpiece {:?}",
                    w.impact_zone, w.size
                ),
            );
        }
        c.positive(wp.field("element_size"), "element size (m)", w.element_size);
        c.positive(
            wp.field("coarse_element_size"),
            "coarse element size (m)",
            w.coarse_element_size,
        );
        if w.coarse_element_size < w.element_size {
            c.fail(
                wp.field("coarse_element_size"),
                format!(
                    "coarse element size {} is smaller than the impact zone's {}",
                    w.coarse_element_size, w.element_size
                ),
            );
        }
    }

    /// The particle: a solid material, positive sizes, a shape that can hold the nominal volume.
    fn check_abrasive(&self, c: &mut Checker) {
        let root = FieldPath::root();
        let a = &self.abrasive;
        let ap = root.field("abrasive");
        self.check_solid_material(c, ap.field("material"), &a.material);
        c.positive(ap.field("element_size"), "element size (m)", a.element_size);
        c.positive(
            ap.field("nominal_diameter"),
            "nominal diameter (m)",
            a.nominal_diameter,
        );
        let sp = ap.field("shape");
        match a.shape {
            Shape::Sphere { diameter } => {
                if let Some(d) = diameter {
                    c.positive(sp.field("diameter"), "diameter (m)", d);
                }
            }
            Shape::TrapezoidalPrism {
                base_length,
                height,
                depth,
                top_length,
            } => {
                c.positive(sp.field("base_length"), "base length (m)", base_length);
                c.positive(sp.field("height"), "height (m)", height);
                c.positive(sp.field("depth"), "depth (m)", depth);
                match top_length {
                    Some(t) => c.positive(sp.field("top_length"), "top length (m)", t),
                    None => {
                        let top = self.top_length(base_length, height, depth);
                        if !(top > 0.0 && top <= base_length) {
                            c.fail(
                                sp.clone(),
                                format!(
                                    "no top length in (0, {base_length}] gives the nominal sphere's volume (it would be {top:.4e} m); give top_length"
                                ),
                            );
                        }
                    }
                }
            }
            Shape::TriangularPrism { side, depth } => {
                c.positive(sp.field("side"), "side (m)", side);
                c.positive(sp.field("depth"), "depth (m)", depth);
            }
            Shape::Icosahedron { edge } => c.positive(sp.field("edge"), "edge (m)", edge),
        }
    }

    /// The jet speed (Bernoulli needs the water) and the particle's speed rule.
    fn check_speeds(&self, c: &mut Checker) {
        let root = FieldPath::root();
        match self.jet_speed {
            JetSpeed::Bernoulli {
                pump_pressure,
                momentum_loss,
            } => {
                let p = root.field("jet_speed");
                c.positive(
                    p.field("pump_pressure"),
                    "pump pressure (Pa)",
                    pump_pressure,
                );
                if !(momentum_loss > 0.0 && momentum_loss <= 1.0) {
                    c.fail(
                        p.field("momentum_loss"),
                        format!(
                            "momentum-loss coefficient must lie in (0, 1] (typically 0.88-0.95), got {momentum_loss}"
                        ),
                    );
                }
                if self.water().is_none() {
                    match &self.jet {
                        Some(_) => c.fail(
                            root.field("jet").field("material"),
                            "the jet's material must be a Fluid of this file",
                        ),
                        None => c.fail(
                            p.clone(),
                            "Bernoulli needs the water's density: keep a Fluid material in the file",
                        ),
                    }
                }
            }
            JetSpeed::Given(v) => c.positive(root.field("jet_speed"), "jet speed (m/s)", v),
        }
        match self.abrasive_speed {
            AbrasiveSpeed::MomentumTransfer { load_ratio } => {
                if !(load_ratio >= 0.0
                    && momentum_transfer_speed(load_ratio, 1.0) > 0.0
                    && load_ratio < 0.785)
                {
                    c.fail(
                        root.field("abrasive_speed").field("load_ratio"),
                        format!(
                            "load ratio must lie in [0, 0.785) (the relation's range of falling speed), got {load_ratio}"
                        ),
                    );
                }
            }
            AbrasiveSpeed::Given(v) => {
                c.positive(root.field("abrasive_speed"), "abrasive speed (m/s)", v)
            }
        }
    }

    /// Where and how the particle meets the plate: angle, distance, its place in the jet,
    /// the traverse speed and the resolution scale.
    fn check_placement(&self, c: &mut Checker) {
        let root = FieldPath::root();
        if !(self.impact_angle_deg > 0.0 && self.impact_angle_deg <= 90.0) {
            c.fail(
                root.field("impact_angle_deg"),
                format!(
                    "impact angle must lie in (0, 90] degrees, got {}",
                    self.impact_angle_deg
                ),
            );
        }
        // Units in the field docs: "vertical distance" is what a study's level names.
        c.positive(
            root.field("vertical_distance"),
            "vertical distance",
            self.vertical_distance,
        );
        if let Some(jet) = &self.jet {
            let jp = root.field("jet");
            c.positive(jp.field("diameter"), "jet diameter (m)", jet.diameter);
            c.positive(jp.field("length"), "jet length (m)", jet.length);
            c.positive(jp.field("spacing"), "particle spacing (m)", jet.spacing);
            c.non_negative(jp.field("run_up"), "jet run-up (s)", jet.run_up);
            if self.radial_position.abs() > 0.5 * jet.diameter {
                c.fail(
                    root.field("radial_position"),
                    format!(
                        "radial position {} m puts the particle outside the jet (radius {} m)",
                        self.radial_position,
                        0.5 * jet.diameter
                    ),
                );
            }
        }
        if !self.radial_position.is_finite() {
            c.fail(
                root.field("radial_position"),
                "radial position must be finite",
            );
        }
        if !(self.traverse_speed.is_finite() && self.traverse_speed.abs() < 100.0) {
            c.fail(
                root.field("traverse_speed"),
                format!(
                    "traverse speed must be finite and below 100 m/s, got {}",
                    self.traverse_speed
                ),
            );
        }
        if !(self.resolution_scale > 0.0 && self.resolution_scale <= 10.0) {
            c.fail(
                root.field("resolution_scale"),
                format!(
                    "resolution scale must lie in (0, 10], got {}",
                    self.resolution_scale
                ),
            );
        }
    }

    /// The time rules: positive limits and windows.
    fn check_time(&self, c: &mut Checker) {
        let root = FieldPath::root();
        let tp = root.field("time");
        if let Some(t) = self.time.max_time {
            c.positive(tp.field("max_time"), "max time (s)", t);
        }
        c.positive(
            tp.field("settle_window"),
            "settling window (s)",
            self.time.settle_window,
        );
        c.positive(
            tp.field("settle_tolerance"),
            "settling tolerance",
            self.time.settle_tolerance,
        );
        c.non_negative(
            tp.field("rebound_delay"),
            "rebound delay (s)",
            self.time.rebound_delay,
        );
    }

    /// An explicit half or quarter the case does not have (only once the particle's mesh can
    /// be built: its own fields are sound).
    fn check_symmetry(&self, c: &mut Checker) {
        let root = FieldPath::root();
        if c.issues.is_empty()
            && self.symmetry != AwjSymmetry::Auto
            && let Err(why) = self.choose_symmetry(&self.particle_probe())
        {
            c.fail(root.field("symmetry"), why);
        }
    }

    fn top_length(&self, base: f64, height: f64, depth: f64) -> f64 {
        2.0 * self.nominal_volume() / (height * depth) - base
    }

    fn nominal_volume(&self) -> f64 {
        std::f64::consts::PI / 6.0 * self.abrasive.nominal_diameter.powi(3)
    }

    /// The jet speed (m/s) the case's rule gives.
    pub fn jet_speed(&self) -> f64 {
        match self.jet_speed {
            JetSpeed::Bernoulli {
                pump_pressure,
                momentum_loss,
            } => bernoulli_speed(
                pump_pressure,
                momentum_loss,
                self.water().map_or(f64::NAN, |w| w.0),
            ),
            JetSpeed::Given(v) => v,
        }
    }

    /// The particle speed (m/s) the case's rule gives.
    pub fn abrasive_speed(&self) -> f64 {
        match self.abrasive_speed {
            AbrasiveSpeed::MomentumTransfer { load_ratio } => {
                momentum_transfer_speed(load_ratio, self.jet_speed())
            }
            AbrasiveSpeed::Given(v) => v,
        }
    }

    /// The case at element size `h` (m) in the impact zone and the particle, the particle
    /// spacing in the case's ratio to it, the far field's cells kept (at least `h`): one
    /// rung of `kerf converge`.
    pub fn at_element_size(&self, h: f64) -> AwjCase {
        let mut c = self.clone();
        let ratio = self.spacing_ratio();
        c.resolution_scale = 1.0;
        c.workpiece.element_size = h;
        c.workpiece.coarse_element_size = c.workpiece.coarse_element_size.max(h);
        c.abrasive.element_size = h;
        if let (Some(j), Some(r)) = (c.jet.as_mut(), ratio) {
            j.spacing = h * r;
        }
        c
    }

    /// The jet's particle spacing over the element size (no jet: none).
    pub fn spacing_ratio(&self) -> Option<f64> {
        self.jet
            .as_ref()
            .map(|j| j.spacing / self.workpiece.element_size)
    }

    /// The particle's mesh generator centred at `centre`, turned by `rotation`.
    fn abrasive_mesh(&self, centre: DVec3, rotation: DQuat) -> Mesh {
        let h = self.abrasive.element_size * self.resolution_scale;
        let rot = |q: DQuat| {
            let (axis, angle) = q.to_axis_angle();
            Some(Rotation {
                axis: axis.into(),
                angle_deg: angle.to_degrees(),
            })
        };
        let c = (centre.x, centre.y, centre.z);
        match self.abrasive.shape {
            Shape::Sphere { diameter } => Mesh::Sphere {
                centre: c,
                radius: 0.5 * diameter.unwrap_or(self.abrasive.nominal_diameter),
                element_size: h,
                // A large, rounded core: the smallest cells, beside the core's corners, set the
                // run's time step. At 20 um these values give a stable step 1.73 times the
                // cube core's (0.4, 0: 6.7e-10 against 3.9e-10 s; `kerf check`), with the
                // surface cells unchanged, radial layers of about one element size, and a
                // smallest Jacobian ratio of 0.29 (0.34 before).
                core_fraction: 0.6,
                core_rounding: 0.6,
                symmetry: Vec::new(),
                refine_toward: None,
                equal_volume: true,
            },
            Shape::TrapezoidalPrism {
                base_length,
                height,
                depth,
                top_length,
            } => Mesh::TrapezoidalPrism {
                centre: c,
                base_length,
                top_length: top_length
                    .unwrap_or_else(|| self.top_length(base_length, height, depth)),
                height,
                depth,
                element_size: h,
                rotation: rot(rotation),
            },
            Shape::TriangularPrism { side, depth } => Mesh::TriangularPrism {
                centre: c,
                side,
                depth,
                element_size: h,
                rotation: rot(rotation),
            },
            Shape::Icosahedron { edge } => Mesh::Icosahedron {
                centre: c,
                edge,
                element_size: h,
                rotation: rot(rotation),
            },
        }
    }

    /// The jet's flow direction `u` and the radial direction `e_r` (exact for a normal
    /// jet, so its symmetry planes are exact), and the particle's orientation.
    fn frame(&self) -> (DVec3, DVec3, DQuat) {
        let theta = self.impact_angle_deg.to_radians();
        let (u, e_r) = if self.impact_angle_deg == 90.0 {
            (DVec3::NEG_Y, DVec3::X)
        } else {
            (
                DVec3::new(theta.cos(), -theta.sin(), 0.0),
                DVec3::new(theta.sin(), theta.cos(), 0.0),
            )
        };
        // The particle tilts with the jet: its leading frame's -y turns onto u.
        let tilt = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2 - theta);
        let rotation = tilt * self.abrasive.rotation.map_or(DQuat::IDENTITY, |r| r.quat());
        (u, e_r, rotation)
    }

    /// The symmetry planes this case is computed with, through the particle's centre and
    /// the predicted impact point (both at x = 0 for a quarter, z = 0 always), and why; an
    /// error when the requested symmetry is not one the case has. `probe` is the particle's
    /// mesh centred at the origin in its orientation.
    pub fn choose_symmetry(
        &self,
        probe: &crate::mesh::HexMesh,
    ) -> Result<(Vec<SymmetryPlane>, String), String> {
        let shape = self.abrasive.shape.label();
        let quality = probe.quality();
        let tol = 1e-9 * quality.max_edge_m.max(1e-300);
        let cuttable = |axis: usize| {
            mirror_symmetric(probe, 1e-6 * quality.min_edge_m.max(1e-300), axis, 0.0)
                && super::spawn::cut_at_plane(&mut probe.clone(), axis, 0.0, tol).is_ok()
        };
        let z_ok = cuttable(2);
        let mut x_blockers = Vec::new();
        if self.impact_angle_deg != 90.0 {
            x_blockers.push(format!("the impact angle is {} deg", self.impact_angle_deg));
        }
        if self.radial_position != 0.0 {
            x_blockers.push(format!("the radial position is {} m", self.radial_position));
        }
        if self.traverse_speed != 0.0 {
            x_blockers.push(format!("the traverse speed is {} m/s", self.traverse_speed));
        }
        if !cuttable(0) {
            x_blockers.push(format!(
                "the {shape} particle is not symmetric about x = 0 (or has no node plane there) in this orientation"
            ));
        }
        let z_plane = SymmetryPlane {
            axis: Axis::Z,
            at: 0.0,
        };
        let x_plane = SymmetryPlane {
            axis: Axis::X,
            at: 0.0,
        };
        let z_reason = format!(
            "the {shape} particle is not symmetric about the tilt plane z = 0 (or has no node plane there) in this orientation"
        );
        match self.symmetry {
            AwjSymmetry::None => Ok((Vec::new(), "whole model (symmetry: None)".into())),
            AwjSymmetry::Half if z_ok => Ok((
                vec![z_plane],
                "half (z >= 0; symmetry: Half): the tilt plane z = 0 is a mirror plane".into(),
            )),
            AwjSymmetry::Quarter if z_ok && x_blockers.is_empty() => Ok((
                vec![x_plane, z_plane],
                "quarter (x >= 0, z >= 0; symmetry: Quarter)".into(),
            )),
            AwjSymmetry::Half => Err(format!("no half model: {z_reason}")),
            AwjSymmetry::Quarter => Err(format!(
                "no quarter model: {}",
                if z_ok {
                    x_blockers.join(", ")
                } else {
                    z_reason
                }
            )),
            AwjSymmetry::Auto if !z_ok => {
                Ok((Vec::new(), format!("whole model (Auto): {z_reason}")))
            }
            AwjSymmetry::Auto if x_blockers.is_empty() => Ok((
                vec![x_plane, z_plane],
                format!(
                    "quarter (x >= 0, z >= 0; Auto): normal impact on the jet axis without traverse, the {shape} particle symmetric about x = 0 and z = 0"
                ),
            )),
            AwjSymmetry::Auto => Ok((
                vec![z_plane],
                format!(
                    "half (z >= 0; Auto): the tilt plane z = 0 is a mirror plane; not a quarter because {}",
                    x_blockers.join(", ")
                ),
            )),
        }
    }

    /// The particle's mesh centred at the origin in its orientation.
    pub fn particle_probe(&self) -> crate::mesh::HexMesh {
        let (_, _, rotation) = self.frame();
        super::spawn::build_mesh(&self.abrasive_mesh(DVec3::ZERO, rotation)).0
    }

    /// The ordinary scene this case describes, and the values derived on the way. Call
    /// after [`AwjCase::validate`] found nothing.
    pub fn expand(&self) -> (Scene, Derived) {
        let theta = self.impact_angle_deg.to_radians();
        let (u, e_r, rotation) = self.frame();
        let v_w = self.jet_speed();
        let v_a = self.abrasive_speed();
        let probe = super::spawn::build_mesh(&self.abrasive_mesh(DVec3::ZERO, rotation)).0;
        let (symmetry, symmetry_reason) = self
            .choose_symmetry(&probe)
            .unwrap_or_else(|why| (Vec::new(), why));
        let particle_volume = probe.volume();
        let lowest = crate::mesh::leading_point(&probe.nodes);
        // Centre on the line R_p e_r - s u with the lowest point at y = d.
        let c_y = self.vertical_distance - lowest.y;
        let s = (c_y - self.radial_position * theta.cos()) / theta.sin();
        let released_at = self.radial_position * e_r - s * u;
        let low = released_at + lowest;
        let free_path = low.y / theta.sin();
        let predicted = low + free_path * u;
        // With a run-up the particle starts farther up its path, carried until it reaches
        // `released_at` at the end of the run-up.
        let run_up = self.jet.as_ref().map_or(0.0, |j| j.run_up);
        let centre = released_at - v_a * run_up * u;
        let path = free_path + v_a * run_up;
        let time_to_contact = path / v_a;
        let max_time = self
            .time
            .max_time
            .unwrap_or(run_up + 1.5 * free_path / v_a + 0.5e-6);

        let w = &self.workpiece;
        let k = self.resolution_scale;
        let (workpiece, bottom) = self.workpiece_body(predicted);
        let mut bodies = vec![
            workpiece,
            Body::Solid(SolidBody {
                name: "abrasive".into(),
                material: self.abrasive.material.clone(),
                mesh: self.abrasive_mesh(centre, rotation),
                velocity: tuple(v_a * u),
                hourglass: self.abrasive.hourglass,
                bulk_viscosity: BulkViscosity::default(),
                erosion: Erosion::default(),
                mass_scaling: 1.0,
                rigid: self.abrasive.rigid.then(Rigid::default),
                held_until: (run_up > 0.0).then_some(run_up),
            }),
        ];
        let mut derived = Derived {
            jet_speed_m_s: v_w,
            abrasive_speed_m_s: v_a,
            path_length_m: path,
            time_to_contact_s: time_to_contact,
            max_time_s: max_time,
            particle_centre_m: centre,
            predicted_impact_m: predicted,
            particle_volume_m3: particle_volume,
            nominal_volume_m3: self.nominal_volume(),
            top_length_m: match self.abrasive.shape {
                Shape::TrapezoidalPrism {
                    base_length,
                    height,
                    depth,
                    top_length,
                } => {
                    Some(top_length.unwrap_or_else(|| self.top_length(base_length, height, depth)))
                }
                _ => None,
            },
            symmetry: symmetry.clone(),
            symmetry_reason,
            ..Default::default()
        };
        if let Some(jet) = &self.jet {
            let (body, length, trim) = self.jet_body(jet, theta, u, v_w, max_time, centre, &probe);
            derived.jet_length_m = Some(length);
            derived.jet_trim_length_m = Some(trim);
            bodies.push(body);
        }
        let driven = if self.traverse_speed == 0.0 {
            Dof::Fixed
        } else {
            Dof::Velocity(self.traverse_speed)
        };
        let scene = Scene {
            name: self.name.clone(),
            description: self.description.clone(),
            materials: self.materials.clone(),
            bodies,
            boundary_conditions: vec![BoundaryCondition {
                body: "workpiece".into(),
                region: Region::Box {
                    min: (-1.0, bottom, -1.0),
                    max: (1.0, bottom, 1.0),
                },
                x: driven,
                y: Dof::Fixed,
                z: Dof::Fixed,
            }],
            loads: Vec::new(),
            walls: Vec::new(),
            outlets: Vec::new(),
            gravity: (0.0, 0.0, 0.0),
            periodic: Vec::new(),
            symmetry,
            sph: self.sph,
            contact: self.contact,
            time: Time {
                end_time: max_time,
                safety_factor: TimeStepControl::default().safety_factor,
                fixed_dt: None,
                allow_unstable_dt: false,
                max_steps: self.time.max_steps,
                stop_when: vec![StopRule::ImpactOver {
                    rebound_delay: self.time.rebound_delay,
                    window: self.time.settle_window,
                    tolerance: self.time.settle_tolerance,
                }],
            },
            output: self.output.clone(),
            diagnostics: self.diagnostics,
            impact: Some(ImpactSpec {
                projectile: "abrasive".into(),
                target: "workpiece".into(),
                section_bin: Some(w.element_size * k),
            }),
        };
        (scene, derived)
    }

    /// The workpiece: a box under the predicted impact point, graded from its impact zone
    /// (an even number of cells across the zone in x and z), moving at the traverse speed;
    /// and the height of its bottom face (m).
    fn workpiece_body(&self, predicted: DVec3) -> (Body, f64) {
        let w = &self.workpiece;
        let k = self.resolution_scale;
        let (size, mut zone) = (DVec3::from(w.size), DVec3::from(w.impact_zone));
        // An even number of cells across the zone in x and z, so that its centre lines are
        // node planes: the half and quarter models are then exact cuts of the whole mesh.
        // (The nested mesh rounds its zone itself, to a multiple of 4 cells across x and z.)
        let h_zone = w.element_size * k;
        if w.coarsening == Coarsening::Tensor {
            for a in [0, 2] {
                zone[a] = (2.0 * (0.5 * zone[a] / h_zone).round()).max(2.0) * h_zone;
            }
        }
        let mid = DVec3::new(predicted.x, 0.0, predicted.z);
        let wp_min = mid + DVec3::new(-0.5 * size.x, -size.y, -0.5 * size.z);
        let wp_max = mid + DVec3::new(0.5 * size.x, 0.0, 0.5 * size.z);
        let body = Body::Solid(SolidBody {
            name: "workpiece".into(),
            material: w.material.clone(),
            mesh: Mesh::Box {
                min: tuple(wp_min),
                max: tuple(wp_max),
                element_size: w.coarse_element_size * k,
                refined: Some(RefinedZone {
                    min: tuple(mid + DVec3::new(-0.5 * zone.x, -zone.y, -0.5 * zone.z)),
                    max: tuple(mid + DVec3::new(0.5 * zone.x, 0.0, 0.5 * zone.z)),
                    element_size: w.element_size * k,
                }),
                growth_ratio: w.growth_ratio,
                coarsening: w.coarsening,
            },
            velocity: (self.traverse_speed, 0.0, 0.0),
            hourglass: w.hourglass,
            bulk_viscosity: BulkViscosity::default(),
            erosion: w.erosion,
            mass_scaling: 1.0,
            rigid: None,
            held_until: None,
        });
        (body, wp_min.y)
    }

    /// The jet: a cylinder of water along the particle's path, its front half a spacing
    /// above the plate, trimmed (where the case says) to what can reach the plate before
    /// the end and at least past the particle; its length and trim length (m).
    #[allow(clippy::too_many_arguments)]
    fn jet_body(
        &self,
        jet: &Jet,
        theta: f64,
        u: DVec3,
        v_w: f64,
        max_time: f64,
        centre: DVec3,
        probe: &crate::mesh::HexMesh,
    ) -> (Body, f64, f64) {
        let k = self.resolution_scale;
        let spacing = jet.spacing * k;
        let radius = 0.5 * jet.diameter;
        // Front disc: its lowest point half a spacing above the top face.
        let gap = 0.5 * spacing;
        let t0 = (gap + radius * theta.cos()) / theta.sin();
        let front = -t0 * u;
        let trim = trimmed_jet_length(max_time, v_w, self.water().map_or(0.0, |w| w.1));
        // Always reach past the particle's far side, with room for a kernel support.
        let extent = probe.nodes.iter().map(|p| p.length()).fold(0.0, f64::max);
        let behind_particle = (centre - front).dot(-u) + extent + 4.0 * spacing;
        // The water that flows onto the plate during a run-up comes on top of the jet's
        // length, so that at the release as much jet is left as without one.
        let full = jet.length + v_w * jet.run_up;
        let length = if jet.trim {
            full.min(trim.max(behind_particle))
        } else {
            full
        };
        // A whole number of spacings: the lattice's layers are then exactly `spacing`
        // apart from the front, and a trimmed jet's particles are a subset of the full
        // jet's (otherwise the layers stretch with the length and the two runs start
        // from different particles).
        let length = (length / spacing).round().max(1.0) * spacing;
        let body = Body::Fluid(FluidBody {
            name: "jet".into(),
            material: jet.material.clone(),
            shape: FluidShape::Cylinder {
                base: tuple(front),
                axis: tuple(-u),
                diameter: jet.diameter,
                length,
                // No particle on the planes through the axis: the half and quarter
                // jets are exact cuts of the whole one.
                even_rows: true,
            },
            spacing,
            velocity: tuple(v_w * u),
            hydrostatic: false,
            pressure: 0.0,
            symmetry: Vec::new(),
            clear_around: vec!["abrasive".into()],
            inflow: jet
                .steady
                .then_some(crate::scene::schema::Inflow { layers: 4 }),
        });
        (body, length, trim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bernoulli_and_momentum_transfer_give_the_reference_speeds() {
        // docs/model.md: 300 MPa, phi 0.93 -> 720.4 m/s; r ~ 0 -> 638.4 m/s. By hand:
        // sqrt(2 * 300e6 / 1000) = 774.597; * 0.93 = 720.375; * 0.8861 = 638.32.
        let v_w = bernoulli_speed(300e6, 0.93, 1000.0);
        assert!((v_w - 720.375).abs() < 1e-3, "{v_w}");
        assert!((momentum_transfer_speed(0.0, v_w) - 638.32).abs() < 1e-2);
        // r = 0.2: 0.04 - 0.314 + 0.8861 = 0.6121.
        assert!((momentum_transfer_speed(0.2, 1000.0) - 612.1).abs() < 1e-9);
    }

    /// The shipped reference case, `scenes/awj/default.ron`.
    fn reference_case() -> AwjCase {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/awj/default.ron");
        super::super::ron_options()
            .from_str(&std::fs::read_to_string(path).unwrap())
            .unwrap()
    }

    #[test]
    fn every_shape_has_the_nominal_volume_within_one_percent_at_20_um() {
        let mut case = reference_case();
        // docs/model.md's shape sizes: each has the 180 um sphere's volume.
        let shapes = [
            Shape::Sphere { diameter: None },
            Shape::TrapezoidalPrism {
                base_length: 164.3e-6,
                height: 164.3e-6,
                depth: 164.3e-6,
                top_length: None,
            },
            Shape::TriangularPrism {
                side: 241.6e-6,
                depth: 120.8e-6,
            },
            Shape::Icosahedron { edge: 111.9e-6 },
        ];
        let rotation = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        for shape in shapes {
            case.abrasive.shape = shape;
            assert_eq!(case.abrasive.element_size, 20e-6);
            let mesh =
                super::super::spawn::build_mesh(&case.abrasive_mesh(DVec3::ZERO, rotation)).0;
            let q = mesh.quality();
            let error = q.volume_m3 / case.nominal_volume() - 1.0;
            // The issue's bound: 1% of the analytic volume at the reference 20 um.
            assert!(error.abs() < 0.01, "{shape:?}: volume error {error}");
            assert!(q.min_jacobian_ratio > 0.2, "{shape:?}: {q:?}");
        }
    }

    /// A run-up T starts the particle v_p T farther up its path (held until T), adds T to
    /// the maximum time and v_w T to the untrimmed jet; where it is released, the impact
    /// point and everything else stay as without one.
    #[test]
    fn a_run_up_starts_the_particle_earlier_on_the_same_path() {
        let mut case = reference_case();
        case.impact_angle_deg = 60.0;
        case.radial_position = 0.2e-3;
        case.jet.as_mut().unwrap().trim = false;
        let (_, without) = case.expand();
        let t = 2e-6;
        case.jet.as_mut().unwrap().run_up = t;
        let (scene, with) = case.expand();
        let (u, _, _) = case.frame();
        let shift = with.particle_centre_m - without.particle_centre_m;
        let v_a = with.abrasive_speed_m_s;
        assert!((shift + v_a * t * u).length() < 1e-15, "{shift}");
        assert!((with.max_time_s - without.max_time_s - t).abs() < 1e-18);
        assert!((with.time_to_contact_s - without.time_to_contact_s - t).abs() < 1e-18);
        assert!((with.path_length_m - without.path_length_m - v_a * t).abs() < 1e-15);
        assert_eq!(with.predicted_impact_m, without.predicted_impact_m);
        let jet = |d: &Derived| d.jet_length_m.unwrap();
        let extra = jet(&with) - jet(&without);
        // Both lengths are whole spacings.
        assert!((extra - with.jet_speed_m_s * t).abs() <= 18e-6, "{extra}");
        let held = scene.bodies.iter().find_map(|b| match b {
            Body::Solid(s) if s.name == "abrasive" => Some(s.held_until),
            _ => None,
        });
        assert_eq!(held, Some(Some(t)));
    }

    #[test]
    fn the_trim_rule_is_the_round_trip_of_a_release() {
        // A signal from the front meets the water that started l behind it at l / c0; the
        // release comes back at c0 + v: total 2 l / (c0 + v) = T.
        let (t, v, c0) = (1.5e-6, 720.4, 1450.0);
        let l = trimmed_jet_length(t, v, c0);
        let meet = l / c0;
        let back = (l - v * meet) / (c0 + v);
        assert!((meet + back - t).abs() < 1e-18);
    }
}
