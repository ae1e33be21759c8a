//! Contact between bodies: FE nodes against the exterior faces of the other FE bodies (both
//! ways, so a sharp vertex of either cannot slip through a face of the other), and SPH
//! particles against FE faces, in stage Contact.
//!
//! **Normal force: penalty.** A slave (a surface node, or a particle) behind a master face by
//! `d` gets `f = k d` along the face normal; the face's four nodes get `-w_i f`, `w_i` the
//! corner weights of the closest point ([`crate::geometry::surface::closest_on_quad`]), so every
//! contact force has its reaction and momentum is conserved exactly. The stiffness follows
//! LS-DYNA's soft-constraint rule, tied to the masses and the step:
//! `k = scale * mu / dt0^2`, `mu = m_s m_f / (m_s + m_f)` the reduced mass of the slave and the
//! face's weighted nodal mass `m_f = sum w_i m_i`, `dt0` the run's first step. The pair then
//! oscillates at `omega dt0 = sqrt(scale)`, inside the central-difference limit 2 for
//! `scale < 4`; the default 1 leaves room for the elements' own stiffness. `dt0` is frozen
//! (as LS-DYNA's SOFT=1 does): a stiffness following the current step grows as the step
//! shrinks, puts energy into every compressed spring and shrinks the step further (the jet
//! on a plate ran away this way), and a constant spring is conservative. (A stiffness from the element
//! bulk modulus, `K A^2 / V`, would exceed the step's limit for the thin elements at a
//! graded surface; the mass rule cannot.)
//!
//! A rigid body's nodes take the body's mass in this rule (they cannot move alone), so
//! the stiffness is set by the other side's mass.
//!
//! **Friction (solids only):** Coulomb, `|f_t| <= mu_f f_n` against the relative tangential
//! velocity, capped by the force that stops the relative sliding within the step
//! (`mu |v_t| / dt`), so it never reverses the slip (a regularised Coulomb law without a
//! tangential spring). Water-solid contact is frictionless (docs/model.md).
//!
//! **Not contact surfaces:** faces on a plane where every node is held normal to it (the
//! rollers of a symmetry plane, a fixed support): nothing can reach them from outside the
//! modelled part, and water beside a symmetry plane would otherwise be pushed off it.
//!
//! **Water on solids** is mainly the fluid's images across the FE faces
//! ([`crate::sph::fe_mirror`], built from the faces [`fluid_surface`] copies into the SPH
//! workspace); their reactions are applied here. The penalty then only catches a particle
//! that gets behind a face. Without images (no SPH neighbour stage) a particle meets a face
//! at half its spacing (the particle's own extent).
//!
//! **Search:** faces are binned with boxes grown by the penetration depth the contact accepts
//! plus the largest distance a slave moves in a step, so a node at 638 m/s is found. A slave
//! is in contact with a face when it is behind it by less than the accepted depth (half the
//! face's size for nodes, one spacing for particles); a slave that went past that depth
//! during the step (from in front of the face or from a contact) has passed through: it is
//! counted, reported once per body pair as a `contact_pass_through_warning` event, and never
//! silent.

use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

use crate::components::*;
use crate::counters::StageTimings;
use crate::geometry::surface::{BoundaryFeature, ClosestPoint, Face, FaceGrid, closest_on_quad};
use crate::parallel::{MIN_ROWS_PER_TASK, gather};
use crate::resources::*;
use crate::solid::SolidWorkspace;
use crate::solid::erosion::ExteriorFaces;
use crate::sph::SphWorkspace;
use crate::{Method, StagePart};

/// The scene's contact options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Coulomb coefficient between solids.
    pub friction: f64,
    /// Penalty scale `s` of `k = s mu / dt^2`, in (0, 4).
    pub penalty_scale: f64,
    /// Normal viscous damping as a fraction of the pair's critical damping, in [0, 1].
    pub damping: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            friction: 0.0,
            penalty_scale: 1.0,
            damping: 0.0,
        }
    }
}

/// Contact figures of one pair of bodies (`first` < `second` by body id).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairContact {
    /// The body with the smaller id.
    pub first: BodyId,
    /// The body with the larger id.
    pub second: BodyId,
    /// The two bodies' names, in the order of `first` and `second`.
    pub names: (String, String),
    /// Force on `first` from `second` this step (N).
    pub force_on_first_n: DVec3,
    /// Sum of the normal force magnitudes this step (N).
    pub normal_force_n: f64,
    /// Sum of the friction force magnitudes this step (N).
    pub friction_force_n: f64,
    /// Slaves in contact this step.
    pub contacts: u32,
    /// Deepest penetration of a slave into a face this step (m).
    pub max_penetration_m: f64,
    /// Penalty energy stored this step (J).
    pub stored_energy_j: f64,
    /// First contact: time (s) and point (m).
    pub first_contact: Option<(f64, DVec3)>,
    /// Last step with a contact (s).
    pub last_contact_s: Option<f64>,
    /// Largest normal force sum of any step (N).
    pub peak_normal_force_n: f64,
    /// Slaves that went past the accepted penetration depth during a step (the contact lost them), since the start.
    pub pass_throughs: u64,
}

/// Body-to-body contact: options and per-pair figures.
#[derive(Resource, Clone, Debug, Default)]
pub struct BodyContact {
    /// The contact options (friction, penalty scale, damping).
    pub params: ContactParams,
    /// One entry per pair of bodies that can touch.
    pub pairs: Vec<PairContact>,
    /// The step the penalty stiffness is tied to (the run's first), once known (s).
    pub reference_dt_s: Option<f64>,
    /// Contact faces and surface nodes, rebuilt when the exterior faces change (erosion).
    surface: Option<CachedSurface>,
    /// Node state by slot, gathered every step into kept buffers (allocating 30 MB a step
    /// for the reference AWJ case cost its page faults every step).
    scratch: NodeScratch,
    /// The water's force on each FE node this step (N, by node slot; empty without
    /// fluids): the reactions of the fluid's images across the faces and the penalty
    /// forces of particles on faces. What `/nodes`' `water_pressure` is made of.
    pub water_force_n: Vec<DVec3>,
}

/// Per-step node arrays by slot, shared by the fluid-surface and contact systems.
#[derive(Clone, Debug, Default)]
struct NodeScratch {
    x: Vec<DVec3>,
    v: Vec<DVec3>,
    m: Vec<f64>,
    held: Vec<[bool; 3]>,
    force: Vec<DVec3>,
}

impl NodeScratch {
    /// Sizes the arrays for `n` nodes (contents left to the caller to overwrite).
    fn resize(&mut self, n: usize) {
        self.x.resize(n, DVec3::ZERO);
        self.v.resize(n, DVec3::ZERO);
        self.m.resize(n, 0.0);
        self.held.resize(n, [false; 3]);
        self.force.resize(n, DVec3::ZERO);
    }
}

#[derive(Clone, Debug, Default)]
struct CachedSurface {
    version: u64,
    faces: Vec<Face>,
    /// (node slot, body id) of every node on a contact face, each once, in slot order.
    nodes: Vec<(u32, u16)>,
}

impl PairContact {
    /// Records the pair's first contact (once) and logs it as a `contact_begin` event.
    fn touch(&mut self, clock: &SimClock, point: DVec3, events: &mut EventLog) {
        if self.first_contact.is_some() {
            return;
        }
        self.first_contact = Some((clock.time_s, point));
        let (a, b) = &self.names;
        events.push(
            SimEvent::new(
                clock,
                "contact_begin",
                format!(
                    "bodies '{a}' and '{b}' first touch at ({:.4e}, {:.4e}, {:.4e}) m",
                    point.x, point.y, point.z
                ),
            )
            .body(a.clone())
            .position(point),
        );
    }
}

impl BodyContact {
    /// Body contact with these options and no pairs yet (the stage adds them).
    pub fn new(params: ContactParams) -> Self {
        Self {
            params,
            ..Default::default()
        }
    }

    fn pair(&mut self, a: BodyId, b: BodyId, names: &[String]) -> &mut PairContact {
        let (first, second) = if a.0 <= b.0 { (a, b) } else { (b, a) };
        let i = match self
            .pairs
            .iter()
            .position(|p| p.first == first && p.second == second)
        {
            Some(i) => i,
            None => {
                let name = |b: BodyId| names.get(b.0 as usize).cloned().unwrap_or_default();
                self.pairs.push(PairContact {
                    first,
                    second,
                    names: (name(first), name(second)),
                    ..Default::default()
                });
                self.pairs.len() - 1
            }
        };
        &mut self.pairs[i]
    }
}

/// Penalty stiffness `k = scale * mu / dt^2` of a slave of mass `m_s` on a face of weighted
/// nodal mass `m_f` (see the module docs).
pub fn penalty_stiffness(scale: f64, m_s: f64, m_f: f64, dt: f64) -> f64 {
    if m_s <= 0.0 || m_f <= 0.0 || dt <= 0.0 {
        return 0.0;
    }
    scale * (m_s * m_f / (m_s + m_f)) / (dt * dt)
}

/// Regularised Coulomb friction on the slave: opposite the relative tangential velocity
/// `v_t`, at most `mu_f f_n` and at most what stops the slip in `dt` for the reduced mass.
pub fn friction_force(mu_f: f64, f_n: f64, v_t: DVec3, reduced_mass: f64, dt: f64) -> DVec3 {
    let speed = v_t.length();
    if mu_f <= 0.0 || f_n <= 0.0 || speed == 0.0 || dt <= 0.0 {
        return DVec3::ZERO;
    }
    let magnitude = (mu_f * f_n).min(reduced_mass * speed / dt);
    -magnitude * v_t / speed
}

/// A slave touching a face this step.
#[derive(Clone, Copy, Debug)]
struct Hit {
    face: u32,
    closest: ClosestPoint,
    /// Penetration (m, > 0).
    depth: f64,
}

/// What the search found for one slave.
#[derive(Clone, Copy, Debug)]
enum Found {
    None,
    Contact(Hit),
    PassedThrough { face: u32, depth: f64 },
}

/// Relative difference of squared distances within which two faces' nearest points count
/// as the same point (an edge they share), far above round-off and far below any gap.
const EDGE_TIE: f64 = 1e-9;

/// The deepest acceptable contact of `p` (moved from `p_old` this step) on the faces of
/// bodies other than `own` among `candidates`; `offset` is subtracted from the gap (a
/// particle's half spacing), `max_depth(face)` the deepest accepted penetration.
#[allow(clippy::too_many_arguments)]
fn search(
    p: DVec3,
    p_old: DVec3,
    own: Option<u16>,
    offset: f64,
    candidates: &[u32],
    faces: &[Face],
    bounds: &[(DVec3, f64)],
    x: &[DVec3],
    max_depth: impl Fn(usize) -> f64,
) -> Found {
    // The nearest point of the other bodies' surfaces decides: behind its face means inside.
    // (The deepest of the faces behind which the point lies would not do: a node on a
    // plate's top, beside its side face, is behind the side face's plane.)
    let mut nearest: Option<(f64, u32, ClosestPoint)> = None;
    for &f in candidates {
        let face = &faces[f as usize];
        if Some(face.body) == own {
            continue;
        }
        if let Some((best, ..)) = nearest {
            let (centre, radius) = bounds[f as usize];
            let lower = (p - centre).length() - radius;
            if lower > 0.0 && lower * lower >= best {
                continue;
            }
        }
        let c = closest_on_quad(p, face.nodes.map(|n| x[n as usize]));
        let d2 = (p - c.point).length_squared();
        let closer = match &nearest {
            None => true,
            // At an edge both faces give the same nearest point (to round-off). Beside an
            // acute edge (the prisms' 60-73 deg edges) the point is in front of one face's
            // plane and behind the other's: it is outside the body, and the face it is in
            // front of must decide. Taking the first face met made it a contact as deep as
            // its distance behind the other plane: water beside a prism's edge was pushed
            // into the particle with a penalty force at the first step and inverted it.
            Some((b, _, best)) => {
                d2 < *b * (1.0 - EDGE_TIE)
                    || (d2 <= *b * (1.0 + EDGE_TIE) && c.gap >= 0.0 && best.gap < 0.0)
            }
        };
        if closer {
            nearest = Some((d2, f, c));
        }
    }
    let Some((_, f, mut c)) = nearest else {
        return Found::None;
    };
    // At an edge or a corner (the nearest point on the face's boundary), the normal is the
    // direction from that point: the same for every face there, so a particle rounding the
    // plate's rim is pushed away from the rim, not along whichever face's normal the search
    // met first (which put energy into the jet-on-plate run). Whether the point is outside
    // is the feature's pseudo-normal's to say, not the face's plane: water beside a prism's
    // corner, behind the plane of the top face but outside the body, was taken as 27 um
    // deep and its penalty threw the corner node through the particle (g6_a30_rp0mm).
    if let Some(feature) = BoundaryFeature::of(&c.weights) {
        let d = p - c.point;
        let r = d.length();
        let corners = |g: u32| {
            let ids = faces[g as usize].nodes;
            (ids, ids.map(|n| x[n as usize]))
        };
        if r > 0.0 {
            let pseudo = feature.pseudo_normal(faces[f as usize].nodes, candidates, corners);
            let side = if d.dot(pseudo) > 0.0 { 1.0 } else { -1.0 };
            c.normal = side * d / r;
            c.gap = side * r;
        }
    }
    let depth = offset - c.gap;
    if depth <= 0.0 {
        return Found::None;
    }
    let limit = max_depth(f as usize);
    if depth < limit {
        return Found::Contact(Hit {
            face: f,
            closest: c,
            depth,
        });
    }
    // Too deep for a contact: a pass-through if the step started less deep than the
    // accepted depth (in front of the face, or in contact with it).
    let depth_before = offset - (p_old - c.point).dot(c.normal);
    if depth_before < limit && c.inside {
        Found::PassedThrough { face: f, depth }
    } else {
        Found::None
    }
}

type SurfaceNodes<'w, 's> = Query<
    'w,
    's,
    (
        &'static NodeSlot,
        &'static Position,
        &'static Velocity,
        &'static Constraint,
    ),
    With<FeNode>,
>;

/// Copies the FE bodies' contact faces (positions and velocities at the step's start) into
/// the SPH workspace, where the fluid images itself across them.
pub fn fluid_surface(
    mut sph: ResMut<SphWorkspace>,
    mut contact: ResMut<BodyContact>,
    ws: Res<SolidWorkspace>,
    exterior: Res<ExteriorFaces>,
    nodes: SurfaceNodes,
    bodies: Query<&Body>,
) {
    let mut scratch = std::mem::take(&mut contact.scratch);
    scratch.resize(ws.node_count());
    let NodeScratch { x, v, held, .. } = &mut scratch;
    if let Some((_, pos, vel, constraint)) = dense_columns!(nodes, ws.node_count()) {
        // One table in slot order: the columns are copied in parallel.
        gather(x, |i| pos[i].0);
        gather(v, |i| vel[i].0);
        gather(held, |i| constraint[i].0.map(|d| d == Dof::Velocity(0.0)));
    } else {
        for (slot, pos, vel, constraint) in nodes.iter() {
            let s = slot.0 as usize;
            x[s] = pos.0;
            v[s] = vel.0;
            held[s] = constraint.0.map(|d| d == Dof::Velocity(0.0));
        }
    }
    let solid_body = solid_body_ids(&ws, &bodies);
    let surface = refresh_surface(&mut contact, &exterior, x, held, &solid_body);
    sph.fe_faces.clear();
    sph.fe_faces
        .extend(surface.faces.iter().map(|f| crate::sph::fe_mirror::FeFace {
            nodes: f.nodes,
            body: f.body,
            x: f.nodes.map(|i| x[i as usize]),
            v: f.nodes.map(|i| v[i as usize]),
        }));
    contact.scratch = scratch;
}

/// Body id of each solid (in solid order).
fn solid_body_ids(ws: &SolidWorkspace, bodies: &Query<&Body>) -> Vec<BodyId> {
    ws.bodies
        .iter()
        .map(|sb| {
            bodies
                .iter()
                .find(|b| b.name == sb.name)
                .map_or(BodyId(0), |b| b.id)
        })
        .collect()
}

/// The contact faces of every FE body, tagged with the body id, and their nodes; rebuilt
/// only when erosion has changed the exterior faces. Faces on held planes (symmetry
/// rollers, supports) are left out: their held nodes never leave the plane, so the choice
/// holds until the faces change.
fn refresh_surface<'a>(
    contact: &'a mut BodyContact,
    exterior: &ExteriorFaces,
    x: &[DVec3],
    held: &[[bool; 3]],
    solid_body: &[BodyId],
) -> &'a CachedSurface {
    if contact
        .surface
        .as_ref()
        .is_none_or(|s| s.version != exterior.version)
    {
        let mut faces = Vec::new();
        for (b, list) in exterior.bodies.iter().enumerate() {
            let id = solid_body.get(b).copied().unwrap_or(BodyId(0));
            faces.extend(
                list.iter()
                    .filter(|q| !on_held_plane(q, x, held))
                    .map(|q| Face {
                        nodes: *q,
                        body: id.0,
                    }),
            );
        }
        let mut nodes: Vec<(u32, u16)> = faces
            .iter()
            .flat_map(|f| f.nodes.map(|i| (i, f.body)))
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        contact.surface = Some(CachedSurface {
            version: exterior.version,
            faces,
            nodes,
        });
    }
    contact.surface.as_ref().expect("just built")
}

/// Contact between bodies: penalty contact in the Contact stage after the body forces and
/// before the walls (whose kinematic prediction then includes the contact forces), and, in
/// scenes with SPH fluids and FE solids, the FE faces the fluid meets as mirrors, in the
/// NeighbourGrid stage before the SPH neighbour grid.
pub const METHOD: Method = Method {
    name: "body contact",
    needed: |world| world.contains_resource::<BodyContact>(),
    add_systems: |world, schedule| {
        schedule.add_systems(body_contact.in_set(StagePart::BodyContact));
        let has_particles = world
            .get_resource::<crate::sph::SphWorkspace>()
            .is_some_and(|s| s.particle_count() > 0);
        if has_particles && world.resource::<SolidWorkspace>().element_count() > 0 {
            schedule.add_systems(fluid_surface.in_set(StagePart::FluidSurface));
        }
    },
};

type ContactNodes<'w, 's> = Query<
    'w,
    's,
    (
        &'static NodeSlot,
        &'static Position,
        &'static Velocity,
        &'static Mass,
        &'static Constraint,
        &'static mut Force,
    ),
    With<FeNode>,
>;

type ContactParticles<'w, 's> = Query<
    'w,
    's,
    (
        &'static ParticleSlot,
        &'static Position,
        &'static Velocity,
        &'static Mass,
        &'static mut Acceleration,
    ),
    With<SphParticle>,
>;

/// The Contact-stage system for body-to-body and fluid-to-body contact, as a pipeline:
/// gather the nodes and particles by slot, refresh the contact surface, search every
/// surface node and particle against the faces, apply the penalty and friction forces (and
/// the reactions of the water's images across the faces), report pass-throughs, and scatter
/// the forces back onto the components.
#[allow(clippy::too_many_arguments)]
pub fn body_contact(
    mut contact: ResMut<BodyContact>,
    clock: Res<SimClock>,
    mut ws: ResMut<SolidWorkspace>,
    exterior: Res<ExteriorFaces>,
    sph: Option<Res<SphWorkspace>>,
    mut events: ResMut<EventLog>,
    mut timings: ResMut<StageTimings>,
    mut nodes: ContactNodes,
    mut particles: ContactParticles,
    bodies: Query<&Body>,
) {
    // The penalty's reference step is the first step's, surface or not.
    contact.reference_dt_s.get_or_insert(clock.dt_s);
    let mut names: Vec<(u16, String)> = bodies.iter().map(|b| (b.id.0, b.name.clone())).collect();
    names.sort();
    let names: Vec<String> = names.into_iter().map(|(_, n)| n).collect();
    let solid_body = solid_body_ids(&ws, &bodies);
    for p in contact.pairs.iter_mut() {
        p.force_on_first_n = DVec3::ZERO;
        p.normal_force_n = 0.0;
        p.friction_force_n = 0.0;
        p.contacts = 0;
        p.max_penetration_m = 0.0;
        p.stored_energy_j = 0.0;
    }

    let mut scratch = std::mem::take(&mut contact.scratch);
    gather_nodes(&mut scratch, &ws, &nodes);
    refresh_surface(
        &mut contact,
        &exterior,
        &scratch.x,
        &scratch.held,
        &solid_body,
    );
    let surface = contact.surface.take().unwrap_or_default();
    if surface.faces.is_empty() {
        contact.surface = Some(surface);
        contact.scratch = scratch;
        contact.water_force_n.clear();
        return;
    }
    let particle_data = gather_particles(sph.as_deref(), &particles);
    let (node_found, particle_found) = search_contacts(
        &surface,
        &scratch,
        &particle_data,
        sph.as_deref(),
        clock.dt_s,
        clock.dt_prev_s,
    );

    let mut water_force = std::mem::take(&mut contact.water_force_n);
    water_force.clear();
    if sph.is_some() {
        water_force.resize(scratch.x.len(), DVec3::ZERO);
    }
    let mut particle_acc: Vec<DVec3> = vec![DVec3::ZERO; particle_data.len()];
    let NodeScratch {
        x,
        v,
        m,
        force: node_force,
        ..
    } = &mut scratch;
    node_force.fill(DVec3::ZERO);
    let mut forces = ContactForces {
        node: node_force,
        particle_acc: &mut particle_acc,
        water: &mut water_force,
    };
    let mut report = PairReport {
        clock: &clock,
        events: &mut events,
        names: &names,
    };
    let pass_throughs = apply_contacts(
        &mut contact,
        &mut report,
        &surface,
        (x, v, m),
        &particle_data,
        node_found.iter().chain(&particle_found),
        &mut forces,
    );
    if let Some(s) = sph.as_deref() {
        apply_image_reactions(&mut contact, &mut report, s, &mut forces);
    }
    report_pass_throughs(&mut report, pass_throughs);

    scatter_forces(
        &mut ws,
        &mut nodes,
        node_force,
        &mut particles,
        &particle_data,
        &particle_acc,
    );
    for p in contact.pairs.iter_mut().filter(|p| p.contacts > 0) {
        p.last_contact_s = Some(clock.time_s);
        p.peak_normal_force_n = p.peak_normal_force_n.max(p.normal_force_n);
    }
    timings.counts.contact_points += (surface.nodes.len() + particle_data.len()) as u64;
    contact.surface = Some(surface);
    contact.scratch = scratch;
    contact.water_force_n = water_force;
    timings.counts.contacts += contact.pairs.iter().map(|p| p.contacts as u64).sum::<u64>();
}

/// A particle as contact sees it: slot, position (m), velocity (m/s), mass (kg), body id
/// and lattice spacing (m).
type ContactParticle = (u32, DVec3, DVec3, f64, u16, f64);

/// The node state by slot: positions, velocities, masses and held degrees of freedom. A
/// rigid body's node moves with the whole body: the mass a contact spring meets there is
/// the body's, so the pair's reduced mass is the other side's (the spring then oscillates
/// at omega dt0 = sqrt(scale) on that side alone, as the rule intends).
fn gather_nodes(scratch: &mut NodeScratch, ws: &SolidWorkspace, nodes: &ContactNodes) {
    scratch.resize(ws.node_count());
    if let Some((_, pos, vel, mass, constraint, _)) = dense_columns!(nodes, ws.node_count()) {
        // One table in slot order: the columns are copied in parallel.
        let NodeScratch { x, v, m, held, .. } = scratch;
        (x.as_mut_slice(), pos)
            .into_par_iter()
            .zip(v.as_mut_slice().par_iter_mut().zip(vel))
            .zip(m.as_mut_slice().par_iter_mut().zip(mass))
            .zip(held.as_mut_slice().par_iter_mut().zip(constraint))
            .with_min_len(MIN_ROWS_PER_TASK)
            .for_each(|((((x, p), (v, u)), (m, mass)), (h, c))| {
                *x = p.0;
                *v = u.0;
                *m = mass.0;
                *h = c.0.map(|d| d == Dof::Velocity(0.0));
            });
    } else {
        for (slot, pos, vel, mass, constraint, _) in nodes.iter() {
            let s = slot.0 as usize;
            scratch.x[s] = pos.0;
            scratch.v[s] = vel.0;
            scratch.m[s] = mass.0;
            scratch.held[s] = constraint.0.map(|d| d == Dof::Velocity(0.0));
        }
    }
    for body in &ws.bodies {
        if let Some(k) = body.rigid {
            let m = ws.rigid[k].mass_kg;
            scratch.m[body.nodes.start as usize..body.nodes.end as usize].fill(m);
        }
    }
}

/// The particles in slot order (none without SPH).
fn gather_particles(
    sph: Option<&SphWorkspace>,
    particles: &ContactParticles,
) -> Vec<ContactParticle> {
    let Some(s) = sph else {
        return Vec::new();
    };
    let contact_particle = |slot: &ParticleSlot, pos: &Position, vel: &Velocity, mass: &Mass| {
        let fluid = s.fluid_of_slot(slot.0 as usize);
        (slot.0, pos.0, vel.0, mass.0, fluid.body.0, fluid.spacing_m)
    };
    if let Some((slots, pos, vel, mass, _)) = dense_columns!(particles, s.particle_count()) {
        // One table in slot order: read in parallel, already in slot order.
        return (slots, pos, vel, mass)
            .into_par_iter()
            .with_min_len(MIN_ROWS_PER_TASK)
            .map(|(slot, pos, vel, mass)| contact_particle(slot, pos, vel, mass))
            .collect();
    }
    let mut p: Vec<_> = particles
        .iter()
        .map(|(slot, pos, vel, mass, _)| contact_particle(slot, pos, vel, mass))
        .collect();
    p.sort_unstable_by_key(|q| q.0);
    p
}

/// Searches every surface node and then every particle against the faces (in parallel,
/// each writing its own result): what each one hit, or that it passed through.
fn search_contacts(
    surface: &CachedSurface,
    scratch: &NodeScratch,
    particle_data: &[ContactParticle],
    sph: Option<&SphWorkspace>,
    dt: f64,
    dt_prev: f64,
) -> (Vec<Found>, Vec<Found>) {
    let (faces, surface_nodes) = (&surface.faces, &surface.nodes);
    let (x, v) = (&scratch.x, &scratch.v);
    let face_size: Vec<f64> = faces
        .iter()
        .map(|f| {
            let c = f.nodes.map(|i| x[i as usize]);
            (c[2] - c[0]).length().max((c[3] - c[1]).length())
        })
        .collect();
    let node_depth = |f: usize| 0.5 * face_size[f];
    let max_speed = surface_nodes
        .iter()
        .map(|(i, _)| v[*i as usize].length())
        .chain(particle_data.iter().map(|p| p.2.length()))
        .fold(0.0, f64::max);
    let particle_depth = particle_data.iter().map(|p| p.5).fold(0.0, f64::max);
    // With the fluid imaged across the faces, the penalty only catches particles that get
    // behind a face; without images a particle meets a face at half its spacing.
    let particle_offset = if sph.is_some_and(|s| !s.fe_faces.is_empty()) {
        0.0
    } else {
        0.5
    };
    let reach = 2.0 * max_speed * dt.max(dt_prev);
    let grid = FaceGrid::build(faces, x, |f| node_depth(f).max(particle_depth) + reach);
    let bounds = crate::geometry::surface::bounding_spheres(faces, x);

    let node_found: Vec<Found> = surface_nodes
        .par_iter()
        .with_min_len(256)
        .map(|&(i, body)| {
            let p = x[i as usize];
            let p_old = p - dt_prev * v[i as usize];
            search(
                p,
                p_old,
                Some(body),
                0.0,
                grid.candidates(p),
                faces,
                &bounds,
                x,
                node_depth,
            )
        })
        .collect();
    let particle_found: Vec<Found> = particle_data
        .par_iter()
        .with_min_len(256)
        .map(|&(_, p, vp, _, _, spacing)| {
            let p_old = p - dt_prev * vp;
            search(
                p,
                p_old,
                None,
                particle_offset * spacing,
                grid.candidates(p),
                faces,
                &bounds,
                x,
                |_| spacing,
            )
        })
        .collect();
    (node_found, particle_found)
}

/// Where the contact forces of a step go, by slot: FE nodes (N), particles (m/s^2), and
/// the water's share of the nodes' force (N).
struct ContactForces<'a> {
    node: &'a mut [DVec3],
    particle_acc: &'a mut [DVec3],
    water: &'a mut Vec<DVec3>,
}

/// What the pair bookkeeping needs to name bodies and log first touches.
struct PairReport<'a> {
    clock: &'a SimClock,
    events: &'a mut EventLog,
    names: &'a [String],
}

/// A slave that passed through a face this step: its body, the face's body, where, how deep.
type PassThrough = (BodyId, BodyId, DVec3, f64);

/// The penalty (with viscous damping) and friction force of every contact found, applied in
/// slave order (deterministic for any thread count) to the slave and, by the closest
/// point's weights, to the face's nodes; the pairs' sums. Returns the first pass-through of
/// each pair this step.
fn apply_contacts<'f>(
    contact: &mut BodyContact,
    report: &mut PairReport,
    surface: &CachedSurface,
    (x, v, m): (&[DVec3], &[DVec3], &[f64]),
    particle_data: &[ContactParticle],
    found: impl Iterator<Item = &'f Found>,
    forces: &mut ContactForces,
) -> Vec<PassThrough> {
    let (faces, surface_nodes) = (&surface.faces, &surface.nodes);
    let params = contact.params;
    let dt_avg = 0.5 * (report.clock.dt_s + report.clock.dt_prev_s);
    let dt_ref = contact.reference_dt_s.unwrap_or(report.clock.dt_s);
    let names = report.names;
    let mut pass_throughs = Vec::new();
    let slaves = surface_nodes
        .iter()
        .map(|&(i, body)| {
            (
                Slave::Node(i),
                BodyId(body),
                x[i as usize],
                v[i as usize],
                m[i as usize],
            )
        })
        .chain(
            particle_data
                .iter()
                .enumerate()
                .map(|(k, p)| (Slave::Particle(k), BodyId(p.4), p.1, p.2, p.3)),
        );
    for ((slave, body, p, vs, ms), found) in slaves.zip(found) {
        match *found {
            Found::None => {}
            Found::PassedThrough { face, depth } => {
                let master = BodyId(faces[face as usize].body);
                let pair = contact.pair(body, master, names);
                pair.pass_throughs += 1;
                if pair.pass_throughs == 1 {
                    pass_throughs.push((body, master, p, depth));
                }
            }
            Found::Contact(hit) => {
                let face = &faces[hit.face as usize];
                let w = hit.closest.weights;
                let m_f: f64 = (0..4).map(|c| w[c] * m[face.nodes[c] as usize]).sum();
                let k = penalty_stiffness(params.penalty_scale, ms, m_f, dt_ref);
                let normal = hit.closest.normal;
                let v_face: DVec3 = (0..4).map(|c| w[c] * v[face.nodes[c] as usize]).sum();
                let v_rel = vs - v_face;
                let mu_pair = ms * m_f / (ms + m_f);
                // Normal viscous damping, a fraction of critical for the pair (LS-DYNA's VDC),
                // never pulling the slave back in.
                let damping = 2.0 * params.damping * (k * mu_pair).sqrt();
                let f_n = (k * hit.depth - damping * v_rel.dot(normal)).max(0.0);
                let mut f = f_n * normal;
                let is_node = matches!(slave, Slave::Node(_));
                let mut f_t = DVec3::ZERO;
                if is_node && params.friction > 0.0 {
                    let v_t = v_rel - v_rel.dot(normal) * normal;
                    f_t = friction_force(params.friction, f_n, v_t, mu_pair, dt_avg);
                    f += f_t;
                }
                match slave {
                    Slave::Node(i) => forces.node[i as usize] += f,
                    Slave::Particle(k) => forces.particle_acc[k] += f / ms,
                }
                for (&n, w) in face.nodes.iter().zip(w) {
                    forces.node[n as usize] -= w * f;
                }
                if !is_node {
                    for (&n, w) in face.nodes.iter().zip(w) {
                        forces.water[n as usize] -= w * f;
                    }
                }
                let master = BodyId(face.body);
                let pair = contact.pair(body, master, names);
                pair.force_on_first_n += if body == pair.first { f } else { -f };
                pair.normal_force_n += f_n;
                pair.friction_force_n += f_t.length();
                pair.contacts += 1;
                pair.max_penetration_m = pair.max_penetration_m.max(hit.depth);
                pair.stored_energy_j += 0.5 * k * hit.depth * hit.depth;
                pair.touch(report.clock, hit.closest.point, report.events);
            }
        }
    }
    pass_throughs
}

/// The fluid's images across FE faces push on the faces: the reverse of their force on the
/// fluid, spread on the face nodes with the closest point's weights.
fn apply_image_reactions(
    contact: &mut BodyContact,
    report: &mut PairReport,
    s: &SphWorkspace,
    forces: &mut ContactForces,
) {
    for (g, f) in s.fe_ghosts.iter().zip(&s.fe_ghost_force_n) {
        let Some(face) = s.fe_faces.get(g.face as usize) else {
            continue;
        };
        let on_face = -(g.reaction_map * *f);
        for c in 0..4 {
            forces.node[face.nodes[c] as usize] += g.weights[c] * on_face;
            forces.water[face.nodes[c] as usize] += g.weights[c] * on_face;
        }
        let fluid_body = s.fluid_of_slot(g.source as usize).body;
        let pair = contact.pair(fluid_body, BodyId(face.body), report.names);
        let on_fluid = -on_face;
        pair.force_on_first_n += if fluid_body == pair.first {
            on_fluid
        } else {
            on_face
        };
        pair.normal_force_n += on_face.length();
        pair.contacts += 1;
        let point = (0..4).map(|c| g.weights[c] * face.x[c]).sum::<DVec3>();
        pair.touch(report.clock, point, report.events);
    }
}

/// A warning per pair whose slave passed through a face this step.
fn report_pass_throughs(report: &mut PairReport, pass_throughs: Vec<PassThrough>) {
    let names = report.names;
    for (slave_body, master, p, depth) in pass_throughs {
        let name = |b: BodyId| names.get(b.0 as usize).cloned().unwrap_or_default();
        report.events.push(
            SimEvent::new(
                report.clock,
                "contact_pass_through_warning",
                format!(
                    "a surface point of '{}' passed through the surface of '{}' this step ({:.3e} m deep at ({:.4e}, {:.4e}, {:.4e}) m): \
                     the contact is too soft or the step too long; raise contact.penalty_scale or refine",
                    name(slave_body),
                    name(master),
                    depth,
                    p.x,
                    p.y,
                    p.z
                ),
            )
            .body(name(slave_body))
            .position(p)
            .value(depth),
        );
    }
}

/// Adds the contact forces to the nodes' [`Force`] (and the workspace's contact force) and
/// the particles' accelerations.
fn scatter_forces(
    ws: &mut SolidWorkspace,
    nodes: &mut ContactNodes,
    node_force: &[DVec3],
    particles: &mut ContactParticles,
    particle_data: &[ContactParticle],
    particle_acc: &[DVec3],
) {
    let n = ws.node_count();
    if dense_columns!(nodes, n).is_some() {
        // One table in slot order: every node adds its own force, in parallel.
        let (.., mut force) = nodes.contiguous_iter_mut().unwrap().next().unwrap();
        (&mut force[..], &mut ws.contact_force[..n], node_force)
            .into_par_iter()
            .with_min_len(MIN_ROWS_PER_TASK)
            .for_each(|(force, contact, &f)| {
                if f != DVec3::ZERO {
                    force.0 += f;
                    *contact += f;
                }
            });
    } else {
        for (slot, _, _, _, _, mut force) in nodes.iter_mut() {
            let s = slot.0 as usize;
            let f = node_force[s];
            if f != DVec3::ZERO {
                force.0 += f;
                ws.contact_force[s] += f;
            }
        }
    }
    if dense_columns!(particles, particle_data.len()).is_some() {
        // One table in slot order, and `particle_data` in the same order.
        let (.., mut acc) = particles.contiguous_iter_mut().unwrap().next().unwrap();
        (&mut acc[..], particle_acc)
            .into_par_iter()
            .with_min_len(MIN_ROWS_PER_TASK)
            .for_each(|(acc, &a)| {
                if a != DVec3::ZERO {
                    acc.0 += a;
                }
            });
    } else if !particle_data.is_empty() {
        let index: std::collections::HashMap<u32, usize> = particle_data
            .iter()
            .enumerate()
            .filter(|(k, _)| particle_acc[*k] != DVec3::ZERO)
            .map(|(k, p)| (p.0, k))
            .collect();
        if !index.is_empty() {
            for (slot, _, _, _, mut acc) in particles.iter_mut() {
                if let Some(&k) = index.get(&slot.0) {
                    acc.0 += particle_acc[k];
                }
            }
        }
    }
}

/// Whether the quad lies in a coordinate plane with all four nodes held along its normal.
fn on_held_plane(q: &[u32; 4], x: &[DVec3], held: &[[bool; 3]]) -> bool {
    let c = q.map(|i| x[i as usize]);
    let normal = (c[2] - c[0]).cross(c[3] - c[1]).normalize_or_zero();
    let axis = normal.abs().max_position();
    normal.abs()[axis] > 1.0 - 1e-9 && q.iter().all(|i| held[*i as usize][axis])
}

#[derive(Clone, Copy, Debug)]
enum Slave {
    Node(u32),
    Particle(usize),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn penalty_pair_frequency_is_sqrt_scale_over_dt() {
        let (ms, mf, dt) = (2.0, 3.0, 1e-3);
        let k = penalty_stiffness(1.0, ms, mf, dt);
        let mu = ms * mf / (ms + mf);
        assert!(((k / mu).sqrt() * dt - 1.0).abs() < 1e-12);
    }

    /// A 60 deg wedge (the triangular prism's leading edge, along z at the origin, the body
    /// above it): a point below the edge is outside, in front of one face and behind the
    /// other's plane, and must not be a contact whichever face the search meets first; a
    /// point inside the wedge is.
    #[test]
    fn a_point_beside_an_acute_edge_is_not_a_contact() {
        let s = 1e-4;
        let (c30, s30) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        // The two faces from the edge up along (+-sin 30, cos 30), outward normals
        // (+-cos 30, -sin 30); corners counter-clockwise seen from outside.
        let x = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, s),
            DVec3::new(s * s30, s * c30, s),
            DVec3::new(s * s30, s * c30, 0.0),
            DVec3::new(-s * s30, s * c30, 0.0),
            DVec3::new(-s * s30, s * c30, s),
        ];
        let right = Face {
            nodes: [0, 3, 2, 1],
            body: 1,
        };
        let left = Face {
            nodes: [0, 1, 5, 4],
            body: 1,
        };
        for f in [right, left] {
            let q = f.nodes.map(|n| x[n as usize]);
            let normal = (q[2] - q[0]).cross(q[3] - q[1]);
            assert!(
                normal.dot(DVec3::new(0.0, -1.0, 0.0)) > 0.0,
                "outward normals"
            );
        }
        let bounds = crate::geometry::surface::bounding_spheres(&[right, left], &x);
        let outside = DVec3::new(0.5 * s, -0.3 * s, 0.5 * s);
        let inside = DVec3::new(0.0, 0.2 * s, 0.5 * s);
        for order in [[0u32, 1], [1, 0]] {
            let find =
                |p: DVec3| search(p, p, None, 0.0, &order, &[right, left], &bounds, &x, |_| s);
            assert!(matches!(find(outside), Found::None), "order {order:?}");
            assert!(matches!(find(inside), Found::Contact(_)), "order {order:?}");
        }
    }

    #[test]
    fn friction_opposes_slip_and_never_reverses_it() {
        let v_t = DVec3::new(0.5, 0.0, 0.0);
        let f = friction_force(0.1, 10.0, v_t, 1.0, 1e-3);
        assert!((f - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
        // Slow slip: capped at the force that stops it within the step.
        let slow = friction_force(0.1, 10.0, DVec3::new(1e-4, 0.0, 0.0), 1.0, 1e-3);
        assert!((slow.x + 0.1).abs() < 1e-12);
    }
}
