//! Memory: the estimate `kerf check` prints and `kerf run` compares with the measured peak
//! (within 15% on three kinds of scene), and scenes too big for the memory available
//! refused before anything large is allocated.

use std::process::Command;

use crate::common::*;

/// `kerf run` on `scene` (edited): its "memory: peak ... (estimated ..., +x%)" line's
/// percentage.
fn estimate_error_pct(relative: &str, edits: &[(&str, &str)], name: &str) -> f64 {
    let mut source = std::fs::read_to_string(scene_path(relative)).unwrap();
    for (from, to) in edits {
        assert!(
            source.contains(from),
            "edit '{from}' does not match {relative}"
        );
        source = source.replacen(from, to, 1);
    }
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("kerf-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, source).unwrap();
    let out = out_path(name);
    let (code, stdout, stderr) = kerf(&[
        "run",
        path.to_str().unwrap(),
        "-q",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("memory: peak"))
        .unwrap_or_else(|| panic!("no memory line in\n{stdout}"));
    let pct = line
        .rsplit(", ")
        .next()
        .and_then(|s| s.trim_end_matches("%)").parse::<f64>().ok())
        .unwrap_or_else(|| panic!("cannot read {line}"));
    println!("{relative}: {line}");
    pct
}

/// A shipped scene, its edits, and a name for its files.
type Case<'a> = (&'a str, &'a [(&'a str, &'a str)], &'a str);

/// The estimate against the peak resident memory `kerf run` measures (VmHWM), on a
/// million-element solid (the Johnson-Cook benchmark, 5 steps), a 130k-particle SPH dam
/// break (5 steps) and the coupled AWJ case at 30 um (quarter model, 40 steps). Measured
/// 2026-12-16: -5.2%, -10.5% and -1.9% (peaks vary by some 5% between runs of the same
/// scene). Tolerance 15%: issue 20's target. Not covered: the later steps of a coupled
/// run, whose neighbour lists and contact buffers grow as the water piles up (the reference
/// case at 20 um, 2,482 steps, peaked 27% above its estimate, 467 against 367 MiB:
/// docs/performance.md).
#[test]
fn the_memory_estimate_is_within_15_percent_of_the_peak() {
    let cases: [Case; 3] = [
        (
            "bench/hex8_johnson_cook.ron",
            &[("max_steps: Some(40)", "max_steps: Some(5)")],
            "mem_hex8",
        ),
        (
            "bench/dam_break_3d.ron",
            &[("max_steps: Some(60)", "max_steps: Some(5)")],
            "mem_dam_break",
        ),
        (
            "awj/default.ron",
            &[
                (
                    "    radial_position: 0.0,",
                    "    radial_position: 0.0,\n    resolution_scale: 1.5,\n    time: (max_steps: 40),",
                ),
                (
                    "channels: [Stats, Events, Mesh, Nodes, Elements, Surface, Particles]",
                    "channels: [Stats, Events]",
                ),
            ],
            "mem_awj30",
        ),
    ];
    for (scene, edits, name) in cases {
        let pct = estimate_error_pct(scene, edits, name);
        assert!(pct.abs() <= 15.0, "{scene}: estimate off by {pct}%");
    }
}

/// With 8 GB available (KERF_MEMORY_LIMIT), a box of 4e7 elements (under the element
/// limit; it made `kerf check` allocate 5.4 GB and abort) and the reference AWJ case as the
/// whole model with 100 MB are refused at once, exit 2, the estimate and the file named;
/// `--ignore-memory` lets a small scene through a tight limit.
#[test]
fn a_scene_too_big_for_memory_is_refused_before_anything_is_built() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("kerf-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("memory_big_box.ron");
    std::fs::write(
        &big,
        "Scene(name: \"big\", materials: {\"steel\": Elastic(density: 7850.0, youngs_modulus: 210e9, poisson_ratio: 0.3)},\n\
         bodies: [Solid(name: \"block\", material: \"steel\", mesh: Box(min: (0.0, 0.0, 0.0), max: (0.34, 0.34, 0.34), element_size: 1e-3))],\n\
         time: (end_time: 1e-6))\n",
    )
    .unwrap();
    let run = |args: &[&str], limit: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_kerf"))
            .args(args)
            .env("KERF_MEMORY_LIMIT", limit)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).to_string(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let started = std::time::Instant::now();
    for command in ["check", "run"] {
        let (code, _, err) = run(&[command, big.to_str().unwrap()], "8000000000");
        assert_eq!(code, Some(2), "{command}: {err}");
        assert!(
            err.contains(big.to_str().unwrap())
                && err.contains("needs about")
                && err.contains("39304000 elements"),
            "{command}: {err}"
        );
        assert!(
            !err.contains("panicked") && !err.contains("memory allocation"),
            "{err}"
        );
    }
    assert!(started.elapsed().as_secs_f64() < 10.0, "refused, not built");
    let whole = dir.join("memory_awj_whole.ron");
    std::fs::write(
        &whole,
        std::fs::read_to_string(scene_path("awj/default.ron"))
            .unwrap()
            .replace("symmetry: Auto", "symmetry: None"),
    )
    .unwrap();
    let (code, _, err) = run(&["check", whole.to_str().unwrap()], "100000000");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("needs about"), "{err}");
    let (code, out, err) = run(
        &[
            "check",
            scene_path("quickstart.ron").to_str().unwrap(),
            "--ignore-memory",
        ],
        "1000",
    );
    assert_eq!(code, Some(0), "{out}{err}");
}

/// The estimate prices the bundles spawning uses (`NodeBundle`, `ElementBundle`,
/// `ParticleBundle`): a component added to the entities some other way would go unpriced.
#[test]
fn the_estimate_prices_every_component_the_entities_carry() {
    use bevy_ecs::prelude::*;
    use kerf::systems::components::*;
    use kerf::systems::sph::open_boundaries::ParticleBundle;
    fn bundle_len<B: bevy_ecs::bundle::Bundle>() -> usize {
        World::new()
            .register_bundle::<B>()
            .explicit_components()
            .len()
    }
    fn carried<F: bevy_ecs::query::QueryFilter>(world: &mut World) -> usize {
        let e = world
            .query_filtered::<Entity, F>()
            .iter(world)
            .next()
            .expect("an entity of this kind");
        world.entity(e).archetype().component_count()
    }
    // Solids and water in one scene.
    let mut sim = unrecorded(load_scene("validation/c2_jet_on_fe_plate.ron", &[]), 1);
    let world = sim.world_mut();
    assert_eq!(carried::<With<FeNode>>(world), bundle_len::<NodeBundle>());
    assert_eq!(carried::<With<Hex8>>(world), bundle_len::<ElementBundle>());
    assert_eq!(
        carried::<With<SphParticle>>(world),
        bundle_len::<ParticleBundle>()
    );
}
