//! Building a World from a validated scene: materials, meshes, node and element entities,
//! boundary conditions, walls and the resources the stages share.

use bevy_ecs::prelude::*;
use glam::DVec3;
use kerf_systems::components::*;
use kerf_systems::contact::{RigidWall, Walls};
use kerf_systems::diagnostics::{DiagnosticsConfig, EnergyReport};
use kerf_systems::materials::MaterialTable;
use kerf_systems::resources::*;
use kerf_systems::solid::erosion::ExteriorFaces;
use kerf_systems::solid::hex8::{self, ElementParams};
use kerf_systems::solid::integrate::EnergyLedger;
use kerf_systems::solid::loads::NodalLoads;
use kerf_systems::solid::rigid::{MassProperties, RigidMotion, RigidRotation};
use kerf_systems::solid::{BodyMesh, BodyOptions, ErosionParams, SolidWorkspace, lumped_masses};

use kerf_systems::sph::boundaries::{MirrorPlane, PeriodicAxis};
use kerf_systems::sph::open_boundaries::{FREE, Inflow, particle_bundle};
use kerf_systems::sph::{DensityMethod, FluidBody as FluidInfo, Kernel, SphParams, SphWorkspace};

use super::locate::FieldPath;
use super::locate::Issue;
use super::schema::{self, Body as BodySpec, Dof as DofSpec, Mesh, Region, Scene};
use crate::mesh::{self, HexMesh, MeshQuality};

/// What spawning made of one body (printed by `kerf check`).
#[derive(Clone, Debug)]
pub struct BodyReport {
    /// The body's name.
    pub name: String,
    /// The name of the body's material in the scene.
    pub material: String,
    /// FE nodes.
    pub nodes: usize,
    /// Elements.
    pub elements: usize,
    /// Mass (kg, of the computed part).
    pub mass_kg: f64,
    pub(crate) quality: MeshQuality,
    /// Nodes with a kinematic condition on some axis.
    pub constrained_nodes: usize,
    /// Nodes tied to coarser faces (a nested mesh's hanging nodes).
    pub tied_nodes: usize,
    /// Wave speed of the material at rest (m/s): longitudinal for solids, the sound speed for fluids.
    pub wave_speed_m_s: f64,
    /// For SPH bodies.
    pub fluid: Option<FluidReport>,
}

/// What spawning made of an SPH body.
#[derive(Clone, Debug, PartialEq)]
pub struct FluidReport {
    /// Particles at the start.
    pub particles: usize,
    /// Lattice spacing along its three directions (m).
    pub spacing_m: [f64; 3],
    pub(crate) smoothing_length_m: f64,
    /// Neighbours of an interior particle of the initial lattice.
    pub lattice_neighbours: usize,
    pub(crate) volume_m3: f64,
    /// SPH acoustic time-step limit of the initial state (s).
    pub initial_dt_s: f64,
}

/// Builds the mesh a generator describes (before symmetry cuts), with the symmetry axes
/// and the centre they cut through.
pub fn build_mesh(spec: &Mesh) -> (HexMesh, Vec<(usize, f64)>) {
    match spec {
        Mesh::Box {
            min,
            max,
            element_size,
            refined,
            growth_ratio,
            coarsening,
        } => {
            let (min, max) = (DVec3::from(*min), DVec3::from(*max));
            let mesh = match (coarsening, refined) {
                (schema::Coarsening::Nested { layers }, Some(z)) => mesh::nested_box(
                    min,
                    max,
                    *element_size,
                    (DVec3::from(z.min), DVec3::from(z.max)),
                    z.element_size,
                    *growth_ratio,
                    *layers,
                ),
                _ => mesh::graded_box(
                    min,
                    max,
                    *element_size,
                    refined.map(|z| (DVec3::from(z.min), DVec3::from(z.max), z.element_size)),
                    *growth_ratio,
                ),
            };
            (mesh, Vec::new())
        }
        Mesh::Sphere {
            centre,
            radius,
            element_size,
            core_fraction,
            core_rounding,
            symmetry,
            refine_toward,
            equal_volume,
        } => {
            let c = DVec3::from(*centre);
            let mut m = mesh::sphere(c, *radius, *element_size, *core_fraction, *core_rounding);
            if let Some(g) = refine_toward {
                mesh::grade_toward(&mut m, c, DVec3::from(g.direction), g.ratio);
            }
            if *equal_volume {
                m.scale_to_volume(c, 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3));
            }
            let axes = cut_by_symmetry(&mut m, symmetry, c, *radius);
            (m, axes)
        }
        Mesh::Cylinder {
            centre,
            radius,
            length,
            axis,
            symmetry,
            ..
        } => {
            let c = DVec3::from(*centre);
            let cells = cylinder_cells(spec).expect("a cylinder");
            let mut m = mesh::cylinder(c, *radius, *length, axis.index(), &cells);
            let axes = cut_by_symmetry(&mut m, symmetry, c, radius.min(*length));
            (m, axes)
        }
        Mesh::TrapezoidalPrism {
            centre,
            base_length,
            top_length,
            height,
            depth,
            element_size,
            rotation,
        } => (
            mesh::trapezoidal_prism(
                DVec3::from(*centre),
                *base_length,
                *top_length,
                *height,
                *depth,
                *element_size,
                quat(rotation),
            ),
            Vec::new(),
        ),
        Mesh::TriangularPrism {
            centre,
            side,
            depth,
            element_size,
            rotation,
        } => (
            mesh::triangular_prism(
                DVec3::from(*centre),
                *side,
                *depth,
                *element_size,
                quat(rotation),
            ),
            Vec::new(),
        ),
        Mesh::Icosahedron {
            centre,
            edge,
            element_size,
            rotation,
        } => (
            mesh::icosahedron(DVec3::from(*centre), *edge, *element_size, quat(rotation)),
            Vec::new(),
        ),
    }
}

/// How a `Cylinder` mesh is cut into cells (None for the other generators): the one place
/// the file's fields become the generator's, for spawning, validation and the memory
/// estimate.
pub fn cylinder_cells(spec: &Mesh) -> Option<mesh::CylinderCells> {
    let Mesh::Cylinder {
        element_size,
        core_fraction,
        radial_growth,
        refined,
        growth_ratio,
        ..
    } = spec
    else {
        return None;
    };
    Some(mesh::CylinderCells {
        element_size: *element_size,
        core_fraction: *core_fraction,
        radial_growth: *radial_growth,
        refined: refined.map(|z| (z.from, z.to, z.element_size)),
        growth_ratio: *growth_ratio,
    })
}

/// Keeps the elements on the positive side of the plane through `centre` normal to each of
/// `symmetry`, with the nodes on a cut snapped onto its plane (mesh planes of the generator,
/// met to round-off at `size` 1e-9); returns the planes `(axis, at)`.
fn cut_by_symmetry(
    m: &mut HexMesh,
    symmetry: &[schema::Axis],
    centre: DVec3,
    size: f64,
) -> Vec<(usize, f64)> {
    let axes: Vec<(usize, f64)> = symmetry
        .iter()
        .map(|a| (a.index(), centre[a.index()]))
        .collect();
    if !axes.is_empty() {
        m.retain_elements(|centroid| axes.iter().all(|&(a, c0)| centroid[a] > c0));
        let tol = 1e-9 * size;
        for p in m.nodes.iter_mut() {
            for &(a, c0) in &axes {
                if (p[a] - c0).abs() < tol {
                    p[a] = c0;
                }
            }
        }
    }
    axes
}

fn quat(r: &Option<schema::Rotation>) -> glam::DQuat {
    r.map_or(glam::DQuat::IDENTITY, |r| r.quat())
}

/// The planes (centroid, unit outward normal) of a mesh's exterior faces.
pub fn face_planes(mesh: &HexMesh) -> Vec<(DVec3, DVec3)> {
    mesh.exterior_faces()
        .iter()
        .map(|f| {
            let x = f.map(|n| mesh.nodes[n as usize]);
            let c = 0.25 * (x[0] + x[1] + x[2] + x[3]);
            (c, (x[2] - x[0]).cross(x[3] - x[1]).normalize())
        })
        .collect()
}

/// Signed distance of `p` from a convex hull given by its face planes (negative inside; a
/// lower bound of the true distance outside).
fn convex_distance(planes: &[(DVec3, DVec3)], p: DVec3) -> f64 {
    planes
        .iter()
        .map(|(c, n)| (p - *c).dot(*n))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Indices of the nodes inside `region` (with tolerance `tol`).
fn select(nodes: &[DVec3], region: &Region, tol: f64) -> Vec<usize> {
    nodes
        .iter()
        .enumerate()
        .filter(|(_, p)| match region {
            Region::All => true,
            Region::Box { min, max } => {
                let (mn, mx) = (DVec3::from(*min), DVec3::from(*max));
                p.cmpge(mn - tol).all() && p.cmple(mx + tol).all()
            }
        })
        .map(|(i, _)| i)
        .collect()
}

fn to_dof(d: DofSpec) -> Dof {
    match d {
        DofSpec::Free => Dof::Free,
        DofSpec::Fixed => Dof::Velocity(0.0),
        DofSpec::Velocity(v) => Dof::Velocity(v),
        DofSpec::StrainRate(r) => Dof::StrainRate(r),
    }
}

/// Spawns the scene into `world` and inserts the shared resources. Returns per-body
/// reports, or issues (with field paths) found only now, such as a boundary-condition
/// region that selects no nodes.
pub fn spawn_scene(world: &mut World, scene: &Scene) -> Result<Vec<BodyReport>, Vec<Issue>> {
    let mut issues = Vec::new();

    // Materials, in the (sorted) order of the scene's map.
    let mut materials = MaterialTable::default();
    for (name, m) in &scene.materials {
        if let Some(model) = m.solid_model() {
            materials.push(name.clone(), model);
        }
    }

    let mut ws = SolidWorkspace::default();
    let mut sph = SphWorkspace {
        params: sph_params(&scene.sph),
        fluid_of_body: vec![None; scene.bodies.len()],
        ..Default::default()
    };
    let mut nodal_loads = NodalLoads::default();
    let mut reports = Vec::new();
    for (b, spec) in scene.bodies.iter().enumerate() {
        let body = match spec {
            BodySpec::Solid(body) => body,
            BodySpec::Fluid(fluid) => {
                if let Some(r) = spawn_fluid(world, scene, b, fluid, &mut sph, &mut issues) {
                    reports.push(r);
                }
                continue;
            }
        };
        if let Some(r) = spawn_solid(
            world,
            scene,
            b,
            body,
            &materials,
            &mut ws,
            &mut nodal_loads,
            &mut issues,
        ) {
            reports.push(r);
        }
    }
    if !issues.is_empty() {
        return Err(issues);
    }

    let walls = spawn_walls(scene, &mut sph);

    if !nodal_loads.entries.is_empty() {
        world.insert_resource(nodal_loads);
    }
    if !sph.fluids.is_empty() {
        fluid_boundaries(scene, &walls, &mut sph);
        world.insert_resource(sph);
    }
    let gravity = DVec3::from(scene.gravity);
    if gravity != DVec3::ZERO {
        world.insert_resource(Gravity(gravity));
    }
    // Body contact where a solid can meet another body.
    let solids = scene
        .bodies
        .iter()
        .filter(|b| matches!(b, schema::Body::Solid(_)))
        .count();
    if solids >= 1 && scene.bodies.len() >= 2 {
        world.insert_resource(kerf_systems::contact::BodyContact::new(
            kerf_systems::contact::ContactParams {
                friction: scene.contact.friction,
                penalty_scale: scene.contact.penalty_scale,
                damping: scene.contact.damping,
            },
        ));
    }
    world.insert_resource(crate::record::whole_model::ModelSymmetry::of(scene));
    world.insert_resource(ExteriorFaces::of(&ws));
    world.insert_resource(materials);
    world.insert_resource(ws);
    if !walls.walls.is_empty() {
        world.insert_resource(walls);
    }
    insert_run_resources(world, scene);
    Ok(reports)
}

/// The scene's walls as rigid walls, and as mirror planes of the fluids they act on.
fn spawn_walls(scene: &Scene, sph: &mut SphWorkspace) -> Walls {
    let mut walls = Walls::default();
    for (i, w) in scene.walls.iter().enumerate() {
        let acts_on_fluid = scene.bodies.iter().any(|b| {
            matches!(b, BodySpec::Fluid(_))
                && (w.bodies.is_empty() || w.bodies.iter().any(|n| n == b.name()))
        });
        if acts_on_fluid {
            sph.boundaries.mirrors.push(MirrorPlane {
                wall: Some(i),
                point: DVec3::from(w.point),
                normal: DVec3::from(w.normal).normalize(),
                no_slip: w.slip == schema::Slip::NoSlip,
                bodies: (!w.bodies.is_empty()).then(|| {
                    w.bodies
                        .iter()
                        .filter_map(|n| scene.bodies.iter().position(|b| b.name() == n))
                        .map(|b| b as u16)
                        .collect()
                }),
            });
        }
        let mut wall = RigidWall::new(
            w.name.clone(),
            DVec3::from(w.point),
            DVec3::from(w.normal),
            w.method,
        );
        if !w.bodies.is_empty() {
            wall.bodies = Some(
                w.bodies
                    .iter()
                    .map(|n| {
                        BodyId(
                            scene
                                .bodies
                                .iter()
                                .position(|b| b.name() == n)
                                .expect("validated") as u16,
                        )
                    })
                    .collect(),
            );
        }
        walls.walls.push(wall);
    }
    walls
}

/// The fluids' periodic axes, wall-pressure bins and outlets, and the wall count.
fn fluid_boundaries(scene: &Scene, walls: &Walls, sph: &mut SphWorkspace) {
    sph.boundaries.periodic = scene
        .periodic
        .iter()
        .map(|p| PeriodicAxis {
            axis: p.axis.index(),
            min: p.min,
            max: p.max,
        })
        .collect();
    sph.wall_pressure = scene
        .output
        .wall_pressure
        .iter()
        .map(|spec| {
            let w = walls
                .walls
                .iter()
                .position(|w| w.name == spec.wall)
                .expect("validated");
            let wall = &walls.walls[w];
            kerf_systems::sph::wall_pressure::WallPressure::new(
                w,
                wall.point,
                wall.normal,
                spec.bin,
            )
        })
        .collect();
    sph.wall_count = walls.walls.len();
    sph.outlets = scene
        .outlets
        .iter()
        .map(|o| kerf_systems::sph::open_boundaries::Outlet {
            name: o.name.clone(),
            point: DVec3::from(o.point),
            normal: DVec3::from(o.normal).normalize(),
            removed: 0,
        })
        .collect();
}

/// The clock, the time-step control, the diagnostics' limits and the bookkeeping every run
/// needs.
fn insert_run_resources(world: &mut World, scene: &Scene) {
    world.insert_resource(SimClock::default());
    world.insert_resource(TimeStepControl {
        safety_factor: scene.time.safety_factor,
        fixed_dt_s: scene.time.fixed_dt,
        allow_unstable: scene.time.allow_unstable_dt,
        end_time_s: Some(scene.time.end_time),
        land_on_s: scene
            .bodies
            .iter()
            .filter_map(|b| match b {
                schema::Body::Solid(s) => s.held_until,
                schema::Body::Fluid(_) => None,
            })
            .collect(),
    });
    world.insert_resource(DiagnosticsConfig {
        energy_error_limit: scene.diagnostics.energy_error_limit,
        hourglass_ratio_limit: scene.diagnostics.hourglass_ratio_limit,
        stop_on_hourglass: scene.diagnostics.stop_on_hourglass,
        ..Default::default()
    });
    world.init_resource::<TimeStepLimits>();
    world.init_resource::<EventLog>();
    world.init_resource::<Failure>();
    world.init_resource::<kerf_systems::counters::StageTimings>();
    world.init_resource::<EnergyLedger>();
    world.init_resource::<EnergyReport>();
}

/// The SPH method choices of a scene.
pub fn sph_params(s: &schema::Sph) -> SphParams {
    SphParams {
        kernel: match s.kernel {
            schema::SphKernel::Quadratic => Kernel::Quadratic,
            schema::SphKernel::CubicSpline => Kernel::CubicSpline,
            schema::SphKernel::WendlandC2 => Kernel::WendlandC2,
        },
        smoothing_ratio: s.smoothing_ratio,
        variable_smoothing: s.variable_smoothing,
        alpha: s.artificial_viscosity.alpha,
        beta: s.artificial_viscosity.beta,
        alpha_min: s.artificial_viscosity.switch.map(|w| w.alpha_min),
        alpha_decay: s
            .artificial_viscosity
            .switch
            .map_or(SphParams::default().alpha_decay, |w| w.decay),
        density_diffusion: s.density_diffusion.unwrap_or(0.0),
        xsph: s.xsph.unwrap_or(0.0),
        artificial_stress: s.artificial_stress.unwrap_or(0.0),
        density: match s.density {
            schema::SphDensity::Continuity => DensityMethod::Continuity,
            schema::SphDensity::Summation => DensityMethod::Summation,
        },
        courant: s.courant,
        normalize_gradient: s.normalize_gradient,
        ..Default::default()
    }
}

/// Neighbours of a particle inside a simple cubic lattice of spacing 1 within `2 h`.
pub fn lattice_neighbours(smoothing_ratio: f64) -> usize {
    let r = 2.0 * smoothing_ratio;
    let n = r.ceil() as i64;
    let mut count = 0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let d2 = (i * i + j * j + k * k) as f64;
                if d2 > 0.0 && d2 < r * r {
                    count += 1;
                }
            }
        }
    }
    count
}

/// Cuts `mesh` at the plane `x[axis] = at`, keeping the elements on its positive side;
/// the plane must run along element faces (no element may straddle it by more than `tol`,
/// m). Nodes within `tol` of it are snapped exactly onto it.
pub fn cut_at_plane(mesh: &mut HexMesh, axis: usize, at: f64, tol: f64) -> Result<(), String> {
    let straddling = mesh.elements.iter().position(|conn| {
        let (lo, hi) = conn
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &n| {
                let x = mesh.nodes[n as usize][axis];
                (lo.min(x), hi.max(x))
            });
        lo < at - tol && hi > at + tol
    });
    if let Some(e) = straddling {
        let name = ["x", "y", "z"][axis];
        return Err(format!(
            "element {e} of its mesh straddles the symmetry plane {name} = {at} m: the plane must run along element faces (an even number of cells across a centred zone)"
        ));
    }
    mesh.retain_elements(|c| c[axis] > at);
    for p in mesh.nodes.iter_mut() {
        if (p[axis] - at).abs() <= tol {
            p[axis] = at;
        }
    }
    Ok(())
}

/// How close to a symmetry plane a node of `mesh` counts as on it: a billionth of its
/// longest edge.
pub fn cut_tolerance(mesh: &HexMesh) -> f64 {
    1e-9 * mesh.quality().max_edge_m.max(1e-300)
}

/// The rigid motion of a body spawned from `mesh`: its mass properties, the constraints of
/// its `rigid` spec and of its symmetry planes (translation held along each normal,
/// rotation only about it).
fn rigid_motion(
    mesh: &HexMesh,
    density: f64,
    velocity: DVec3,
    spec: &schema::Rigid,
    symmetry: &[(usize, f64)],
) -> Result<RigidMotion, String> {
    let mut fixed = [false; 3];
    for a in &spec.fixed_translation {
        fixed[a.index()] = true;
    }
    let mut rotation = match spec.rotation {
        schema::RigidRotation::Free => RigidRotation::Free,
        schema::RigidRotation::About(a) => RigidRotation::About(a.index()),
        schema::RigidRotation::Fixed => RigidRotation::Fixed,
    };
    for &(axis, _) in symmetry {
        fixed[axis] = true;
        rotation = match rotation {
            RigidRotation::Free => RigidRotation::About(axis),
            RigidRotation::About(k) if k == axis => rotation,
            _ => RigidRotation::Fixed,
        };
    }
    let omega = DVec3::from(spec.angular_velocity);
    for axis in 0..3 {
        if fixed[axis] && velocity[axis].abs() > 1e-9 * velocity.length() {
            return Err(format!(
                "the velocity along {} is held at 0 (fixed translation or a symmetry plane) but the body starts at {} m/s there",
                ["x", "y", "z"][axis],
                velocity[axis]
            ));
        }
    }
    let allowed = |w: DVec3| match rotation {
        RigidRotation::Free => true,
        RigidRotation::About(k) => (0..3).all(|a| a == k || w[a] == 0.0),
        RigidRotation::Fixed => w == DVec3::ZERO,
    };
    if !allowed(omega) {
        return Err(format!(
            "the initial angular velocity {:?} rad/s turns the body about an axis its rotation constraint ({rotation:?}, symmetry planes included) holds",
            spec.angular_velocity
        ));
    }
    let props = MassProperties::of_mesh(&mesh.nodes, &mesh.elements, density);
    Ok(RigidMotion::new(
        0,
        &mesh.nodes,
        props,
        velocity,
        omega,
        fixed,
        rotation,
    ))
}

/// Spawns one SPH body (scene body `b`): its particles, its body entity, and its entry in
/// the SPH workspace.
/// The lattice filling a fluid body's shape (before its symmetry cuts and clearing).
pub fn fluid_lattice(spec: &schema::FluidBody) -> mesh::ParticleLattice {
    match spec.shape {
        schema::FluidShape::Box { min, max } => {
            mesh::box_lattice(DVec3::from(min), DVec3::from(max), spec.spacing)
        }
        schema::FluidShape::Cylinder {
            base,
            axis,
            diameter,
            length,
            even_rows,
        } => mesh::cylinder_lattice(
            DVec3::from(base),
            DVec3::from(axis),
            diameter,
            length,
            spec.spacing,
            even_rows,
        ),
    }
}

/// The smallest and largest signed distance of `points` from the plane through `point`
/// with `normal` (m; positive on the normal's side).
fn plane_extent(points: &[DVec3], point: schema::Vec3, normal: schema::Vec3) -> (f64, f64) {
    let (pt, n) = (DVec3::from(point), DVec3::from(normal).normalize());
    points
        .iter()
        .map(|p| (*p - pt).dot(n))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        })
}

/// A fluid body's upstream lattice layers along its velocity: the first layer's positions,
/// its coordinate along the flow, the layer pitch and the buffer's layer count.
struct UpstreamLayers {
    layer: Vec<DVec3>,
    start_along_m: f64,
    pitch_m: f64,
    count: u32,
}

fn upstream_layers(positions: &[DVec3], velocity: DVec3, inflow: schema::Inflow) -> UpstreamLayers {
    let u = velocity.normalize();
    let mut along: Vec<f64> = positions.iter().map(|p| p.dot(u)).collect();
    along.sort_by(f64::total_cmp);
    let start = along[0];
    // The pitch: the first gap between layers (the lattice's layers normal to the flow are
    // equally spaced; validation checks that the shape is a prism along the velocity).
    let scale = (along[along.len() - 1] - start)
        .abs()
        .max(f64::MIN_POSITIVE);
    let pitch = along
        .iter()
        .map(|a| a - start)
        .find(|d| *d > 1e-9 * scale)
        .unwrap_or(scale);
    UpstreamLayers {
        layer: positions
            .iter()
            .filter(|p| p.dot(u) < start + 0.5 * pitch)
            .copied()
            .collect(),
        start_along_m: start,
        pitch_m: pitch,
        count: inflow.layers,
    }
}

/// A body's mesh after the symmetry cuts, the planes it was cut at (axis, coordinate) and its
/// quality.
type CutMesh = (HexMesh, Vec<(usize, f64)>, mesh::MeshQuality);

/// A solid body's mesh from its generator, cut by the scene's symmetry planes (the planes
/// it was cut at), with its quality; `None` where no element is left or one is inverted.
fn solid_mesh(
    scene: &Scene,
    body: &schema::SolidBody,
    path: &FieldPath,
    issues: &mut Vec<Issue>,
) -> Option<CutMesh> {
    let root = FieldPath::root();
    let (mut mesh, mut symmetry) = build_mesh(&body.mesh);
    // The scene's symmetry planes cut every solid along element faces.
    let cut_tol = if scene.symmetry.is_empty() {
        0.0
    } else {
        cut_tolerance(&mesh)
    };
    for (i, plane) in scene.symmetry.iter().enumerate() {
        let (a, at) = (plane.axis.index(), plane.at);
        match cut_at_plane(&mut mesh, a, at, cut_tol) {
            Ok(()) => symmetry.push((a, at)),
            Err(message) => issues.push(Issue {
                path: root.field("symmetry").index(i),
                message: format!("body '{}': {message}", body.name),
            }),
        }
    }
    if mesh.elements.is_empty() {
        issues.push(Issue {
            path: path.field("mesh"),
            message: "no element of this body lies on the modelled side of the symmetry planes"
                .into(),
        });
        return None;
    }
    let quality = mesh.quality();
    if quality.min_jacobian_ratio <= 0.0 {
        issues.push(Issue {
            path: path.field("mesh"),
            message: format!(
                "the generated mesh has an inverted element (Jacobian ratio {:.3})",
                quality.min_jacobian_ratio
            ),
        });
        return None;
    }

    Some((mesh, symmetry, quality))
}

/// The box of a body's nodes and the tolerance its regions select nodes with.
struct NodeExtent {
    lo: DVec3,
    hi: DVec3,
    tol: f64,
}

impl NodeExtent {
    fn of(nodes: &[DVec3]) -> Self {
        let (lo, hi) = nodes.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let tol = 1e-6 * (hi - lo).length();
        Self { lo, hi, tol }
    }

    /// The issue of a region (at `path`) that selects no node of the body.
    fn selects_nothing(&self, path: FieldPath, body: &str) -> Issue {
        Issue {
            path,
            message: format!(
                "selects no nodes of body '{body}' (its nodes span {:?} .. {:?} m)",
                self.lo.to_array(),
                self.hi.to_array()
            ),
        }
    }
}

/// Each node's boundary condition: held normal to the symmetry planes (a deformable body),
/// then the scene's conditions, later ones overriding earlier ones.
fn node_constraints(
    scene: &Scene,
    body: &schema::SolidBody,
    mesh: &HexMesh,
    symmetry: &[(usize, f64)],
    size: f64,
    extent: &NodeExtent,
    issues: &mut Vec<Issue>,
) -> Vec<Constraint> {
    let root = FieldPath::root();
    let mut constraints = vec![Constraint::default(); mesh.nodes.len()];
    // A rigid body's symmetry planes constrain its motion instead (below).
    for &(axis, c0) in symmetry.iter().filter(|_| body.rigid.is_none()) {
        for (p, con) in mesh.nodes.iter().zip(constraints.iter_mut()) {
            if (p[axis] - c0).abs() <= 1e-9 * size {
                con.0[axis] = Dof::Velocity(0.0);
            }
        }
    }
    for (i, bc) in scene.boundary_conditions.iter().enumerate() {
        if bc.body != body.name {
            continue;
        }
        let dofs = [to_dof(bc.x), to_dof(bc.y), to_dof(bc.z)];
        let selected = select(&mesh.nodes, &bc.region, extent.tol);
        for &n in &selected {
            for (axis, dof) in constraints[n].0.iter_mut().zip(dofs) {
                if dof != Dof::Free {
                    *axis = dof;
                }
            }
        }
        if selected.is_empty() {
            let path = root.field("boundary_conditions").index(i).field("region");
            issues.push(extent.selects_nothing(path, &body.name));
        }
    }
    constraints
}

/// Each node's share of the scene's loads on this body (N).
fn node_loads(
    scene: &Scene,
    body: &schema::SolidBody,
    mesh: &HexMesh,
    extent: &NodeExtent,
    issues: &mut Vec<Issue>,
) -> Vec<DVec3> {
    let root = FieldPath::root();
    let mut loads = vec![DVec3::ZERO; mesh.nodes.len()];
    for (i, load) in scene.loads.iter().enumerate() {
        if load.body != body.name {
            continue;
        }
        let selected = select(&mesh.nodes, &load.region, extent.tol);
        if selected.is_empty() {
            let path = root.field("loads").index(i).field("region");
            issues.push(extent.selects_nothing(path, &body.name));
            continue;
        }
        let share = DVec3::from(load.force) / selected.len() as f64;
        for n in selected {
            loads[n] += share;
        }
    }

    loads
}

/// A body must start clear of the walls that act on it.
fn check_clear_of_walls(
    scene: &Scene,
    body: &schema::SolidBody,
    mesh: &HexMesh,
    extent: &NodeExtent,
    issues: &mut Vec<Issue>,
) {
    let root = FieldPath::root();
    for (i, w) in scene.walls.iter().enumerate() {
        if !w.bodies.is_empty() && !w.bodies.contains(&body.name) {
            continue;
        }
        let (worst, _) = plane_extent(&mesh.nodes, w.point, w.normal);
        if worst < -extent.tol {
            issues.push(Issue {
                path: root.field("walls").index(i).field("point"),
                message: format!(
                    "body '{}' starts {:.4e} m behind wall '{}'; move the body or the wall",
                    body.name, -worst, w.name
                ),
            });
        }
    }
}

/// One solid body: its mesh (cut by the symmetry planes), boundary conditions and loads,
/// the check that it starts clear of its walls, its rigid motion, and its node and element
/// entities with their workspace slots. `None` (with the issues pushed) where it cannot be
/// built.
#[allow(clippy::too_many_arguments)]
fn spawn_solid(
    world: &mut World,
    scene: &Scene,
    b: usize,
    body: &schema::SolidBody,
    materials: &MaterialTable,
    ws: &mut SolidWorkspace,
    nodal_loads: &mut NodalLoads,
    issues: &mut Vec<Issue>,
) -> Option<BodyReport> {
    let root = FieldPath::root();
    let path = root.field("bodies").index(b);
    let material_id = materials
        .names
        .iter()
        .position(|n| *n == body.material)
        .expect("validated") as u16;
    let material = materials.get(material_id);
    let density = material.reference_density();
    let (mesh, symmetry, quality) = solid_mesh(scene, body, &path, issues)?;
    let size = quality.max_edge_m.max(1e-300);
    let extent = NodeExtent::of(&mesh.nodes);
    let constraints = node_constraints(scene, body, &mesh, &symmetry, size, &extent, issues);
    let loads = node_loads(scene, body, &mesh, &extent, issues);
    check_clear_of_walls(scene, body, &mesh, &extent, issues);

    // Entities.
    let velocity = DVec3::from(body.velocity);
    let motion = match &body.rigid {
        None => None,
        Some(rigid) => {
            match rigid_motion(
                &mesh,
                density * body.mass_scaling,
                velocity,
                rigid,
                &symmetry,
            ) {
                Ok(motion) => Some(motion),
                Err(message) => {
                    issues.push(Issue {
                        path: path.field("rigid"),
                        message,
                    });
                    return None;
                }
            }
        }
    };
    // A spinning rigid body's nodes start at v + w x r.
    let node_velocity = |p: DVec3| match &motion {
        Some(m) => m.velocity_m_s + m.angular_velocity(m.angular_momentum).cross(p - m.centre_m),
        None => velocity,
    };
    let body_mesh = BodyMesh {
        positions: &mesh.nodes,
        connectivity: &mesh.elements,
        ties: &mesh.ties,
    };
    let mut masses: Vec<f64> = lumped_masses(&body_mesh, density)
        .into_iter()
        .map(|m| m * body.mass_scaling)
        .collect();
    kerf_systems::solid::tied::transfer_masses(&mesh.ties, &mut masses);
    let body_id = BodyId(b as u16);
    let body_entity = world.spawn(body_id).id();
    let node_base = ws.node_count() as u32;
    let node_entities: Vec<Entity> = world
        .spawn_batch(
            mesh.nodes
                .iter()
                .zip(&constraints)
                .zip(&masses)
                .enumerate()
                .map(|(i, ((p, c), m))| -> NodeBundle {
                    (
                        FeNode,
                        NodeSlot(node_base + i as u32),
                        body_id,
                        Position(*p),
                        InitialPosition(*p),
                        Velocity(node_velocity(*p)),
                        Mass(*m),
                        Force::default(),
                        *c,
                    )
                }),
        )
        .collect();
    let element_base = ws.element_count() as u32;
    let element_entities: Vec<Entity> = world
        .spawn_batch(
            mesh.elements
                .iter()
                .enumerate()
                .map(|(e, conn)| -> ElementBundle {
                    (
                        Hex8 {
                            nodes: conn.map(|n| node_entities[n as usize]),
                        },
                        ElementSlot(element_base + e as u32),
                        body_id,
                        MaterialId(material_id),
                        Stress::default(),
                        Strain::default(),
                        HourglassForce::default(),
                        {
                            let v0 = hex8::volume(&mesh.corners(e));
                            ElementState {
                                initial_volume_m3: v0,
                                volume_m3: v0,
                                ..Default::default()
                            }
                        },
                        MaterialState::default(),
                    )
                }),
        )
        .collect();
    let params = ElementParams {
        hourglass: body.hourglass,
        bulk_viscosity: body.bulk_viscosity,
    };
    let (nodes, elements) = ws.add_body(
        &body.name,
        body_entity,
        body_mesh,
        &node_entities,
        &element_entities,
        BodyOptions {
            material: material_id,
            density,
            params,
            erosion: ErosionParams {
                damage: body.erosion.damage,
                inverted: body.erosion.inverted,
                min_time_step_s: body.erosion.min_time_step,
                min_jacobian_ratio: body.erosion.min_jacobian_ratio,
            },
            mass_scaling: body.mass_scaling,
        },
    );
    let body_slot = ws.bodies.len() - 1;
    for &(axis, at) in &symmetry {
        ws.mark_symmetry_faces(body_slot, &mesh.nodes, axis, at, 1e-9 * size);
    }
    if let Some(motion) = motion {
        ws.make_rigid(body_slot, motion);
    }
    if let Some(until) = body.held_until {
        ws.hold(body_slot, until, velocity);
    }
    for (i, &e) in node_entities.iter().enumerate() {
        if loads[i] != DVec3::ZERO {
            nodal_loads.entries.push((e, loads[i]));
        }
    }
    let mass: f64 = masses.iter().sum();
    world.entity_mut(body_entity).insert((
        Body {
            id: body_id,
            name: body.name.clone(),
            nodes: nodes.clone(),
            elements,
            particles: 0..0,
        },
        BodySummary {
            mass_kg: mass,
            ..Default::default()
        },
    ));
    let probe = kerf_systems::materials::MaterialInput {
        rate_of_deformation: Default::default(),
        dt: 0.0,
        relative_volume: 1.0,
        relative_volume_old: 1.0,
        density,
        bulk_viscosity_pa: 0.0,
        initial_volume_m3: 1.0,
    };
    Some(BodyReport {
        name: body.name.clone(),
        material: body.material.clone(),
        nodes: mesh.nodes.len(),
        elements: mesh.elements.len(),
        mass_kg: mass,
        quality,
        constrained_nodes: constraints.iter().filter(|c| !c.is_free()).count(),
        tied_nodes: mesh.ties.len(),
        wave_speed_m_s: material
            .moduli(&Default::default(), &probe)
            .wave_speed(density),
        fluid: None,
    })
}

fn spawn_fluid(
    world: &mut World,
    scene: &Scene,
    b: usize,
    spec: &schema::FluidBody,
    sph: &mut SphWorkspace,
    issues: &mut Vec<Issue>,
) -> Option<BodyReport> {
    let path = FieldPath::root().field("bodies").index(b);
    let material = scene.materials[&spec.material]
        .fluid_model()
        .expect("validated: a fluid");
    let lattice = fluid_lattice(spec);
    // Symmetry planes: keep the positive side, mirror in the plane.
    let centre = match spec.shape {
        schema::FluidShape::Box { min, max } => 0.5 * (DVec3::from(min) + DVec3::from(max)),
        schema::FluidShape::Cylinder { base, .. } => DVec3::from(base),
    };
    let mut lattice = lattice;
    for axis in &spec.symmetry {
        let a = axis.index();
        lattice.positions.retain(|p| p[a] > centre[a]);
        lattice.volume_m3 *= 0.5;
        let mut normal = DVec3::ZERO;
        normal[a] = 1.0;
        sph.boundaries.mirrors.push(MirrorPlane {
            wall: None,
            point: centre,
            normal,
            no_slip: false,
            bodies: Some(vec![b as u16]),
        });
    }
    // The scene's symmetry planes: the same cut and mirror for every fluid. Each kept
    // particle keeps the full lattice's share of the volume, so the masses are the full
    // model's whether or not the shape is symmetric about the plane.
    for plane in &scene.symmetry {
        let a = plane.axis.index();
        let before = lattice.positions.len().max(1) as f64;
        lattice.positions.retain(|p| p[a] > plane.at);
        lattice.volume_m3 *= lattice.positions.len() as f64 / before;
        let mut normal = DVec3::ZERO;
        normal[a] = 1.0;
        let mut point = DVec3::ZERO;
        point[a] = plane.at;
        sph.boundaries.mirrors.push(MirrorPlane {
            wall: None,
            point,
            normal,
            no_slip: false,
            bodies: Some(vec![b as u16]),
        });
    }
    if lattice.positions.is_empty() {
        issues.push(Issue {
            path: path.field("shape"),
            message: format!(
                "the shape holds no particles at spacing {:.4e} m; use a smaller spacing",
                spec.spacing
            ),
        });
        return None;
    }
    for (i, w) in scene.walls.iter().enumerate() {
        if !w.bodies.is_empty() && !w.bodies.contains(&spec.name) {
            continue;
        }
        let (worst, _) = plane_extent(&lattice.positions, w.point, w.normal);
        if worst < 0.0 {
            issues.push(Issue {
                path: FieldPath::root().field("walls").index(i).field("point"),
                message: format!(
                    "fluid '{}' has particles {:.4e} m behind wall '{}'; move the body or the wall",
                    spec.name, -worst, w.name
                ),
            });
        }
    }
    for (i, o) in scene.outlets.iter().enumerate() {
        let (_, worst) = plane_extent(&lattice.positions, o.point, o.normal);
        if worst > 0.0 {
            issues.push(Issue {
                path: FieldPath::root().field("outlets").index(i).field("point"),
                message: format!(
                    "fluid '{}' has particles {:.4e} m past outlet '{}' at the start; move the body or the outlet",
                    spec.name, worst, o.name
                ),
            });
        }
    }
    let rho0 = material.density_kg_m3;
    // Masses match the initial uniform pressure's density; the hydrostatic part varies with
    // depth and is carried by the density alone (a weakly compressible column differs from
    // rho0 by under 1%).
    let mass = material.eos.density_at(rho0, spec.pressure) * lattice.volume_m3
        / lattice.positions.len() as f64;
    let spacing = lattice.spacing_m.max_element();
    // The inlet's lattice layer, before the clearing around solids (a layer fed later has
    // the whole cross-section).
    let inflow_layer = spec
        .inflow
        .map(|inflow| upstream_layers(&lattice.positions, DVec3::from(spec.velocity), inflow));
    for name in &spec.clear_around {
        let Some(BodySpec::Solid(solid)) = scene.bodies.iter().find(|b| b.name() == name) else {
            continue;
        };
        let planes = face_planes(&build_mesh(&solid.mesh).0);
        lattice
            .positions
            .retain(|p| convex_distance(&planes, *p) >= 0.5 * spacing);
    }
    let count = lattice.positions.len();
    let h0 = sph.params.smoothing_ratio * spacing;
    let gravity = DVec3::from(scene.gravity);
    // Hydrostatic start: pressure from the depth below the top along -g (the top found
    // once: per particle it made spawning quadratic, 16 s for the 130k-particle dam break).
    let hydrostatic = spec.hydrostatic && gravity != DVec3::ZERO;
    let up = if hydrostatic {
        -gravity.normalize()
    } else {
        DVec3::ZERO
    };
    let top = if hydrostatic {
        lattice
            .positions
            .iter()
            .map(|q| q.dot(up))
            .fold(f64::NEG_INFINITY, f64::max)
            + 0.5 * spacing
    } else {
        0.0
    };
    let depth_of = |p: DVec3| -> f64 {
        if !hydrostatic {
            return 0.0;
        }
        top - p.dot(up)
    };
    let velocity = DVec3::from(spec.velocity);
    let body_id = BodyId(b as u16);
    let body_entity = world.spawn(body_id).id();
    let base = sph.particle_count() as u32;
    let fluid_index = sph.fluids.len() as u16;
    let variable = sph.params.variable_smoothing;
    let density_of = |p: DVec3| {
        let pressure = spec.pressure + rho0 * gravity.length() * depth_of(p);
        if pressure != 0.0 {
            material.eos.density_at(rho0, pressure)
        } else {
            rho0
        }
    };
    let smoothing_of = |rho: f64| {
        if variable {
            kerf_systems::sph::workspace::variable_smoothing_length(h0, rho0, rho)
        } else {
            h0
        }
    };
    let entities: Vec<Entity> = world
        .spawn_batch(lattice.positions.iter().enumerate().map(|(i, p)| {
            let rho = density_of(*p);
            particle_bundle(
                base + i as u32,
                body_id,
                *p,
                velocity,
                mass,
                rho,
                material.pressure(rho),
                smoothing_of(rho),
                sph.params.alpha,
            )
        }))
        .collect();
    let range = base..base + count as u32;
    sph.particle_entity.extend(&entities);
    sph.particle_fluid
        .extend(std::iter::repeat_n(fluid_index, count));
    sph.particle_inflow.resize(base as usize, FREE);
    match inflow_layer {
        Some(layers) => {
            let inflow = sph.inflows.len() as u16;
            let u = velocity.normalize();
            // The buffer's `count` layers lie upstream of the inlet plane, half a pitch past
            // the last one's centre.
            let inlet_along_m = layers.start_along_m + (layers.count as f64 - 0.5) * layers.pitch_m;
            sph.particle_inflow
                .extend(lattice.positions.iter().map(|p| {
                    if p.dot(u) < inlet_along_m {
                        inflow
                    } else {
                        FREE
                    }
                }));
            let rho = density_of(layers.layer[0]);
            sph.inflows.push(Inflow {
                fluid: fluid_index,
                direction: u,
                velocity_m_s: velocity,
                density_kg_m3: rho,
                mass_kg: mass,
                smoothing_length_m: smoothing_of(rho),
                pitch_m: layers.pitch_m,
                layer_along_m: layers.start_along_m,
                start_along_m: layers.start_along_m,
                inlet_along_m,
                layer: layers.layer,
                fed: 0,
            });
        }
        None => sph.particle_inflow.extend(std::iter::repeat_n(FREE, count)),
    }
    sph.fluid_of_body[b] = Some(fluid_index);
    sph.fluids.push(FluidInfo {
        name: spec.name.clone(),
        body: body_id,
        entity: body_entity,
        material,
        spacing_m: spacing,
        h0_m: h0,
        particles: range.clone(),
    });
    let total_mass = mass * count as f64;
    world.entity_mut(body_entity).insert((
        Body {
            id: body_id,
            name: spec.name.clone(),
            nodes: 0..0,
            elements: 0..0,
            particles: range,
        },
        BodySummary {
            mass_kg: total_mass,
            kinetic_energy_j: 0.5 * total_mass * velocity.length_squared(),
            momentum: total_mass * velocity,
            ..Default::default()
        },
        FluidSummary {
            particles: count as u64,
            ..Default::default()
        },
    ));
    Some(BodyReport {
        name: spec.name.clone(),
        material: spec.material.clone(),
        nodes: 0,
        elements: 0,
        mass_kg: total_mass,
        quality: MeshQuality::default(),
        constrained_nodes: 0,
        tied_nodes: 0,
        wave_speed_m_s: material.reference_sound_speed(),
        fluid: Some(FluidReport {
            particles: count,
            spacing_m: lattice.spacing_m.to_array(),
            smoothing_length_m: h0,
            lattice_neighbours: lattice_neighbours(sph.params.smoothing_ratio),
            volume_m3: lattice.volume_m3,
            // Acoustic limit of the initial state: courant h / (c + |v|).
            initial_dt_s: sph.params.courant * h0
                / (material.reference_sound_speed() + velocity.length()),
        }),
    })
}
