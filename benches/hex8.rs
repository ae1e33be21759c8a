//! Hex8 step (stress update + hourglass + node integration) in element-cycles per second:
//! elastic at 1e4, 1e5 and 1e6 elements on plain arrays and through the ECS schedule, and
//! Johnson-Cook + Mie-Gruneisen + damage at 1e5 and 1e6 elements, elastic and plastic.
//!
//! `cargo bench --bench hex8` (criterion; the "elements/s" throughput is element-cycles
//! per second). The plain-array variant runs the passes the systems run
//! (`SolidWorkspace::element_pass`, `assemble_forces`, `node_pass`) on Vecs outside any
//! World; the ECS variant runs the whole step schedule, so the difference is what the ECS
//! costs: the systems' queries and change ticks, and the bookkeeping systems of a step
//! (force clearing, time-step choice, energy diagnostics).

use bevy_ecs::entity::Entity;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use kerf::mesh;
use kerf::scene::SceneFile;
use kerf::scene::schema::Material;
use kerf::systems::components::*;
use kerf::systems::materials::MaterialTable;
use kerf::systems::solid::hex8::ElementParams;
use kerf::systems::solid::{
    BodyMesh, BodyOptions, ElementColumns, ErosionParams, NodeColumns, SolidWorkspace,
    lumped_masses,
};

mod common;

/// Cells per axis for about `n` elements.
fn cells(n: usize) -> [usize; 3] {
    match n {
        10_000 => [22, 22, 21],
        100_000 => [47, 46, 46],
        1_000_000 => [100, 100, 100],
        _ => unreachable!(),
    }
}

const H: f64 = 1e-3;

/// A material of a shipped scene: the benchmarks use the scenes' numbers, not their own.
fn scene_material(scene: &str, name: &str) -> Material {
    let path = format!("{}/scenes/{scene}", env!("CARGO_MANIFEST_DIR"));
    SceneFile::load(&path).unwrap().scene.materials[name].clone()
}

/// The garnet of the quickstart.
fn garnet() -> Material {
    scene_material("quickstart.ron", "garnet")
}

/// The Al 7075-T6 of the reference model (Johnson-Cook, Mie-Gruneisen, damage).
fn al7075() -> Material {
    scene_material("validation/plastic_bar_impact.ron", "al7075")
}

/// The model as plain slot-indexed arrays of the component types, outside any World.
struct Plain {
    ws: SolidWorkspace,
    materials: MaterialTable,
    position: Vec<Position>,
    velocity: Vec<Velocity>,
    force: Vec<Force>,
    mass: Vec<Mass>,
    constraint: Vec<Constraint>,
    stress: Vec<Stress>,
    strain: Vec<Strain>,
    state: Vec<ElementState>,
    hourglass: Vec<HourglassForce>,
    material: Vec<MaterialState>,
}

fn plain(c: [usize; 3]) -> Plain {
    plain_with(c, &garnet(), 1e3)
}

/// A block of `c` cells of `material`, sheared at `shear_rate` (1/s).
fn plain_with(c: [usize; 3], material: &Material, shear_rate: f64) -> Plain {
    let max = DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * H;
    let m = mesh::graded_box(DVec3::ZERO, max, H, None, 1.2);
    let model = material.solid_model().expect("a solid material");
    let density = model.reference_density();
    let mut materials = MaterialTable::default();
    materials.push("material", model);
    let mut ws = SolidWorkspace::default();
    let body = BodyMesh {
        positions: &m.nodes,
        connectivity: &m.elements,
        ties: &m.ties,
    };
    let mass = lumped_masses(&body, density);
    ws.add_body(
        "block",
        Entity::PLACEHOLDER,
        body,
        &vec![Entity::PLACEHOLDER; m.nodes.len()],
        &vec![Entity::PLACEHOLDER; m.elements.len()],
        BodyOptions {
            material: 0,
            density,
            params: ElementParams::default(),
            erosion: ErosionParams::default(),
            mass_scaling: 1.0,
        },
    );
    let ne = m.elements.len();
    Plain {
        ws,
        materials,
        position: m.nodes.iter().map(|p| Position(*p)).collect(),
        // A shear velocity field, so every element deforms.
        velocity: m
            .nodes
            .iter()
            .map(|x| Velocity(DVec3::new(x.y * shear_rate, 0.0, -x.x * 0.5 * shear_rate)))
            .collect(),
        force: vec![Force::default(); m.nodes.len()],
        mass: mass.into_iter().map(Mass).collect(),
        constraint: vec![Constraint::default(); m.nodes.len()],
        stress: vec![Stress::default(); ne],
        strain: vec![Strain::default(); ne],
        state: (0..ne)
            .map(|e| ElementState {
                initial_volume_m3: kerf::systems::solid::hex8::volume(&m.corners(e)),
                volume_m3: kerf::systems::solid::hex8::volume(&m.corners(e)),
                ..Default::default()
            })
            .collect(),
        hourglass: vec![HourglassForce::default(); ne],
        material: vec![MaterialState::default(); ne],
    }
}

/// One explicit step on plain arrays with the passes the systems run.
fn plain_step(p: &mut Plain, dt: f64) {
    p.force.fill(Force::default());
    p.ws.element_pass(
        &p.materials,
        dt,
        &p.position,
        &p.velocity,
        ElementColumns {
            stress: &mut p.stress,
            strain: &mut p.strain,
            state: &mut p.state,
            hourglass: &mut p.hourglass,
            material: &mut p.material,
        },
    );
    p.ws.assemble_forces(&mut p.force);
    p.ws.node_pass(
        dt,
        dt,
        NodeColumns {
            mass: &p.mass,
            constraint: &p.constraint,
            force: &mut p.force,
            velocity: &mut p.velocity,
            position: &mut p.position,
        },
    );
}

fn scene(c: [usize; 3]) -> SceneFile {
    let material = ron::to_string(&garnet()).unwrap();
    let source = format!(
        r#"Scene(
    name: "bench",
    materials: {{ "garnet": {material} }},
    bodies: [Solid(name: "block", material: "garnet",
        mesh: Box(min: (0.0, 0.0, 0.0), max: ({}, {}, {}), element_size: {H}),
        velocity: (1.0, 0.0, -0.5))],
    time: (end_time: 1.0),
    output: (channels: []),
)"#,
        c[0] as f64 * H,
        c[1] as f64 * H,
        c[2] as f64 * H
    );
    SceneFile::parse("bench.ron", source).unwrap()
}

fn bench(crit: &mut Criterion) {
    let mut group = common::group(crit, "hex8_elastic_step", 6);
    for n in [10_000usize, 100_000, 1_000_000] {
        let c = cells(n);
        let elements = c.iter().product::<usize>();
        group.throughput(Throughput::Elements(elements as u64));
        {
            let mut p = plain(c);
            group.bench_function(BenchmarkId::new("plain_arrays", n), |b| {
                b.iter(|| plain_step(&mut p, 1e-8))
            });
        }
        // The schedule on all cores (2 here) and on one thread: the thread scaling.
        for (name, threads) in [("ecs_schedule", None), ("ecs_schedule_1_thread", Some(1))] {
            let mut sim = common::unrecorded(scene(c), threads);
            sim.step().unwrap();
            group.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter(|| sim.step().unwrap())
            });
        }
    }
    group.finish();
}

/// The Johnson-Cook, Mie-Gruneisen, damage update in its two regimes: elastic (a slow
/// shear that stays below yield) and plastic (a fast shear: every element returns to the
/// flow stress every step), so the cost of the radial return shows.
fn bench_johnson_cook(crit: &mut Criterion) {
    let mut group = common::group(crit, "hex8_johnson_cook_step", 6);
    for n in [100_000usize, 1_000_000] {
        let c = cells(n);
        group.throughput(Throughput::Elements(c.iter().product::<usize>() as u64));
        for (state, rate) in [("elastic", 10.0), ("plastic", 5e4)] {
            let mut p = plain_with(c, &al7075(), rate);
            // The shear is imposed every step (velocities reset to the field), so every
            // element deforms at the same rate throughout.
            let field = p.velocity.clone();
            let driven = |p: &mut Plain| {
                p.velocity.copy_from_slice(&field);
                plain_step(p, 1e-8);
            };
            // Let the plastic block reach the flow stress before measuring.
            for _ in 0..40 {
                driven(&mut p);
            }
            if state == "plastic" {
                assert!(p.material.iter().all(|m| m.plastic_strain_rate > 0.0));
            } else {
                assert!(
                    p.material
                        .iter()
                        .all(|m| m.equivalent_plastic_strain == 0.0)
                );
            }
            group.bench_function(BenchmarkId::new(state, n), |b| b.iter(|| driven(&mut p)));
        }
    }
    group.finish();
}

criterion_group!(benches, bench, bench_johnson_cook);
criterion_main!(benches);
