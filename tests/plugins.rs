//! User systems in the schedule: they run in stage order, see the current component values
//! through ordinary queries, their effects enter the physics, and an unordered conflict with
//! one of kerf's systems is reported by name.

use bevy_ecs::prelude::*;
use kerf::systems::SimSet;
use kerf::systems::components::*;
use kerf::systems::resources::{Failure, FailureKind, NumericalFailure, SimClock};
use kerf::systems::solid::stress_update::hex8_stress_update;
use kerf::{OutputTarget, SimOptions, Simulation};

use crate::common::*;

#[derive(Resource, Default)]
struct StageLog(Vec<&'static str>);

fn logger(stage: &'static str) -> impl FnMut(ResMut<StageLog>) {
    move |mut log: ResMut<StageLog>| log.0.push(stage)
}

fn sim(relative: &str, edits: &[(&str, &str)]) -> Simulation {
    Simulation::with_options(
        load_scene(relative, edits),
        SimOptions {
            threads: Some(2),
            output: OutputTarget::Disabled,
        },
    )
    .unwrap()
}

#[test]
fn user_systems_run_in_stage_order() {
    let mut s = sim("validation/s1_bar_impact.ron", &[]);
    s.world_mut().init_resource::<StageLog>();
    for set in SimSet::ALL {
        s.add_systems(set, logger(set.name()));
    }
    s.step().unwrap();
    s.step().unwrap();
    let names: Vec<&str> = SimSet::ALL.iter().map(|s| s.name()).collect();
    let expected: Vec<&str> = names.iter().chain(names.iter()).copied().collect();
    assert_eq!(s.world().resource::<StageLog>().0, expected);
}

/// Largest |Force| a user system sees in the Contact stage, and the node positions it sees
/// in the Record stage (after Integrate has moved them).
#[derive(Resource, Default)]
struct Seen {
    max_force_in_contact: f64,
    max_y_in_record: f64,
}

fn see_forces(nodes: Query<&Force, With<FeNode>>, mut seen: ResMut<Seen>) {
    let f = nodes.iter().map(|f| f.0.length()).fold(0.0, f64::max);
    seen.max_force_in_contact = seen.max_force_in_contact.max(f);
}

fn see_positions(nodes: Query<&Position, With<FeNode>>, mut seen: ResMut<Seen>) {
    seen.max_y_in_record = nodes.iter().map(|p| p.0.y).fold(f64::MIN, f64::max);
}

/// A body force: adds m g to every node, in the Contact stage (before Integrate).
fn gravity(mut nodes: Query<(&Mass, &mut Force), With<FeNode>>) {
    for (m, mut f) in nodes.iter_mut() {
        f.0.y -= m.0 * 9.81e6;
    }
}

#[test]
fn user_systems_see_current_values_and_their_forces_act() {
    // A free garnet bar (no wall): with the user's body force of 1e6 g its centre of mass
    // must accelerate at exactly that, and nothing else.
    let mut s = sim(
        "validation/s1_bar_impact.ron",
        &[(
            "walls: [(name: \"wall\", point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0))],",
            "",
        )],
    );
    s.world_mut().init_resource::<Seen>();
    s.add_systems(SimSet::Contact, (gravity, see_forces).chain());
    s.add_systems(SimSet::Record, see_positions);
    let v0 = -10.0;
    for _ in 0..50 {
        s.step().unwrap();
    }
    let clock = *s.world().resource::<SimClock>();
    let world = s.world_mut();
    let (mass, momentum) = world
        .query::<(&Mass, &Velocity)>()
        .iter(world)
        .fold((0.0, 0.0), |(m, p), (mass, v)| {
            (m + mass.0, p + mass.0 * v.0.y)
        });
    // Velocities are at t(n) - dt/2 after the step: v = v0 - g (t - dt/2).
    let expected = v0 - 9.81e6 * (clock.time_s - 0.5 * clock.dt_prev_s);
    let got = momentum / mass;
    assert!(
        (got - expected).abs() < 1e-9 * expected.abs(),
        "{got} vs {expected}"
    );
    let max_y = world
        .query::<&Position>()
        .iter(world)
        .map(|p| p.0.y)
        .fold(f64::MIN, f64::max);
    let seen = world.resource::<Seen>();
    assert!(seen.max_force_in_contact > 0.0);
    assert_eq!(
        seen.max_y_in_record, max_y,
        "Record sees the positions Integrate wrote"
    );
}

/// Internal forces are in `Force` by the Contact stage: an elastic bar pressed against the
/// wall has large nodal forces there even without user forces.
#[test]
fn internal_forces_are_visible_after_stress_update() {
    let mut s = sim("validation/s1_bar_impact.ron", &[]);
    s.world_mut().init_resource::<Seen>();
    s.add_systems(SimSet::Contact, see_forces);
    for _ in 0..60 {
        s.step().unwrap();
    }
    assert!(s.world().resource::<Seen>().max_force_in_contact > 1e-3);
}

fn racy_force(mut nodes: Query<&mut Force>) {
    for mut f in nodes.iter_mut() {
        f.0 *= 1.0;
    }
}

#[test]
fn an_unordered_conflict_with_kerf_systems_is_reported() {
    let mut s = sim("validation/s1_bar_impact.ron", &[]);
    assert!(
        s.schedule_report().unwrap().ambiguities.is_empty(),
        "kerf's own schedule is unambiguous"
    );
    s.add_systems(SimSet::StressUpdate, racy_force);
    let report = s.schedule_report().unwrap();
    assert_eq!(report.ambiguities.len(), 1, "{:?}", report.ambiguities);
    let a = &report.ambiguities[0];
    assert!(
        a.contains("racy_force") && a.contains("hex8_stress_update") && a.contains("Force"),
        "{a}"
    );
    // Ordered, the conflict is gone.
    let mut s = sim("validation/s1_bar_impact.ron", &[]);
    s.add_systems(SimSet::StressUpdate, racy_force.after(hex8_stress_update));
    assert!(s.schedule_report().unwrap().ambiguities.is_empty());
}

/// Sleeps in the stage it is added to: the stage's time must include it.
fn slow_user_system() {
    std::thread::sleep(std::time::Duration::from_millis(20));
}

#[test]
fn a_user_system_is_timed_with_its_stage() {
    use kerf::systems::counters::StageTimings;
    let mut s = sim("validation/s1_bar_impact.ron", &[]);
    s.add_systems(SimSet::Contact, slow_user_system);
    s.step().unwrap();
    let t = s.world().resource::<StageTimings>();
    // The sleep is a lower bound; the other stages did not take it.
    assert!(
        t.seconds[SimSet::Contact.index()] >= 0.020,
        "{:?}",
        t.seconds
    );
    assert!(
        t.seconds[SimSet::Integrate.index()] < 0.020,
        "{:?}",
        t.seconds
    );
}

/// Raises a failure in the stage it is added to, as a failing kerf system would.
fn failing_user_system(clock: Res<SimClock>, mut failure: ResMut<Failure>) {
    failure.raise(NumericalFailure {
        kind: FailureKind::NonFinite,
        step: clock.step,
        time_s: clock.time_s,
        entity: None,
        body: None,
        message: "raised by a test".into(),
    });
}

#[test]
fn after_a_failure_the_later_stages_are_skipped_and_the_step_is_recorded() {
    let mut s = sim("validation/s1_bar_impact.ron", &[]);
    s.world_mut().init_resource::<StageLog>();
    for set in SimSet::ALL {
        s.add_systems(set, logger(set.name()));
    }
    s.step().unwrap();
    s.world_mut().resource_mut::<StageLog>().0.clear();
    s.add_systems(
        SimSet::StressUpdate,
        failing_user_system.after(hex8_stress_update),
    );
    let step_before = s.clock().step;
    let err = s.step().unwrap_err();
    assert!(err.to_string().contains("raised by a test"), "{err}");
    // The failing stage's own systems ran (the logger is not ordered against the failing
    // system), no later stage but Record did, and the clock did not advance.
    let log = &s.world().resource::<StageLog>().0;
    for skipped in ["ErosionDeletion", "Contact", "Integrate"] {
        assert!(!log.contains(&skipped), "{log:?}");
    }
    assert_eq!(log.last(), Some(&"Record"), "{log:?}");
    assert_eq!(s.clock().step, step_before);
}

#[test]
fn kerf_schedules_are_unambiguous_with_every_method() {
    // Solids, walls and SPH with FE faces and body contact (C2); inlets and outlets (F7);
    // prescribed loads (the patch test); gravity on water (F2).
    for scene in [
        "validation/c2_jet_on_fe_plate.ron",
        "validation/f7_steady_jet.ron",
        "validation/hourglass_patch_load.ron",
        "validation/f2_dam_break.ron",
    ] {
        let mut s = sim(scene, &[]);
        let report = s.schedule_report().unwrap();
        assert!(
            report.ambiguities.is_empty(),
            "{scene}: {:?}",
            report.ambiguities
        );
    }
}
