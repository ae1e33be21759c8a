//! SPH step (neighbour grid + kernel sums + integrate) at 1e4, 1e5 and 1e6 particles, 1 and 2
//! threads, in pair interactions per second (criterion's "elements/s": for every particle the
//! neighbours within the kernel support, summed, once per step, as DualSPHysics counts them).
//!
//! `cargo bench --bench sph`. The water is that of the jet scenes (linear Us-Up,
//! 1450 m/s), a periodic box (no surface, every particle with the same ~56 neighbours of
//! the default quadratic kernel at h = 1.2 dx) drifting at a few m/s so particles cross cells.
//! Two variants: the whole ECS schedule (`Simulation::step`), and the same hot kernels on the
//! workspace's plain arrays outside the schedule (`sort_and_list`, `density_pass`,
//! `force_pass`): the difference is what the ECS gather/scatter and the per-particle
//! bookkeeping (EOS, summaries, time-step limits, integration) cost.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use kerf::Simulation;
use kerf::scene::SceneFile;
use kerf::systems::sph::SphWorkspace;
use kerf::systems::sph::kernel_sums::{density_pass, force_pass};

mod common;

const DX: f64 = 20e-6;

/// The jet water of the shipped F5 scene: the benchmark uses the scene's numbers.
fn water() -> String {
    let path = format!(
        "{}/scenes/validation/f5_jet_on_plate.ron",
        env!("CARGO_MANIFEST_DIR")
    );
    let scene = SceneFile::load(&path).unwrap().scene;
    ron::to_string(&scene.materials["water"]).unwrap()
}

/// A periodic box of `cells^3` particles.
fn scene(cells: usize) -> SceneFile {
    let l = cells as f64 * DX;
    let source = format!(
        r#"Scene(
    name: "sph_bench",
    materials: {{ "water": {} }},
    bodies: [Fluid(name: "box", material: "water",
        shape: Box(min: (0.0, 0.0, 0.0), max: ({l}, {l}, {l})), spacing: {DX},
        velocity: (3.0, 2.0, 1.0))],
    periodic: [(axis: X, min: 0.0, max: {l}), (axis: Y, min: 0.0, max: {l}), (axis: Z, min: 0.0, max: {l})],
    time: (end_time: 1.0),
    output: (channels: []),
)"#,
        water()
    );
    SceneFile::parse("sph_bench.ron", source).unwrap()
}

fn simulation(cells: usize, threads: usize) -> Simulation {
    let mut sim = common::unrecorded(scene(cells), Some(threads));
    sim.step().unwrap();
    sim
}

/// The hot kernels of one step on the workspace's arrays, outside the schedule.
fn plain_step(ws: &mut SphWorkspace) {
    ws.sort_and_list();
    let params = ws.pair_params();
    let chains = ws.wall_chains();
    let fluids = ws.fluids.len();
    kerf::systems::with_kernel!(ws.params.kernel, k => density_pass(k, &ws.sorted, &ws.lists, &params, &chains, &mut ws.density_out));
    ws.chunk_forces = kerf::systems::with_kernel!(ws.params.kernel, k => force_pass(k, &ws.sorted, &ws.lists, &params, &chains, fluids, &mut ws.force_out));
}

fn bench(crit: &mut Criterion) {
    let mut group = common::group(crit, "sph_step", 8);
    for (n, cells) in [(10_000usize, 22usize), (100_000, 46), (1_000_000, 100)] {
        for threads in [1usize, 2] {
            let mut sim = simulation(cells, threads);
            let pairs = sim
                .world()
                .resource::<SphWorkspace>()
                .counters
                .pair_interactions;
            eprintln!(
                "sph_step {n}: {} particles, {:.1} neighbours each",
                cells.pow(3),
                pairs as f64 / cells.pow(3) as f64
            );
            group.throughput(Throughput::Elements(pairs));
            group.bench_function(
                BenchmarkId::new(format!("ecs_schedule_{threads}_threads"), n),
                |b| b.iter(|| sim.step().unwrap()),
            );
            let mut ws = sim.world_mut().remove_resource::<SphWorkspace>().unwrap();
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            group.bench_function(
                BenchmarkId::new(format!("plain_kernels_{threads}_threads"), n),
                |b| b.iter(|| pool.install(|| plain_step(&mut ws))),
            );
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
