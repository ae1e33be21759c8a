//! VALIDATION S3, S4 and the plastic energy balance (docs/validation.md), and element
//! deletion, through the shipped scene files.

use kerf::record::foxglove::Columns;
use kerf::record::reader::RunFile;
use kerf::scene::SceneFile;
use kerf::scene::schema::{Material, Mesh};

use crate::common::*;

/// The Johnson-Cook constants of a scene's first material.
struct JcConstants {
    density: f64,
    a: f64,
    b: f64,
    n: f64,
    c: f64,
    rate0: f64,
    c0: f64,
    s: f64,
    damage: Option<kerf::scene::schema::Damage>,
}

fn johnson_cook(scene: &SceneFile) -> JcConstants {
    match scene.scene.materials.values().next().unwrap() {
        Material::JohnsonCook(m) => JcConstants {
            density: m.density_kg_m3,
            a: m.yield_stress_pa,
            b: m.hardening_pa,
            n: m.hardening_exponent,
            c: m.strain_rate_coefficient,
            rate0: m.reference_strain_rate,
            c0: m.eos.c0_m_s,
            s: m.eos.s,
            damage: m.damage,
        },
        other => panic!("not a Johnson-Cook material: {other:?}"),
    }
}

impl JcConstants {
    /// VALIDATION S3's flow stress, rate factor 1 below the reference rate.
    fn flow_stress(&self, eps_p: f64, rate: f64) -> f64 {
        let factor = if rate > self.rate0 {
            1.0 + self.c * (rate / self.rate0).ln()
        } else {
            1.0
        };
        (self.a + self.b * eps_p.powf(self.n)) * factor
    }
}

/// The element snapshots of body 0, in time order, decoded.
fn element_history(file: &RunFile) -> Vec<(f64, Columns)> {
    file.element_snapshots
        .iter()
        .map(|s| (s.time_s, s.cloud.columns().unwrap()))
        .collect()
}

/// (plastic strain, von Mises) of the single element, while it is not deleted.
fn curve(history: &[(f64, Columns)]) -> Vec<(f64, f64)> {
    history
        .iter()
        .filter(|(_, c)| c.get("eroded").unwrap()[0] == 0.0)
        .map(|(_, c)| {
            (
                c.get("plastic_strain").unwrap()[0],
                c.get("von_mises").unwrap()[0],
            )
        })
        .collect()
}

/// Linear interpolation of the curve at plastic strain `eps`.
fn stress_at(curve: &[(f64, f64)], eps: f64) -> f64 {
    let i = curve
        .iter()
        .position(|(e, _)| *e >= eps)
        .expect("strain reached");
    let ((e0, s0), (e1, s1)) = (curve[i - 1], curve[i]);
    s0 + (s1 - s0) * (eps - e0) / (e1 - e0)
}

/// S3: uniaxial stress at constant true strain rate. The flow stress must follow
/// (A + B eps^n)(1 + C ln(rate/rate0)) within 0.5% at 1/s and at 1e4/s. The radial return
/// solves the hardening law exactly, so what remains is the f32 packing of the snapshots
/// (1e-7) and the elastic part of the strain rate (the plastic rate is about 0.5% below the
/// imposed one at eps_p = 0.1, which moves the rate factor by 2e-4).
#[test]
fn s3_flow_stress_follows_johnson_cook_at_two_rates() {
    for (rate, edits) in [
        (1.0, vec![]),
        (
            1e4,
            vec![
                ("StrainRate(1.0)", "StrainRate(1e4)"),
                ("mass_scaling: 1e6,", "mass_scaling: 1.0,"),
                ("end_time: 0.35", "end_time: 1.3e-5"),
            ],
        ),
    ] {
        let scene = load_scene("validation/s3_johnson_cook_tension.ron", &edits);
        let jc = johnson_cook(&scene);
        let (_, file) = run(scene, &format!("s3_rate_{rate}"));
        let curve = curve(&element_history(&file));
        for eps in [0.02, 0.05, 0.1] {
            let measured = stress_at(&curve, eps);
            let expected = jc.flow_stress(eps, rate);
            println!(
                "S3 at {rate:e}/s, eps_p {eps}: {:.2} MPa vs {:.2} MPa ({:+.3}%)",
                measured * 1e-6,
                expected * 1e-6,
                100.0 * rel(measured, expected)
            );
            assert!(rel(measured, expected).abs() < 0.005);
        }
    }
}

/// S3: the element is deleted when its damage reaches 1; in uniaxial tension (triaxiality
/// 1/3) at the reference rate that is at eps_p = D1 + D2 exp(D3/3). Within 2%: the damage
/// sums d(eps_p)/eps_f over steps of about 1e-5 strain, so the deletion strain is exact but
/// for the last step's increment.
#[test]
fn s3_element_is_deleted_at_the_tensile_failure_strain() {
    let scene = load_scene("validation/s3_johnson_cook_tension.ron", &[]);
    let d = johnson_cook(&scene).damage.unwrap();
    let eps_f = d.d1 + d.d2 * (d.d3 / 3.0).exp();
    let (results, file) = run(scene, "s3_failure");
    let deleted: Vec<_> = file
        .events
        .iter()
        .filter(|e| e.kind == "element_eroded")
        .collect();
    assert_eq!(deleted.len(), 1);
    assert!(deleted[0].message.contains("(damage)") && deleted[0].entity.is_some());
    let history = element_history(&file);
    let (_, last) = history.last().unwrap();
    assert_eq!(last.get("eroded").unwrap()[0], 1.0);
    let at_deletion = last.get("plastic_strain").unwrap()[0];
    println!(
        "S3 deletion at eps_p {at_deletion:.5} vs D1 + D2 exp(D3/3) = {eps_f:.5} ({:+.3}%)",
        100.0 * rel(at_deletion, eps_f)
    );
    assert!(rel(at_deletion, eps_f).abs() < 0.02);
    // Its volume is the body's eroded volume.
    assert!((results.bodies[0].eroded_volume_m3 - 1e-9).abs() < 1e-15);
    assert_eq!(results.bodies[0].eroded_elements, 1);
    // And it is booked under its cause, damage, and nothing else.
    let by_cause = results.bodies[0].eroded_by_cause;
    assert_eq!(by_cause.damage.elements, 1);
    assert!((by_cause.damage.volume_m3 - 1e-9).abs() < 1e-15);
    assert_eq!(
        by_cause.inverted.elements + by_cause.time_step.elements + by_cause.distortion.elements,
        0
    );
}

/// S3 note: under confined compression the triaxiality falls far below -0.570, where the
/// failure strain of these constants is negative. With the cut-off no damage accumulates and
/// the element is not deleted, however far it flows.
#[test]
fn s3_element_in_deep_compression_is_not_deleted() {
    let scene = load_scene("validation/s3_johnson_cook_confined_compression.ron", &[]);
    let scene_constants = load_scene("validation/s3_johnson_cook_confined_compression.ron", &[]);
    let (_, file) = run(scene, "s3_compression");
    let history = element_history(&file);
    let (_, last) = history.last().unwrap();
    let eps_p = last.get("plastic_strain").unwrap()[0];
    let triaxiality = -last.get("pressure").unwrap()[0] / last.get("von_mises").unwrap()[0];
    // The failure strain of uniaxial compression (triaxiality -1/3, at the cut-off).
    let d = johnson_cook(&scene_constants).damage.unwrap();
    let eps_f_compression = d.d1 + d.d2 * (-d.d3 / 3.0).exp();
    println!(
        "S3 confined compression: eps_p {eps_p:.3} (uniaxial-compression failure strain {eps_f_compression:.3}), triaxiality {triaxiality:.2}, damage {}",
        last.get("damage").unwrap()[0]
    );
    assert!(
        eps_p > eps_f_compression,
        "the element must flow past the failure strains at the cut-off"
    );
    assert!(triaxiality < -0.57);
    assert_eq!(last.get("damage").unwrap()[0], 0.0);
    assert_eq!(last.get("eroded").unwrap()[0], 0.0);
    assert!(!file.events.iter().any(|e| e.kind == "element_eroded"));
}

/// S4: symmetric plate impact at v, as a column in uniaxial strain on a rigid wall at v/2.
/// The shock must run at Us = C0 + S up (up = v/2) and the pressure behind it be
/// rho0 Us up, within 3%. The front is found where the pressure crosses half the plateau;
/// its speed is fitted over the snapshots after it has formed (t > 0.3 us) and Us is that
/// speed relative to the unshocked material, which moves at -up.
#[test]
fn s4_shock_speed_and_pressure_plateau() {
    let scene = load_scene("validation/s4_plate_impact.ron", &[]);
    let jc = johnson_cook(&scene);
    let b = solid(&scene, 0);
    let up = -b.velocity.1;
    let Mesh::Box { element_size, .. } = b.mesh else {
        panic!("box")
    };
    let us = jc.c0 + jc.s * up;
    let p_expected = jc.density * us * up;
    let (_, file) = run(scene, "s4");
    let mut fronts = Vec::new();
    let mut plateaus = Vec::new();
    for (t, c) in element_history(&file) {
        if t < 0.3e-6 {
            continue;
        }
        let (y, p) = (c.get("y").unwrap(), c.get("pressure").unwrap());
        let mut order: Vec<usize> = (0..y.len()).collect();
        order.sort_by(|&i, &j| y[i].total_cmp(&y[j]));
        // Plateau: from 3 elements off the wall to 10 elements behind the front.
        let rough_front = order
            .iter()
            .rposition(|&i| p[i] > 0.5 * p_expected)
            .unwrap();
        let plateau: Vec<f64> = order[3..rough_front.saturating_sub(10)]
            .iter()
            .map(|&i| p[i])
            .collect();
        let mean = plateau.iter().sum::<f64>() / plateau.len() as f64;
        let k = order.iter().rposition(|&i| p[i] > 0.5 * mean).unwrap();
        let (i0, i1) = (order[k], order[k + 1]);
        let front = y[i0] + (y[i1] - y[i0]) * (p[i0] - 0.5 * mean) / (p[i0] - p[i1]);
        fronts.push((t, front));
        plateaus.push(mean);
    }
    assert!(fronts.len() >= 5);
    // Least-squares speed of the front in the wall frame.
    let n = fronts.len() as f64;
    let (st, sy) = fronts
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, y)| (a + t, b + y));
    let (mt, my) = (st / n, sy / n);
    let (num, den) = fronts.iter().fold((0.0, 0.0), |(a, b), (t, y)| {
        (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
    });
    let us_measured = num / den + up;
    let p_measured = plateaus.iter().sum::<f64>() / plateaus.len() as f64;
    println!(
        "S4 ({} elements of {element_size:e} m): Us {us_measured:.1} m/s vs {us:.1} m/s ({:+.2}%), plateau {:.4} GPa vs {:.4} GPa ({:+.2}%)",
        file.meshes["flyer"].elements.len(),
        100.0 * rel(us_measured, us),
        p_measured * 1e-9,
        p_expected * 1e-9,
        100.0 * rel(p_measured, p_expected)
    );
    assert!(rel(us_measured, us).abs() < 0.03);
    assert!(rel(p_measured, p_expected).abs() < 0.03);
}

/// A plastic impact (the Taylor bar) closes its energy balance within 2% and keeps the
/// hourglass energy below 5% of the internal energy: plastic work is part of the internal
/// energy, and the energy of any deleted element moves to the eroded part.
#[test]
fn plastic_impact_closes_its_energy_balance() {
    let (results, file) = run(
        load_scene("validation/plastic_bar_impact.ron", &[]),
        "plastic_bar",
    );
    let last = file.stats.last().unwrap();
    let hourglass_ratio = last.hourglass_energy_j / last.internal_energy_j;
    println!(
        "plastic bar: largest balance error {:.3}%, plastic work {:.4} J of {:.4} J internal, hourglass {:.2}% of internal, {} elements eroded",
        100.0 * results.max_abs_energy_balance_error,
        last.plastic_work_j,
        last.internal_energy_j,
        100.0 * hourglass_ratio,
        results.bodies[0].eroded_elements
    );
    assert!(results.max_abs_energy_balance_error < 0.02);
    assert!(hourglass_ratio < 0.05);
    // Most of the impact energy ends as plastic work.
    assert!(last.plastic_work_j > 0.5 * results.initial_energy_j);
}

/// A block crushed inside out: with deletion on, the inverted elements are deleted and
/// logged and the run reaches its end; with deletion off, kerf stops at the first inverted
/// element, naming it and the step, and the recording stays readable.
#[test]
fn an_inverted_element_is_deleted_or_stops_the_run() {
    let (results, file) = run(
        load_scene("validation/crush_to_inversion.ron", &[]),
        "crush_on",
    );
    let inverted = file
        .events
        .iter()
        .filter(|e| e.kind == "element_eroded" && e.message.contains("(inverted)"))
        .count();
    println!(
        "crush with deletion: {} ({inverted} inverted elements deleted, largest balance error {:.2}%)",
        results.status,
        100.0 * results.max_abs_energy_balance_error
    );
    assert_eq!(results.status, "completed");
    assert!(inverted > 0);
    // The results book the deletions under their causes, as the events name them.
    let body = &results.bodies[0];
    let booked = body.eroded_by_cause;
    assert_eq!(booked.inverted.elements as usize, inverted);
    assert_eq!(
        booked.damage.elements
            + booked.inverted.elements
            + booked.time_step.elements
            + booked.distortion.elements,
        body.eroded_elements
    );
    assert!(
        file.events
            .iter()
            .all(|e| e.kind != "element_eroded" || e.entity.is_some())
    );

    let (results, file) = run(
        load_scene(
            "validation/crush_to_inversion.ron",
            &[("erosion: (inverted: true, min_time_step: 1e-9),", "")],
        ),
        "crush_off",
    );
    let f = results.failure.expect("the run must stop");
    println!(
        "crush without deletion: step {} {}: {}",
        f.step, f.kind, f.message
    );
    assert_eq!(f.kind, "inverted_element");
    assert!(f.entity.is_some() && f.message.contains("inverted"));
    assert_eq!(file.results.unwrap().status, "failed");
}
