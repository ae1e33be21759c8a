//! How much memory a scene needs, known before anything large is allocated: the counts of a
//! scene (nodes, elements, particles, neighbour pairs) from its description alone, the
//! resident bytes they take, and the memory the machine has free. `kerf check` and
//! `kerf run` refuse a scene that would not fit (exit 2, `--ignore-memory` to try anyway),
//! so no scene makes kerf abort on allocation.
//!
//! The bytes per entity come from the sizes of the types involved (components, workspace
//! arrays, the transients of setting up), then three terms measured on this machine
//! (2026-12-16, glibc malloc), against the peak resident memory `kerf run` reports:
//! - 32 MiB for the program itself (the quickstart's 10k-element sphere peaks at 45 MiB);
//! - 260 bytes per element of a scene with contact (the exterior faces, the contact
//!   surfaces and their grids): the whole AWJ plate without water, 533k elements, peaked
//!   at 814 MiB where the type sizes give 654;
//! - 145 bytes per element of the whole mesh for a body cut by symmetry planes (it is
//!   built whole, then cut): the same plate as the half and quarter models peaked at 511
//!   and 312 MiB.
//!
//! Against the measured peaks (test `the_memory_estimate_is_within_15_percent_of_the_peak`
//! and docs/performance.md): within 10% for solids, SPH and the coupled case over their
//! first steps, within 15% over the whole coupled reference run at 20 um.

use glam::DVec3;

use crate::scene::schema::{Body, FluidShape, Mesh, Scene};

/// What a scene is made of, counted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Footprint {
    /// FE nodes.
    pub nodes: usize,
    /// Elements (after symmetry cuts).
    pub elements: usize,
    /// Elements of the whole meshes of the bodies that symmetry planes cut (before the
    /// cut); 0 when nothing is cut.
    pub uncut_elements: usize,
    /// SPH particles at the start.
    pub particles: usize,
    /// Neighbour pairs of the particles on their initial lattice.
    pub pairs: usize,
    /// Whether bodies touch (two or more bodies): contact surfaces are built.
    pub contact: bool,
}

/// The program's own resident memory (bytes), whatever the scene.
const PROGRAM_BYTES: u64 = 32 << 20;
/// Per element of a scene with contact (bytes).
const CONTACT_BYTES_PER_ELEMENT: usize = 260;
/// Per element of the whole mesh of a body cut by symmetry planes (bytes).
const UNCUT_BYTES_PER_ELEMENT: usize = 145;

impl Footprint {
    /// Resident bytes at the peak of a run.
    pub fn resident_bytes(&self) -> u64 {
        let solids = self.nodes * bytes_per_node() + self.elements * bytes_per_element();
        let contact = if self.contact {
            self.elements * CONTACT_BYTES_PER_ELEMENT
        } else {
            0
        };
        let setup = self.uncut_elements * UNCUT_BYTES_PER_ELEMENT;
        (solids + contact + setup + particle_bytes(self.particles, self.pairs)) as u64
            + PROGRAM_BYTES
    }

    /// The counts of `scene` from its description, without building its meshes or
    /// lattices: exact for boxes (their graded axes), close for the other generators
    /// (their cell-count rules), the particles as the shape's volume over the spacing
    /// cubed, halved per symmetry plane.
    pub fn of_scene(scene: &Scene) -> Self {
        let mut f = Footprint {
            contact: scene.bodies.len() > 1,
            ..Default::default()
        };
        let cuts = scene.symmetry.len() as u32;
        for body in &scene.bodies {
            match body {
                Body::Solid(s) => {
                    let (nodes, elements) = mesh_counts(&s.mesh);
                    // Each scene symmetry plane through a body keeps about half of it.
                    let keep = 0.5f64.powi(cuts as i32);
                    f.nodes += (nodes as f64 * keep).ceil() as usize;
                    f.elements += (elements as f64 * keep).ceil() as usize;
                    if cuts > 0 {
                        f.uncut_elements += elements;
                    }
                }
                Body::Fluid(fl) => {
                    let volume = match fl.shape {
                        FluidShape::Box { min, max } => (DVec3::from(max) - DVec3::from(min))
                            .abs()
                            .element_product(),
                        FluidShape::Cylinder {
                            diameter, length, ..
                        } => std::f64::consts::FRAC_PI_4 * diameter * diameter * length,
                    };
                    let keep = 0.5f64.powi(fl.symmetry.len() as i32);
                    let n = (volume / fl.spacing.powi(3) * keep).ceil() as usize;
                    f.particles += n;
                    f.pairs +=
                        n * crate::scene::spawn::lattice_neighbours(scene.sph.smoothing_ratio);
                }
            }
        }
        f
    }
}

/// Nodes and elements a mesh generator makes.
fn mesh_counts(mesh: &Mesh) -> (usize, usize) {
    match mesh {
        Mesh::Box {
            coarsening: crate::scene::schema::Coarsening::Nested { .. },
            refined: Some(_),
            ..
        } => {
            let (m, _) = crate::scene::spawn::build_mesh(mesh);
            (m.nodes.len(), m.elements.len())
        }
        Mesh::Box {
            min,
            max,
            element_size,
            refined,
            growth_ratio,
            ..
        } => {
            let (lo, hi) = (DVec3::from(*min), DVec3::from(*max));
            let cells: Vec<usize> = (0..3)
                .map(|a| {
                    let zone = refined
                        .map(|z| (DVec3::from(z.min)[a], DVec3::from(z.max)[a], z.element_size));
                    crate::mesh::graded_axis(lo[a], hi[a], *element_size, zone, *growth_ratio)
                        .len()
                        .saturating_sub(1)
                })
                .collect();
            (
                cells.iter().map(|n| n + 1).product(),
                cells.iter().product(),
            )
        }
        Mesh::Sphere {
            radius,
            element_size,
            symmetry,
            ..
        } => {
            let keep = 0.5f64.powi(symmetry.len() as i32);
            let elements = (sphere_cells(*radius, *element_size) * keep).ceil() as usize;
            (elements + elements / 8, elements)
        }
        Mesh::Cylinder {
            radius,
            length,
            element_size,
            symmetry,
            ..
        } => {
            let cells = crate::scene::spawn::cylinder_cells(mesh).expect("a cylinder");
            let layers = crate::mesh::graded_axis(
                -0.5 * length,
                0.5 * length,
                *element_size,
                cells.refined,
                cells.growth_ratio,
            )
            .len()
                - 1;
            let keep = 0.5f64.powi(symmetry.len() as i32);
            let nodes = (crate::mesh::section_nodes(*radius, &cells) * (layers + 1)) as f64 * keep;
            let elements = (crate::mesh::section_cells(*radius, &cells) * layers) as f64 * keep;
            (nodes.ceil() as usize, elements.ceil() as usize)
        }
        Mesh::TrapezoidalPrism {
            base_length,
            top_length,
            height,
            depth,
            element_size,
            ..
        } => polyhedron_counts(
            0.5 * (base_length + top_length) * height * depth,
            *element_size,
        ),
        Mesh::TriangularPrism {
            side,
            depth,
            element_size,
            ..
        } => polyhedron_counts(0.25 * 3f64.sqrt() * side * side * depth, *element_size),
        Mesh::Icosahedron {
            edge, element_size, ..
        } => polyhedron_counts(
            5.0 / 12.0 * (3.0 + 5f64.sqrt()) * edge.powi(3),
            *element_size,
        ),
    }
}

/// Cells of the O-grid sphere (validation's size limit uses it too): 7 n^3, n the cells
/// along a quarter of the circumference (the core cube and its six shell blocks).
pub fn sphere_cells(radius: f64, element_size: f64) -> f64 {
    let n = (std::f64::consts::FRAC_PI_2 * radius / element_size).round();
    7.0 * n * n * n
}

/// About one element per `h^3` of volume.
fn polyhedron_counts(volume: f64, h: f64) -> (usize, usize) {
    let elements = (volume / (h * h * h)).ceil() as usize;
    (elements + elements / 4, elements)
}

/// Bytes of one entity's components in bevy's tables: each component's size (what bevy
/// registers for the bundle spawning uses) and its two change ticks, and the entity id.
fn component_bytes<B: bevy_ecs::bundle::Bundle>() -> usize {
    let mut world = bevy_ecs::world::World::new();
    let ids: Vec<_> = world.register_bundle::<B>().explicit_components().to_vec();
    let components = world.components();
    let sizes: usize = ids
        .iter()
        .filter_map(|id| components.get_info(*id))
        .map(|info| info.layout().size())
        .sum();
    sizes
        + ids.len() * 2 * std::mem::size_of::<u32>()
        + std::mem::size_of::<bevy_ecs::entity::Entity>()
}

/// Bytes per node: components (the bundle spawning uses), workspace and set-up arrays.
pub fn bytes_per_node() -> usize {
    use std::mem::size_of;
    let components = component_bytes::<kerf_systems::components::NodeBundle>();
    // Workspace: entity, body, 2 vectors (internal and contact force).
    let workspace = size_of::<bevy_ecs::entity::Entity>() + 2 + 2 * size_of::<DVec3>();
    // Set-up: the generated mesh, the boundary-condition, load and mass arrays, the entity
    // lists and bevy's entity metadata.
    let setup = size_of::<DVec3>() * 2
        + size_of::<kerf_systems::components::Constraint>()
        + size_of::<f64>()
        + size_of::<bevy_ecs::entity::Entity>()
        + 24;
    components + workspace + setup
}

/// Bytes per element: components (the bundle spawning uses), workspace and set-up arrays.
pub fn bytes_per_element() -> usize {
    use std::mem::size_of;
    let components = component_bytes::<kerf_systems::components::ElementBundle>();
    // Workspace: entity, body, connectivity, corner forces, failure, incidence.
    let workspace = size_of::<bevy_ecs::entity::Entity>()
        + 2
        + size_of::<[u32; 8]>()
        + size_of::<[DVec3; 8]>()
        + size_of::<Option<kerf_systems::solid::hex8::ElementFailure>>()
        + 8 * size_of::<(u32, u8)>();
    let setup = size_of::<[u32; 8]>() * 2 + size_of::<bevy_ecs::entity::Entity>() + 24;
    components + workspace + setup
}

/// SPH particles: components, the slot and sorted arrays, neighbour lists and pass
/// outputs, with ghosts as a share of the real particles.
pub fn particle_bytes(particles: usize, pairs: usize) -> usize {
    use kerf_systems::sph::kernel_sums::{DensityOut, ForceOut};
    use std::mem::size_of;
    if particles == 0 {
        return 0;
    }
    let components = component_bytes::<kerf_systems::sph::open_boundaries::ParticleBundle>();
    // Slot arrays (x, v, m, h, rho, alpha, grad scale, fluid, entity, rank, accelerations).
    let slots = 2 * 24 + 5 * 8 + 2 + 8 + 4 + 3 * 24 + 8;
    // Sorted arrays with their ghosts (~20% more on open boxes), grid keys, pass outputs.
    let sorted =
        (2 * 24 + 9 * 8 + 2 + 4 + 2 + 16 + 8 + size_of::<DensityOut>() + size_of::<ForceOut>()) * 6
            / 5;
    // Neighbour lists: u32 per pair, with compression raising the count by ~50%.
    let lists = 4 * pairs * 3 / 2;
    (components + slots + sorted) * particles + lists
}

/// Memory this process may still take (bytes): the smallest of the machine's available
/// memory (`MemAvailable`), what its cgroup's limit leaves (containers, Slurm jobs) and
/// `KERF_MEMORY_LIMIT` (bytes) when set. `None` where none is known (not Linux).
pub fn available_bytes() -> Option<u64> {
    let limit = std::env::var("KERF_MEMORY_LIMIT")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok());
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        let line = s.lines().find(|l| l.starts_with("MemAvailable:"))?;
        line.split_whitespace()
            .nth(1)?
            .parse::<u64>()
            .ok()
            .map(|kib| kib * 1024)
    });
    let read = |p: &str| -> Option<u64> { std::fs::read_to_string(p).ok()?.trim().parse().ok() };
    let cgroup = match (
        read("/sys/fs/cgroup/memory.max"),
        read("/sys/fs/cgroup/memory.current"),
    ) {
        (Some(max), Some(used)) => Some(max.saturating_sub(used)),
        _ => None,
    };
    [meminfo, cgroup, limit].into_iter().flatten().min()
}

/// Whether a scene of `footprint` fits in memory: `Err` with the message when its estimate
/// exceeds what is available.
pub fn check_fits(footprint: &Footprint) -> Result<(), String> {
    let need = footprint.resident_bytes();
    match available_bytes() {
        Some(free) if need > free => Err(format!(
            "this scene needs about {} of memory ({} nodes, {} elements, {} particles) and {} is available; \
             coarsen it, use a symmetry plane, or pass --ignore-memory to try anyway",
            bytes(need),
            footprint.nodes,
            footprint.elements,
            footprint.particles,
            bytes(free)
        )),
        _ => Ok(()),
    }
}

/// A byte count for people: KiB, MiB or GiB.
pub fn bytes(n: u64) -> String {
    let n = n as f64;
    if n >= 1024.0 * 1024.0 * 1024.0 {
        format!("{:.2} GiB", n / (1024.0 * 1024.0 * 1024.0))
    } else if n >= 1024.0 * 1024.0 {
        format!("{:.1} MiB", n / (1024.0 * 1024.0))
    } else {
        format!("{:.1} KiB", n / 1024.0)
    }
}
