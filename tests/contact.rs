//! VALIDATION C1-C3 (docs/validation.md): body-to-body and fluid-to-body contact,
//! through the shipped scene files.

use crate::common::*;
use kerf::record::reader::RunFile;

/// Largest penetration and pass-through count over the run for the first contact pair.
fn contact_extremes(file: &RunFile) -> (f64, u64) {
    let pen = file
        .stats
        .iter()
        .flat_map(|s| s.contacts.iter().map(|c| c.max_penetration_m))
        .fold(0.0, f64::max);
    let through = file
        .stats
        .iter()
        .flat_map(|s| s.contacts.iter().map(|c| c.pass_throughs))
        .max()
        .unwrap_or(0);
    (pen, through)
}

/// C3: a block sliding on a plate with friction 0.1 decelerates at 0.1 g. The slope of a
/// least-squares line through the block's velocity after the first millisecond (when the
/// contact has settled under the block's weight) must be within 2% of mu g (the issue's
/// tolerance; the regularised Coulomb law only departs from mu f_n where the slip would
/// stop within one step).
#[test]
fn c3_sliding_block_decelerates_at_mu_g() {
    let (results, file) = run(
        load_scene("validation/c3_sliding_friction.ron", &[]),
        "c3_friction",
    );
    assert_eq!(results.status, "completed", "{}", results.reason);
    let samples: Vec<(f64, f64)> = file
        .stats
        .iter()
        .filter(|s| s.time_s > 1e-3)
        .map(|s| (s.time_s, s.bodies[1].velocity_m_s[0]))
        .collect();
    let n = samples.len() as f64;
    let (mt, mv) = (
        samples.iter().map(|s| s.0).sum::<f64>() / n,
        samples.iter().map(|s| s.1).sum::<f64>() / n,
    );
    let slope = samples.iter().map(|s| (s.0 - mt) * (s.1 - mv)).sum::<f64>()
        / samples.iter().map(|s| (s.0 - mt).powi(2)).sum::<f64>();
    let expected = 0.1 * 9.81;
    println!(
        "C3 friction: deceleration {:.5} m/s^2 vs mu g {expected:.5} ({:+.3}%), still sliding at {:.4} m/s, energy balance {:.3}%",
        -slope,
        100.0 * rel(-slope, expected),
        samples.last().unwrap().1,
        100.0 * results.max_abs_energy_balance_error
    );
    assert!(
        samples.last().unwrap().1 > 0.05,
        "the block must still slide"
    );
    assert!(rel(-slope, expected).abs() < 0.02);
}

/// C1 at 638.4 m/s: a garnet sphere into a free aluminium block. Surface nodes must stay
/// within 10% of the smaller element size (15 um) of the other body's surface (the issue's
/// bound), nothing may pass through, and the pair's momentum (a closed system) must stay the
/// sphere's initial momentum within 1e-6 relative: every contact force has its reaction on
/// the face nodes.
#[test]
fn c1_high_speed_contact_penetration_and_momentum() {
    let scene = load_scene(
        "validation/c1_sphere_on_block.ron",
        &[("stats_every: 5", "stats_every: 1")],
    );
    let out = out_path("c1_high_speed");
    let mut sim = simulation(scene, &out, 2);
    let masses: Vec<f64> = sim.body_reports().iter().map(|b| b.mass_kg).collect();
    let results = sim.run(|_| {}).unwrap();
    assert_eq!(results.status, "completed", "{}", results.reason);
    drop(sim);
    let file = RunFile::open(&out).unwrap();
    let (pen, through) = contact_extremes(&file);
    let initial = masses[0] * -638.4;
    let worst_momentum = file
        .stats
        .iter()
        .map(|s| {
            let p: f64 = s
                .bodies
                .iter()
                .zip(&masses)
                .map(|(b, m)| m * b.velocity_m_s[1])
                .sum();
            ((p - initial) / initial).abs()
        })
        .fold(0.0, f64::max);
    let rebound = results.bodies[0].final_velocity_m_s[1];
    println!(
        "C1 at 638.4 m/s: largest penetration {:.3e} m ({:.2}% of 15 um), pass-throughs {through}, \
         worst momentum drift {worst_momentum:.2e}, sphere leaves at {rebound:.1} m/s, block at {:.1} m/s",
        pen,
        100.0 * pen / 15e-6,
        results.bodies[1].final_velocity_m_s[1]
    );
    assert!(pen > 0.0 && pen < 0.1 * 15e-6);
    assert_eq!(through, 0);
    // First contact in the results: the 5 um gap closed at 638.4 m/s (within a step or two),
    // on the axis.
    let first = &results.contacts[0];
    let expected_first = 5e-6 / 638.4;
    println!(
        "first contact {:.4e} s vs gap / v {expected_first:.4e} s at {:?}",
        first.first_contact_s, first.first_contact_point_m
    );
    assert!(rel(first.first_contact_s, expected_first).abs() < 0.05);
    assert!(
        first.first_contact_point_m[0].abs() < 1e-6 && first.first_contact_point_m[2].abs() < 1e-6
    );
    assert!(worst_momentum < 1e-6);
    assert!(rebound > 0.0, "the sphere must bounce back");
}

/// A too-soft penalty (scale 0.001: the contact spring is 1000 times softer than the
/// default) lets the sphere sink into the block: kerf must report the pass-through.
#[test]
fn too_soft_contact_reports_a_pass_through() {
    let scene = load_scene(
        "validation/c1_sphere_on_block.ron",
        &[(
            "    time: (end_time: 120e-9),",
            "    contact: (penalty_scale: 0.001),\n    time: (end_time: 120e-9),",
        )],
    );
    let (results, file) = run(scene, "c1_too_soft");
    let (_, through) = contact_extremes(&file);
    let warned = file
        .events
        .iter()
        .any(|e| e.kind == "contact_pass_through_warning");
    println!("too-soft contact: {through} pass-throughs, warned: {warned}");
    assert!(through > 0 && warned);
    assert!(
        results
            .warnings
            .iter()
            .any(|w| w.contains("passed through"))
    );
}

/// C2: the F5 jet on a deformable aluminium plate, the water meeting the plate's faces as
/// mirrors (images across each particle's nearest face, their reactions on the face nodes).
/// Over F5's steady window the plate force must be within 5% of rho v^2 A and the mean
/// pressure of the first layer within one spacing of the axis within 5% of the compressible
/// stagnation pressure (the tolerances, as F5).
#[test]
fn c2_jet_on_deformable_plate_force_and_stagnation_pressure() {
    let (results, file) = run(
        load_scene("validation/c2_jet_on_fe_plate.ron", &[]),
        "c2_jet",
    );
    assert_eq!(results.status, "completed", "{}", results.reason);
    let (rho0, c0, v, d, dx) = (1000.0, 1450.0, 720.4, 1.02e-3, 85e-6);
    let expected = rho0 * v * v * std::f64::consts::FRAC_PI_4 * d * d;
    let (t0, t1) = (8e-6, 36.1e-6);
    // A quarter of the plate: a quarter of the force. The pair's first body is the plate.
    let window: Vec<f64> = file
        .stats
        .iter()
        .filter(|s| s.time_s >= t0 && s.time_s < t1)
        .map(|s| -4.0 * s.contacts.first().map_or(0.0, |c| c.force_on_first_n[1]))
        .collect();
    let force = window.iter().sum::<f64>() / window.len() as f64;
    let samples = stagnation_pressures(&file, dx, t0, t1);
    let stagnation = samples.iter().sum::<f64>() / samples.len() as f64;
    let expected_p = rho0 * c0 * c0 * (1.0 - (1.0 - (v / c0).powi(2)).sqrt());
    println!(
        "C2 jet on FE plate: force {force:.1} N vs {expected:.1} N ({:+.2}%), stagnation pressure {:.1} MPa vs {:.1} MPa ({:+.2}%), \
         {} samples, energy balance {:.3}%",
        100.0 * rel(force, expected),
        stagnation * 1e-6,
        expected_p * 1e-6,
        100.0 * rel(stagnation, expected_p),
        samples.len(),
        100.0 * results.max_abs_energy_balance_error
    );
    assert!(rel(force, expected).abs() < 0.05);
    assert!(rel(stagnation, expected_p).abs() < 0.05);
    assert!(results.max_abs_energy_balance_error < 0.01);

    // The water's pressure on the plate's nodes (the `/nodes` column `water_pressure`).
    let nodes = water_pressure_on_plate(&file, 0.17e-3, t0, t1);
    println!(
        "C2 water pressure on the plate's nodes: {}",
        nodes.summary(expected_p)
    );
    // Over the window, the top face's nodal pressures times their areas add up to the
    // water's force on the plate (to 1%: the pressure takes the normal part of the nodal
    // force on the deformed faces, the areas here are the undeformed ones).
    assert!(nodes.worst_sum_error < 0.01);
}

/// The water's pressure on the top face (y = 0) of a quarter plate 3 mm square of cells
/// `element_size` (from the `/nodes` column `water_pressure`) over `[t0, t1)`: the
/// time-mean pressure of the node on the axis and by distance from the axis (in node
/// spacings), and the worst relative difference, snapshot by snapshot, between the nodal
/// pressures times their areas (a whole plate's: 4 quarters) and the stats' plate force of
/// the same step.
struct PlatePressure {
    axis_pa: f64,
    samples: usize,
    worst_sum_error: f64,
    by_radius: Vec<(i64, f64)>,
}

impl PlatePressure {
    fn summary(&self, stagnation_pa: f64) -> String {
        format!(
            "at the axis {:.1} MPa vs {:.1} MPa ({:+.2}%), {} samples; nodal pressure x area vs the plate force: worst {:.3}%; by radius (node spacings): {:?} MPa",
            self.axis_pa * 1e-6,
            stagnation_pa * 1e-6,
            100.0 * rel(self.axis_pa, stagnation_pa),
            self.samples,
            100.0 * self.worst_sum_error,
            self.by_radius
                .iter()
                .take(8)
                .map(|(r, p)| (*r, (p * 1e-5).round() / 10.0))
                .collect::<Vec<_>>()
        )
    }
}

/// The node snapshots in `[t0, t1)`: each one's time and its x, y, z and `water_pressure`
/// columns.
fn plate_snapshots(file: &RunFile, (t0, t1): (f64, f64)) -> Vec<(f64, [Vec<f64>; 4])> {
    file.node_snapshots
        .iter()
        .filter(|s| s.time_s >= t0 && s.time_s < t1)
        .map(|snap| {
            let c = snap.cloud.columns().unwrap();
            let column = |name: &str| {
                c.get(name)
                    .unwrap_or_else(|| panic!("no column {name} in /nodes"))
                    .to_vec()
            };
            (
                snap.time_s,
                [
                    column("x"),
                    column("y"),
                    column("z"),
                    column("water_pressure"),
                ],
            )
        })
        .collect()
}

/// The stats record of the step a snapshot was taken at, if one was written then (the run's
/// last snapshot can fall between stats records, and the force a few steps off differs by
/// its fluctuation, about 1% under a steady jet).
fn stats_at(file: &RunFile, time_s: f64) -> Option<&kerf::record::messages::StatsRecord> {
    file.stats
        .iter()
        .find(|s| (s.time_s - time_s).abs() <= 1e-9 * time_s.abs())
}

fn water_pressure_on_plate(
    file: &kerf::record::reader::RunFile,
    element_size: f64,
    t0: f64,
    t1: f64,
) -> PlatePressure {
    let size = 3e-3;
    let h = size / (size / element_size).round();
    let (mut axis, mut count) = (0.0, 0usize);
    let mut by_radius = std::collections::BTreeMap::<i64, (f64, usize)>::new();
    let mut worst = 0.0f64;
    let mut compared = 0;
    for (time_s, [x, y, z, p]) in plate_snapshots(file, (t0, t1)) {
        // The top face's nodes (the plate deforms by microns).
        let top: Vec<usize> = (0..x.len()).filter(|&i| y[i] > -0.5 * h).collect();
        // A node's share of the face: a square of the grid spacing, halved on the symmetry
        // planes and the plate's edges.
        let share = |v: f64| {
            let k = (v / h).round();
            if k == 0.0 || k == (size / h).round() {
                0.5
            } else {
                1.0
            }
        };
        let sum: f64 = 4.0
            * top
                .iter()
                .map(|&i| p[i] * h * h * share(x[i]) * share(z[i]))
                .sum::<f64>();
        if let Some(stats) = stats_at(file, time_s) {
            compared += 1;
            let force = -4.0
                * stats
                    .contacts
                    .first()
                    .map_or(0.0, |c| c.force_on_first_n[1]);
            worst = worst.max(rel(sum, force).abs());
        }
        for &i in &top {
            let r = (x[i].hypot(z[i]) / h).round() as i64;
            let e = by_radius.entry(r).or_insert((0.0, 0));
            e.0 += p[i];
            e.1 += 1;
            if r == 0 {
                axis += p[i];
                count += 1;
            }
        }
    }
    assert!(
        compared > 0,
        "no snapshot in the window has a stats record of its step"
    );
    PlatePressure {
        axis_pa: axis / count.max(1) as f64,
        samples: count,
        worst_sum_error: worst,
        by_radius: by_radius
            .into_iter()
            .map(|(r, (s, n))| (r, s / n as f64))
            .collect(),
    }
}

/// The F7 steady jet on a deformable aluminium plate of 85 um cells (one particle
/// spacing): the water's pressure on the plate's nodes. The node on the axis stands for
/// the mean over its share of the face (a tent of one cell either side), so at one spacing
/// it should carry the stagnation pressure within F5's 5%, and the nodal pressures times
/// their areas the plate's force within 1% (as C2). **Misses** (ignored until mended, see
/// docs/validation.md): the axis node 204 MPa (-26%), the next ring 287 MPa, the sums within
/// 5.9%: at one spacing per cell the nodal pressures alias the particle lattice.
#[test]
#[ignore = "misses: the nodal water pressure at one spacing per cell (docs/validation.md)"]
fn c2_water_pressure_on_a_fine_plate_under_a_steady_jet() {
    let (rho0, c0, v) = (1000.0f64, 1450.0f64, 720.4f64);
    let expected_p = rho0 * c0 * c0 * (1.0 - (1.0 - (v / c0).powi(2)).sqrt());
    let (results, file) = run(
        load_scene("validation/c2_steady_jet_on_fine_plate.ron", &[]),
        "c2_steady_fine",
    );
    assert_eq!(results.status, "completed", "{}", results.reason);
    let nodes = water_pressure_on_plate(&file, 85e-6, 10e-6, 30.1e-6);
    println!(
        "C2 steady jet, 85 um plate, water pressure on the nodes: {}",
        nodes.summary(expected_p)
    );
    assert!(nodes.worst_sum_error < 0.01);
    assert!(rel(nodes.axis_pa, expected_p).abs() < 0.05);
}

/// C1 at low speed: Hertz impact of a garnet sphere on a garnet block (two elastic bodies,
/// E* = E / (2 (1 - nu^2))) at 20 m/s through the body contact. Contact time and peak force
/// within 5% of Hertz (the tolerance: the discrete contact of a graded mesh, 4-5
/// cells across the contact radius, as in S2), rebound speed within 2% of the impact speed.
#[test]
fn c1_hertz_sphere_on_elastic_block() {
    check_hertz(
        "validation/c1_hertz_sphere_on_block.ron",
        "C1 Hertz on an elastic block",
        garnet_pair_e_star(),
    );
}

/// C1 on the nested block (issue 15's leaner plate mesh): the same Hertz impact with the
/// block meshed by 2:1 nested blocks joined by tied nodes (`coarsening: Nested(layers: 3)`,
/// 1,672 elements where the tensor grid has 8,000), the same tolerances. The contact zone is
/// inside the fine zone; what the mesh changes is how the block's far field carries the
/// load, so this checks that the tied interfaces transmit it (mass, stiffness and the
/// energy that comes back as rebound).
#[test]
fn c1_hertz_sphere_on_nested_block() {
    check_hertz(
        "validation/c1_hertz_sphere_on_nested_block.ron",
        "C1 Hertz on the nested block",
        garnet_pair_e_star(),
    );
}

/// The contact modulus of two garnet bodies (E 248 GPa, nu 0.3, as in the C1 scenes):
/// E* = E / (2 (1 - nu^2)), two equal half-spaces.
fn garnet_pair_e_star() -> f64 {
    let (e, nu) = (248e9f64, 0.3f64);
    e / (2.0 * (1.0 - nu * nu))
}

/// Runs a Hertz scene of the C1 sphere (garnet, R 5 mm, 20 m/s, a quarter by symmetry) and
/// checks contact time and peak force within 5% of Hertz for `e_star`, and the rebound speed
/// within 2% of the impact speed. Returns the results.
pub fn check_hertz(scene: &str, label: &str, e_star: f64) -> kerf::record::messages::ResultsRecord {
    let (rho, r, v) = (4120.0f64, 5e-3f64, 20.0f64);
    let mass = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let delta = (15.0 * mass * v * v / (16.0 * e_star * r.sqrt())).powf(0.4);
    let f_max = 4.0 / 3.0 * e_star * r.sqrt() * delta.powf(1.5);
    let t_c = 2.943 * delta / v;
    let name = scene
        .trim_start_matches("validation/")
        .trim_end_matches(".ron");
    let (results, file) = run(load_scene(scene, &[]), name);
    assert_eq!(results.status, "completed", "{}", results.reason);
    let touching: Vec<(f64, f64)> = file
        .stats
        .iter()
        .filter_map(|s| {
            s.contacts
                .first()
                .filter(|c| c.contacts > 0)
                .map(|c| (s.time_s, c.force_on_first_n[1]))
        })
        .collect();
    let tc = touching.last().unwrap().0 - touching.first().unwrap().0;
    // A quarter of each body: a quarter of the force.
    let peak = 4.0 * touching.iter().map(|t| t.1).fold(0.0, f64::max);
    let rebound = results.bodies[0].final_velocity_m_s[1];
    println!(
        "{label}: t_c {tc:.4e} s vs {t_c:.4e} s ({:+.2}%), F_max {peak:.5e} N vs {f_max:.5e} N ({:+.2}%), rebound {rebound:.3} m/s ({:+.2}%)",
        100.0 * rel(tc, t_c),
        100.0 * rel(peak, f_max),
        100.0 * rel(rebound, v)
    );
    assert!(rel(tc, t_c).abs() < 0.05);
    assert!(rel(peak, f_max).abs() < 0.05);
    assert!(rel(rebound, v).abs() < 0.02);
    results
}

/// Contact on eroding surfaces: the sphere digs through deleted elements of the block and
/// must keep meeting the faces each deletion exposes. Elements are deleted over the run (not
/// all at once), the pair is in contact at the last step, no surface point passes through,
/// and the surface nodes stay within 10% of an element of the faces they touch.
#[test]
fn contact_follows_the_faces_erosion_exposes() {
    let (results, file) = run(
        load_scene("validation/c_eroding_surface.ron", &[]),
        "c_eroding",
    );
    assert_eq!(results.status, "completed", "{}", results.reason);
    let eroded = results.bodies[1].eroded_elements;
    let deletion_times: Vec<f64> = file
        .events
        .iter()
        .filter(|e| e.kind == "element_eroded")
        .map(|e| e.time_s)
        .collect();
    let (pen, through) = contact_extremes(&file);
    let last = file.stats.last().unwrap();
    let touching_at_end = last.contacts.first().is_some_and(|c| c.contacts > 0);
    let v_end = results.bodies[0].final_velocity_m_s[1];
    println!(
        "eroding surface: {eroded} elements deleted between {:.3e} and {:.3e} s, in contact at the end: {touching_at_end}, \
         pass-throughs {through}, largest penetration {pen:.3e} m, sphere at {v_end:.1} m/s",
        deletion_times.first().copied().unwrap_or(f64::NAN),
        deletion_times.last().copied().unwrap_or(f64::NAN)
    );
    assert!(eroded > 50);
    let (t0, t1) = (deletion_times[0], *deletion_times.last().unwrap());
    assert!(
        t1 - t0 > 0.25 * results.end_time_s,
        "deletions must go on as the crater deepens"
    );
    assert!(touching_at_end && through == 0);
    assert!(pen < 0.1 * 15e-6);
    assert!(
        v_end < 0.0 && v_end > -638.4,
        "the sphere is still digging, slower"
    );
}

/// A body-on-body impact stops itself when the contact ends (`ContactEnded` with `with`):
/// the C1 Hertz sphere leaves the block after about t_c (19 us at 20 m/s, here 18.6 us)
/// and the run stops 1 us later, well before its 25 us end time, with the rebound already
/// at its final speed.
#[test]
fn a_body_on_body_impact_stops_when_the_contact_ends() {
    let scene = load_scene(
        "validation/c1_hertz_sphere_on_block.ron",
        &[(
            "time: (end_time: 25e-6)",
            "time: (end_time: 25e-6, stop_when: [ContactEnded(body: \"sphere\", with: \"block\", delay: 1e-6)])",
        )],
    );
    let (results, _) = run(scene, "c1_contact_ended");
    assert_eq!(results.status, "stopped", "{}", results.reason);
    assert!(
        results
            .reason
            .contains("'sphere' left contact with 'block'"),
        "{}",
        results.reason
    );
    let pair = results
        .contacts
        .iter()
        .find(|c| c.first == "block" || c.second == "block")
        .expect("the pair touched");
    let last = pair.last_contact_s.unwrap();
    assert!(
        results.end_time_s >= last + 1e-6 && results.end_time_s < last + 1.1e-6,
        "{} s, last contact {last} s",
        results.end_time_s
    );
    assert!(results.end_time_s < 25e-6);
    assert!(
        results.bodies[0].final_velocity_m_s[1] > 19.0,
        "the sphere is on its way back"
    );
}

/// What F8 on the FE plate measures: the nodal profile, the nodal sums' worst miss of the
/// plate force, and the force per unit length.
struct PlanarNodalProfile {
    /// (x of the node line, kerf, exact), pressures over 1/2 rho v^2.
    lines: Vec<(f64, f64, f64)>,
    worst_sum_error: f64,
    force_per_m: f64,
}

/// The water's pressure on the top nodes (y = 0) of F8's FE plate of cells `h`, over `p0`,
/// time-mean over `[t0, t1)`: for each node line along the period (x = k h), the mean of
/// its nodes' `water_pressure` (the two nodes on the periodic planes share one line's
/// place; lines at -x, on a whole plate, folded onto +x), beside the free-streamline solution's mean under the node's hat function,
/// `int p N dx / int N dx` (the load a node of bilinear faces collects is `int p N dA`, the
/// image reactions being spread with the faces' weights; Simpson's rule, 400 panels), out to
/// `x_max`. Also, snapshot by snapshot, the nodal pressures times their areas against the
/// plate's force, and the time-mean force per unit length of the period.
fn planar_jet_nodal_profile(
    file: &RunFile,
    h: f64,
    (b, period, p0): (f64, f64, f64),
    (t0, t1): (f64, f64),
    x_max: f64,
) -> PlanarNodalProfile {
    use crate::fluids::planar_jet_wall_speed;
    let mut sum = std::collections::BTreeMap::<i64, (f64, f64)>::new();
    let mut worst_sum_error = 0.0f64;
    let mut compared = 0;
    let force_at = |t: f64| stats_at(file, t).map(|s| -s.contacts[0].force_on_first_n[1]);
    for (time_s, [x, y, z, p]) in plate_snapshots(file, (t0, t1)) {
        let x_start = x.iter().cloned().fold(f64::INFINITY, f64::min);
        let x_end = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut pressure_times_area = 0.0;
        for i in (0..x.len()).filter(|&i| y[i] > -0.5 * h) {
            // A node on a periodic plane is half of a line's node; on the symmetry plane or
            // the far edge it has half a cell's width.
            let on_period = z[i] < 0.5 * h || z[i] > period - 0.5 * h;
            let share_z = if on_period { 0.5 } else { 1.0 };
            let share_x = if x[i] < x_start + 0.5 * h || x[i] > x_end - 0.5 * h {
                0.5
            } else {
                1.0
            };
            pressure_times_area += p[i] * h * h * share_x * share_z;
            // Lines at -x fold onto +x (a whole plate; the half plate starts at x = 0).
            let e = sum
                .entry((x[i].abs() / h).round() as i64)
                .or_insert((0.0, 0.0));
            e.0 += share_z * p[i];
            e.1 += share_z;
        }
        if let Some(force) = force_at(time_s) {
            compared += 1;
            worst_sum_error = worst_sum_error.max(rel(pressure_times_area, force).abs());
        }
    }
    let exact_hat_mean = |xc: f64| {
        let n = 400;
        let (lo, hi) = (xc - h, xc + h);
        let dx = (hi - lo) / n as f64;
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..=n {
            let xk = lo + k as f64 * dx;
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let hat = 1.0 - (xk - xc).abs() / h;
            let q = planar_jet_wall_speed(xk.abs(), b);
            num += w * hat * (1.0 - q * q);
            den += w * hat;
        }
        num / den
    };
    assert!(
        compared > 0,
        "no snapshot in the window has a stats record of its step"
    );
    PlanarNodalProfile {
        lines: sum
            .into_iter()
            .map(|(k, (s, n))| (k as f64 * h, s / n / p0, exact_hat_mean(k as f64 * h)))
            .filter(|(x, ..)| *x <= x_max + 1e-12)
            .collect(),
        worst_sum_error,
        force_per_m: crate::fluids::mean_over(file, t0, t1, |s| -s.contacts[0].force_on_first_n[1])
            / period,
    }
}

/// The two rungs of the FE-plate ladders (F8's and F9's scenes share their spacing, cell and
/// snapshot lines): 12 particles across on 170 um cells (the shipped scenes), then 24 across
/// on 85 um cells; two particle spacings per cell each.
fn fe_plate_rungs() -> [(&'static str, Vec<(&'static str, &'static str)>); 2] {
    [
        ("12 across, 170 um cells", vec![]),
        (
            "24 across, 85 um cells",
            vec![
                ("spacing: 85e-6,", "spacing: 42.5e-6,"),
                ("element_size: 170e-6", "element_size: 85e-6"),
                ("snapshot_every: 100,", "snapshot_every: 200,"),
            ],
        ),
    ]
}

/// The cell size (m) of a scene's first body, a box plate.
fn plate_cell_m(scene: &kerf::scene::SceneFile) -> f64 {
    use kerf::scene::schema::{Body, Mesh};
    let Body::Solid(plate) = &scene.scene.bodies[0] else {
        panic!("the first body is the plate")
    };
    let Mesh::Box { element_size, .. } = &plate.mesh else {
        panic!("the plate is a box")
    };
    *element_size
}

/// A nodal profile of (position, measured, reference) over `unit`: the largest difference
/// with its position, and the profile as text (`position: measured (reference)`).
fn nodal_profile_summary(profile: &[(f64, f64, f64)], unit: f64) -> ((f64, f64), String) {
    let worst = profile
        .iter()
        .map(|(x, m, e)| (m - e, x / unit))
        .fold(
            (0.0f64, 0.0),
            |w, d| if d.0.abs() > w.0.abs() { d } else { w },
        );
    let text = profile
        .iter()
        .map(|(x, m, e)| format!("{:.2}: {m:.3} ({e:.3})", x / unit))
        .collect::<Vec<_>>()
        .join(", ");
    (worst, text)
}

/// What an FE-plate rung misses: a node beyond F5's 5% of 1/2 rho v^2, the nodal sums
/// beyond C2's 1% of the plate force, the force beyond 5% of the momentum flux.
fn fe_plate_misses(
    label: &str,
    (worst, at): (f64, f64),
    position: &str,
    worst_sum_error: f64,
    force_error: f64,
) -> Vec<String> {
    let mut misses = Vec::new();
    if worst.abs() >= 0.05 {
        misses.push(format!("{label}: {worst:+.4} at {position} {at:.2}"));
    }
    if worst_sum_error >= 0.01 {
        misses.push(format!(
            "{label}: nodal sums {:.3}%",
            100.0 * worst_sum_error
        ));
    }
    if force_error.abs() >= 0.05 {
        misses.push(format!("{label}: force {:+.2}%", 100.0 * force_error));
    }
    misses
}

/// F8 on a deformable plate (issue 17 item 2, the FE plate): the planar jet of F8 (a sheet
/// B = 1.02 mm wide, periodic along z, 100 m/s) on an elastic aluminium plate, its water
/// pressure read at the top nodes, against the free-streamline solution (Milne-Thomson,
/// Theoretical Hydrodynamics, 1968, ch. 11) averaged under each node's hat function. The
/// tolerance is F5's and F8's 5% of 1/2 rho v^2 at every node line out to 2 B; the plate's
/// force per unit length within 5% of the momentum flux; the nodal pressures times their
/// areas within 1% of the plate force (C2's). Time-mean over 60-150 us. Two rungs, two
/// particle spacings per cell each, the finer one held to the tolerances:
///
/// - 12 particles across on 170 um cells (the shipped scene, about 2 min on two cores):
///   every line within 2.8% except the node on the symmetry plane, -5.3% (**misses** by 0.3
///   points; on a whole plate without the symmetry plane the axis node is -4.6%, so it is
///   not the plane); F8's rigid wall at the same resolution, averaged under the same hat, is
///   -1.9% there. Nodal sums within 0.03%, force per metre +0.41%.
/// - 24 across on 85 um cells (about 25 min): every line within 2.4% (the worst +2.4% at
///   x/B 0.08, the axis -0.7%), nodal sums within 0.005%, force per metre +0.15%.
///
/// At one spacing per cell (12 across on 85 um cells, not a rung) the nodal pressures alias
/// the particle lattice, as in C2: the axis node -19.5%, then +7.7%, -9.0%, +3.1%, -7.6% of
/// 1/2 rho v^2 node by node, while the force (+0.47%) stays right.
#[test]
#[ignore = "about 25 minutes (docs/validation.md, F8)"]
fn f8_planar_jet_wall_pressure_on_an_fe_plate() {
    let rungs = fe_plate_rungs();
    let mut misses = Vec::new();
    let finest = rungs.len() - 1;
    for (rung, (label, edits)) in rungs.into_iter().enumerate() {
        let scene = load_scene("validation/f8_planar_jet_on_fe_plate.ron", &edits);
        let sheet = planar_sheet(&scene);
        let (rho0, v, b, period) = (
            sheet.density_kg_m3,
            sheet.speed_m_s,
            sheet.width_m,
            sheet.period_m,
        );
        let h = plate_cell_m(&scene);
        let p0 = 0.5 * rho0 * v * v;
        let (results, file) = run(scene, "f8_fe_plate");
        assert_eq!(results.status, "completed", "{}", results.reason);
        let prof = planar_jet_nodal_profile(&file, h, (b, period, p0), (60e-6, 150.1e-6), 2.0 * b);
        let (worst, text) = nodal_profile_summary(&prof.lines, b);
        let flux_per_m = rho0 * v * v * b / 2.0;
        println!(
            "F8 on the FE plate, {label}: nodal pressure over 1/2 rho v^2 (x/B: kerf (exact)) {text}; worst {:+.4} at x/B {:.2}; nodal sums vs the plate force worst {:.3}%; force per metre {:.1} N/m vs {flux_per_m:.1} ({:+.2}%)",
            worst.0,
            worst.1,
            100.0 * prof.worst_sum_error,
            prof.force_per_m,
            100.0 * rel(prof.force_per_m, flux_per_m)
        );
        assert!(prof.lines.len() >= 12, "node lines out to 2 B");
        let rung_misses = fe_plate_misses(
            label,
            worst,
            "x/B",
            prof.worst_sum_error,
            rel(prof.force_per_m, flux_per_m),
        );
        // The coarse rung is reported (it misses at the axis node, see the doc comment).
        if rung == finest {
            assert!(
                rung_misses.is_empty(),
                "{rung_misses:?} (coarser rungs: {misses:?})"
            );
        }
        misses.extend(rung_misses);
    }
}

/// What [`round_jet_nodal_profile`] reads from a run.
struct RoundNodalProfile {
    /// (r, measured / p0, reference / p0) per node, nearest the axis first.
    nodes: Vec<(f64, f64, f64)>,
    /// The largest relative difference, over the snapshots, between the nodal pressures
    /// times their areas and the plate's force.
    worst_sum_error: f64,
    /// The whole plate's time-mean force (N).
    force_n: f64,
}

/// The water's pressure on the top nodes (y = 0) of a quarter FE plate of cells `h` under
/// F9's round jet of radius `a`, over `p0`, time-mean over `[t0, t1)`: for each node within
/// `r_max` of the axis, its mean `water_pressure` beside the round jet's free-streamline
/// solution averaged under the node's hat function, `int p N dA / int N dA` (N the bilinear
/// hat of the node's four faces; 40 x 40 midpoints). Also, snapshot by snapshot, the nodal
/// pressures times their areas against the plate's force, and the time-mean force of the
/// whole plate (four quarters).
fn round_jet_nodal_profile(
    file: &RunFile,
    h: f64,
    (a, p0): (f64, f64),
    (t0, t1): (f64, f64),
    r_max: f64,
) -> RoundNodalProfile {
    let reference = crate::fluids::round_jet_wall_pressure();
    let mut sum = std::collections::BTreeMap::<(i64, i64), (f64, usize)>::new();
    let mut worst_sum_error = 0.0f64;
    let mut compared = 0;
    let force_at = |t: f64| stats_at(file, t).map(|s| -s.contacts[0].force_on_first_n[1]);
    for (time_s, [x, y, z, p]) in plate_snapshots(file, (t0, t1)) {
        let x_end = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let z_end = z.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        // A node on a symmetry plane or the far edge has half a cell's width that way.
        let share = |v: f64, end: f64| {
            if v < 0.5 * h || v > end - 0.5 * h {
                0.5
            } else {
                1.0
            }
        };
        let mut pressure_times_area = 0.0;
        for i in (0..x.len()).filter(|&i| y[i] > -0.5 * h) {
            pressure_times_area += p[i] * h * h * share(x[i], x_end) * share(z[i], z_end);
            let e = sum
                .entry(((x[i] / h).round() as i64, (z[i] / h).round() as i64))
                .or_insert((0.0, 0));
            e.0 += p[i];
            e.1 += 1;
        }
        if let Some(force) = force_at(time_s) {
            compared += 1;
            worst_sum_error = worst_sum_error.max(rel(pressure_times_area, force).abs());
        }
    }
    assert!(
        compared > 0,
        "no snapshot in the window has a stats record of its step"
    );
    let hat_mean = |xc: f64, zc: f64| {
        let n = 40;
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                let dx = (-1.0 + 2.0 * (i as f64 + 0.5) / n as f64) * h;
                let dz = (-1.0 + 2.0 * (j as f64 + 0.5) / n as f64) * h;
                let w = (1.0 - dx.abs() / h) * (1.0 - dz.abs() / h);
                num += w * reference((xc + dx).hypot(zc + dz) / a);
                den += w;
            }
        }
        num / den
    };
    let mut nodes: Vec<(f64, f64, f64)> = sum
        .into_iter()
        .map(|((i, k), (s, n))| {
            let (xc, zc) = (i as f64 * h, k as f64 * h);
            (xc.hypot(zc), s / n as f64 / p0, hat_mean(xc, zc))
        })
        .filter(|(r, ..)| *r <= r_max + 1e-12)
        .collect();
    nodes.sort_by(|a, b| a.0.total_cmp(&b.0));
    RoundNodalProfile {
        nodes,
        worst_sum_error,
        force_n: 4.0
            * crate::fluids::mean_over(file, t0, t1, |s| -s.contacts[0].force_on_first_n[1]),
    }
}

/// F9 on a deformable plate (issue 17 item 2, the FE plate): F9's round jet (1.02 mm
/// across, a quarter, 100 m/s) on an elastic aluminium plate, its water pressure read at the
/// top nodes against the axisymmetric free-streamline solution (tests/data/round_jet/
/// wall_pressure.csv; no closed form is known, see F9) averaged under each node's hat
/// function. The tolerances are F8's on its FE plate: 5% of 1/2 rho v^2 at every node out to
/// 2 a (F5's), the plate force within 5% of rho v^2 A, the nodal pressures times their areas
/// within 1% of the plate force (C2's). Time-mean over 60-150 us. Two rungs, two particle
/// spacings per cell each, the finer one held to the tolerances. Measured 2026-12-18 (30
/// minutes on two cores, the finer rung 28 of them):
///
/// - 12 across on 170 um cells: the axis node -6.6% of 1/2 rho v^2 (**misses**, as F8's FE
///   plate does at this rung: -5.3%), every other node out to 2 a within 3.8%; nodal sums
///   within 0.065%, force -0.28%.
/// - 24 across on 85 um cells: every node within 4.4% (the worst the axis node, -4.4%;
///   off the axis within 3.4%), nodal sums within 0.002%, force -0.58%.
#[test]
#[ignore = "the finer rung takes about half an hour (docs/validation.md, F9)"]
fn f9_round_jet_wall_pressure_on_an_fe_plate() {
    use kerf::scene::schema::FluidShape;
    let rungs = fe_plate_rungs();
    let mut misses = Vec::new();
    let finest = rungs.len() - 1;
    for (rung, (label, edits)) in rungs.into_iter().enumerate() {
        let scene = load_scene("validation/f9_round_jet_on_fe_plate.ron", &edits);
        let (jet, rho0) = first_fluid(&scene);
        let FluidShape::Cylinder { diameter, .. } = jet.shape else {
            panic!("the jet is a cylinder")
        };
        let (v, a) = (-jet.velocity.1, diameter / 2.0);
        let h = plate_cell_m(&scene);
        let p0 = 0.5 * rho0 * v * v;
        let (results, file) = run(scene, "f9_fe_plate");
        assert_eq!(results.status, "completed", "{}", results.reason);
        let prof = round_jet_nodal_profile(&file, h, (a, p0), (60e-6, 150.1e-6), 2.0 * a);
        let (worst, text) = nodal_profile_summary(&prof.nodes, a);
        let flux = rho0 * v * v * std::f64::consts::PI * a * a;
        println!(
            "F9 on the FE plate, {label}: nodal pressure over 1/2 rho v^2 (r/a: kerf (reference)) {text}; worst {:+.4} at r/a {:.2}; nodal sums vs the plate force worst {:.3}%; plate force {:.3} N vs rho v^2 A {flux:.3} N ({:+.2}%); energy balance {:.3}%",
            worst.0,
            worst.1,
            100.0 * prof.worst_sum_error,
            prof.force_n,
            100.0 * rel(prof.force_n, flux),
            100.0 * results.max_abs_energy_balance_error
        );
        assert!(prof.nodes.len() >= 20, "nodes out to 2 a");
        let rung_misses = fe_plate_misses(
            label,
            worst,
            "r/a",
            prof.worst_sum_error,
            rel(prof.force_n, flux),
        );
        if rung == finest {
            assert!(
                rung_misses.is_empty(),
                "{rung_misses:?} (coarser rungs: {misses:?})"
            );
        }
        misses.extend(rung_misses);
    }
}
