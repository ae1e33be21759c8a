//! The solid workspace: dense slot arrays of every FE body, and the passes over them.
//!
//! Slots are dense indices assigned at spawn: a body's nodes and elements occupy contiguous
//! slot ranges, in spawn order, and entities carry their slot ([`NodeSlot`],
//! [`ElementSlot`]). The passes take the component columns as slices indexed by slot. When a
//! stage's query covers one table whose rows are in slot order (the layout spawning
//! produces) the slices are the ECS columns themselves and nothing is copied; otherwise
//! (a user added a component to some entities, say) the stage gathers the components into
//! the workspace's mirror arrays by slot, runs the same pass, and scatters the results
//! back. Either way the results are the same, bit for bit.

use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

use super::tied::{self, TiedFaces, TiedNode};
use super::{hex8, hold, rigid};
use crate::components::*;
use crate::materials::MaterialTable;
use crate::parallel::REDUCE_CHUNK;
use hex8::{ElementConstants, ElementFailure, ElementHistory, ElementParams};

/// When elements of a body are deleted (eroded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErosionParams {
    /// When the material's damage reaches 1.
    pub damage: bool,
    /// When the element turns inside out (instead of stopping the run).
    pub inverted: bool,
    /// When its stable time step falls below this (s), so one crushed element cannot stall
    /// the run.
    pub min_time_step_s: Option<f64>,
    /// When its corner-Jacobian ratio falls below this (excessive distortion).
    pub min_jacobian_ratio: Option<f64>,
}

impl Default for ErosionParams {
    fn default() -> Self {
        Self {
            damage: true,
            inverted: false,
            min_time_step_s: None,
            min_jacobian_ratio: None,
        }
    }
}

/// Why an element is deleted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErosionCause {
    /// The Johnson-Cook damage reached 1 (material failure).
    Damage,
    /// The element turned inside out (erosion on inversion).
    Inverted,
    /// The element's stable time step fell below the body's floor.
    TimeStep,
    /// The element's corner-Jacobian ratio fell below the body's limit (excessive distortion).
    Distortion,
}

impl ErosionCause {
    /// Every cause, in the order of [`ErodedByCause`]'s fields.
    pub const ALL: [ErosionCause; 4] = [
        ErosionCause::Damage,
        ErosionCause::Inverted,
        ErosionCause::TimeStep,
        ErosionCause::Distortion,
    ];

    /// The cause's name in records and the study CSV, e.g. "time_step".
    pub fn as_str(self) -> &'static str {
        match self {
            ErosionCause::Damage => "damage",
            ErosionCause::Inverted => "inverted",
            ErosionCause::TimeStep => "time_step",
            ErosionCause::Distortion => "distortion",
        }
    }
}

/// Elements of one cause deleted so far: how many, and their initial volume (m^3).
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub struct ErosionTally {
    /// Elements deleted.
    pub elements: u64,
    /// Their initial volume (m^3).
    pub volume_m3: f64,
}

/// A body's deleted elements by why they went: what the eroded volume is made of (damage
/// is material failure; the other causes are numerical safeguards whose share a user must
/// see before taking the eroded volume for removed material).
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub struct ErodedByCause {
    /// Deleted by damage.
    pub damage: ErosionTally,
    /// Deleted on inversion.
    pub inverted: ErosionTally,
    /// Deleted at the time-step floor.
    pub time_step: ErosionTally,
    /// Deleted for distortion.
    pub distortion: ErosionTally,
}

impl ErodedByCause {
    /// The tally of `cause`, to change.
    pub fn tally_mut(&mut self, cause: ErosionCause) -> &mut ErosionTally {
        match cause {
            ErosionCause::Damage => &mut self.damage,
            ErosionCause::Inverted => &mut self.inverted,
            ErosionCause::TimeStep => &mut self.time_step,
            ErosionCause::Distortion => &mut self.distortion,
        }
    }

    /// The tally of `cause`.
    pub fn tally(&self, cause: ErosionCause) -> ErosionTally {
        // The cause-to-field map lives in `tally_mut` alone (the struct is Copy).
        let mut copy = *self;
        *copy.tally_mut(cause)
    }

    /// Books one deleted element.
    pub fn add(&mut self, cause: ErosionCause, volume_m3: f64) {
        let t = self.tally_mut(cause);
        t.elements += 1;
        t.volume_m3 += volume_m3;
    }
}

/// What a body is made of and how it is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyOptions {
    /// Id in the [`MaterialTable`](crate::materials::MaterialTable).
    pub material: u16,
    /// Reference density of the material (kg/m^3).
    pub density: f64,
    /// Hourglass control and bulk viscosity.
    pub params: ElementParams,
    /// When elements are deleted.
    pub erosion: ErosionParams,
    /// Factor on nodal masses (and on the density in the stable time step): 1 for dynamics;
    /// larger only for quasi-static runs, where inertia does not matter.
    pub mass_scaling: f64,
}

/// A solid body's slot ranges and options.
#[derive(Clone, Debug)]
pub struct SolidBody {
    /// The body's name in the scene.
    pub name: String,
    /// The body's entity.
    pub entity: Entity,
    /// The body's node slots.
    pub nodes: std::ops::Range<u32>,
    /// The body's element slots.
    pub elements: std::ops::Range<u32>,
    /// Id in the [`MaterialTable`](crate::materials::MaterialTable).
    pub material: u16,
    /// Reference density of the material (kg/m^3).
    pub density: f64,
    /// Hourglass control and bulk viscosity.
    pub params: ElementParams,
    /// When elements are deleted.
    pub erosion: ErosionParams,
    pub(crate) mass_scaling: f64,
    /// Index into [`SolidWorkspace::rigid`] for a rigid body: its elements are not updated
    /// and its nodes follow the rigid motion ([`rigid`]).
    pub rigid: Option<usize>,
    /// Held on its initial velocity until a release time ([`hold`]).
    pub hold: Option<hold::Hold>,
}

/// Node-to-element incidence in compressed rows: node n's elements are
/// `entries[offsets[n]..offsets[n+1]]`, each (element slot, local corner 0..8), in
/// increasing element order so that force assembly sums in a fixed order.
#[derive(Clone, Debug, Default)]
pub struct Incidence {
    pub(crate) offsets: Vec<u32>,
    pub(crate) entries: Vec<(u32, u8)>,
}

impl Incidence {
    pub(crate) fn build(node_count: usize, connectivity: &[[u32; 8]]) -> Self {
        let mut counts = vec![0u32; node_count + 1];
        for conn in connectivity {
            for &n in conn {
                counts[n as usize + 1] += 1;
            }
        }
        for i in 0..node_count {
            counts[i + 1] += counts[i];
        }
        let offsets = counts.clone();
        let mut cursor = counts;
        let mut entries = vec![(0u32, 0u8); connectivity.len() * 8];
        for (e, conn) in connectivity.iter().enumerate() {
            for (local, &n) in conn.iter().enumerate() {
                let at = cursor[n as usize] as usize;
                entries[at] = (e as u32, local as u8);
                cursor[n as usize] += 1;
            }
        }
        Self { offsets, entries }
    }

    /// The (element slot, local corner) pairs of node slot `node`.
    pub fn of(&self, node: usize) -> &[(u32, u8)] {
        &self.entries[self.offsets[node] as usize..self.offsets[node + 1] as usize]
    }
}

/// Per-body results of an element pass.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElementSums {
    /// Internal energy of the live elements (J).
    pub internal_energy_j: f64,
    /// Work of the hourglass forces (J).
    pub hourglass_energy_j: f64,
    pub(crate) hourglass_mode_energy_j: f64,
    /// Smallest stable step and its element slot.
    pub min_dt: Option<(f64, u32)>,
    /// Largest hourglass-mode energy and its element slot.
    pub worst_hourglass: Option<(f64, u32)>,
    /// Lowest slot whose update failed.
    pub first_failure: Option<u32>,
    /// Plastic work of the body's live elements (J).
    pub plastic_work_j: f64,
    /// Elements that met an erosion criterion in this pass.
    pub to_erode: u32,
}

impl ElementSums {
    fn combine(self, o: Self) -> Self {
        let lower = |a: Option<(f64, u32)>, b: Option<(f64, u32)>| match (a, b) {
            (None, x) | (x, None) => x,
            (Some(a), Some(b)) => Some(if b.0 < a.0 || (b.0 == a.0 && b.1 < a.1) {
                b
            } else {
                a
            }),
        };
        let higher = |a: Option<(f64, u32)>, b: Option<(f64, u32)>| match (a, b) {
            (None, x) | (x, None) => x,
            (Some(a), Some(b)) => Some(if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
                b
            } else {
                a
            }),
        };
        Self {
            internal_energy_j: self.internal_energy_j + o.internal_energy_j,
            hourglass_energy_j: self.hourglass_energy_j + o.hourglass_energy_j,
            hourglass_mode_energy_j: self.hourglass_mode_energy_j + o.hourglass_mode_energy_j,
            min_dt: lower(self.min_dt, o.min_dt),
            worst_hourglass: higher(self.worst_hourglass, o.worst_hourglass),
            first_failure: match (self.first_failure, o.first_failure) {
                (None, x) | (x, None) => x,
                (Some(a), Some(b)) => Some(a.min(b)),
            },
            plastic_work_j: self.plastic_work_j + o.plastic_work_j,
            to_erode: self.to_erode + o.to_erode,
        }
    }
}

/// Per-body results of a node pass.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeSums {
    /// Kinetic energy at the half steps before and after the update, `KE(n-1/2)` and
    /// `KE(n+1/2)` (J).
    pub kinetic_before_j: f64,
    pub(crate) kinetic_after_j: f64,
    /// Momentum at t(n), from `(v(n-1/2) + v(n+1/2))/2` (kg m/s).
    pub momentum: DVec3,
    /// A rigid body's angular momentum about its centre of mass at t(n), the mean of the
    /// half steps' (kg m^2/s); zero for deformable bodies.
    pub angular_momentum: DVec3,
    /// Largest node speed (m/s).
    pub max_speed_m_s: f64,
    pub(crate) fastest: Option<u32>,
    /// Energy the non-element forces put in over the step, `F(n) . vbar(n) dt_avg` (J), and
    /// its wall/contact part: the leapfrog's exact counterpart of the kinetic energy change.
    pub external_power_j: f64,
    pub(crate) contact_power_j: f64,
    /// Lowest slot with a non-finite velocity or position.
    pub first_non_finite: Option<u32>,
}

impl NodeSums {
    fn combine(self, o: Self) -> Self {
        Self {
            kinetic_before_j: self.kinetic_before_j + o.kinetic_before_j,
            kinetic_after_j: self.kinetic_after_j + o.kinetic_after_j,
            momentum: self.momentum + o.momentum,
            angular_momentum: self.angular_momentum + o.angular_momentum,
            max_speed_m_s: self.max_speed_m_s.max(o.max_speed_m_s),
            fastest: if o.max_speed_m_s > self.max_speed_m_s {
                o.fastest
            } else {
                self.fastest.or(o.fastest)
            },
            external_power_j: self.external_power_j + o.external_power_j,
            contact_power_j: self.contact_power_j + o.contact_power_j,
            first_non_finite: match (self.first_non_finite, o.first_non_finite) {
                (None, x) | (x, None) => x,
                (Some(a), Some(b)) => Some(a.min(b)),
            },
        }
    }
}

/// The element columns a pass works on, indexed by element slot.
pub struct ElementColumns<'a> {
    /// Cauchy stress.
    pub stress: &'a mut [Stress],
    /// Accumulated strain.
    pub strain: &'a mut [Strain],
    /// Volumes, energies, the stable step and the erosion flag.
    pub state: &'a mut [ElementState],
    /// Hourglass forces.
    pub hourglass: &'a mut [HourglassForce],
    /// Plastic strain, damage and plastic work.
    pub material: &'a mut [MaterialState],
}

/// The node columns the integrator works on, indexed by node slot.
pub struct NodeColumns<'a> {
    /// Lumped masses.
    pub mass: &'a [Mass],
    /// Boundary conditions.
    pub constraint: &'a [Constraint],
    /// The whole force on each node (internal, contact and the rest); a tied node's is
    /// moved to its masters here.
    pub force: &'a mut [Force],
    /// Velocities at the half step.
    pub velocity: &'a mut [Velocity],
    /// Positions.
    pub position: &'a mut [Position],
}

/// Component mirrors by slot, used only when a query's rows are not in slot order.
#[derive(Debug, Default)]
pub struct Mirrors {
    /// Node positions.
    pub position: Vec<Position>,
    /// Node velocities.
    pub velocity: Vec<Velocity>,
    /// Node forces.
    pub force: Vec<Force>,
    /// Node masses.
    pub mass: Vec<Mass>,
    /// Node boundary conditions.
    pub constraint: Vec<Constraint>,
    /// Element stresses.
    pub stress: Vec<Stress>,
    /// Element strains.
    pub strain: Vec<Strain>,
    /// Element states.
    pub state: Vec<ElementState>,
    /// Element hourglass forces.
    pub hourglass: Vec<HourglassForce>,
    /// Element material states.
    pub material: Vec<MaterialState>,
}

/// Dense per-slot data of all FE nodes and elements that is not a component: topology,
/// the corner forces of the last element pass, and the integrator's bookkeeping.
#[derive(Resource, Debug, Default)]
pub struct SolidWorkspace {
    /// The solid bodies, in the order they were added.
    pub bodies: Vec<SolidBody>,

    /// Node entity by node slot.
    pub node_entity: Vec<Entity>,
    pub(crate) node_body: Vec<u16>,
    /// Internal plus hourglass force of the last assembly (N).
    pub internal_force: Vec<DVec3>,
    /// Wall and contact forces of this step (N), added by the Contact stage.
    pub contact_force: Vec<DVec3>,

    /// Element entity by element slot.
    pub element_entity: Vec<Entity>,
    /// Index into `bodies` by element slot.
    pub element_body: Vec<u16>,
    /// Corner node slots by element slot (the [`Hex8`](crate::components::Hex8) order).
    pub connectivity: Vec<[u32; 8]>,
    /// Internal plus hourglass force on each corner from the last element pass (N).
    pub corner_forces: Vec<[DVec3; 8]>,
    pub(crate) failure: Vec<Option<ElementFailure>>,
    /// Erosion criterion met in the last element pass (cleared by the erosion stage).
    pub erode: Vec<Option<ErosionCause>>,
    /// Elements deleted so far (mirrors `ElementState::eroded`, kept by the erosion stage).
    pub eroded: Vec<bool>,
    /// The element across each face (`hex8::FACES` order), or [`NO_NEIGHBOUR`].
    pub face_neighbour: Vec<[u32; 6]>,

    /// The elements of each node, for force assembly.
    pub incidence: Incidence,
    /// Slot-ordered copies of the components, used when a query's rows are not in slot order.
    pub mirrors: Mirrors,
    /// The motions of the rigid bodies.
    pub rigid: Vec<rigid::RigidMotion>,
    /// Element faces (`hex8::FACES` order) that lie on a symmetry plane: never part of the
    /// exterior surface (no contact, no water images, not drawn).
    pub on_symmetry_plane: Vec<[bool; 6]>,
    /// Element faces on a tied interface (a 2:1 coarsening, [`tied`]): inside the body,
    /// never part of its surface.
    pub on_tied_interface: Vec<[bool; 6]>,
    /// The tied nodes of all bodies (node slots), in the bodies' order.
    pub ties: Vec<TiedNode>,
}

/// Marks a face on the boundary of the mesh in [`SolidWorkspace::face_neighbour`].
pub const NO_NEIGHBOUR: u32 = u32::MAX;

/// One body's mesh as handed to [`SolidWorkspace::add_body`].
pub struct BodyMesh<'a> {
    /// Node positions (m).
    pub positions: &'a [DVec3],
    /// Element corners as indices into `positions`.
    pub connectivity: &'a [[u32; 8]],
    /// Nodes tied to coarser faces (indices into `positions`; empty for a conforming mesh).
    pub ties: &'a [TiedNode],
}

/// Lumped nodal masses of a mesh: `rho V0 / 8` from each element to each of its corners.
pub fn lumped_masses(mesh: &BodyMesh, density: f64) -> Vec<f64> {
    let mut mass = vec![0.0; mesh.positions.len()];
    for conn in mesh.connectivity {
        let m = density * hex8::volume(&conn.map(|n| mesh.positions[n as usize]));
        for &n in conn {
            mass[n as usize] += 0.125 * m;
        }
    }
    mass
}

impl SolidWorkspace {
    /// "element 5 of body 'plate'": element slot `e` by its index within its body.
    pub fn element_label(&self, e: usize) -> String {
        let body = &self.bodies[self.element_body[e] as usize];
        format!(
            "element {} of body '{}'",
            e - body.elements.start as usize,
            body.name
        )
    }

    /// "node 12 of body 'plate'": node slot `n` by its index within its body.
    pub fn node_label(&self, n: usize) -> String {
        let body = &self.bodies[self.node_body[n] as usize];
        format!(
            "node {} of body '{}'",
            n - body.nodes.start as usize,
            body.name
        )
    }

    /// Number of FE nodes of all bodies.
    pub fn node_count(&self) -> usize {
        self.node_entity.len()
    }

    /// The smallest stable time step of the mesh at positions `x` (by node slot; before the
    /// safety factor) and the element slot that sets it, lowest slot on a tie. Each
    /// element's density follows from its volume against `initial_volume_m3` (by element
    /// slot); a rigid body's elements are never updated and set no limit.
    pub fn stable_time_step(
        &self,
        materials: &MaterialTable,
        x: &[DVec3],
        initial_volume_m3: &[f64],
    ) -> Option<(f64, usize)> {
        let mut best: Option<(f64, usize)> = None;
        for (e, conn) in self.connectivity.iter().enumerate() {
            let body = &self.bodies[self.element_body[e] as usize];
            if body.rigid.is_some() {
                continue;
            }
            let xe = conn.map(|n| x[n as usize]);
            let g = hex8::geometry(&xe);
            let v0 = initial_volume_m3[e];
            let input = crate::materials::MaterialInput {
                rate_of_deformation: Default::default(),
                dt: 0.0,
                relative_volume: g.volume / v0,
                relative_volume_old: g.volume / v0,
                density: body.density * v0 / g.volume,
                bulk_viscosity_pa: 0.0,
                initial_volume_m3: v0,
            };
            let moduli = materials
                .get(body.material)
                .moduli(&Default::default(), &input);
            let l = hex8::characteristic_length(&xe, g.volume);
            let dt = hex8::stable_time_step(
                &g,
                l,
                &moduli,
                input.density * body.mass_scaling,
                &body.params.bulk_viscosity,
                0.0,
            );
            if best.is_none_or(|(d, _)| dt < d) {
                best = Some((dt, e));
            }
        }
        best
    }

    /// Number of elements of all bodies, deleted ones included.
    pub fn element_count(&self) -> usize {
        self.element_entity.len()
    }

    /// Appends a body's topology; entities are supplied by the caller (already spawned, in
    /// the same order as the mesh). Returns the body's node and element slot ranges.
    pub fn add_body(
        &mut self,
        name: &str,
        body_entity: Entity,
        mesh: BodyMesh,
        node_entities: &[Entity],
        element_entities: &[Entity],
        options: BodyOptions,
    ) -> (std::ops::Range<u32>, std::ops::Range<u32>) {
        let body = self.bodies.len() as u16;
        let node_base = self.node_count() as u32;
        let element_base = self.element_count() as u32;
        // Exactly what the body adds: pushed one by one, these arrays grew to the next
        // power of two (the reference plate's 133k elements took room for 262k).
        let (elements, nodes) = (mesh.connectivity.len(), mesh.positions.len());
        self.element_entity.reserve_exact(elements);
        self.element_body.reserve_exact(elements);
        self.connectivity.reserve_exact(elements);
        self.corner_forces.reserve_exact(elements);
        self.failure.reserve_exact(elements);
        self.erode.reserve_exact(elements);
        self.eroded.reserve_exact(elements);
        self.face_neighbour.reserve_exact(elements);
        self.on_symmetry_plane.reserve_exact(elements);
        self.on_tied_interface.reserve_exact(elements);
        self.node_entity.reserve_exact(nodes);
        self.node_body.reserve_exact(nodes);
        self.internal_force.reserve_exact(nodes);
        self.contact_force.reserve_exact(nodes);
        for (conn, &entity) in mesh.connectivity.iter().zip(element_entities) {
            self.element_entity.push(entity);
            self.element_body.push(body);
            self.connectivity.push(conn.map(|n| n + node_base));
            self.corner_forces.push([DVec3::ZERO; 8]);
            self.failure.push(None);
            self.erode.push(None);
            self.eroded.push(false);
        }
        for &entity in node_entities.iter().take(mesh.positions.len()) {
            self.node_entity.push(entity);
            self.node_body.push(body);
            self.internal_force.push(DVec3::ZERO);
            self.contact_force.push(DVec3::ZERO);
        }
        let nodes = node_base..self.node_count() as u32;
        let elements = element_base..self.element_count() as u32;
        self.bodies.push(SolidBody {
            name: name.to_string(),
            entity: body_entity,
            nodes: nodes.clone(),
            elements: elements.clone(),
            material: options.material,
            density: options.density,
            params: options.params,
            erosion: options.erosion,
            mass_scaling: options.mass_scaling,
            rigid: None,
            hold: None,
        });
        self.incidence = Incidence::build(self.node_count(), &self.connectivity);
        let first_tie = self.ties.len();
        self.ties
            .extend(mesh.ties.iter().map(|t| t.shifted(node_base)));
        // The body's own ties: its faces cannot lie on another body's interface.
        let tied_faces = TiedFaces::new(&self.ties[first_tie..]);
        // A face is shared when another element around its lowest-numbered node holds all
        // four of its nodes.
        for e in elements.start as usize..elements.end as usize {
            let conn = self.connectivity[e];
            let mut across = [NO_NEIGHBOUR; 6];
            for (f, local) in hex8::FACES.iter().enumerate() {
                let face = local.map(|i| conn[i]);
                let lowest = *face.iter().min().expect("four nodes");
                across[f] = self
                    .incidence
                    .of(lowest as usize)
                    .iter()
                    .map(|&(other, _)| other)
                    .find(|&other| {
                        other as usize != e
                            && face
                                .iter()
                                .all(|n| self.connectivity[other as usize].contains(n))
                    })
                    .unwrap_or(NO_NEIGHBOUR);
            }
            let tied = std::array::from_fn(|f| {
                across[f] == NO_NEIGHBOUR && tied_faces.hides(hex8::FACES[f].map(|i| conn[i]))
            });
            self.face_neighbour.push(across);
            self.on_symmetry_plane.push([false; 6]);
            self.on_tied_interface.push(tied);
        }
        (nodes, elements)
    }

    /// Makes body `body` rigid with the given motion (its `body` field is set here).
    pub fn make_rigid(&mut self, body: usize, mut motion: rigid::RigidMotion) {
        motion.body = body;
        self.bodies[body].rigid = Some(self.rigid.len());
        self.rigid.push(motion);
    }

    /// Holds `body` at `velocity_m_s` until `until_s` ([`hold`]).
    pub fn hold(&mut self, body: usize, until_s: f64, velocity_m_s: DVec3) {
        self.bodies[body].hold = Some(hold::Hold::new(until_s, velocity_m_s));
    }

    /// Marks the exterior faces of `body` whose four nodes lie on the plane
    /// `x[axis] = at` (within `tol`) as symmetry faces: the model's cut, not a surface.
    /// `positions` are the body's own nodes (its first node at index 0).
    pub fn mark_symmetry_faces(
        &mut self,
        body: usize,
        positions: &[DVec3],
        axis: usize,
        at: f64,
        tol: f64,
    ) {
        let b = &self.bodies[body];
        let base = b.nodes.start as usize;
        for e in b.elements.start as usize..b.elements.end as usize {
            for (f, local) in hex8::FACES.iter().enumerate() {
                if self.face_neighbour[e][f] == NO_NEIGHBOUR
                    && local.iter().all(|&i| {
                        let n = self.connectivity[e][i] as usize - base;
                        (positions[n][axis] - at).abs() <= tol
                    })
                {
                    self.on_symmetry_plane[e][f] = true;
                }
            }
        }
    }

    /// The body's exterior faces as node-slot quads with outward normals: faces of live
    /// elements with no live element across. Deleting elements exposes the faces beneath.
    /// Faces on a tied interface stay hidden even when an element beside them is deleted
    /// (keep the coarsening away from where the body erodes).
    pub fn exterior_faces(&self, body: usize) -> Vec<[u32; 4]> {
        let b = &self.bodies[body];
        let mut faces = Vec::new();
        for e in b.elements.start as usize..b.elements.end as usize {
            if self.eroded[e] {
                continue;
            }
            for (f, local) in hex8::FACES.iter().enumerate() {
                let across = self.face_neighbour[e][f];
                if self.on_symmetry_plane[e][f] || self.on_tied_interface[e][f] {
                    continue;
                }
                if across == NO_NEIGHBOUR || self.eroded[across as usize] {
                    faces.push(local.map(|i| self.connectivity[e][i]));
                }
            }
        }
        faces
    }

    /// Updates every element from the node positions `x` and mid-step velocities `v` over
    /// the interval `dt` (all slices indexed by slot). Each element writes only its own
    /// slots; per-body sums are taken over fixed chunks of slots, so they are the same for
    /// any thread count.
    pub fn element_pass(
        &mut self,
        materials: &MaterialTable,
        dt: f64,
        x: &[Position],
        v: &[Velocity],
        columns: ElementColumns,
    ) -> Vec<ElementSums> {
        let ElementColumns {
            stress,
            strain,
            state,
            hourglass,
            material,
        } = columns;
        let connectivity = &self.connectivity;
        let mut sums = Vec::with_capacity(self.bodies.len());
        for body in &self.bodies {
            if body.rigid.is_some() || hold::Hold::velocity(&body.hold).is_some() {
                // No stress, no forces, no time step: the corner forces stay zero (a held
                // body's elements have been skipped since the start, so theirs are zero).
                sums.push(ElementSums::default());
                continue;
            }
            let r = body.elements.start as usize..body.elements.end as usize;
            let model = materials.get(body.material);
            let (params, density, erosion) = (body.params, body.density, body.erosion);
            let mass_scaling = body.mass_scaling;
            let partial: Vec<ElementSums> = stress[r.clone()]
                .par_chunks_mut(REDUCE_CHUNK)
                .zip(strain[r.clone()].par_chunks_mut(REDUCE_CHUNK))
                .zip(state[r.clone()].par_chunks_mut(REDUCE_CHUNK))
                .zip(hourglass[r.clone()].par_chunks_mut(REDUCE_CHUNK))
                .zip(material[r.clone()].par_chunks_mut(REDUCE_CHUNK))
                .zip(self.corner_forces[r.clone()].par_chunks_mut(REDUCE_CHUNK))
                .zip(self.failure[r.clone()].par_chunks_mut(REDUCE_CHUNK))
                .zip(self.erode[r.clone()].par_chunks_mut(REDUCE_CHUNK))
                .enumerate()
                .map(
                    |(
                        c,
                        (
                            (
                                (((((stress, strain), state), hourglass), material), corners),
                                failure,
                            ),
                            erode,
                        ),
                    )| {
                        let base = r.start + c * REDUCE_CHUNK;
                        let mut s = ElementSums::default();
                        for i in 0..stress.len() {
                            let e = base + i;
                            failure[i] = None;
                            erode[i] = None;
                            let st = &mut state[i];
                            if st.eroded {
                                corners[i] = [DVec3::ZERO; 8];
                                continue;
                            }
                            let conn = &connectivity[e];
                            let xe = conn.map(|n| x[n as usize].0);
                            let ve = conn.map(|n| v[n as usize].0);
                            let constants = ElementConstants {
                                initial_volume_m3: st.initial_volume_m3,
                                mass_kg: density * st.initial_volume_m3,
                                material: model,
                                params,
                                mass_scaling,
                            };
                            let mut h = ElementHistory {
                                stress: stress[i].0,
                                strain: strain[i].0,
                                hourglass_force: hourglass[i].0,
                                internal_energy_j: st.internal_energy_j,
                                hourglass_energy_j: st.hourglass_energy_j,
                                material: material[i],
                                volume_old_m3: st.volume_m3,
                            };
                            match hex8::update(&xe, &ve, dt, &constants, &mut h, &mut corners[i]) {
                                Ok(out) => {
                                    let cause = if erosion.damage && h.material.damage >= 1.0 {
                                        Some(ErosionCause::Damage)
                                    } else if erosion
                                        .min_time_step_s
                                        .is_some_and(|floor| out.stable_time_step_s < floor)
                                    {
                                        Some(ErosionCause::TimeStep)
                                    } else if erosion
                                        .min_jacobian_ratio
                                        .is_some_and(|limit| hex8::jacobian_ratio(&xe) < limit)
                                    {
                                        Some(ErosionCause::Distortion)
                                    } else {
                                        None
                                    };
                                    erode[i] = cause;
                                    if matches!(
                                        cause,
                                        Some(ErosionCause::TimeStep | ErosionCause::Distortion)
                                    ) {
                                        // A failing material carried load up to this step; a
                                        // crushed or distorted element cannot: it goes with
                                        // its state before this update and no forces.
                                        corners[i] = [DVec3::ZERO; 8];
                                        s.internal_energy_j += st.internal_energy_j;
                                        s.hourglass_energy_j += st.hourglass_energy_j;
                                        s.to_erode += 1;
                                        continue;
                                    }
                                    stress[i].0 = h.stress;
                                    strain[i].0 = h.strain;
                                    hourglass[i].0 = h.hourglass_force;
                                    material[i] = h.material;
                                    st.internal_energy_j = h.internal_energy_j;
                                    st.hourglass_energy_j = h.hourglass_energy_j;
                                    st.volume_m3 = out.volume_m3;
                                    st.bulk_viscosity_pa = out.bulk_viscosity_pa;
                                    st.stable_time_step_s = out.stable_time_step_s;
                                    st.hourglass_mode_energy_j = out.hourglass_mode_energy_j;
                                    s = s.combine(ElementSums {
                                        internal_energy_j: h.internal_energy_j,
                                        hourglass_energy_j: h.hourglass_energy_j,
                                        hourglass_mode_energy_j: out.hourglass_mode_energy_j,
                                        // An element about to go does not limit the step.
                                        min_dt: cause
                                            .is_none()
                                            .then_some((out.stable_time_step_s, e as u32)),
                                        worst_hourglass: Some((
                                            out.hourglass_mode_energy_j,
                                            e as u32,
                                        )),
                                        first_failure: None,
                                        plastic_work_j: h.material.plastic_work_j_m3
                                            * st.initial_volume_m3,
                                        to_erode: cause.is_some() as u32,
                                    });
                                }
                                Err(ElementFailure::Inverted { .. }) if erosion.inverted => {
                                    // No forces from a turned-inside-out element; it goes this step.
                                    corners[i] = [DVec3::ZERO; 8];
                                    erode[i] = Some(ErosionCause::Inverted);
                                    s.internal_energy_j += st.internal_energy_j;
                                    s.hourglass_energy_j += st.hourglass_energy_j;
                                    s.to_erode += 1;
                                }
                                Err(f) => {
                                    failure[i] = Some(f);
                                    s.first_failure.get_or_insert(e as u32);
                                }
                            }
                        }
                        s
                    },
                )
                .collect();
            sums.push(
                partial
                    .into_iter()
                    .fold(ElementSums::default(), ElementSums::combine),
            );
        }
        sums
    }

    /// Sums the corner forces of the last element pass node by node (gather form: fixed
    /// order, no atomics), keeps them in `internal_force` and adds them to `force`.
    pub fn assemble_forces(&mut self, force: &mut [Force]) {
        let incidence = &self.incidence;
        let corners = &self.corner_forces;
        force
            .par_iter_mut()
            .zip(self.internal_force.par_iter_mut())
            .enumerate()
            .for_each(|(n, (f, fi))| {
                let mut sum = DVec3::ZERO;
                for &(e, local) in incidence.of(n) {
                    sum += corners[e as usize][local as usize];
                }
                *fi = sum;
                f.0 += sum;
            });
    }

    /// Central-difference update of every node over `dt` (Belytschko, Liu, Moran,
    /// "Nonlinear Finite Elements", box 6.1):
    /// `v(n+1/2) = v(n-1/2) + (dt_prev + dt)/2 F/m`, `x(n+1) = x(n) + dt v(n+1/2)`, with
    /// prescribed velocities imposed. For the energy balance it returns the kinetic energy
    /// of the half steps on either side and the energy each force put in,
    /// `F . (v(n-1/2) + v(n+1/2))/2 dt_avg`, which is exactly the kinetic energy change it
    /// caused (so impulses such as a node stopped by a wall balance exactly); reactions of
    /// prescribed velocities count as external forces. Each node writes only its own slots.
    pub fn node_pass(&mut self, dt: f64, dt_prev: f64, columns: NodeColumns) -> Vec<NodeSums> {
        let NodeColumns {
            mass,
            constraint,
            force,
            velocity,
            position,
        } = columns;
        let dt_avg = 0.5 * (dt_prev + dt);
        tied::transfer_forces(
            &self.ties,
            force,
            &mut self.internal_force,
            &mut self.contact_force,
        );
        let force = &*force;
        let mut sums = Vec::with_capacity(self.bodies.len());
        for body in &self.bodies {
            let r = body.nodes.start as usize..body.nodes.end as usize;
            let held = hold::Hold::velocity(&body.hold);
            if let (Some(k), None) = (body.rigid, held) {
                sums.push(self.rigid[k].step(
                    dt,
                    dt_prev,
                    &force[r.clone()],
                    &self.contact_force[r.clone()],
                    &mut velocity[r.clone()],
                    &mut position[r.clone()],
                    r.start as u32,
                ));
                continue;
            }
            let (internal, contact) = (
                &self.internal_force[r.clone()],
                &self.contact_force[r.clone()],
            );
            let (mass, constraint, force) =
                (&mass[r.clone()], &constraint[r.clone()], &force[r.clone()]);
            let partial: Vec<NodeSums> = velocity[r.clone()]
                .par_chunks_mut(REDUCE_CHUNK)
                .zip(position[r.clone()].par_chunks_mut(REDUCE_CHUNK))
                .enumerate()
                .map(|(c, (v, x))| {
                    let base = c * REDUCE_CHUNK;
                    let mut s = NodeSums::default();
                    for k in 0..v.len() {
                        let i = base + k;
                        let m = mass[i].0;
                        let old = v[k].0;
                        let mut new = if m > 0.0 {
                            old + force[i].0 * (dt_avg / m)
                        } else {
                            old
                        };
                        let mut reaction = DVec3::ZERO;
                        for axis in 0..3 {
                            let vp = match (constraint[i].0[axis], held) {
                                (Dof::Free, Some(h)) => h[axis],
                                (Dof::Free, None) => continue,
                                (Dof::Velocity(vp), _) => vp,
                                (Dof::StrainRate(rate), _) => rate * x[k].0[axis],
                            };
                            if dt_avg > 0.0 {
                                reaction[axis] = m * (vp - new[axis]) / dt_avg;
                            }
                            new[axis] = vp;
                        }
                        v[k].0 = new;
                        x[k].0 += dt * new;
                        let mid = 0.5 * (old + new);
                        let f_ext = force[i].0 - internal[i] + reaction;
                        s.external_power_j += f_ext.dot(mid) * dt_avg;
                        s.contact_power_j += contact[i].dot(mid) * dt_avg;
                        s.kinetic_before_j += 0.5 * m * old.length_squared();
                        s.kinetic_after_j += 0.5 * m * new.length_squared();
                        s.momentum += m * mid;
                        let speed = new.length();
                        if speed > s.max_speed_m_s || s.fastest.is_none() {
                            s.max_speed_m_s = speed.max(s.max_speed_m_s);
                            s.fastest = Some((r.start + i) as u32);
                        }
                        if !(new.is_finite() && x[k].0.is_finite()) && s.first_non_finite.is_none()
                        {
                            s.first_non_finite = Some((r.start + i) as u32);
                        }
                    }
                    s
                })
                .collect();
            sums.push(
                partial
                    .into_iter()
                    .fold(NodeSums::default(), NodeSums::combine),
            );
            if let (Some(k), Some(h)) = (body.rigid, held) {
                // The nodes moved with the hold: the rigid motion goes along (no turn).
                self.rigid[k].centre_m += dt * h;
            }
        }
        tied::follow_masters(&self.ties, velocity, position);
        sums
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incidence_lists_each_corner_once_in_element_order() {
        let conn = [[0, 1, 2, 3, 4, 5, 6, 7], [1, 8, 9, 2, 5, 10, 11, 6]];
        let inc = Incidence::build(12, &conn);
        assert_eq!(inc.of(1), &[(0, 1), (1, 0)]);
        assert_eq!(inc.of(8), &[(1, 1)]);
        assert_eq!(inc.entries.len(), 16);
    }

    /// Three elements in a row: deleting the middle one removes its faces from the surface
    /// and exposes the faces of its neighbours that touched it.
    #[test]
    fn deleting_an_element_exposes_the_faces_beneath() {
        // Nodes of a 3 x 1 x 1 grid, x fastest.
        let mut positions = Vec::new();
        for z in 0..2 {
            for y in 0..2 {
                for x in 0..4 {
                    positions.push(DVec3::new(x as f64, y as f64, z as f64));
                }
            }
        }
        let id = |x: u32, y: u32, z: u32| x + 4 * (y + 2 * z);
        let connectivity: Vec<[u32; 8]> = (0..3)
            .map(|i| {
                [
                    id(i, 0, 0),
                    id(i + 1, 0, 0),
                    id(i + 1, 1, 0),
                    id(i, 1, 0),
                    id(i, 0, 1),
                    id(i + 1, 0, 1),
                    id(i + 1, 1, 1),
                    id(i, 1, 1),
                ]
            })
            .collect();
        let mut ws = SolidWorkspace::default();
        ws.add_body(
            "row",
            Entity::PLACEHOLDER,
            BodyMesh {
                positions: &positions,
                connectivity: &connectivity,
                ties: &[],
            },
            &vec![Entity::PLACEHOLDER; positions.len()],
            &[Entity::PLACEHOLDER; 3],
            BodyOptions {
                material: 0,
                density: 1.0,
                params: ElementParams::default(),
                erosion: ErosionParams::default(),
                mass_scaling: 1.0,
            },
        );
        assert_eq!(ws.exterior_faces(0).len(), 14);
        assert_eq!(ws.face_neighbour[1][0], 0);
        assert_eq!(ws.face_neighbour[1][1], 2);
        ws.eroded[1] = true;
        let faces = ws.exterior_faces(0);
        // Two cubes: 12 faces, among them the two that faced the deleted element.
        assert_eq!(faces.len(), 12);
        let facing = |f: &[u32; 4], x: f64| f.iter().all(|&n| positions[n as usize].x == x);
        assert!(faces.iter().any(|f| facing(f, 1.0)) && faces.iter().any(|f| facing(f, 2.0)));
    }
}
