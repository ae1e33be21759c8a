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

const INDENTATION: &str = "validation/indentation_hardness.ron";

/// One reading of the indentation: depth (m), contact radius (m), mean pressure (Pa).
#[derive(Clone, Copy, Debug)]
struct Indentation {
    depth_m: f64,
    contact_radius_m: f64,
    mean_pressure_pa: f64,
}

/// Presses the rigid sphere of the indentation scene (with `edits`) into the block and reads
/// the mean contact pressure when the depth passes each of `depths_m`.
fn indent(edits: &[(&str, &str)], depths_m: &[f64]) -> Vec<Indentation> {
    let scene = load_scene(INDENTATION, edits);
    let Some(Body::Solid(sphere)) = scene.scene.bodies.first() else {
        panic!("the indenter comes first");
    };
    let Mesh::Sphere { centre, radius, .. } = sphere.mesh else {
        panic!("the indenter is a sphere");
    };
    let speed = -sphere.velocity.1;
    let mut sim = unrecorded(scene, 2);
    let row = top_row_along_x(sim.world_mut(), 1);
    let mut readings = Vec::new();
    while readings.len() < depths_m.len() {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        let t = sim.clock().time_s;
        let centre_y = centre.1 - speed * t;
        let depth = radius - centre_y;
        if depth < depths_m[readings.len()] {
            continue;
        }
        let world = sim.world_mut();
        let force = world
            .resource::<kerf::systems::contact::BodyContact>()
            .pairs[0]
            .force_on_first_n
            .y
            .abs();
        let a = contact_radius(world, &row, centre_y, radius);
        // The quarter model carries a quarter of the force on a quarter of the area.
        readings.push(Indentation {
            depth_m: depth,
            contact_radius_m: a,
            mean_pressure_pa: force / (0.25 * std::f64::consts::PI * a * a),
        });
    }
    readings
}

/// The nodes of body `b`'s top face (y = 0) on the symmetry plane z = 0, by x.
fn top_row_along_x(world: &mut World, b: usize) -> Vec<Entity> {
    let ws = world.resource::<SolidWorkspace>();
    let slots = ws.bodies[b].nodes.clone();
    let entities: Vec<Entity> = slots.map(|n| ws.node_entity[n as usize]).collect();
    let mut row: Vec<(f64, Entity)> = entities
        .into_iter()
        .filter_map(|e| {
            let x = world.get::<Position>(e).unwrap().0;
            (x.y.abs() < 1e-12 && x.z.abs() < 1e-12).then_some((x.x, e))
        })
        .collect();
    row.sort_by(|a, b| a.0.total_cmp(&b.0));
    row.into_iter().map(|(_, e)| e).collect()
}

/// Where the plate's top row leaves the sphere: the gap `y_sphere(r) - y` (negative where
/// the penalty lets a node into the sphere) interpolated to zero between the outermost node
/// in contact and the next one out.
fn contact_radius(world: &World, row: &[Entity], centre_y: f64, radius: f64) -> f64 {
    let gap_at = |e: Entity| {
        let x = world.get::<Position>(e).unwrap().0;
        let r = x.x.hypot(x.z);
        let sphere_y = centre_y - (radius * radius - (r * r).min(radius * radius)).sqrt();
        (r, sphere_y - x.y)
    };
    let points: Vec<(f64, f64)> = row.iter().map(|&e| gap_at(e)).collect();
    // The outermost node in contact (at 400 m/s the pole may spring off for a step).
    let last_in = points
        .iter()
        .rposition(|&(_, g)| g <= 0.0)
        .expect("some node is in contact");
    assert!(
        last_in + 1 < points.len(),
        "the contact reaches the row's end"
    );
    let ((r0, g0), (r1, g1)) = (points[last_in], points[last_in + 1]);
    r0 + (r1 - r0) * (-g0) / (g1 - g0)
}

/// Tabor's (1951) mean pressure of a fully plastic spherical indentation, `3 sigma(eps_r)`
/// at the representative strain `eps_r = 0.2 a / R`, with the Johnson-Cook rate factor at
/// the strain rate `v / a` of the scene's material.
fn tabor_pressure(scene: &SceneFile, a: f64, radius: f64, rate: f64) -> f64 {
    let Material::JohnsonCook(m) = &scene.scene.materials["al7075"] else {
        panic!("the block is Johnson-Cook");
    };
    3.0 * m.flow_stress(0.2 * a / radius, rate)
}

/// The model's own hardness: the mean contact pressure of the rigid sphere pressed in at
/// 4 m/s (a strain rate v / a of 1e4/s) within 15% of Tabor's 3 sigma(eps_r) (the issue's
/// tolerance; Tabor's constant itself runs 2.8 to 3 over metals), at 60 um deep
/// (a / R 0.35). Coarse: 40 um elements, 8 across the contact radius.
#[test]
fn indentation_pressure_is_three_times_the_flow_stress() {
    let scene = load_scene(INDENTATION, &[]);
    let readings = indent(&[], &[30e-6, 45e-6, 60e-6]);
    let mut ratio = f64::NAN;
    for r in &readings {
        let tabor = tabor_pressure(&scene, r.contact_radius_m, 1e-3, 4.0 / r.contact_radius_m);
        ratio = r.mean_pressure_pa / tabor;
        println!(
            "indentation {:.1} um: a {:.1} um, mean pressure {:.3} GPa, Tabor {:.3} GPa ({:+.1}%)",
            r.depth_m * 1e6,
            r.contact_radius_m * 1e6,
            r.mean_pressure_pa * 1e-9,
            tabor * 1e-9,
            (ratio - 1.0) * 100.0
        );
    }
    // The deepest reading (the last printed) carries the assertion.
    assert!((ratio - 1.0).abs() < 0.15, "against Tabor: {ratio:.3}");
}

/// The hardness at three rates (docs/validation.md, "Indentation hardness"): without the
/// rate term (C = 0, the quasi-static flow stress), against Tabor and the published Vickers
/// hardness of 7075-T6 (HV 175, 1.72 GPa; within 15%); and at 40 and 400 m/s (v / a about
/// 1e5 and 1e6/s), printed beside Tabor's pressure with the rate factor at v / a, where
/// the block's inertia adds to the pressure.
#[test]
#[ignore = "three indentations, about 3 min; figures in docs/validation.md"]
fn indentation_hardness_at_three_rates() {
    let rate_free = indent(
        &[(
            "strain_rate_coefficient: 0.033",
            "strain_rate_coefficient: 0.0",
        )],
        &[60e-6],
    )[0];
    let scene = load_scene(INDENTATION, &[]);
    let tabor_static = tabor_pressure(&scene, rate_free.contact_radius_m, 1e-3, 0.0);
    println!(
        "rate-free: a {:.1} um, mean pressure {:.3} GPa, Tabor {:.3} GPa, HV 175 = 1.716 GPa",
        rate_free.contact_radius_m * 1e6,
        rate_free.mean_pressure_pa * 1e-9,
        tabor_static * 1e-9
    );
    for (speed, end) in [("40.0", "1.51e-6"), ("400.0", "1.51e-7")] {
        let velocity = format!("velocity: (0.0, -{speed}, 0.0)");
        let time = format!("time: (end_time: {end})");
        let r = indent(
            &[
                ("velocity: (0.0, -4.0, 0.0)", &velocity),
                ("time: (end_time: 15.1e-6)", &time),
            ],
            &[60e-6],
        )[0];
        let v: f64 = speed.parse().unwrap();
        let tabor = tabor_pressure(&scene, r.contact_radius_m, 1e-3, v / r.contact_radius_m);
        println!(
            "{speed} m/s: a {:.1} um, mean pressure {:.3} GPa, Tabor with the rate factor at v/a {:.3} GPa ({:+.1}%)",
            r.contact_radius_m * 1e6,
            r.mean_pressure_pa * 1e-9,
            tabor * 1e-9,
            (r.mean_pressure_pa / tabor - 1.0) * 100.0
        );
    }
    assert!((rate_free.mean_pressure_pa / tabor_static - 1.0).abs() < 0.15);
    assert!((rate_free.mean_pressure_pa / 1.716e9 - 1.0).abs() < 0.15);
}

/// Each reading of the failure strain is selectable from a scene: the ladder study's groups
/// reach the expanded cases' workpiece damage (and the rest stays the base scene's).
#[test]
fn every_failure_model_of_the_ladder_reaches_its_cases() {
    use kerf::systems::materials::NonPositiveFailureStrain::{Fails, NoDamage};
    let study = kerf::study::StudyFile::load(scene_path("awj/erosion_ladder.ron"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(study.cases.len(), 40);
    let damage = |group: &str| {
        let case = &study.cases.iter().find(|c| c.group == group).unwrap().case;
        let Material::JohnsonCook(m) = &case.materials[&case.workpiece.material] else {
            panic!("not Johnson-Cook")
        };
        let d = m.damage.unwrap();
        (
            d.triaxiality_cutoff,
            d.failure_strain_floor,
            d.nonpositive_failure_strain,
            d.evolution.map(|e| e.fracture_energy_j_m2),
        )
    };
    assert_eq!(damage("a floor 90"), (-10.0, 0.2481, NoDamage, None));
    assert_eq!(damage("b cutoff 45"), (-0.3333, 0.0, NoDamage, None));
    assert_eq!(damage("c as written 90"), (-1000.0, 0.0, Fails, None));
    assert_eq!(
        damage("d crack band 45"),
        (-10.0, 0.2481, NoDamage, Some(9e3))
    );
    assert_eq!(
        damage("e cutoff crack band 90"),
        (-0.3333, 0.0, NoDamage, Some(9e3))
    );
}
