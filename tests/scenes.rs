//! Scene files: every shipped scene loads and spawns; every malformed or unphysical scene
//! in tests/bad_scenes/ is refused by `kerf check` with exit code 2 and its own message at
//! the right line and field (each file's first line says which).

use std::process::Command;

use crate::common::*;
use kerf::scene::SceneFile;
use kerf::{OutputTarget, SimOptions, Simulation};

fn ron_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            ron_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "ron") {
            out.push(p);
        }
    }
}

#[test]
fn every_shipped_scene_loads_and_spawns() {
    let mut files = Vec::new();
    ron_files(&repo().join("scenes"), &mut files);
    assert!(files.len() >= 7, "{files:?}");
    for f in files {
        // Study files are not scenes: they must expand (each case checked as a scene).
        if kerf::scene::top_level_kind(&std::fs::read_to_string(&f).unwrap()) == "Study" {
            kerf::study::StudyFile::load(&f).unwrap_or_else(|e| panic!("{e}"));
            continue;
        }
        let scene = SceneFile::load(&f).unwrap_or_else(|e| panic!("{e}"));
        let mut sim = Simulation::with_options(
            scene,
            SimOptions {
                threads: Some(1),
                output: OutputTarget::Disabled,
            },
        )
        .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(!sim.body_reports().is_empty());
        // A step limit: the elements' stable step, (fluid-only scenes) the SPH one, or (rigid
        // bodies only) the fixed step the scene must give.
        let fluid_dt = sim
            .body_reports()
            .iter()
            .filter_map(|b| b.fluid.as_ref())
            .map(|f| f.initial_dt_s)
            .fold(f64::INFINITY, f64::min);
        assert!(
            sim.initial_stable_time_step().is_some()
                || (fluid_dt > 0.0 && fluid_dt.is_finite())
                || sim.scene().scene.time.fixed_dt.is_some(),
            "{}",
            f.display()
        );
    }
}

/// A UTF-8 byte-order mark (some editors write one) is not part of the scene: the file
/// loads as it does without one, and errors keep their line and column.
#[test]
fn a_byte_order_mark_is_accepted_and_locations_are_unchanged() {
    let path = repo().join("scenes/quickstart.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let plain = SceneFile::parse("quickstart.ron", text.clone()).unwrap();
    let marked = SceneFile::parse("quickstart.ron", format!("\u{feff}{text}")).unwrap();
    assert_eq!(
        ron::to_string(&plain.scene).unwrap(),
        ron::to_string(&marked.scene).unwrap()
    );
    let bad = std::fs::read_to_string(repo().join("tests/bad_scenes/missing_comma.ron")).unwrap();
    let plain = SceneFile::parse("bad.ron", bad.clone())
        .unwrap_err()
        .to_string();
    let marked = SceneFile::parse("bad.ron", format!("\u{feff}{bad}"))
        .unwrap_err()
        .to_string();
    assert_eq!(plain, marked);
}

#[test]
fn bad_scenes_are_refused_with_their_own_located_message() {
    let mut files = Vec::new();
    ron_files(&repo().join("tests/bad_scenes"), &mut files);
    files.sort();
    assert!(files.len() >= 10);
    let mut messages = std::collections::HashSet::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("// expect: "))
            .unwrap_or_else(|| {
                panic!(
                    "{} lacks its '// expect: LINE FIELD :: TEXT' line",
                    f.display()
                )
            });
        let (location, fragment) = expect.split_once(" :: ").unwrap();
        let (line, field) = location.split_once(' ').unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_kerf"))
            .arg("check")
            .arg(f)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let name = f.display().to_string();
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        let first = stderr.lines().next().unwrap_or("");
        assert!(
            first.contains(&format!("{name}:{line}:")),
            "{name}: expected line {line} in: {first}"
        );
        assert!(
            first.contains(&format!(": {field}: ")),
            "{name}: expected field {field} in: {first}"
        );
        assert!(
            first.contains(fragment),
            "{name}: expected '{fragment}' in: {first}"
        );
        assert!(
            messages.insert(
                first
                    .split_once(": ")
                    .map(|x| x.1)
                    .unwrap_or("")
                    .to_string()
            )
        );
    }
}
