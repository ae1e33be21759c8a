//! The typed JSON messages kerf writes (and `kerf play` reads back). Field names carry
//! their units.

use crate::measure::SurfaceCrater;
use kerf_systems::solid::ErodedByCause;
use serde::{Deserialize, Serialize};

/// JSON has no NaN or infinity: serde_json writes them as `null`. These read `null` back as
/// NaN, so a record from a run that went non-finite stays readable.
mod lenient {
    use serde::{Deserialize, Deserializer};

    pub fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    pub fn vec3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
        let v = <[Option<f64>; 3]>::deserialize(d)?;
        Ok(v.map(|c| c.unwrap_or(f64::NAN)))
    }
}

/// `/stats`, one per `stats_every` steps (schema `kerf.Stats`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StatsRecord {
    /// Steps completed (the step this record ends).
    pub step: u64,
    /// Time at the end of the step (s).
    #[serde(deserialize_with = "lenient::number")]
    pub time_s: f64,
    /// Step size used (s).
    #[serde(deserialize_with = "lenient::number")]
    pub dt_s: f64,
    /// Stable limit of the step before the safety factor (s), and what set it.
    #[serde(deserialize_with = "lenient::number")]
    pub stable_dt_s: f64,
    /// What set the stable limit, e.g. "hex8 element 66 of body 'plate'".
    pub dt_limited_by: String,
    #[serde(deserialize_with = "lenient::number")]
    /// Kinetic energy of all bodies (J).
    pub kinetic_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Internal energy of all bodies (J).
    pub internal_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Work of the hourglass forces (J).
    pub hourglass_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Kinetic energy in hourglass velocity modes (J; a diagnostic, not in the total).
    pub hourglass_mode_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Energy taken by walls and contact (J).
    pub contact_energy_j: f64,
    /// Plastic work of the live elements (part of the internal energy).
    #[serde(deserialize_with = "lenient::number")]
    pub plastic_work_j: f64,
    /// Internal and hourglass energy carried off by deleted elements.
    #[serde(deserialize_with = "lenient::number")]
    pub eroded_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Work of the non-element forces: walls, contact, loads, water on solids (J).
    pub external_work_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// `kinetic + internal + hourglass + eroded - external work` (J).
    pub total_energy_j: f64,
    /// (total - initial) / reference energy.
    #[serde(deserialize_with = "lenient::number")]
    pub energy_balance_error: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Largest node or particle speed (m/s).
    pub max_speed_m_s: f64,
    /// One entry per body, in the scene's order.
    pub bodies: Vec<BodyStats>,
    /// One entry per rigid wall, in the scene's order.
    pub walls: Vec<WallStats>,
    /// SPH figures per fluid body (absent in runs without fluids).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fluids: Vec<FluidStats>,
    /// Contact per pair of bodies that has touched (absent without body contact).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contacts: Vec<ContactStats>,
    /// Seconds spent in each stage this step, in stage order: everything in the stage's
    /// set, user systems included (Record's own time is not known yet when the step is
    /// written: 0).
    pub stage_time_s: Vec<f64>,
    /// The whole step's wall time up to recording: kerf's stages, the schedule's own work
    /// and any user systems (absent in recordings before these counters).
    #[serde(default, deserialize_with = "lenient::number")]
    pub step_wall_s: f64,
    /// What the FE stages did this step (elements updated, points integrated, contact
    /// points searched and in contact); the SPH counts are in `fluids`.
    #[serde(default)]
    pub counts: kerf_systems::counters::StageCounts,
    /// Wall-clock seconds since the run started.
    #[serde(deserialize_with = "lenient::number")]
    pub wall_time_s: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
/// One body's figures in `/stats`.
pub struct BodyStats {
    /// The body's name.
    pub name: String,
    #[serde(deserialize_with = "lenient::number")]
    /// Kinetic energy (J).
    pub kinetic_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Internal energy (J).
    pub internal_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Work of the hourglass forces (J).
    pub hourglass_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Kinetic energy in hourglass velocity modes (J).
    pub hourglass_mode_energy_j: f64,
    /// max(hourglass, hourglass-mode energy) / max(peak internal energy, 5% of peak body energy).
    #[serde(deserialize_with = "lenient::number")]
    pub hourglass_ratio: f64,
    /// Centre-of-mass velocity (m/s).
    #[serde(deserialize_with = "lenient::vec3")]
    pub velocity_m_s: [f64; 3],
    #[serde(deserialize_with = "lenient::number")]
    /// Largest node or particle speed (m/s).
    pub max_speed_m_s: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Smallest stable time step of the body's elements (s).
    pub min_time_step_s: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Plastic work of the live elements (J).
    pub plastic_work_j: f64,
    /// Elements deleted so far.
    pub eroded_elements: u64,
    /// Sum of the initial volumes of the deleted elements (m^3).
    #[serde(deserialize_with = "lenient::number")]
    pub eroded_volume_m3: f64,
    /// A rigid body's angular momentum about its centre of mass (kg m^2/s); zero for
    /// deformable bodies.
    #[serde(default, deserialize_with = "lenient::vec3")]
    pub angular_momentum_kg_m2_s: [f64; 3],
}

/// SPH figures of one fluid body in `/stats`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FluidStats {
    /// The body's name.
    pub name: String,
    /// Live particles.
    pub particles: u64,
    #[serde(deserialize_with = "lenient::number")]
    /// Kinetic energy (J).
    pub kinetic_energy_j: f64,
    /// Compression energy (J); with the dissipated heat it makes the internal energy.
    #[serde(deserialize_with = "lenient::number")]
    pub compression_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Heat from artificial and physical viscosity (J).
    pub dissipated_energy_j: f64,
    /// Largest |rho/rho0 - 1|.
    #[serde(deserialize_with = "lenient::number")]
    pub max_density_error: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Largest particle pressure (Pa).
    pub max_pressure_pa: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Smallest particle pressure (Pa; negative in tension).
    pub min_pressure_pa: f64,
    /// Fewest neighbours of a particle.
    pub neighbours_min: u32,
    #[serde(deserialize_with = "lenient::number")]
    /// Mean neighbours per particle.
    pub neighbours_mean: f64,
    /// Most neighbours of a particle.
    pub neighbours_max: u32,
    /// Fraction of particles closer to a neighbour than the clumping distance.
    #[serde(deserialize_with = "lenient::number")]
    pub clumped_fraction: f64,
    /// Particles put back in front of a wall they had crossed, since the start.
    pub wall_reflections: u64,
    /// Pair interactions of the step's force evaluation (all fluids) and ghost particles.
    pub pair_interactions: u64,
    /// Ghost particles (images in walls, symmetry and periodic planes, FE faces).
    pub ghosts: u64,
    /// The front along the axis the scene's `output.fronts` names (m), when it names this
    /// body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front_m: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
/// One rigid wall's figures in `/stats`.
pub struct WallStats {
    /// The wall's name.
    pub name: String,
    /// Total force of the wall on the nodes (N).
    #[serde(deserialize_with = "lenient::vec3")]
    pub force_n: [f64; 3],
    /// Its component along the wall normal (N).
    #[serde(deserialize_with = "lenient::number")]
    pub normal_force_n: f64,
    /// Nodes held by the wall this step.
    pub nodes_in_contact: u32,
    #[serde(deserialize_with = "lenient::number")]
    /// Deepest node past the wall (m).
    pub max_penetration_m: f64,
    /// The water's pressure on the wall, binned, when the scene's `output.wall_pressure`
    /// names this wall.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<WallPressureRecord>,
}

/// A wall's binned water pressure this step: bin `(i[k], j[k])` spans `bin_m` from
/// `origin_m + i bin_m u_axis + j bin_m v_axis` along `u_axis` and `v_axis`, and carries
/// `pressure_pa[k]`, the normal force of the wall's images on the fluid there over the
/// bin's area. Only bins that carry force are listed; the lists are parallel (flat, for
/// Foxglove).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct WallPressureRecord {
    /// Bin edge (m).
    pub bin_m: f64,
    /// The corner of bin (0, 0) (m).
    pub origin_m: [f64; 3],
    /// Direction of the first bin index (unit).
    pub u_axis: [f64; 3],
    /// Direction of the second bin index (unit).
    pub v_axis: [f64; 3],
    /// First bin index of each listed bin.
    pub i: Vec<i32>,
    /// Second bin index of each listed bin.
    pub j: Vec<i32>,
    /// Mean normal pressure on each listed bin (Pa).
    pub pressure_pa: Vec<f64>,
}

impl WallPressureRecord {
    /// The centre of listed bin `k` (m).
    pub fn bin_centre(&self, k: usize) -> [f64; 3] {
        let (u, v) = (self.i[k] as f64 + 0.5, self.j[k] as f64 + 0.5);
        std::array::from_fn(|c| {
            self.origin_m[c] + u * self.bin_m * self.u_axis[c] + v * self.bin_m * self.v_axis[c]
        })
    }
}

/// Contact between two bodies in one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ContactStats {
    /// One body's name.
    pub first: String,
    /// The other body's name.
    pub second: String,
    /// Force on `first` from `second` (N).
    #[serde(deserialize_with = "lenient::vec3")]
    pub force_on_first_n: [f64; 3],
    /// Sums of the normal and friction force magnitudes (N).
    #[serde(deserialize_with = "lenient::number")]
    pub normal_force_n: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Sum of the friction force magnitudes (N).
    pub friction_force_n: f64,
    /// Nodes and particles in contact.
    pub contacts: u32,
    #[serde(deserialize_with = "lenient::number")]
    /// Deepest penetration (m).
    pub max_penetration_m: f64,
    /// Penalty energy stored (J).
    #[serde(deserialize_with = "lenient::number")]
    pub stored_energy_j: f64,
    /// Surface points found passed through the other body so far.
    pub pass_throughs: u64,
}

/// `/events` (schema `kerf.Event`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct EventRecord {
    /// The step it happened in.
    pub step: u64,
    #[serde(deserialize_with = "lenient::number")]
    /// Time at the start of that step (s).
    pub time_s: f64,
    /// Short machine-readable kind, e.g. "contact_begin".
    pub kind: String,
    /// What happened, in words.
    pub message: String,
    // The optional fields are left out when empty, not written as null: Foxglove's schema
    // parser takes one type per field, so the schema cannot say "string or null".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// The body it concerns.
    pub body: Option<String>,
    /// Entity id (`Entity::to_bits`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub entity: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Where it happened (m).
    pub position_m: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// A figure that goes with it (its unit is the kind's).
    pub value: Option<f64>,
}

/// `/mesh/<body>`, once at the start (schema `kerf.Mesh`). Node indices are local to the
/// body (0-based), in the order of the `/nodes/<body>` point clouds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshRecord {
    /// The body's name.
    pub body: String,
    /// Written flat (x0, y0, z0, x1, ...): Foxglove's schema parser takes no arrays of
    /// arrays. Recordings of older builds, nested, read as well.
    #[serde(with = "flat")]
    pub initial_positions_m: Vec<[f64; 3]>,
    /// Eight node indices per element, written flat.
    #[serde(with = "flat")]
    pub elements: Vec<[u32; 8]>,
    /// Exterior quads, counter-clockwise seen from outside; four indices per face, flat.
    #[serde(with = "flat")]
    pub surface: Vec<[u32; 4]>,
}

/// Arrays of fixed-size rows written as one flat array, read flat or nested.
mod flat {
    use serde::de::{DeserializeOwned, Error as _};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<T: Serialize + Copy, const N: usize, S: Serializer>(
        rows: &[[T; N]],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        s.collect_seq(rows.iter().flatten())
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    #[serde(bound(deserialize = "T: DeserializeOwned, [T; N]: DeserializeOwned"))]
    enum Either<T, const N: usize> {
        Nested(Vec<[T; N]>),
        Flat(Vec<T>),
    }

    pub fn deserialize<'de, T, const N: usize, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Vec<[T; N]>, D::Error>
    where
        T: DeserializeOwned + Copy + Default,
        [T; N]: DeserializeOwned,
    {
        match Either::<T, N>::deserialize(d)? {
            Either::Nested(rows) => Ok(rows),
            Either::Flat(v) if v.len().is_multiple_of(N) => Ok(v
                .chunks_exact(N)
                .map(|c| {
                    let mut row = [T::default(); N];
                    row.copy_from_slice(c);
                    row
                })
                .collect()),
            Either::Flat(v) => Err(D::Error::custom(format!(
                "{} numbers is not a whole number of rows of {N}",
                v.len()
            ))),
        }
    }
}

/// `/results`, once at the end of a run (schema `kerf.Results`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ResultsRecord {
    /// The scene's name.
    pub scene: String,
    /// The git commit of the build that made these results ([`crate::KERF_COMMIT`]; empty
    /// in older recordings).
    #[serde(default)]
    pub kerf_commit: String,
    /// The physics fingerprint of the build ([`crate::KERF_PHYSICS`]; empty in older
    /// recordings): a study reruns a finished case whose fingerprint is not the build's.
    #[serde(default)]
    pub kerf_physics: String,
    /// What was computed: "whole model", or the part and its symmetry planes (every figure
    /// here is for the whole model either way).
    #[serde(default)]
    pub model: String,
    /// "completed" (end time), "stopped" (a stop rule), or "failed" (numerical failure).
    pub status: String,
    /// Why the run ended, in words.
    pub reason: String,
    /// Steps taken.
    pub steps: u64,
    #[serde(deserialize_with = "lenient::number")]
    /// Simulated time at the end (s).
    pub end_time_s: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Wall-clock time of the run (s).
    pub wall_time_s: f64,
    /// Worker threads used.
    pub threads: usize,
    #[serde(deserialize_with = "lenient::number")]
    /// Kinetic energy at the end (J).
    pub kinetic_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Internal energy at the end (J).
    pub internal_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Work of the hourglass forces at the end (J).
    pub hourglass_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Total energy at the end (J), as in `/stats`.
    pub total_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Total energy at the start (J).
    pub initial_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Energy balance error at the end (relative).
    pub energy_balance_error: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Largest |energy balance error| of any step (relative).
    pub max_abs_energy_balance_error: f64,
    /// One entry per body.
    pub bodies: Vec<BodyResult>,
    /// One entry per wall and body that touched it.
    pub walls: Vec<WallResult>,
    /// Body pairs that touched (absent without body contact).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contacts: Vec<ContactResult>,
    /// Warnings raised during the run (also on `/events`).
    pub warnings: Vec<String>,
    /// Absent when the run did not fail.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<FailureRecord>,
    /// The impact measurements (scenes with `impact`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact: Option<ImpactResult>,
}

/// A projectile's impact on a target and the crater (see `docs/study.md`). Optional fields
/// are absent when the event did not happen (no contact, no rebound).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ImpactResult {
    /// The projectile body's name.
    pub projectile: String,
    /// The target body's name.
    pub target: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Time of first contact (s).
    pub impact_time_s: Option<f64>,
    /// Velocity at the end of the last step before first contact (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_velocity_m_s: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Speed at impact (m/s).
    pub impact_speed_m_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Kinetic energy at impact (J, whole particle).
    pub impact_kinetic_energy_j: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// First contact point (m).
    pub impact_point_m: Option<[f64; 3]>,
    /// Where the straight initial path meets the target's top face.
    pub predicted_point_m: [f64; 3],
    /// Distance in the top plane between the impact point and the predicted point (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_shift_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// When the rebound was taken (s).
    pub rebound_time_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Velocity at the rebound (m/s).
    pub rebound_velocity_m_s: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Kinetic energy at the rebound (J).
    pub rebound_kinetic_energy_j: Option<f64>,
    /// Which rule took the rebound (absent without a rebound, and in records of older
    /// builds, whose rebounds were all `LeftContact`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rebound_rule: Option<ReboundRule>,
    /// When the kinetic energy settled after contact (the stop rule's other ending).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settled_time_s: Option<f64>,
    /// Velocity at the end of the run (m/s).
    pub final_velocity_m_s: [f64; 3],
    /// Kinetic energy at the end of the run (J).
    pub final_kinetic_energy_j: f64,
    /// The target's deleted elements.
    pub eroded_elements: u64,
    /// Initial volume of the target's deleted elements (m^3).
    pub eroded_volume_m3: f64,
    /// The target's deleted elements by cause (absent in records of older builds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eroded_by_cause: Option<ErodedByCause>,
    /// Deepest point of the crater below the initial top surface, from element bins (m).
    pub crater_depth_m: f64,
    /// Crater width along x (the section through the impact point) and along z (m).
    pub crater_width_m: f64,
    /// Crater width along z (m).
    pub crater_width_z_m: f64,
    /// (x, depth) along the section through the impact point (m).
    pub crater_profile_m: Vec<[f64; 2]>,
    /// The crater from the interpolated deformed surface: displaced volume, pile-up, depth
    /// and widths (absent in records of older builds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceCrater>,
}

/// How a rebound was recognised. Whichever rule ends the run, a projectile moving away
/// from the target (+y) at the end has rebounded (issue 19: the settled rule used to end
/// runs before the rebound rule could fire, leaving the rebound empty).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReboundRule {
    /// Out of contact with the target for the rebound delay, moving away: the `rebound`
    /// event.
    LeftContact,
    /// Its kinetic energy settled while it moved away (it may still graze the target): the
    /// rebound energy is then known to the settle tolerance times the impact kinetic
    /// energy, since that bounds what the contact still exchanged over the window.
    Settled,
    /// Out of contact and moving away when the run reached its maximum time, for less than
    /// the rebound delay.
    RunEnd,
}

impl ReboundRule {
    /// The name in results files and the study table.
    pub fn as_str(self) -> &'static str {
        match self {
            ReboundRule::LeftContact => "left_contact",
            ReboundRule::Settled => "settled",
            ReboundRule::RunEnd => "run_end",
        }
    }
}

impl ImpactResult {
    /// Takes the projectile's final state as its rebound when the run ended with the
    /// kinetic energy settled and the projectile moving away, and no rebound was taken
    /// before (and names the rule of a rebound that records of older builds took). The final state is the state at settling, since settling ends the run.
    /// Applied when a run closes and when a study reads results of older builds, so both
    /// give the same figures.
    pub fn complete_rebound(&mut self) {
        if self.rebound_time_s.is_some() && self.rebound_rule.is_none() {
            // Records of older builds: only the rebound event took rebounds then.
            self.rebound_rule = Some(ReboundRule::LeftContact);
        }
        if self.rebound_time_s.is_none()
            && self.settled_time_s.is_some()
            && self.final_velocity_m_s[1] > 0.0
        {
            self.take_final_as_rebound(self.settled_time_s, ReboundRule::Settled);
        }
    }

    /// The final velocity and kinetic energy as the rebound, at `time_s`.
    pub fn take_final_as_rebound(&mut self, time_s: Option<f64>, rule: ReboundRule) {
        self.rebound_time_s = time_s;
        self.rebound_velocity_m_s = Some(self.final_velocity_m_s);
        self.rebound_kinetic_energy_j = Some(self.final_kinetic_energy_j);
        self.rebound_rule = Some(rule);
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
/// One body's figures at the end of the run.
pub struct BodyResult {
    /// The body's name.
    pub name: String,
    #[serde(deserialize_with = "lenient::number")]
    /// Mass (kg; the whole body, also where a part is modelled).
    pub mass_kg: f64,
    /// FE nodes (0 for fluids).
    pub nodes: usize,
    /// Elements (0 for fluids).
    pub elements: usize,
    /// SPH particles (0 for solids).
    #[serde(default)]
    pub particles: usize,
    #[serde(deserialize_with = "lenient::vec3")]
    /// Centre-of-mass velocity at the start (m/s).
    pub initial_velocity_m_s: [f64; 3],
    #[serde(deserialize_with = "lenient::vec3")]
    /// Centre-of-mass velocity at the end (m/s).
    pub final_velocity_m_s: [f64; 3],
    #[serde(deserialize_with = "lenient::number")]
    /// Kinetic energy at the end (J).
    pub kinetic_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Internal energy at the end (J).
    pub internal_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Work of the hourglass forces (J).
    pub hourglass_energy_j: f64,
    #[serde(deserialize_with = "lenient::number")]
    /// Plastic work of the live elements (J).
    pub plastic_work_j: f64,
    /// Elements deleted.
    pub eroded_elements: u64,
    #[serde(deserialize_with = "lenient::number")]
    /// Initial volume of the deleted elements (m^3).
    pub eroded_volume_m3: f64,
    /// The deleted elements by cause (zero in records of older builds).
    #[serde(default)]
    pub eroded_by_cause: ErodedByCause,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
/// One wall's contact with one body over the run.
pub struct WallResult {
    /// The wall's name.
    pub name: String,
    /// The body's name.
    pub body: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// First contact (s).
    pub first_contact_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// End of the last contact (s; absent while still in contact).
    pub contact_end_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// `contact_end_s - first_contact_s` (s).
    pub contact_duration_s: Option<f64>,
    #[serde(deserialize_with = "lenient::number")]
    /// Largest normal force (N).
    pub peak_normal_force_n: f64,
}

/// Contact between two bodies over the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ContactResult {
    /// The body with the smaller index.
    pub first: String,
    /// The other body.
    pub second: String,
    #[serde(deserialize_with = "lenient::number")]
    /// First contact (s).
    pub first_contact_s: f64,
    #[serde(deserialize_with = "lenient::vec3")]
    /// Where it was (m).
    pub first_contact_point_m: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Last step with a contact (s).
    pub last_contact_s: Option<f64>,
    #[serde(deserialize_with = "lenient::number")]
    /// Largest normal force sum of any step (N).
    pub peak_normal_force_n: f64,
    /// Slaves that passed through the other body's faces, over the run.
    pub pass_throughs: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
/// The numerical failure that stopped a run.
pub struct FailureRecord {
    /// The failure's kind, e.g. "inverted_element".
    pub kind: String,
    /// The step in which it happened.
    pub step: u64,
    #[serde(deserialize_with = "lenient::number")]
    /// Time at the start of that step (s).
    pub time_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Entity id (`Entity::to_bits`) where it showed first.
    pub entity: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// That entity's body.
    pub body: Option<String>,
    /// The diagnostic, naming the step and the entity.
    pub message: String,
}

/// The MCAP metadata record named "kerf", written first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RunMetadata {
    /// The kerf version (Cargo's).
    pub kerf_version: String,
    /// The git commit of the build ([`crate::KERF_COMMIT`]; empty in older recordings).
    #[serde(default)]
    pub kerf_commit: String,
    /// The scene's name.
    pub scene: String,
    /// Path of the scene file as given.
    pub scene_file: String,
    /// Worker threads.
    pub threads: usize,
    /// Start of the run, UTC (`YYYY-MM-DDTHH:MM:SSZ`).
    pub started_utc: String,
    /// The command line that made the recording.
    pub command_line: String,
    /// MCAP log seconds per simulated second (1 in recordings of older builds).
    pub log_time_scale: f64,
}

impl RunMetadata {
    /// The metadata as the MCAP metadata record's string map.
    pub fn to_map(&self) -> std::collections::BTreeMap<String, String> {
        [
            ("kerf_version", &self.kerf_version),
            ("kerf_commit", &self.kerf_commit),
            ("scene", &self.scene),
            ("scene_file", &self.scene_file),
            ("threads", &self.threads.to_string()),
            ("started_utc", &self.started_utc),
            ("command_line", &self.command_line),
            ("log_time_scale", &format!("{:e}", self.log_time_scale)),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
    }

    /// Reads the string map back (missing keys empty or default).
    pub fn from_map(m: &std::collections::BTreeMap<String, String>) -> Self {
        let get = |k: &str| m.get(k).cloned().unwrap_or_default();
        Self {
            kerf_version: get("kerf_version"),
            kerf_commit: get("kerf_commit"),
            scene: get("scene"),
            scene_file: get("scene_file"),
            threads: get("threads").parse().unwrap_or(0),
            started_utc: get("started_utc"),
            command_line: get("command_line"),
            log_time_scale: get("log_time_scale")
                .parse()
                .ok()
                .filter(|s: &f64| *s > 0.0 && s.is_finite())
                .unwrap_or(1.0),
        }
    }
}

/// `YYYY-MM-DDTHH:MM:SSZ` for seconds since the Unix epoch (proleptic Gregorian calendar,
/// H. Hinnant's days-from-civil inverse).
pub fn utc_string(unix_seconds: u64) -> String {
    let days = (unix_seconds / 86_400) as i64;
    let secs = unix_seconds % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        (secs / 60) % 60,
        secs % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_formatting() {
        assert_eq!(utc_string(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_string(1_798_761_600), "2027-01-01T00:00:00Z");
        assert_eq!(utc_string(951_782_400 + 3661), "2000-02-29T01:01:01Z");
    }

    /// An impact result of an older build, settled at `settled` with the final upward
    /// velocity `vy` and no rebound.
    fn settled_result(settled: Option<f64>, vy: f64) -> ImpactResult {
        let settled = settled.map_or("null".to_string(), |t| t.to_string());
        serde_json::from_str(&format!(
            r#"{{"projectile": "abrasive", "target": "workpiece", "predicted_point_m": [0, 0, 0],
                "settled_time_s": {settled}, "final_velocity_m_s": [3.0, {vy}, 0.0],
                "final_kinetic_energy_j": 2.5e-5, "eroded_elements": 0, "eroded_volume_m3": 0.0,
                "crater_depth_m": 0.0, "crater_width_m": 0.0, "crater_width_z_m": 0.0,
                "crater_profile_m": []}}"#
        ))
        .unwrap()
    }

    #[test]
    fn a_settled_projectile_moving_away_has_rebounded() {
        let mut away = settled_result(Some(1.5e-6), 40.0);
        away.complete_rebound();
        assert_eq!(away.rebound_time_s, Some(1.5e-6));
        assert_eq!(away.rebound_velocity_m_s, Some([3.0, 40.0, 0.0]));
        assert_eq!(away.rebound_kinetic_energy_j, Some(2.5e-5));
        assert_eq!(away.rebound_rule, Some(ReboundRule::Settled));
        let json = serde_json::to_string(&away).unwrap();
        assert!(json.contains(r#""rebound_rule":"settled""#), "{json}");
        // Moving into the target (pressed by the jet), or not settled: no rebound.
        for (settled, vy) in [(Some(1.5e-6), -40.0), (None, 40.0)] {
            let mut r = settled_result(settled, vy);
            r.complete_rebound();
            assert_eq!(r.rebound_kinetic_energy_j, None);
            assert_eq!(r.rebound_rule, None);
        }
    }
}
