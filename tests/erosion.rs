//! The failure model's compressive branch and its damage evolution (docs/model.md, "The
//! failure model"; docs/validation.md, "The crack band"): the mesh objectivity of the
//! evolution law, and each reading of the Johnson-Cook formula selectable from a scene.

use bevy_ecs::prelude::*;
use kerf::scene::SceneFile;
use kerf::scene::schema::{Body, Material, Mesh};
use kerf::systems::components::{ElementState, MaterialState, Position};
use kerf::systems::solid::SolidWorkspace;

use crate::common::*;

const BAR: &str = "validation/damage_evolution_bar.ron";

/// The bar's fracture energy G_f (J/m^2) and its section (m^2), from the scene.
fn fracture_energy_and_section(scene: &SceneFile) -> (f64, f64) {
    let Material::JohnsonCook(m) = scene.scene.materials.values().next().unwrap() else {
        panic!("the bar is Johnson-Cook");
    };
    let g_f = m.damage.unwrap().evolution.unwrap().fracture_energy_j_m2;
    let Some(Body::Solid(bar)) = scene.scene.bodies.first() else {
        panic!("the bar is a solid");
    };
    let Mesh::Box { min, max, .. } = &bar.mesh else {
        panic!("the bar is a box");
    };
    (g_f, (max.0 - min.0) * (max.2 - min.2))
}

/// Sum of the plastic work (J) of `elements`, or of every element; deleted ones included (a
/// deleted element keeps its state at deletion).
fn plastic_work_j(world: &mut World, elements: Option<&[Entity]>) -> f64 {
    world
        .query::<(Entity, &ElementState, &MaterialState)>()
        .iter(world)
        .filter(|(e, _, _)| elements.is_none_or(|set| set.contains(e)))
        .map(|(_, s, m)| m.plastic_work_j_m3 * s.initial_volume_m3)
        .sum()
}

/// The elements whose initial centroid lies in the row just below the bar's middle.
fn middle_row(world: &mut World, bar_length_m: f64, element_size_m: f64) -> Vec<Entity> {
    let ws = world.resource::<SolidWorkspace>();
    let rows: Vec<(Entity, [Entity; 8])> = ws
        .connectivity
        .iter()
        .zip(&ws.element_entity)
        .map(|(conn, &e)| (e, conn.map(|n| ws.node_entity[n as usize])))
        .collect();
    rows.into_iter()
        .filter(|(_, nodes)| {
            let y = nodes
                .iter()
                .map(|&n| world.get::<Position>(n).unwrap().0.y)
                .sum::<f64>()
                / 8.0;
            (y - (0.5 * bar_length_m - 0.5 * element_size_m)).abs() < 0.25 * element_size_m
        })
        .map(|(e, _)| e)
        .collect()
}

/// What the bar did at one element size.
struct BarRun {
    /// Plastic work of the band from its initiation to its deletion (J).
    band_j: f64,
    /// Plastic work of the rest of the bar over the same time: the neck beside the band (J).
    beside_j: f64,
    /// G_f times the section (J).
    expected_j: f64,
    /// Elements deleted, and the elements of a row.
    eroded: usize,
    row: usize,
}

/// Stretches the bar at `element_size_m` with its middle row given a head start of 0.05 on
/// the initiation indicator, until that row is deleted.
fn stretch_bar(element_size_m: f64) -> BarRun {
    let size = format!("element_size: {element_size_m:e})");
    let scene = load_scene(BAR, &[("element_size: 0.25e-3)", &size)]);
    let (g_f, section) = fracture_energy_and_section(&scene);
    let length = 2e-3;
    let end = scene.scene.time.end_time;
    let mut sim = unrecorded(scene, 2);
    let band = middle_row(sim.world_mut(), length, element_size_m);
    for &e in &band {
        sim.world_mut()
            .get_mut::<MaterialState>(e)
            .unwrap()
            .damage_initiation = 0.05;
    }
    let mut at_initiation = None;
    loop {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        let clock = sim.clock();
        let world = sim.world_mut();
        let initiated = world
            .query::<&MaterialState>()
            .iter(world)
            .any(|m| m.damage_initiation >= 1.0);
        if initiated && at_initiation.is_none() {
            at_initiation = Some((
                plastic_work_j(world, Some(&band)),
                plastic_work_j(world, None),
            ));
        }
        let band_gone = band
            .iter()
            .all(|&e| world.get::<ElementState>(e).unwrap().eroded);
        if band_gone {
            break;
        }
        assert!(clock.time_s < end, "the band was not deleted by {end} s");
    }
    let world = sim.world_mut();
    let eroded = world
        .query::<&ElementState>()
        .iter(world)
        .filter(|s| s.eroded)
        .count();
    let (band_0, all_0) = at_initiation.expect("initiation");
    let band_j = plastic_work_j(world, Some(&band)) - band_0;
    BarRun {
        band_j,
        beside_j: plastic_work_j(world, None) - all_0 - band_j,
        expected_j: g_f * section,
        eroded,
        row: band.len(),
    }
}

/// The crack band's mesh objectivity: a bar that localises in one row of elements spends
/// G_f times its section in that row after the damage initiates, within 5% (the tolerance
/// of the issue that asked for it), at 0.25, 0.125 and 0.0625 mm elements (one, four and
/// sixteen elements a row), and breaks in that row. A softening law without the length
/// scaling would spend a fixed work per unit volume, so a band's dissipation in proportion
/// to the element size (a factor 4 across these three).
#[test]
fn damage_evolution_spends_the_fracture_energy_in_the_band_at_three_element_sizes() {
    for h in [0.25e-3, 0.125e-3, 0.0625e-3] {
        let r = stretch_bar(h);
        let ratio = r.band_j / r.expected_j;
        describe(h, &r);
        assert_eq!(r.eroded, r.row, "the bar must break in one row");
        assert!((ratio - 1.0).abs() < 0.05, "{h}: ratio {ratio}");
    }
}

/// The whole bar's plastic work after initiation against G_f times its section, within 5%:
/// a MISS (docs/validation.md, "The crack band"). The band's isochoric flow to failure,
/// a strain of about `2 G_f / (sigma_y h)`, narrows it sideways in proportion to `1 / h`, and
/// it drags the rows beside it into plastic flow: they add 0.94, 2.0 and 4.2 times G_f A at
/// 0.25, 0.125 and 0.0625 mm.
#[test]
#[ignore = "a reported miss: the neck beside the band grows as the mesh is refined"]
fn damage_evolution_whole_bar_dissipates_the_fracture_energy() {
    for h in [0.25e-3, 0.125e-3, 0.0625e-3] {
        let r = stretch_bar(h);
        describe(h, &r);
        let ratio = (r.band_j + r.beside_j) / r.expected_j;
        assert!((ratio - 1.0).abs() < 0.05, "{h}: whole bar {ratio}");
    }
}

fn describe(h: f64, r: &BarRun) {
    println!(
        "crack band at {:.4} mm: the band {:.4e} J after initiation ({:.4} G_f A), the rows beside it {:.4e} J ({:.3} G_f A), G_f A {:.4e} J; {} elements deleted, {} a row",
        h * 1e3,
        r.band_j,
        r.band_j / r.expected_j,
        r.beside_j,
        r.beside_j / r.expected_j,
        r.expected_j,
        r.eroded,
        r.row
    );
}
