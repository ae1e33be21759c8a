//! Parameter studies: a `Study(..)` file names a base AWJ case and groups of parameter
//! levels; each group expands to the cartesian product of its levels (on top of its fixed
//! settings), one case per combination. [`runner`] runs them (resumable), writes the
//! results table and the charts the file asks for.
//!
//! ```ron
//! Study(
//!     name: "example",
//!     base: "default.ron",
//!     groups: [
//!         (name: "distance", vary: [VerticalDistance([0.1e-3, 0.5e-3]), RadialPosition([0.0, 0.21e-3])]),
//!         (name: "no jet", set: [Jet(false)]),
//!     ],
//! )
//! ```

pub mod runner;
pub mod slurm;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::KerfError;
use crate::scene::awj::{AwjCase, JetSpeed, Shape};
use crate::scene::schema::{ArtificialViscosity, Coarsening, Damage, JohnsonCook, Material};
use crate::scene::{
    FieldPath, Issue, LocatedIssue, SceneError, SourceMap, locate_issues, ron_options, syntax_error,
};
use kerf_systems::materials::{DamageEvolution, NonPositiveFailureStrain};

/// A study file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// The study's name (in charts and reports).
    pub name: String,
    #[serde(default)]
    /// What the study asks, in words (optional).
    pub description: String,
    /// The base case (an `AwjCase` file), relative to the study file.
    pub base: String,
    /// Settings applied to every case (e.g. a resolution for a quick look).
    #[serde(default)]
    pub set: Vec<Param>,
    /// The groups of cases, run in order.
    pub groups: Vec<Group>,
    #[serde(default)]
    /// Charts drawn from the results. Default none.
    pub charts: Vec<Chart>,
    /// What each case records: `Results` (stats, events and results; default) or `Full`
    /// (the base case's channels, snapshots included).
    #[serde(default)]
    pub record: Record,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
/// What each case of a study records.
pub enum Record {
    #[default]
    /// `/stats`, `/events` and `/results` only (small files).
    Results,
    /// Everything the base case records, snapshots included.
    Full,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
/// A group of cases: the fixed settings and every combination of the levels.
pub struct Group {
    /// The group's name (in case names, CSV rows and chart legends).
    pub name: String,
    /// Fixed settings of the group's cases.
    #[serde(default)]
    pub set: Vec<Param>,
    /// Levels; the group runs every combination.
    #[serde(default)]
    pub vary: Vec<Levels>,
}

/// One setting of a case.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
pub enum Param {
    /// m
    VerticalDistance(f64),
    /// m
    RadialPosition(f64),
    /// deg
    ImpactAngle(f64),
    /// m/s
    TraverseSpeed(f64),
    /// Pa (Bernoulli jet speed only)
    PumpPressure(f64),
    /// With (true) or without (false) the water jet.
    Jet(bool),
    /// The abrasive particle's shape and size.
    Shape(Shape),
    /// Factor on every element size and particle spacing (1: the base case's resolution).
    ResolutionScale(f64),
    /// The workpiece's Johnson-Cook failure-strain floor in compression (its material's
    /// `damage.failure_strain_floor`), for sensitivity studies of the assumption.
    FailureStrainFloor(f64),
    /// The workpiece's triaxiality cut-off (`damage.triaxiality_cutoff`): no damage below it.
    TriaxialityCutoff(f64),
    /// Particle-workpiece Coulomb friction (`contact.friction`).
    Friction(f64),
    /// Contact penalty scale (`contact.penalty_scale`).
    PenaltyScale(f64),
    /// Delete plate elements that turn inside out (`erosion.inverted`; false: the run
    /// stops at the first one).
    ErodeInverted(bool),
    /// Trim the jet to the water that can act within the run (`jet.trim`).
    JetTrim(bool),
    /// The water's tension cut-off (Pa, at most 0): its `min_pressure`.
    TensionCutoff(f64),
    /// The Morris-Monaghan viscosity switch on (the default) or a constant alpha.
    ViscositySwitch(bool),
    /// The smoothing length following the density (`sph.variable_smoothing`).
    VariableSmoothing(bool),
    /// The workpiece's Johnson-Cook strength constants (A (Pa), B (Pa), n, C): its
    /// material's `yield_stress`, `hardening`, `hardening_exponent` and
    /// `strain_rate_coefficient`.
    WorkpieceStrength(f64, f64, f64, f64),
    /// The jet's run-up (s) before the particle is free (`jet.run_up`).
    RunUp(f64),
    /// How the workpiece's mesh coarsens away from the impact zone (`workpiece.coarsening`:
    /// `Tensor` or `Nested(layers: 3)`).
    PlateMesh(Coarsening),
    /// What the workpiece's Johnson-Cook failure strain means where it is zero or less
    /// (`damage.nonpositive_failure_strain`: `NoDamage` or `Fails`).
    NonPositiveFailureStrain(NonPositiveFailureStrain),
    /// The workpiece's damage evolution after initiation, by its fracture energy G_f
    /// (J/m^2; `damage.evolution.fracture_energy`). 0: none, the element is deleted when the
    /// indicator reaches 1 (the brittle limit of a vanishing fracture energy).
    FractureEnergy(f64),
}

/// The levels of one parameter.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub enum Levels {
    /// Levels of [`Param::VerticalDistance`].
    VerticalDistance(Vec<f64>),
    /// Levels of [`Param::RadialPosition`].
    RadialPosition(Vec<f64>),
    /// Levels of [`Param::ImpactAngle`].
    ImpactAngle(Vec<f64>),
    /// Levels of [`Param::TraverseSpeed`].
    TraverseSpeed(Vec<f64>),
    /// Levels of [`Param::PumpPressure`].
    PumpPressure(Vec<f64>),
    /// Levels of [`Param::Jet`].
    Jet(Vec<bool>),
    /// Levels of [`Param::Shape`].
    Shape(Vec<Shape>),
    /// Levels of [`Param::ResolutionScale`].
    ResolutionScale(Vec<f64>),
    /// Levels of [`Param::FailureStrainFloor`].
    FailureStrainFloor(Vec<f64>),
    /// Levels of [`Param::TriaxialityCutoff`].
    TriaxialityCutoff(Vec<f64>),
    /// Levels of [`Param::Friction`].
    Friction(Vec<f64>),
    /// Levels of [`Param::PenaltyScale`].
    PenaltyScale(Vec<f64>),
    /// Levels of [`Param::ErodeInverted`].
    ErodeInverted(Vec<bool>),
    /// Levels of [`Param::JetTrim`].
    JetTrim(Vec<bool>),
    /// Levels of [`Param::TensionCutoff`].
    TensionCutoff(Vec<f64>),
    /// Levels of [`Param::ViscositySwitch`].
    ViscositySwitch(Vec<bool>),
    /// Levels of [`Param::VariableSmoothing`].
    VariableSmoothing(Vec<bool>),
    /// Levels of [`Param::WorkpieceStrength`].
    WorkpieceStrength(Vec<(f64, f64, f64, f64)>),
    /// Levels of [`Param::RunUp`].
    RunUp(Vec<f64>),
    /// Levels of [`Param::PlateMesh`].
    PlateMesh(Vec<Coarsening>),
    /// Levels of [`Param::NonPositiveFailureStrain`].
    NonPositiveFailureStrain(Vec<NonPositiveFailureStrain>),
    /// Levels of [`Param::FractureEnergy`].
    FractureEnergy(Vec<f64>),
}

/// Which parameter (chart axes, series and filters).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Hash)]
pub enum ParamKind {
    /// [`Param::VerticalDistance`].
    VerticalDistance,
    /// [`Param::RadialPosition`].
    RadialPosition,
    /// [`Param::ImpactAngle`].
    ImpactAngle,
    /// [`Param::TraverseSpeed`].
    TraverseSpeed,
    /// [`Param::PumpPressure`].
    PumpPressure,
    /// [`Param::Jet`].
    Jet,
    /// [`Param::Shape`].
    Shape,
    /// [`Param::ResolutionScale`].
    ResolutionScale,
    /// [`Param::FailureStrainFloor`].
    FailureStrainFloor,
    /// [`Param::TriaxialityCutoff`].
    TriaxialityCutoff,
    /// [`Param::Friction`].
    Friction,
    /// [`Param::PenaltyScale`].
    PenaltyScale,
    /// [`Param::ErodeInverted`].
    ErodeInverted,
    /// [`Param::JetTrim`].
    JetTrim,
    /// [`Param::TensionCutoff`].
    TensionCutoff,
    /// [`Param::ViscositySwitch`].
    ViscositySwitch,
    /// [`Param::VariableSmoothing`].
    VariableSmoothing,
    /// [`Param::WorkpieceStrength`].
    WorkpieceStrength,
    /// [`Param::RunUp`].
    RunUp,
    /// [`Param::PlateMesh`].
    PlateMesh,
    /// [`Param::NonPositiveFailureStrain`].
    NonPositiveFailureStrain,
    /// [`Param::FractureEnergy`].
    FractureEnergy,
}

/// A measured figure of a case.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
pub enum Metric {
    /// Impact speed (m/s).
    ImpactSpeed,
    /// Eroded volume (m^3).
    ErodedVolume,
    /// Rebound kinetic energy (J).
    ReboundEnergy,
    /// Impact shift in the top plane from the straight-path point (m).
    ImpactShift,
    /// Crater depth (m): the deepest eroded or displaced element column.
    CraterDepth,
    /// Crater depth of the interpolated surface (m; `impact.surface.depth_m`).
    SurfaceCraterDepth,
    /// Volume displaced below the plate's top (m^3; `impact.surface.displaced_volume_m3`).
    DisplacedVolume,
    /// Crater width along x (m).
    CraterWidth,
    /// Wall time of the run (s).
    WallTime,
}

/// A chart: `y` against parameter `x` over the cases of `groups`, one line per value of
/// `series` (and per group when there are several), keeping the cases that match `filter`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Chart {
    /// File name (without `.png`).
    pub name: String,
    /// The groups whose cases are drawn.
    pub groups: Vec<String>,
    /// The parameter on the x axis.
    pub x: ParamKind,
    /// The figure on the y axis.
    pub y: Metric,
    #[serde(default)]
    /// One line per value of this parameter. Default: one line (per group).
    pub series: Option<ParamKind>,
    #[serde(default)]
    /// Keep only the cases with these settings. Default: all.
    pub filter: Vec<Param>,
    #[serde(default)]
    /// Logarithmic x axis.
    pub log_x: bool,
}

impl Levels {
    fn params(&self) -> Vec<Param> {
        match self {
            Levels::VerticalDistance(v) => v.iter().map(|x| Param::VerticalDistance(*x)).collect(),
            Levels::RadialPosition(v) => v.iter().map(|x| Param::RadialPosition(*x)).collect(),
            Levels::ImpactAngle(v) => v.iter().map(|x| Param::ImpactAngle(*x)).collect(),
            Levels::TraverseSpeed(v) => v.iter().map(|x| Param::TraverseSpeed(*x)).collect(),
            Levels::PumpPressure(v) => v.iter().map(|x| Param::PumpPressure(*x)).collect(),
            Levels::Jet(v) => v.iter().map(|x| Param::Jet(*x)).collect(),
            Levels::Shape(v) => v.iter().map(|x| Param::Shape(*x)).collect(),
            Levels::ResolutionScale(v) => v.iter().map(|x| Param::ResolutionScale(*x)).collect(),
            Levels::FailureStrainFloor(v) => {
                v.iter().map(|x| Param::FailureStrainFloor(*x)).collect()
            }
            Levels::TriaxialityCutoff(v) => {
                v.iter().map(|x| Param::TriaxialityCutoff(*x)).collect()
            }
            Levels::Friction(v) => v.iter().map(|x| Param::Friction(*x)).collect(),
            Levels::PenaltyScale(v) => v.iter().map(|x| Param::PenaltyScale(*x)).collect(),
            Levels::ErodeInverted(v) => v.iter().map(|x| Param::ErodeInverted(*x)).collect(),
            Levels::JetTrim(v) => v.iter().map(|x| Param::JetTrim(*x)).collect(),
            Levels::TensionCutoff(v) => v.iter().map(|x| Param::TensionCutoff(*x)).collect(),
            Levels::RunUp(v) => v.iter().map(|x| Param::RunUp(*x)).collect(),
            Levels::PlateMesh(v) => v.iter().map(|x| Param::PlateMesh(*x)).collect(),
            Levels::NonPositiveFailureStrain(v) => v
                .iter()
                .map(|x| Param::NonPositiveFailureStrain(*x))
                .collect(),
            Levels::FractureEnergy(v) => v.iter().map(|x| Param::FractureEnergy(*x)).collect(),
            Levels::ViscositySwitch(v) => v.iter().map(|x| Param::ViscositySwitch(*x)).collect(),
            Levels::VariableSmoothing(v) => {
                v.iter().map(|x| Param::VariableSmoothing(*x)).collect()
            }
            Levels::WorkpieceStrength(v) => v
                .iter()
                .map(|&(a, b, n, c)| Param::WorkpieceStrength(a, b, n, c))
                .collect(),
        }
    }

    fn len(&self) -> usize {
        self.params().len()
    }
}

impl Param {
    /// Which parameter the setting sets.
    pub fn kind(&self) -> ParamKind {
        match self {
            Param::VerticalDistance(_) => ParamKind::VerticalDistance,
            Param::RadialPosition(_) => ParamKind::RadialPosition,
            Param::ImpactAngle(_) => ParamKind::ImpactAngle,
            Param::TraverseSpeed(_) => ParamKind::TraverseSpeed,
            Param::PumpPressure(_) => ParamKind::PumpPressure,
            Param::Jet(_) => ParamKind::Jet,
            Param::Shape(_) => ParamKind::Shape,
            Param::ResolutionScale(_) => ParamKind::ResolutionScale,
            Param::FailureStrainFloor(_) => ParamKind::FailureStrainFloor,
            Param::TriaxialityCutoff(_) => ParamKind::TriaxialityCutoff,
            Param::Friction(_) => ParamKind::Friction,
            Param::PenaltyScale(_) => ParamKind::PenaltyScale,
            Param::ErodeInverted(_) => ParamKind::ErodeInverted,
            Param::JetTrim(_) => ParamKind::JetTrim,
            Param::TensionCutoff(_) => ParamKind::TensionCutoff,
            Param::ViscositySwitch(_) => ParamKind::ViscositySwitch,
            Param::VariableSmoothing(_) => ParamKind::VariableSmoothing,
            Param::WorkpieceStrength(..) => ParamKind::WorkpieceStrength,
            Param::RunUp(_) => ParamKind::RunUp,
            Param::PlateMesh(_) => ParamKind::PlateMesh,
            Param::NonPositiveFailureStrain(_) => ParamKind::NonPositiveFailureStrain,
            Param::FractureEnergy(_) => ParamKind::FractureEnergy,
        }
    }

    /// Applies the setting to a case; an error says why it cannot.
    pub fn apply(&self, case: &mut AwjCase) -> Result<(), String> {
        match *self {
            Param::VerticalDistance(v) => case.vertical_distance = v,
            Param::RadialPosition(v) => case.radial_position = v,
            Param::ImpactAngle(v) => case.impact_angle_deg = v,
            Param::TraverseSpeed(v) => case.traverse_speed = v,
            Param::PumpPressure(p) => match &mut case.jet_speed {
                JetSpeed::Bernoulli { pump_pressure, .. } => *pump_pressure = p,
                JetSpeed::Given(_) => {
                    return Err(
                        "PumpPressure needs the base case's jet speed to be Bernoulli(..)".into(),
                    );
                }
            },
            Param::Jet(true) => {
                if case.jet.is_none() {
                    return Err("Jet(true) needs a jet in the base case".into());
                }
            }
            Param::Jet(false) => case.jet = None,
            Param::Shape(s) => case.abrasive.shape = s,
            Param::ResolutionScale(k) => case.resolution_scale = k,
            Param::FailureStrainFloor(v) => workpiece_damage(case)?.failure_strain_floor = v,
            Param::TriaxialityCutoff(v) => workpiece_damage(case)?.triaxiality_cutoff = v,
            Param::Friction(v) => case.contact.friction = v,
            Param::PenaltyScale(v) => case.contact.penalty_scale = v,
            Param::ErodeInverted(on) => case.workpiece.erosion.inverted = on,
            Param::JetTrim(on) => match &mut case.jet {
                Some(jet) => jet.trim = on,
                None => return Err("JetTrim needs a jet in the base case".into()),
            },
            Param::RunUp(t) => match &mut case.jet {
                Some(jet) => jet.run_up = t,
                None => return Err("RunUp needs a jet in the base case".into()),
            },
            Param::TensionCutoff(v) => *water_min_pressure(case)? = Some(v),
            Param::ViscositySwitch(on) => {
                case.sph.artificial_viscosity.switch = if on {
                    ArtificialViscosity::default().switch
                } else {
                    None
                }
            }
            Param::VariableSmoothing(on) => case.sph.variable_smoothing = on,
            Param::PlateMesh(c) => case.workpiece.coarsening = c,
            Param::NonPositiveFailureStrain(v) => {
                workpiece_damage(case)?.nonpositive_failure_strain = v
            }
            Param::FractureEnergy(g_f) => {
                workpiece_damage(case)?.evolution = (g_f > 0.0).then_some(DamageEvolution {
                    fracture_energy_j_m2: g_f,
                })
            }
            Param::WorkpieceStrength(a, b, n, c) => {
                let m = workpiece_johnson_cook(case)?;
                m.yield_stress_pa = a;
                m.hardening_pa = b;
                m.hardening_exponent = n;
                m.strain_rate_coefficient = c;
            }
        }
        Ok(())
    }

    /// The value this setting gives its parameter (as [`value`] reads it from a case).
    pub fn value(&self) -> Value {
        match *self {
            Param::VerticalDistance(v)
            | Param::RadialPosition(v)
            | Param::ImpactAngle(v)
            | Param::TraverseSpeed(v)
            | Param::PumpPressure(v)
            | Param::ResolutionScale(v)
            | Param::FailureStrainFloor(v)
            | Param::TriaxialityCutoff(v)
            | Param::Friction(v)
            | Param::PenaltyScale(v)
            | Param::TensionCutoff(v)
            | Param::FractureEnergy(v)
            | Param::RunUp(v) => Value::Number(v),
            Param::NonPositiveFailureStrain(v) => nonpositive_failure_strain_value(v),
            Param::ErodeInverted(on) => erode_inverted_value(on),
            Param::JetTrim(on) => jet_trim_value(on),
            Param::ViscositySwitch(on) => viscosity_switch_value(on),
            Param::VariableSmoothing(on) => variable_smoothing_value(on),
            Param::WorkpieceStrength(a, b, n, c) => strength_value(a, b, n, c),
            Param::Jet(j) => jet_value(j),
            Param::Shape(s) => Value::Text(s.label().into()),
            Param::PlateMesh(c) => plate_mesh_value(c),
        }
    }

    /// A short tag for case names: `d0.5mm`, `rp-0.42mm`, `a45`, `vf25mm_s`, `p300MPa`.
    pub fn tag(&self) -> String {
        let num = |v: f64| crate::plot::tick_label(v);
        match *self {
            Param::VerticalDistance(v) => format!("d{}mm", num(v * 1e3)),
            Param::RadialPosition(v) => format!("rp{}mm", num(v * 1e3)),
            Param::ImpactAngle(v) => format!("a{}", num(v)),
            Param::TraverseSpeed(v) => format!("vf{}mm_s", num(v * 1e3)),
            Param::PumpPressure(v) => format!("p{}MPa", num(v * 1e-6)),
            Param::Jet(j) => if j { "jet" } else { "nojet" }.into(),
            Param::Shape(s) => s.label().into(),
            Param::ResolutionScale(k) => format!("x{}", num(k)),
            Param::FailureStrainFloor(v) => format!("floor{}", num(v)),
            Param::TriaxialityCutoff(v) => format!("cutoff{}", num(v)),
            Param::Friction(v) => format!("mu{}", num(v)),
            Param::PenaltyScale(v) => format!("penalty{}", num(v)),
            Param::ErodeInverted(on) => if on { "inv_erode" } else { "inv_stop" }.into(),
            Param::JetTrim(on) => if on { "trim" } else { "untrimmed" }.into(),
            Param::TensionCutoff(v) => format!("pmin{}MPa", num(v * 1e-6)),
            Param::RunUp(v) => format!("runup{}us", num(v * 1e6)),
            Param::PlateMesh(Coarsening::Tensor) => "tensor".into(),
            Param::PlateMesh(Coarsening::Nested { layers }) => format!("nested{layers}"),
            Param::NonPositiveFailureStrain(NonPositiveFailureStrain::NoDamage) => {
                "epsf0_nodamage".into()
            }
            Param::NonPositiveFailureStrain(NonPositiveFailureStrain::Fails) => {
                "epsf0_fails".into()
            }
            Param::FractureEnergy(v) => format!("gf{}kJ", num(v * 1e-3)),
            Param::ViscositySwitch(on) => if on { "switch" } else { "alpha_const" }.into(),
            Param::VariableSmoothing(on) => if on { "h_var" } else { "h_const" }.into(),
            Param::WorkpieceStrength(a, b, n, c) => format!(
                "jc{}_{}_{}_{}",
                num(a * 1e-6),
                num(b * 1e-6),
                num(n),
                num(c)
            ),
        }
    }
}

/// The value of a parameter in a case (for tables, charts and filters).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A number, in the parameter's SI unit.
    Number(f64),
    /// A label (a shape, with or without the jet).
    Text(String),
}

impl Value {
    /// The number, if the value is one.
    pub fn number(&self) -> Option<f64> {
        match self {
            Value::Number(v) => Some(*v),
            Value::Text(_) => None,
        }
    }

    /// The value for a table or a legend, in the parameter's customary unit (mm, deg, mm/s).
    pub fn label(&self, kind: ParamKind) -> String {
        match (self, kind) {
            (Value::Number(v), ParamKind::VerticalDistance | ParamKind::RadialPosition) => {
                format!("{} mm", crate::plot::tick_label(v * 1e3))
            }
            (Value::Number(v), ParamKind::ImpactAngle) => {
                format!("{} deg", crate::plot::tick_label(*v))
            }
            (Value::Number(v), ParamKind::TraverseSpeed) => {
                format!("{} mm/s", crate::plot::tick_label(v * 1e3))
            }
            (Value::Number(v), _) => crate::plot::tick_label(*v),
            (Value::Text(s), _) => s.clone(),
        }
    }
}

fn jet_value(with_jet: bool) -> Value {
    on_off(with_jet, "with jet", "no jet")
}

/// The value of `kind` in a (final) case.
pub fn value(case: &AwjCase, kind: ParamKind) -> Value {
    match kind {
        ParamKind::VerticalDistance => Value::Number(case.vertical_distance),
        ParamKind::RadialPosition => Value::Number(case.radial_position),
        ParamKind::ImpactAngle => Value::Number(case.impact_angle_deg),
        ParamKind::TraverseSpeed => Value::Number(case.traverse_speed),
        ParamKind::PumpPressure => match case.jet_speed {
            JetSpeed::Bernoulli { pump_pressure, .. } => Value::Number(pump_pressure),
            JetSpeed::Given(_) => Value::Number(f64::NAN),
        },
        ParamKind::Jet => jet_value(case.jet.is_some()),
        ParamKind::Shape => Value::Text(case.abrasive.shape.label().into()),
        ParamKind::ResolutionScale => Value::Number(case.resolution_scale),
        ParamKind::FailureStrainFloor => {
            Value::Number(workpiece_damage_of(case).map_or(f64::NAN, |d| d.failure_strain_floor))
        }
        ParamKind::TriaxialityCutoff => {
            Value::Number(workpiece_damage_of(case).map_or(f64::NAN, |d| d.triaxiality_cutoff))
        }
        ParamKind::Friction => Value::Number(case.contact.friction),
        ParamKind::PenaltyScale => Value::Number(case.contact.penalty_scale),
        ParamKind::ErodeInverted => erode_inverted_value(case.workpiece.erosion.inverted),
        ParamKind::JetTrim => match &case.jet {
            Some(jet) => jet_trim_value(jet.trim),
            None => Value::Text("no jet".into()),
        },
        ParamKind::TensionCutoff => {
            Value::Number(water_min_pressure_of(case).flatten().unwrap_or(f64::NAN))
        }
        ParamKind::RunUp => Value::Number(case.jet.as_ref().map_or(f64::NAN, |j| j.run_up)),
        ParamKind::PlateMesh => plate_mesh_value(case.workpiece.coarsening),
        ParamKind::NonPositiveFailureStrain => workpiece_damage_of(case)
            .map_or(Value::Text("no damage".into()), |d| {
                nonpositive_failure_strain_value(d.nonpositive_failure_strain)
            }),
        ParamKind::FractureEnergy => Value::Number(
            workpiece_damage_of(case)
                .and_then(|d| d.evolution)
                .map_or(0.0, |e| e.fracture_energy_j_m2),
        ),
        ParamKind::ViscositySwitch => {
            viscosity_switch_value(case.sph.artificial_viscosity.switch.is_some())
        }
        ParamKind::VariableSmoothing => variable_smoothing_value(case.sph.variable_smoothing),
        ParamKind::WorkpieceStrength => match case.materials.get(&case.workpiece.material) {
            Some(Material::JohnsonCook(m)) => strength_value(
                m.yield_stress_pa,
                m.hardening_pa,
                m.hardening_exponent,
                m.strain_rate_coefficient,
            ),
            _ => Value::Text("not Johnson-Cook".into()),
        },
    }
}

/// The label of a setting that is on or off.
fn on_off(on: bool, yes: &str, no: &str) -> Value {
    Value::Text(if on { yes } else { no }.into())
}

fn erode_inverted_value(on: bool) -> Value {
    on_off(on, "inverted erode", "inverted stop")
}

fn jet_trim_value(on: bool) -> Value {
    on_off(on, "trimmed jet", "untrimmed jet")
}

fn plate_mesh_value(c: Coarsening) -> Value {
    Value::Text(match c {
        Coarsening::Tensor => "tensor grid".into(),
        Coarsening::Nested { layers } => format!("nested, {layers} layers"),
    })
}

fn viscosity_switch_value(on: bool) -> Value {
    on_off(on, "viscosity switch", "constant alpha")
}

fn variable_smoothing_value(on: bool) -> Value {
    on_off(on, "variable h", "constant h")
}

fn strength_value(a: f64, b: f64, n: f64, c: f64) -> Value {
    let num = crate::plot::tick_label;
    Value::Text(format!(
        "A {} MPa; B {} MPa; n {}; C {}",
        num(a * 1e-6),
        num(b * 1e-6),
        num(n),
        num(c)
    ))
}

/// The jet water's tension cut-off, if the case has a jet of a fluid material.
fn water_min_pressure_of(case: &AwjCase) -> Option<Option<f64>> {
    match case.materials.get(&case.jet.as_ref()?.material)? {
        Material::Fluid { min_pressure, .. } => Some(*min_pressure),
        _ => None,
    }
}

/// The same, to set: an error without a jet of a fluid material.
fn water_min_pressure(case: &mut AwjCase) -> Result<&mut Option<f64>, String> {
    let Some(name) = case.jet.as_ref().map(|j| j.material.clone()) else {
        return Err("TensionCutoff needs a jet in the base case".into());
    };
    match case.materials.get_mut(&name) {
        Some(Material::Fluid { min_pressure, .. }) => Ok(min_pressure),
        _ => Err(format!("the jet's material '{name}' is not a fluid")),
    }
}

/// The workpiece's Johnson-Cook model, to set: an error for another material.
fn workpiece_johnson_cook(case: &mut AwjCase) -> Result<&mut JohnsonCook, String> {
    let name = case.workpiece.material.clone();
    match case.materials.get_mut(&name) {
        Some(Material::JohnsonCook(m)) => Ok(m),
        _ => Err(format!(
            "the workpiece's material '{name}' is not Johnson-Cook"
        )),
    }
}

/// A failure-strain reading as a value: `eps_f <= 0 fails` or `eps_f <= 0 no damage`.
fn nonpositive_failure_strain_value(v: NonPositiveFailureStrain) -> Value {
    Value::Text(
        match v {
            NonPositiveFailureStrain::NoDamage => "eps_f <= 0 no damage",
            NonPositiveFailureStrain::Fails => "eps_f <= 0 fails",
        }
        .into(),
    )
}

/// The Johnson-Cook damage of the workpiece's material, if it has one.
fn workpiece_damage_of(case: &AwjCase) -> Option<&Damage> {
    match case.materials.get(&case.workpiece.material)? {
        Material::JohnsonCook(m) => m.damage.as_ref(),
        _ => None,
    }
}

/// The same, to set: an error when the workpiece has no Johnson-Cook damage.
fn workpiece_damage(case: &mut AwjCase) -> Result<&mut Damage, String> {
    let name = case.workpiece.material.clone();
    match case.materials.get_mut(&name) {
        Some(Material::JohnsonCook(JohnsonCook {
            damage: Some(d), ..
        })) => Ok(d),
        _ => Err(format!(
            "the workpiece's material '{name}' has no Johnson-Cook damage to set"
        )),
    }
}

/// One case of a study.
#[derive(Clone, Debug)]
pub struct Case {
    /// 1-based position in the study (`kerf study --list` order; `--case K`).
    pub index: usize,
    /// The group's name.
    pub group: String,
    /// Unique within the study: the group's index and the tags of its varied settings.
    pub id: String,
    /// The settings that make this case (the group's and its levels).
    pub params: Vec<Param>,
    /// The case to run, settings applied.
    pub case: AwjCase,
}

/// A study read from its file, with its base case.
#[derive(Debug)]
pub struct StudyFile {
    /// The study file.
    pub path: PathBuf,
    /// The study.
    pub study: Study,
    /// The base case file.
    pub base_path: PathBuf,
    /// The base case file's text.
    pub base_source: String,
    /// Every case, in `--list` order.
    pub cases: Vec<Case>,
}

impl StudyFile {
    /// Reads the study and its base case and expands every group; each case is checked as
    /// a scene, so a bad level is reported before anything runs.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, SceneError> {
        Self::load_with(path, &[])
    }

    /// As [`StudyFile::load`], with settings from the command line (`kerf study --set`)
    /// applied to every case after the file's own `set`.
    pub fn load_with(path: impl AsRef<Path>, extra: &[Param]) -> Result<Self, SceneError> {
        let path = path.as_ref().to_path_buf();
        let err = |field: &str, line: usize, message: String| SceneError {
            file: path.clone(),
            issues: vec![LocatedIssue {
                line,
                col: 1,
                field: field.into(),
                message,
            }],
        };
        let source = std::fs::read_to_string(&path)
            .map_err(|e| err("(file)", 0, format!("cannot read the study file: {e}")))?;
        crate::scene::lexical_error(&path, &source)?;
        let map = SourceMap::parse(&source);
        let study: Study = ron_options()
            .from_str(&source)
            .map_err(|e| syntax_error(&path, map.as_ref(), &e))?;
        let located = |path_in_file: FieldPath, message: String| {
            let issue = Issue {
                path: path_in_file,
                message,
            };
            locate_issues(&path, map.as_ref(), vec![issue])
        };
        let root = FieldPath::root();
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&study.base);
        let base_source = std::fs::read_to_string(&base_path).map_err(|e| {
            located(
                root.field("base"),
                format!("cannot read the base case {}: {e}", base_path.display()),
            )
        })?;
        crate::scene::lexical_error(&base_path, &base_source)?;
        let base_map = SourceMap::parse(&base_source);
        let base: AwjCase = ron_options()
            .from_str(&base_source)
            .map_err(|e| syntax_error(&base_path, base_map.as_ref(), &e))?;
        if study.groups.is_empty() {
            return Err(located(
                root.field("groups"),
                "a study needs at least one group".into(),
            ));
        }
        let mut cases = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for (gi, g) in study.groups.iter().enumerate() {
            let gp = root.field("groups").index(gi);
            if !seen.insert(g.name.clone()) {
                return Err(located(
                    gp.field("name"),
                    format!("group name '{}' is used twice", g.name),
                ));
            }
            for (li, l) in g.vary.iter().enumerate() {
                if l.len() == 0 {
                    return Err(located(
                        gp.field("vary").index(li),
                        "a parameter needs at least one level".into(),
                    ));
                }
            }
            let mut combos: Vec<Vec<Param>> = vec![Vec::new()];
            for l in &g.vary {
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        l.params().into_iter().map(move |p| {
                            let mut c = c.clone();
                            c.push(p);
                            c
                        })
                    })
                    .collect();
            }
            for combo in combos {
                let mut case = base.clone();
                let fixed = study
                    .set
                    .iter()
                    .map(|p| (root.field("set"), p))
                    .chain(g.set.iter().map(|p| (gp.field("set"), p)))
                    .chain(extra.iter().map(|p| (FieldPath::root().field("--set"), p)));
                for (p, param) in fixed {
                    param.apply(&mut case).map_err(|m| located(p.clone(), m))?;
                }
                for param in &combo {
                    param
                        .apply(&mut case)
                        .map_err(|m| located(gp.field("vary"), m))?;
                }
                let tags: Vec<String> = combo.iter().map(Param::tag).collect();
                let id = if tags.is_empty() {
                    format!("g{}", gi + 1)
                } else {
                    format!("g{}_{}", gi + 1, tags.join("_"))
                };
                let issues = case.validate();
                if let Some(i) = issues.first() {
                    return Err(located(
                        gp.clone(),
                        format!("case {id}: {}: {}", i.path, i.message),
                    ));
                }
                case.name = format!("{}/{}", study.name, id);
                cases.push(Case {
                    index: cases.len() + 1,
                    group: g.name.clone(),
                    id,
                    params: combo,
                    case,
                });
            }
        }
        for (ci, c) in study.charts.iter().enumerate() {
            for (i, g) in c.groups.iter().enumerate() {
                if !study.groups.iter().any(|s| s.name == *g) {
                    return Err(located(
                        root.field("charts").index(ci).field("groups").index(i),
                        format!("no group named '{g}'"),
                    ));
                }
            }
        }
        Ok(Self {
            path,
            study,
            base_path,
            base_source,
            cases,
        })
    }

    /// The case named on the command line: its 1-based number or its id.
    pub fn case(&self, key: &str) -> Result<&Case, KerfError> {
        let found = match key.trim().parse::<usize>() {
            Ok(k) => self.cases.iter().find(|c| c.index == k),
            Err(_) => self.cases.iter().find(|c| c.id == key.trim()),
        };
        found.ok_or_else(|| {
            KerfError::Usage(format!(
                "{}: no case '{key}' (cases 1 to {}, or an id from --list)",
                self.path.display(),
                self.cases.len()
            ))
        })
    }

    /// Cases per group, in file order.
    pub fn counts(&self) -> Vec<(String, usize)> {
        self.study
            .groups
            .iter()
            .map(|g| {
                (
                    g.name.clone(),
                    self.cases.iter().filter(|c| c.group == g.name).count(),
                )
            })
            .collect()
    }
}
