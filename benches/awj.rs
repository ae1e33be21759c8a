//! The whole default AWJ case (sphere, jet on) at reduced resolution: one step through the
//! schedule, the contact stage alone, and the per-stage split of the step from kerf's own
//! counters (`StageTimings`, the figures `kerf play` summarises).
//!
//! `cargo bench --bench awj`. The case is `scenes/awj/default.ron` at 60 um elements (the
//! spacing follows in the case's ratio, 54 um): `AwjCase::at_element_size`, the code path of
//! `kerf converge`. The steps measured are the first ones: the jet's front on the plate and
//! the particle on its way through the water (contact with the plate comes later).
//! Criterion's "elements/s" is entity-steps per second (FE elements + nodes + particles).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use kerf::Simulation;
use kerf::scene::SceneFile;
use kerf::systems::counters::StageTimings;

mod common;

/// The default case at `element_size_m`, warmed up by a few steps.
fn simulation(element_size_m: f64, threads: usize) -> Simulation {
    let path = format!("{}/scenes/awj/default.ron", env!("CARGO_MANIFEST_DIR"));
    let base = SceneFile::load(&path).unwrap();
    let (case, _) = base.awj.clone().unwrap();
    let mut scene = SceneFile::from_awj_case(
        &path,
        base.source.clone(),
        case.at_element_size(element_size_m),
    )
    .unwrap();
    scene.scene.output.channels = Vec::new();
    let mut sim = common::unrecorded(scene, Some(threads));
    for _ in 0..3 {
        sim.step().unwrap();
    }
    sim
}

fn entities(sim: &Simulation) -> u64 {
    let t = sim.world().resource::<StageTimings>();
    let particles = sim
        .world()
        .get_resource::<kerf::systems::sph::SphWorkspace>()
        .map_or(0, |s| s.counters.particles);
    t.counts.elements_updated + t.counts.points_integrated.max(particles)
}

/// Mean seconds per stage over `steps` steps, and the whole step's.
fn stage_split(sim: &mut Simulation, steps: usize) -> (Vec<f64>, f64) {
    let mut sums = vec![0.0; kerf::systems::SimSet::COUNT];
    let started = std::time::Instant::now();
    for _ in 0..steps {
        sim.step().unwrap();
        let t = sim.world().resource::<StageTimings>();
        for (s, v) in sums.iter_mut().zip(t.seconds) {
            *s += v / steps as f64;
        }
    }
    (sums, started.elapsed().as_secs_f64() / steps as f64)
}

fn bench(crit: &mut Criterion) {
    let mut group = common::group(crit, "awj_default_60um", 10);
    for threads in [1usize, 2] {
        let mut sim = simulation(60e-6, threads);
        let n = entities(&sim);
        let (split, step_s) = stage_split(&mut sim, 10);
        let total: f64 = split.iter().sum();
        eprintln!(
            "awj_default_60um, {threads} thread(s): {n} entities; {:.2} ms a step, {:.1}% in kerf's stages:",
            1e3 * step_s,
            100.0 * total / step_s
        );
        for (stage, t) in kerf::systems::SimSet::ALL.iter().zip(&split) {
            if *t > 0.0 {
                eprintln!(
                    "  {:<16} {:>9.3} ms {:>5.1}%",
                    stage.name(),
                    1e3 * t,
                    100.0 * t / total
                );
            }
        }
        group.throughput(Throughput::Elements(n));
        group.bench_function(BenchmarkId::new("whole_step", threads), |b| {
            b.iter(|| sim.step().unwrap())
        });
        // The contact stage alone, on the state the steps left (it only adds forces).
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let contact = sim
            .world_mut()
            .register_system(kerf::systems::contact::bodies::body_contact);
        group.bench_function(BenchmarkId::new("contact_stage", threads), |b| {
            b.iter(|| pool.install(|| sim.world_mut().run_system(contact).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
