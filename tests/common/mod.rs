//! Helpers shared by the integration tests: locating scenes, running them through the
//! library with a recording in the test's temporary directory, and reading it back.

#![allow(dead_code)]

pub mod vtu;

use std::path::{Path, PathBuf};

use kerf::record::messages::ResultsRecord;
use kerf::record::reader::RunFile;
use kerf::scene::SceneFile;
use kerf::{OutputTarget, SimOptions, Simulation};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn scene_path(relative: &str) -> PathBuf {
    repo().join("scenes").join(relative)
}

/// A fresh output path under the test temporary directory.
pub fn out_path(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("kerf-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.mcap"));
    let _ = std::fs::remove_file(&p);
    p
}

/// Loads a shipped scene, optionally editing its text first: each `(from, to)` must match.
pub fn load_scene(relative: &str, edits: &[(&str, &str)]) -> SceneFile {
    let path = scene_path(relative);
    let mut source = std::fs::read_to_string(&path).unwrap();
    for (from, to) in edits {
        assert!(
            source.contains(from),
            "edit '{from}' does not match {relative}"
        );
        source = source.replacen(from, to, 1);
    }
    SceneFile::parse(&path, source).unwrap_or_else(|e| panic!("{e}"))
}

/// A simulation that records nothing, on `threads` threads.
pub fn unrecorded(scene: SceneFile, threads: usize) -> Simulation {
    Simulation::with_options(
        scene,
        SimOptions {
            threads: Some(threads),
            output: OutputTarget::Disabled,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

pub fn simulation(scene: SceneFile, out: &Path, threads: usize) -> Simulation {
    Simulation::with_options(
        scene,
        SimOptions {
            threads: Some(threads),
            output: OutputTarget::File(out.to_path_buf()),
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Runs a scene to its end and reads the recording back.
pub fn run(scene: SceneFile, name: &str) -> (ResultsRecord, RunFile) {
    let out = out_path(name);
    let mut sim = simulation(scene, &out, 2);
    let results = sim.run(|_| {}).unwrap_or_else(|e| panic!("{e}"));
    let file = RunFile::open(&out).unwrap_or_else(|e| panic!("{e}"));
    (results, file)
}

/// Runs the `kerf` binary in the repository root: (exit code, stdout, stderr).
pub fn kerf(args: &[&str]) -> (Option<i32>, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_kerf"))
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Relative difference `(measured - expected) / expected`.
/// The edit of an AWJ scene's damage line that restores the failure model of version 1 of
/// the study (docs/model.md, "The failure model": reading (a), the failure strain held at
/// 0.2481 in compression down to a triaxiality of -10, no softening), for the tests of
/// what erodes: the default reading erodes nothing under the particle without the jet.
pub const FAILURE_MODEL_V1: (&str, &str) = (
    "evolution: (fracture_energy: 9.0e3)",
    "triaxiality_cutoff: -10.0, failure_strain_floor: 0.2481",
);

pub fn rel(measured: f64, expected: f64) -> f64 {
    (measured - expected) / expected
}

/// Elastic constants (density, E, nu) of the first material of a scene.
pub fn elastic(scene: &SceneFile) -> (f64, f64, f64) {
    match scene.scene.materials.values().next().unwrap() {
        kerf::scene::schema::Material::Elastic(m) => {
            (m.density_kg_m3, m.youngs_modulus_pa, m.poisson_ratio)
        }
        other => panic!("not an elastic material: {other:?}"),
    }
}

/// The solid body spec `i` of a scene.
pub fn solid(scene: &SceneFile, i: usize) -> &kerf::scene::schema::SolidBody {
    match &scene.scene.bodies[i] {
        kerf::scene::schema::Body::Solid(b) => b,
        kerf::scene::schema::Body::Fluid(f) => panic!("body '{}' is a fluid", f.name),
    }
}

/// A planar water sheet as a scene states it (F8): its density (kg/m^3), speed along -y (m/s),
/// width B along x (m) and period along z (m), from the scene's first fluid body (a box) and
/// its first periodic pair.
pub struct PlanarSheet {
    pub density_kg_m3: f64,
    pub speed_m_s: f64,
    pub width_m: f64,
    pub period_m: f64,
}

/// The first fluid body of `scene` and its material's density (kg/m^3).
pub fn first_fluid(scene: &SceneFile) -> (&kerf::scene::schema::FluidBody, f64) {
    use kerf::scene::schema::Material;
    let (fluid, material) = scene
        .scene
        .first_fluid()
        .expect("the scene has a fluid body");
    let Material::Fluid { density, .. } = *material else {
        panic!("fluid '{}' has no fluid material", fluid.name)
    };
    (fluid, density)
}

/// The first fluid body of `scene` read as a planar sheet ([`PlanarSheet`]).
pub fn planar_sheet(scene: &SceneFile) -> PlanarSheet {
    use kerf::scene::schema::FluidShape;
    let (sheet, density) = first_fluid(scene);
    let FluidShape::Box { min, max } = sheet.shape else {
        panic!("the sheet is a box")
    };
    let periodic = scene.scene.periodic.first().expect("the sheet is periodic");
    PlanarSheet {
        density_kg_m3: density,
        speed_m_s: -sheet.velocity.1,
        width_m: max.0 - min.0,
        period_m: periodic.max - periodic.min,
    }
}

/// Pressures of the particles of the first layer (`y < dx`) within `dx` of the y axis, in
/// every particle snapshot with `t0 <= time < t1`: the stagnation zone of a jet along -y on
/// the plane y = 0.
pub fn stagnation_pressures(file: &RunFile, dx: f64, t0: f64, t1: f64) -> Vec<f64> {
    let mut samples = Vec::new();
    for snap in file
        .particle_snapshots
        .iter()
        .filter(|s| s.time_s >= t0 && s.time_s < t1)
    {
        let c = snap.cloud.columns().unwrap();
        let (x, y, z, p) = (
            c.get("x").unwrap(),
            c.get("y").unwrap(),
            c.get("z").unwrap(),
            c.get("pressure").unwrap(),
        );
        for i in 0..x.len() {
            if x[i] * x[i] + z[i] * z[i] < dx * dx && y[i] < dx {
                samples.push(p[i]);
            }
        }
    }
    samples
}
