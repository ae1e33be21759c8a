//! Each method's failure mode, provoked: hourglassing without control, and a time step above
//! the stable limit. With the remedy the run is sound; without it kerf detects and reports it.

use crate::common::*;
use kerf::record::reader::RunFile;

fn hourglass_mode_energy(file: &RunFile, fraction: f64) -> f64 {
    let i = ((file.stats.len() - 1) as f64 * fraction) as usize;
    file.stats[i].hourglass_mode_energy_j
}

/// A coarse block pressed by unevenly shared nodal forces. Without hourglass control the
/// zero-energy modes take the load: their kinetic energy keeps growing (more than 4x from a
/// quarter of the run to its end) and kerf flags the body. With the stiffness form the
/// block settles: no warning, hourglass energy under 5% of the peak internal energy (the
/// usual limit for a trustworthy one-point solution), and no growth of the mode energy.
#[test]
fn hourglassing_is_flagged_without_control_and_held_with_it() {
    let (off, off_file) = run(
        load_scene(
            "validation/hourglass_patch_load.ron",
            &[("form: Stiffness, coefficient: 0.1", "form: Off")],
        ),
        "hourglass_off",
    );
    let growth = hourglass_mode_energy(&off_file, 1.0) / hourglass_mode_energy(&off_file, 0.25);
    let flagged: Vec<_> = off_file
        .events
        .iter()
        .filter(|e| e.kind == "hourglass_warning")
        .collect();
    println!(
        "hourglass off: mode energy grew {growth:.1}x from t/4 to the end; {} warning(s): {}",
        flagged.len(),
        flagged.first().map(|e| e.message.as_str()).unwrap_or("-")
    );
    assert!(growth > 4.0);
    assert_eq!(flagged.len(), 1);
    assert_eq!(flagged[0].body.as_deref(), Some("block"));
    assert!(
        flagged[0].entity.is_some(),
        "the warning names the worst element"
    );
    // By its index in the body, not by an ECS entity id ("64853v0").
    assert!(
        flagged[0].message.contains("worst: element ") && !flagged[0].message.contains("v0"),
        "{}",
        flagged[0].message
    );
    assert!(off.warnings.iter().any(|w| w.contains("hourglassing")));

    let (_, on_file) = run(
        load_scene("validation/hourglass_patch_load.ron", &[]),
        "hourglass_on",
    );
    let peak_internal = on_file
        .stats
        .iter()
        .map(|s| s.internal_energy_j)
        .fold(0.0, f64::max);
    let last = on_file.stats.last().unwrap();
    let ratio = last.hourglass_energy_j / peak_internal;
    let first_half = on_file.stats[..on_file.stats.len() / 2]
        .iter()
        .map(|s| s.hourglass_mode_energy_j)
        .fold(0.0, f64::max);
    let second_half = on_file.stats[on_file.stats.len() / 2..]
        .iter()
        .map(|s| s.hourglass_mode_energy_j)
        .fold(0.0, f64::max);
    println!(
        "hourglass stiffness control: hourglass energy {:.2}% of peak internal, mode energy max {first_half:.3e} J (first half) / {second_half:.3e} J (second half)",
        100.0 * ratio
    );
    assert!(ratio < 0.05);
    assert!(second_half <= first_half);
    assert!(!on_file.events.iter().any(|e| e.kind == "hourglass_warning"));
}

/// A fixed step three times the stable one. By default kerf refuses it at step 0 and names
/// the limiting element; when told to run anyway the scheme diverges and kerf stops the run
/// with a diagnostic naming the step and the entity, leaving a readable recording.
#[test]
fn a_time_step_above_the_stable_limit_is_refused_or_caught() {
    let (refused, file) = run(
        load_scene("validation/unstable_time_step.ron", &[]),
        "dt_refused",
    );
    let f = refused.failure.expect("the run must fail");
    println!("refused: {}", f.message);
    assert_eq!(f.kind, "unstable_time_step");
    assert_eq!(f.step, 0);
    assert!(f.entity.is_some());
    assert!(f.message.contains("above the stable limit"));
    assert!(file.events.iter().any(|e| e.kind == "unstable_time_step"));

    let (forced, file) = run(
        load_scene(
            "validation/unstable_time_step.ron",
            &[(
                "fixed_dt: 25e-9)",
                "fixed_dt: 25e-9, allow_unstable_dt: true)",
            )],
        ),
        "dt_forced",
    );
    let f = forced.failure.expect("the unstable run must be stopped");
    println!("forced: step {} {}: {}", f.step, f.kind, f.message);
    assert!(["energy_blow_up", "inverted_element", "non_finite"].contains(&f.kind.as_str()));
    assert!(f.step > 0 && f.entity.is_some());
    assert!(
        forced
            .warnings
            .iter()
            .any(|w| w.contains("above the stable limit"))
    );
    assert_eq!(file.results.as_ref().unwrap().status, "failed");
    assert!(!file.stats.is_empty());
}
