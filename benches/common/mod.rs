//! What the benchmarks share: an unrecorded simulation of a scene, and a benchmark group
//! with kerf's sampling (10 samples, 1 s warm-up: a step of the big cases takes a second).

use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion};
use kerf::scene::SceneFile;
use kerf::{OutputTarget, SimOptions, Simulation};

/// A simulation of `scene` that records nothing, on `threads` threads (`None`: all cores).
pub fn unrecorded(scene: SceneFile, threads: Option<usize>) -> Simulation {
    Simulation::with_options(
        scene,
        SimOptions {
            threads,
            output: OutputTarget::Disabled,
        },
    )
    .unwrap()
}

/// A benchmark group of 10 samples, 1 s of warm-up and `measurement_s` of measurement.
pub fn group<'a>(
    crit: &'a mut Criterion,
    name: &str,
    measurement_s: u64,
) -> BenchmarkGroup<'a, WallTime> {
    let mut group = crit.benchmark_group(name);
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(measurement_s));
    group
}
