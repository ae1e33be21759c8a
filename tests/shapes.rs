//! Particles with sharp edges in the jet: water on the edges and corners of an FE solid
//! (docs/validation.md, "Water on sharp edges").

use bevy_ecs::prelude::*;
use glam::DVec3;
use kerf::scene::SceneFile;
use kerf::study::StudyFile;
use kerf::systems::components::{Body, BodyId, Hex8, Position, SphParticle};
use kerf::systems::solid::hex8::FACES;

use crate::common::*;

/// A case of the study at a resolution scale, stopped after `max_steps`.
fn study_case(id: &str, resolution_scale: f64, max_steps: Option<u64>) -> SceneFile {
    let path = scene_path("awj/study.ron");
    let study = StudyFile::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut case = study
        .cases
        .iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no case {id}"))
        .case
        .clone();
    case.resolution_scale = resolution_scale;
    case.time.max_steps = max_steps;
    SceneFile::from_awj_case(&study.base_path, study.base_source.clone(), case).unwrap()
}

/// Water particles inside the elements of body `name`: a particle is inside a hexahedron
/// when it lies behind the planes of all six faces (each through the face's centroid,
/// normal to its diagonals), an independent check of the contact search's inside test.
fn particles_inside(world: &mut World, name: &str) -> usize {
    let id = world
        .query::<&Body>()
        .iter(world)
        .find(|b| b.name == name)
        .map(|b| b.id)
        .expect("the body");
    let elements: Vec<[Entity; 8]> = world
        .query::<(&Hex8, &BodyId)>()
        .iter(world)
        .filter(|(_, b)| **b == id)
        .map(|(h, _)| h.nodes)
        .collect();
    let mut positions = world.query::<&Position>();
    let hexes: Vec<[DVec3; 8]> = elements
        .iter()
        .map(|nodes| nodes.map(|n| positions.get(world, n).unwrap().0))
        .collect();
    let planes: Vec<Vec<(DVec3, DVec3)>> = hexes
        .iter()
        .map(|x| {
            let centre = x.iter().sum::<DVec3>() / 8.0;
            FACES
                .iter()
                .map(|f| {
                    let c = f.iter().map(|&i| x[i]).sum::<DVec3>() / 4.0;
                    let n = (x[f[2]] - x[f[0]]).cross(x[f[3]] - x[f[1]]);
                    // Outward: away from the element's centre.
                    let n = if n.dot(c - centre) < 0.0 { -n } else { n };
                    (c, n)
                })
                .collect()
        })
        .collect();
    world
        .query_filtered::<&Position, With<SphParticle>>()
        .iter(world)
        .filter(|p| {
            planes
                .iter()
                .any(|faces| faces.iter().all(|(c, n)| (p.0 - *c).dot(*n) < 0.0))
        })
        .count()
}

/// The trapezoidal prism at 30 degrees on the jet's axis (`g6_a30_rp0mm`) at 40 um: it
/// failed at step 754 (an edge element inverted), and at step 232 with the water imaged
/// across the edges alone. Water beside a corner, behind the plane of the top face but
/// outside the body, was taken for a 27 um deep contact. 800 steps run past both.
///
/// Tolerances: the run's own energy check (5%, the scene's default); no particle inside the
/// prism; the water's force on the prism at most five times the sphere's peak in the same
/// jet (under 120 N, docs/study.md), the bound: it peaked at 1.3e4 N.
#[test]
fn a_prism_that_failed_in_the_jet_runs_with_no_water_inside_it() {
    let scene = study_case("g6_a30_rp0mm", 2.0, Some(800));
    let mut sim = unrecorded(scene, 2);
    let r = sim.run(|_| {}).unwrap();
    assert_eq!(r.steps, 800, "{}: {}", r.status, r.reason);
    assert_ne!(r.status, "failed", "{}", r.reason);
    let force = r
        .contacts
        .iter()
        .find(|c| c.first == "abrasive" || c.second == "abrasive")
        .filter(|c| c.first == "jet" || c.second == "jet")
        .map(|c| c.peak_normal_force_n)
        .expect("the water meets the prism");
    let inside = particles_inside(sim.world_mut(), "abrasive");
    println!(
        "g6_a30_rp0mm at 40 um, 800 steps: energy balance within {:.4}% over the run, the water's peak force on the prism {force:.2} N, {inside} particles inside it",
        100.0 * r.max_abs_energy_balance_error
    );
    assert!(r.max_abs_energy_balance_error < 0.05);
    assert_eq!(inside, 0);
    assert!(force < 5.0 * 120.0, "{force} N");
}
