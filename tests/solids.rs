//! VALIDATION S1, S2, S5 (docs/validation.md) through the shipped scene files.

use crate::common::*;
use kerf::scene::schema::Mesh;

/// Bar length (y extent of its box mesh), cross-section area and impact speed.
fn bar_geometry(scene: &kerf::scene::SceneFile) -> (f64, f64, f64) {
    let b = solid(scene, 0);
    let Mesh::Box { min, max, .. } = b.mesh else {
        panic!("bar scenes use a box mesh")
    };
    (
        (max.1 - min.1),
        (max.0 - min.0) * (max.2 - min.2),
        -b.velocity.1,
    )
}

/// The dilatational (uniaxial-strain) wave speed sqrt(E (1-nu) / ((1+nu)(1-2nu) rho)) (m/s).
fn dilatational_speed(rho: f64, e: f64, nu: f64) -> f64 {
    (e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * rho)).sqrt()
}

/// Median of the wall's normal force over the middle half of the contact.
fn plateau_force(file: &kerf::record::reader::RunFile, begin: f64, end: f64) -> f64 {
    median_wall_force(file, begin, end, (0.25, 0.75))
}

/// Median of the wall's normal force over the fractions `(from, to)` of the contact
/// `[begin, end]`.
fn median_wall_force(
    file: &kerf::record::reader::RunFile,
    begin: f64,
    end: f64,
    (from, to): (f64, f64),
) -> f64 {
    let (a, b) = (begin + from * (end - begin), begin + to * (end - begin));
    let mut f: Vec<f64> = file
        .stats
        .iter()
        .filter(|s| s.time_s > a && s.time_s < b)
        .map(|s| s.walls[0].normal_force_n)
        .collect();
    f.sort_by(f64::total_cmp);
    f[f.len() / 2]
}

/// S1: a thin elastic bar (200 elements along) hits a rigid wall at 10 m/s. It must stay in
/// contact 2L/c with c = sqrt(E/rho), carry the stress rho c v, and leave at 10 m/s.
/// Tolerance 2% (the issue's): the one-point element disperses the sharp front (Gibbs
/// ringing) and the kinematic wall stops each arriving node, both O(h); at 200 elements the
/// measured errors are about 0.5% (time) and 1.2% (rebound).
#[test]
fn s1_thin_bar_contact_time_stress_and_rebound() {
    let scene = load_scene("validation/s1_bar_impact.ron", &[]);
    let (rho, e, _) = elastic(&scene);
    let (length, area, v) = bar_geometry(&scene);
    let c = (e / rho).sqrt();
    let (results, file) = run(scene, "s1_bar");
    let wall = &results.walls[0];
    let tc = wall.contact_duration_s.expect("the bar left the wall");
    let expected_tc = 2.0 * length / c;
    let rebound = results.bodies[0].final_velocity_m_s[1];
    let stress = plateau_force(
        &file,
        wall.first_contact_s.unwrap(),
        wall.contact_end_s.unwrap(),
    ) / area;
    println!(
        "S1 bar: t_c {tc:.5e} s vs 2L/c {expected_tc:.5e} s ({:+.2}%), rebound {rebound:.4} m/s ({:+.2}%), stress {stress:.4e} Pa vs rho c v {:.4e} Pa ({:+.2}%)",
        100.0 * rel(tc, expected_tc),
        100.0 * rel(rebound, v),
        rho * c * v,
        100.0 * rel(stress, rho * c * v)
    );
    assert!(rel(tc, expected_tc).abs() < 0.02);
    assert!(rel(rebound, v).abs() < 0.02);
    assert!(rel(stress, rho * c * v).abs() < 0.02);
}

/// S1, dilatational: with the sides on rollers the bar is in uniaxial strain and the pulse
/// runs at c_d = sqrt(E (1-nu) / ((1+nu)(1-2nu) rho)). Same tolerance and reason.
#[test]
fn s1_column_contact_time_at_dilatational_speed() {
    let scene = load_scene("validation/s1_column_dilatational.ron", &[]);
    let (rho, e, nu) = elastic(&scene);
    let (length, _, v) = bar_geometry(&scene);
    let cd = dilatational_speed(rho, e, nu);
    let (results, _) = run(scene, "s1_column");
    let tc = results.walls[0].contact_duration_s.unwrap();
    let rebound = results.bodies[0].final_velocity_m_s[1];
    println!(
        "S1 column: t_c {tc:.5e} s vs 2L/c_d {:.5e} s ({:+.2}%), rebound {rebound:.4} m/s ({:+.2}%)",
        2.0 * length / cd,
        100.0 * rel(tc, 2.0 * length / cd),
        100.0 * rel(rebound, v)
    );
    assert!(rel(tc, 2.0 * length / cd).abs() < 0.02);
    assert!(rel(rebound, v).abs() < 0.02);
}

/// S1 across 2:1 transitions (issue 15's nested plate mesh): the dilatational column, 0.8 mm
/// square, meshed as nested blocks of 50, 100, 200 and 400 um cubes joined by tied nodes
/// (scenes/validation/s1_column_across_transitions.ron). The plane pulse crosses three
/// faces where four fine faces meet one coarse face. Contact time 2L/c_d and the stress
/// rho c_d v within S1's 2%; a spurious reflection at a transition would return to the
/// wall inside the contact and move the plateau, so the wall stress is also held within 2%
/// of rho c_d v over each quarter of the contact's middle half (the medians of 0.25-0.5 and
/// 0.5-0.75 of the contact). The rebound is printed, not held: the 400 um cells at the
/// free end disperse the released pulse (-4.2% here; the tensor grid graded 50 to 400 um
/// along the column gives -3.1%, the uniform 50 um column -1.5%), which S1's 2% on 200
/// uniform elements does not cover.
#[test]
fn s1_plane_wave_crosses_nested_transitions() {
    let scene = load_scene("validation/s1_column_across_transitions.ron", &[]);
    let (rho, e, nu) = elastic(&scene);
    let (length, area, v) = bar_geometry(&scene);
    let cd = dilatational_speed(rho, e, nu);
    let (results, file) = run(scene, "s1_transitions");
    let wall = &results.walls[0];
    let tc = wall.contact_duration_s.expect("the column left the wall");
    let (t0, t1) = (wall.first_contact_s.unwrap(), wall.contact_end_s.unwrap());
    let quarter = |a: f64, b: f64| median_wall_force(&file, t0, t1, (a, b)) / area;
    let sigma = rho * cd * v;
    let (early, late) = (quarter(0.25, 0.5), quarter(0.5, 0.75));
    let rebound = results.bodies[0].final_velocity_m_s[1];
    println!(
        "S1 across transitions: t_c {tc:.5e} s vs 2L/c_d {:.5e} s ({:+.2}%), stress {early:.4e} and {late:.4e} Pa vs rho c_d v {sigma:.4e} Pa ({:+.2}%, {:+.2}%), rebound {rebound:.4} m/s ({:+.2}%)",
        2.0 * length / cd,
        100.0 * rel(tc, 2.0 * length / cd),
        100.0 * rel(early, sigma),
        100.0 * rel(late, sigma),
        100.0 * rel(rebound, v)
    );
    assert!(rel(tc, 2.0 * length / cd).abs() < 0.02);
    assert!(rel(early, sigma).abs() < 0.02);
    assert!(rel(late, sigma).abs() < 0.02);
}

/// S2: Hertz impact of a garnet sphere (R 5 mm, 20 m/s, a/R = 0.12) on a rigid wall, a
/// quarter model graded toward the contact. Contact time and peak force within 5% (the
/// issue's): about four elements span the contact radius, so the contact area grows in
/// steps of one node ring and the kinematic wall's force is that of discrete nodes.
#[test]
fn s2_hertz_contact_time_and_peak_force() {
    let scene = load_scene("validation/s2_hertz.ron", &[]);
    let (rho, e, nu) = elastic(&scene);
    let b = solid(&scene, 0);
    let Mesh::Sphere {
        radius, symmetry, ..
    } = &b.mesh
    else {
        panic!("sphere")
    };
    let (r, v) = (*radius, -b.velocity.1);
    let portions = 2f64.powi(symmetry.len() as i32);
    let mass = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let e_star = e / (1.0 - nu * nu);
    let delta = (15.0 * mass * v * v / (16.0 * e_star * r.sqrt())).powf(0.4);
    let f_max = 4.0 / 3.0 * e_star * r.sqrt() * delta.powf(1.5);
    let t_c = 2.943 * delta / v;
    let (results, file) = run(scene, "s2_hertz");
    let tc = results.walls[0].contact_duration_s.unwrap();
    let peak = portions
        * file
            .stats
            .iter()
            .map(|s| s.walls[0].normal_force_n)
            .fold(0.0, f64::max);
    println!(
        "S2 Hertz: delta {delta:.4e} m, t_c {tc:.4e} s vs {t_c:.4e} s ({:+.2}%), F_max {peak:.5e} N vs {f_max:.5e} N ({:+.2}%)",
        100.0 * rel(tc, t_c),
        100.0 * rel(peak, f_max)
    );
    assert!(rel(tc, t_c).abs() < 0.05);
    assert!(rel(peak, f_max).abs() < 0.05);
    // The kinetic energy comes back: elastic rebound.
    assert!(results.bodies[0].final_velocity_m_s[1] > 0.97 * v);
}

/// S5: elastic runs conserve energy. The bar on a penalty wall (spring energy stored and
/// returned) and the quickstart sphere on a kinematic wall (whose arrival losses are booked
/// as contact energy) keep kinetic + internal + hourglass + contact energy within 1% at every
/// step, and the bar leaves with its impact kinetic energy within 1%.
#[test]
fn s5_elastic_energy_is_conserved() {
    let scene = load_scene("validation/s5_energy_penalty_wall.ron", &[]);
    let (results, file) = run(scene, "s5_penalty");
    let worst = file
        .stats
        .iter()
        .map(|s| s.energy_balance_error.abs())
        .fold(0.0, f64::max);
    let initial = results.initial_energy_j;
    let last = file.stats.last().unwrap();
    let kept = last.kinetic_energy_j + last.internal_energy_j + last.hourglass_energy_j;
    println!(
        "S5 penalty bar: largest balance error {:.3}%, energy after rebound {:+.3}% of the initial",
        100.0 * worst,
        100.0 * rel(kept, initial)
    );
    assert!(worst < 0.01);
    assert!(rel(kept, initial).abs() < 0.01);
    assert!(file.stats.iter().any(|s| s.walls[0].nodes_in_contact > 0));

    let (results, _) = run(load_scene("quickstart.ron", &[]), "s5_quickstart");
    println!(
        "S5 quickstart: largest balance error {:.3}%",
        100.0 * results.max_abs_energy_balance_error
    );
    assert!(results.max_abs_energy_balance_error < 0.01);
}

/// What a Taylor bar run gives: the footprint radius (the struck end's largest distance from
/// the axis) and the final length (m), the largest energy balance error, hourglass energy
/// over internal energy, elements, steps and eroded elements.
struct TaylorBar {
    footprint_radius_m: f64,
    length_m: f64,
    balance_error: f64,
    hourglass_ratio: f64,
    elements: usize,
    steps: u64,
    eroded: u64,
}

/// Runs scenes/validation/s6_taylor_bar.ron with cells of `element_size` (m) along the
/// circumference and the axis, half that in the refined stretch at the struck end.
fn taylor_bar(element_size: f64) -> TaylorBar {
    use bevy_ecs::prelude::With;
    use kerf_systems::components::{FeNode, InitialPosition, Position};
    let scene = load_scene(
        "validation/s6_taylor_bar.ron",
        &[
            (
                "element_size: 0.4e-3",
                &format!("element_size: {element_size:e}"),
            ),
            (
                "element_size: 0.2e-3",
                &format!("element_size: {:e}", 0.5 * element_size),
            ),
        ],
    );
    let mut sim = unrecorded(scene, 2);
    let results = sim.run(|_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(results.status, "completed");
    let world = sim.world_mut();
    let mut q = world.query_filtered::<(&InitialPosition, &Position), With<FeNode>>();
    let nodes: Vec<(glam::DVec3, glam::DVec3)> = q.iter(world).map(|(a, b)| (a.0, b.0)).collect();
    let (y_lo, y_hi) = nodes
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), n| {
            (lo.min(n.0.y), hi.max(n.0.y))
        });
    let tol = 1e-9;
    let end = |y0: f64| -> Vec<glam::DVec3> {
        nodes
            .iter()
            .filter(|n| (n.0.y - y0).abs() < tol)
            .map(|n| n.1)
            .collect()
    };
    let (struck, rear) = (end(y_lo), end(y_hi));
    let mean_y = |p: &[glam::DVec3]| p.iter().map(|p| p.y).sum::<f64>() / p.len() as f64;
    let footprint = struck
        .iter()
        .map(|p| glam::DVec2::new(p.x, p.z).length())
        .fold(0.0, f64::max);
    let body = &results.bodies[0];
    TaylorBar {
        footprint_radius_m: footprint,
        length_m: mean_y(&rear) - mean_y(&struck),
        balance_error: results.max_abs_energy_balance_error,
        hourglass_ratio: results.hourglass_energy_j / results.internal_energy_j,
        elements: body.elements,
        steps: results.steps,
        eroded: body.eroded_elements,
    }
}

fn print_taylor(label: &str, element_size: f64, t: &TaylorBar) {
    println!(
        "S6 Taylor bar {label} ({:.3} mm cells, {} elements, {} steps): footprint radius {:.3} mm ({:.3} R0), length {:.3} mm ({:.4} L0), balance error {:.3}%, hourglass {:.2}% of internal, {} eroded",
        element_size * 1e3,
        t.elements,
        t.steps,
        t.footprint_radius_m * 1e3,
        t.footprint_radius_m / 3.2e-3,
        t.length_m * 1e3,
        t.length_m / 32.4e-3,
        100.0 * t.balance_error,
        100.0 * t.hourglass_ratio,
        t.eroded
    );
}

/// S6: the Taylor bar (a copper rod on a rigid wall at 227 m/s, the cylinder mesh) on three
/// meshes of 4, 6 and 8 cells along a quarter of the circumference (1.26, 0.84 and 0.63 mm
/// cells, the axis likewise): on each the energy balance
/// closes within 2% and the hourglass energy stays under 5% of the internal energy (the
/// tolerances of S5, docs/validation.md), and the footprint radius and the final length
/// converge: each refinement moves them less than the one before. Measured 2026-12-17:
/// footprint radius 5.25 / 5.72 / 6.14 mm and length 20.32 / 20.65 / 20.87 mm; at 12 cells
/// (the ignored `taylor_bar_ladder`) 6.71 mm and 21.18 mm.
#[test]
fn taylor_bar_closes_its_energy_balance_and_its_footprint_converges() {
    let sizes = [4, 6, 8].map(taylor_cells);
    let runs: Vec<TaylorBar> = sizes.iter().map(|&e| taylor_bar(e)).collect();
    for (t, &e) in runs.iter().zip(&sizes) {
        print_taylor("", e, t);
        assert!(t.balance_error < 0.02);
        assert!(t.hourglass_ratio < 0.05);
        assert_eq!(t.eroded, 0);
        // The bar mushrooms and shortens: plastic flow, not an elastic rebound.
        assert!(t.footprint_radius_m > 1.5 * 3.2e-3 && t.length_m < 0.7 * 32.4e-3);
    }
    let step = |f: fn(&TaylorBar) -> f64| {
        [
            (f(&runs[1]) - f(&runs[0])).abs(),
            (f(&runs[2]) - f(&runs[1])).abs(),
        ]
    };
    let radius = step(|t| t.footprint_radius_m);
    let length = step(|t| t.length_m);
    println!(
        "S6 changes per refinement: footprint radius {:.3} then {:.3} mm, length {:.3} then {:.3} mm",
        radius[0] * 1e3,
        radius[1] * 1e3,
        length[0] * 1e3,
        length[1] * 1e3
    );
    assert!(radius[1] < radius[0], "footprint radius does not converge");
    assert!(length[1] < length[0], "final length does not converge");
}

/// The cell size (m) that gives the Taylor bar `n` cells along a quarter circumference.
fn taylor_cells(n: usize) -> f64 {
    std::f64::consts::FRAC_PI_2 * 3.2e-3 / n as f64
}

/// The Taylor bar's ladder (4, 6, 8 and 12 cells along a quarter circumference): the footprint radius
/// and the final length, printed. `cargo test --release -- --ignored taylor_bar_ladder`.
#[test]
#[ignore = "a ladder of four runs, about 4 minutes"]
fn taylor_bar_ladder() {
    for element_size in [4, 6, 8, 12].map(taylor_cells) {
        let t = taylor_bar(element_size);
        print_taylor("ladder", element_size, &t);
    }
}

/// A held body (`held_until`, the AWJ jet's run-up) moves at its initial velocity whatever
/// the forces on it, and its small elements do not set the step, until its release; from
/// then it accelerates under its forces and its elements set the step. Two steel blocks
/// under gravity 1e6 m/s^2: the held one (0.25 mm cells) released at 2 us, a free one
/// (1 mm cells) far away. Expected: before the release the held block's velocity is its
/// initial -10 m/s to round-off (1e-12) and the free block limits the step; after it, its
/// velocity follows v0 - g (t - T) to within g dt (the leapfrog's half-step staggering: a
/// release one step late would miss by more) and its elements limit the step; the energy
/// balance closes as for any prescribed velocity.
#[test]
fn a_held_body_keeps_its_velocity_until_its_release() {
    let source = r#"Scene(
        name: "held_release",
        materials: {"steel": Elastic(density: 7850.0, youngs_modulus: 210e9, poisson_ratio: 0.3)},
        bodies: [
            Solid(name: "held", material: "steel",
                  mesh: Box(min: (0.0, 0.0, 0.0), max: (1e-3, 1e-3, 1e-3), element_size: 0.25e-3),
                  velocity: (0.0, -10.0, 0.0), held_until: 2e-6),
            Solid(name: "free", material: "steel",
                  mesh: Box(min: (5e-3, 0.0, 0.0), max: (7e-3, 2e-3, 2e-3), element_size: 1e-3)),
        ],
        gravity: (0.0, -1e6, 0.0),
        time: (end_time: 4e-6),
        output: (stats_every: 1, snapshot_every: 100000, channels: [Stats, Events]),
    )"#;
    let scene = kerf::scene::SceneFile::parse("held_release.ron", source.into())
        .unwrap_or_else(|e| panic!("{e}"));
    let (results, file) = run(scene, "held_release");
    assert_eq!(results.status, "completed", "{}", results.reason);
    let (release, g, v0) = (2e-6, 1e6, -10.0);
    let (mut held, mut free, mut worst) = (0, 0, 0.0f64);
    for s in &file.stats {
        // `time_s` is the end of the record's step.
        let v = s.bodies[0].velocity_m_s;
        if s.time_s <= release {
            held += 1;
            assert!(
                (v[1] / v0 - 1.0).abs() < 1e-12 && v[0] == 0.0 && v[2] == 0.0,
                "held at {}: {v:?}",
                s.time_s
            );
            assert!(s.dt_limited_by.contains("'free'"), "{}", s.dt_limited_by);
        } else {
            free += 1;
            let expected = v0 - g * (s.time_s - release);
            let miss = (v[1] - expected).abs() / (g * s.dt_s);
            worst = worst.max(miss);
            assert!(
                miss < 1.0,
                "free at {}: {} against {expected}",
                s.time_s,
                v[1]
            );
            assert!(s.dt_limited_by.contains("'held'"), "{}", s.dt_limited_by);
        }
    }
    println!(
        "held body: {held} steps held, {free} free; velocity off v0 - g (t - T) by at most {worst:.2} g dt; energy balance {:.2e}",
        results.max_abs_energy_balance_error
    );
    assert!(held > 5 && free > 5, "{held} held, {free} free");
    assert!(
        results.max_abs_energy_balance_error < 1e-6,
        "{}",
        results.max_abs_energy_balance_error
    );
    assert!(
        file.events.iter().any(|e| e.kind == "released"),
        "no release event"
    );
}
