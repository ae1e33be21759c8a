//! The same scene on 1 and 2 threads gives bit-identical results: parallel loops write only
//! their own slot and every reduction sums in fixed chunks.

use kerf::systems::components::*;

use crate::common::*;

/// A user's marker component, put on some nodes and elements to split their tables.
#[derive(bevy_ecs::component::Component)]
struct Tagged;

/// Gives every third entity with slot component `S` (by slot) the user's [`Tagged`].
fn tag_every_third<S: bevy_ecs::component::Component>(
    world: &mut bevy_ecs::world::World,
    slot: fn(&S) -> u32,
) {
    let tagged: Vec<_> = world
        .query::<(bevy_ecs::entity::Entity, &S)>()
        .iter(world)
        .filter(|(_, s)| slot(s).is_multiple_of(3))
        .map(|(e, _)| e)
        .collect();
    for e in tagged {
        world.entity_mut(e).insert(Tagged);
    }
}

type State = (Vec<(u32, [u64; 6])>, Vec<(u32, [u64; 6])>, u64);

fn state(threads: usize) -> State {
    run_state(threads, false)
}

fn run_state(threads: usize, split_tables: bool) -> State {
    let scene = load_scene(
        "quickstart.ron",
        &[("element_size: 10e-6", "element_size: 15e-6")],
    );
    let mut sim = unrecorded(scene, threads);
    if split_tables {
        // Every third node and element gets a component of the user's: their rows move to
        // other tables, so the stages must gather and scatter by slot.
        let world = sim.world_mut();
        tag_every_third::<NodeSlot>(world, |s| s.0);
        tag_every_third::<ElementSlot>(world, |s| s.0);
    }
    let results = sim.run(|_| {}).unwrap();
    assert_eq!(results.status, "stopped");
    // The spawn layout runs on the component columns; the mirrors fill only when gathering.
    let mirrors = &sim
        .world()
        .resource::<kerf::systems::solid::SolidWorkspace>()
        .mirrors;
    assert_eq!(mirrors.position.is_empty(), !split_tables);
    assert_eq!(mirrors.stress.is_empty(), !split_tables);
    let world = sim.world_mut();
    let mut nodes: Vec<_> = world
        .query::<(&NodeSlot, &Position, &Velocity)>()
        .iter(world)
        .map(|(s, x, v)| {
            (
                s.0,
                [x.0.x, x.0.y, x.0.z, v.0.x, v.0.y, v.0.z].map(f64::to_bits),
            )
        })
        .collect();
    nodes.sort();
    let mut elements: Vec<_> = world
        .query::<(&ElementSlot, &Stress)>()
        .iter(world)
        .map(|(s, st)| {
            let t = st.0;
            (s.0, [t.xx, t.yy, t.zz, t.xy, t.yz, t.zx].map(f64::to_bits))
        })
        .collect();
    elements.sort();
    (nodes, elements, results.total_energy_j.to_bits())
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let one = state(1);
    let two = state(2);
    assert_eq!(one.0.len(), two.0.len());
    assert!(one.0 == two.0, "node states differ between 1 and 2 threads");
    assert!(
        one.1 == two.1,
        "element stresses differ between 1 and 2 threads"
    );
    assert_eq!(one.2, two.2, "total energy differs");
}

#[test]
fn gathering_by_slot_gives_the_same_bits_as_the_column_path() {
    let direct = run_state(2, false);
    let gathered = run_state(2, true);
    assert!(direct.0 == gathered.0, "node states differ");
    assert!(direct.1 == gathered.1, "element stresses differ");
    assert_eq!(direct.2, gathered.2);
}

/// Particle slot, position and velocity bits and the total energy bits after an SPH run.
fn sph_state(threads: usize) -> (Vec<(u32, [u64; 6])>, u64) {
    sph_run_state(threads, false)
}

/// [`sph_state`], with every third particle given a user's component when `split_tables`
/// (their rows move to another table, so the stages go through the slots, not the columns).
fn sph_run_state(threads: usize, split_tables: bool) -> (Vec<(u32, [u64; 6])>, u64) {
    // The tensile block while it clumps (any difference in summation order would grow),
    // 20^3 particles: enough for the pair loops to split over both threads.
    let scene = load_scene(
        "validation/tensile_instability.ron",
        &[
            ("end_time: 0.03", "end_time: 0.011"),
            ("max: (0.012, 0.012, 0.012)", "max: (0.02, 0.02, 0.02)"),
            (
                "(axis: X, min: 0.0, max: 0.012)",
                "(axis: X, min: 0.0, max: 0.02)",
            ),
            (
                "(axis: Y, min: 0.0, max: 0.012)",
                "(axis: Y, min: 0.0, max: 0.02)",
            ),
            (
                "(axis: Z, min: 0.0, max: 0.012)",
                "(axis: Z, min: 0.0, max: 0.02)",
            ),
        ],
    );
    let mut sim = unrecorded(scene, threads);
    if split_tables {
        tag_every_third::<ParticleSlot>(sim.world_mut(), |s| s.0);
    }
    let results = sim.run(|_| {}).unwrap();
    assert_eq!(results.status, "completed", "{}", results.reason);
    (
        particle_bits(sim.world_mut()),
        results.total_energy_j.to_bits(),
    )
}

/// Every particle's slot with its position and velocity bits, in slot order.
fn particle_bits(world: &mut bevy_ecs::world::World) -> Vec<(u32, [u64; 6])> {
    let mut particles: Vec<(u32, [u64; 6])> = world
        .query::<(&ParticleSlot, &Position, &Velocity)>()
        .iter(world)
        .map(|(s, x, v)| {
            (
                s.0,
                [x.0.x, x.0.y, x.0.z, v.0.x, v.0.y, v.0.z].map(f64::to_bits),
            )
        })
        .collect();
    particles.sort_unstable();
    particles
}

#[test]
fn sph_one_and_two_threads_give_identical_bits() {
    let (a, ea) = sph_state(1);
    let (b, eb) = sph_state(2);
    assert_eq!(a.len(), 8000);
    assert!(
        a == b && ea == eb,
        "SPH results differ between 1 and 2 threads"
    );
}

/// The SPH stages read and write the component columns in parallel when the particles are
/// one table in slot order, and go row by row through the slots otherwise: the same
/// particle bits either way. (The energy sums of the leapfrog are grouped by fixed chunks on
/// the columns and sequentially otherwise, so only the particles are compared.)
#[test]
fn sph_columns_and_split_tables_give_identical_particle_bits() {
    let (dense, _) = sph_run_state(2, false);
    let (split, _) = sph_run_state(2, true);
    assert_eq!(dense.len(), 8000);
    assert!(
        dense == split,
        "SPH particles differ between the column and slot paths"
    );
}

/// The steady jet (F7) on 1 and 2 threads while its inlet feeds particles and its outlets
/// take them out (from about 4 us): the same particles in the same slots, bit for bit.
#[test]
fn inlets_and_outlets_give_identical_bits_on_one_and_two_threads() {
    let state = |threads: usize| {
        let scene = load_scene(
            "validation/f7_steady_jet.ron",
            &[("end_time: 60e-6", "end_time: 7e-6")],
        );
        let mut sim = unrecorded(scene, threads);
        let results = sim.run(|_| {}).unwrap();
        assert_eq!(results.status, "completed", "{}", results.reason);
        let ws = sim.world().resource::<kerf::systems::sph::SphWorkspace>();
        let fed: u64 = ws.inflows.iter().map(|i| i.fed).sum();
        let removed: u64 = ws.outlets.iter().map(|o| o.removed).sum();
        let particles = particle_bits(sim.world_mut());
        (particles, fed, removed, results.total_energy_j.to_bits())
    };
    let (a, b) = (state(1), state(2));
    assert!(
        a.1 > 0 && a.2 > 0,
        "fed {} and removed {} particles",
        a.1,
        a.2
    );
    // Slots are dense: 0..n.
    assert!(a.0.iter().enumerate().all(|(i, p)| p.0 == i as u32));
    assert!(a == b, "open-boundary runs differ between 1 and 2 threads");
}

/// Node and particle bits, the total energy's bits and the plate-particle contact count
/// after the coupled AWJ case: jet, particle and plate, with the particle started close to
/// the plate so that the steps cover the FE images of the water, the contact search on its
/// face grid, the dense SPH cell grid and the parallel equation of state and summaries.
fn awj_state(threads: usize, edit: fn(&mut kerf::scene::awj::AwjCase)) -> (Vec<u64>, u64, u64) {
    use kerf::scene::SceneFile;
    let path = scene_path("awj/default.ron");
    let base = SceneFile::load(&path).unwrap();
    let (case, _) = base.awj.clone().unwrap();
    let mut case = case.at_element_size(80e-6);
    case.vertical_distance = 0.05e-3;
    case.time.max_steps = Some(100);
    edit(&mut case);
    let scene = SceneFile::from_awj_case(&path, base.source.clone(), case).unwrap();
    let mut sim = unrecorded(scene, threads);
    let results = sim.run(|_| {}).unwrap();
    assert_eq!(results.status, "stopped", "{}", results.reason);
    // Contacts of the particle on the plate (the pairs with the water count its images).
    let contacts = sim
        .world()
        .resource::<kerf::systems::contact::BodyContact>()
        .pairs
        .iter()
        .filter(|p| p.names == ("workpiece".into(), "abrasive".into()))
        .map(|p| p.peak_normal_force_n.to_bits())
        .sum();
    let bits =
        |x: &Position, v: &Velocity| [x.0.x, x.0.y, x.0.z, v.0.x, v.0.y, v.0.z].map(f64::to_bits);
    let world = sim.world_mut();
    let mut nodes: Vec<(u32, [u64; 6])> = world
        .query::<(&NodeSlot, &Position, &Velocity)>()
        .iter(world)
        .map(|(s, x, v)| (s.0, bits(x, v)))
        .collect();
    let mut particles: Vec<(u32, [u64; 6])> = world
        .query::<(&ParticleSlot, &Position, &Velocity)>()
        .iter(world)
        .map(|(s, x, v)| (s.0, bits(x, v)))
        .collect();
    nodes.sort_unstable();
    particles.sort_unstable();
    let flat = nodes
        .into_iter()
        .chain(particles)
        .flat_map(|(_, a)| a)
        .collect();
    (flat, results.total_energy_j.to_bits(), contacts)
}

/// [`awj_state`] on 1 and 2 threads: the particle has pressed on the plate (its peak
/// contact force, bit for bit), and every bit agrees.
fn awj_same_bits_on_one_and_two_threads(edit: fn(&mut kerf::scene::awj::AwjCase), what: &str) {
    let (a, ea, ca) = awj_state(1, edit);
    let (b, eb, cb) = awj_state(2, edit);
    assert!(ca > 0 && ca == cb, "peak contact force bits {ca} and {cb}");
    assert!(a == b && ea == eb, "{what} differs between 1 and 2 threads");
}

#[test]
fn coupled_awj_case_gives_identical_bits_on_one_and_two_threads() {
    let whole =
        |c: &mut kerf::scene::awj::AwjCase| c.symmetry = kerf::scene::awj::AwjSymmetry::None;
    awj_same_bits_on_one_and_two_threads(whole, "the coupled AWJ case");
}

/// The same with the rigid particle and one symmetry plane (the half model: the particle
/// may turn about the plane's normal), which adds the rigid body's force and torque sums,
/// the cut meshes and the fluid's mirror at the plane.
#[test]
fn rigid_particle_half_model_gives_identical_bits_on_one_and_two_threads() {
    let rigid_half = |c: &mut kerf::scene::awj::AwjCase| {
        c.abrasive.rigid = true;
        c.symmetry = kerf::scene::awj::AwjSymmetry::Half;
    };
    awj_same_bits_on_one_and_two_threads(rigid_half, "the rigid half model");
}

/// The same with a sharp particle, the trapezoidal prism at 30 degrees (half model): the
/// water's images and the contact search at its edges and corners, whose side is read from
/// the pseudo-normals of the faces around them.
#[test]
fn prism_case_gives_identical_bits_on_one_and_two_threads() {
    let prism = |c: &mut kerf::scene::awj::AwjCase| {
        c.abrasive.shape = kerf::scene::awj::Shape::TrapezoidalPrism {
            base_length: 164.3e-6,
            height: 164.3e-6,
            depth: 164.3e-6,
            top_length: None,
        };
        c.impact_angle_deg = 30.0;
    };
    awj_same_bits_on_one_and_two_threads(prism, "the prism case");
}
