//! The step's schedule: the stages in order ([`SimSet`]), the parts some stages are cut
//! into ([`StagePart`]), the timer and the failure guard the schedule puts around every
//! stage, and the methods ([`METHODS`]) that each say when a scene needs them and add their
//! own systems. `Simulation` builds a step with [`configure_stages`] and
//! [`add_needed_methods`]; a system never times itself or checks for an earlier failure.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;

use crate::counters::StageTimings;
use crate::resources::Failure;

/// The stages of one explicit step, run in this order. User systems go into (or between)
/// these sets: `sim.add_systems(SimSet::Contact, my_system)`; they are timed with their
/// stage and skipped with it once the step has failed.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SimSet {
    /// SPH neighbour search.
    NeighbourGrid,
    /// SPH density, pressure and force sums.
    KernelSums,
    /// FE element stress update and internal forces; element stable time steps.
    StressUpdate,
    /// Damage, element deletion, exterior-face refresh.
    ErosionDeletion,
    /// Walls and contact forces (the step's dt is known from here on).
    Contact,
    /// Central-difference update of velocities and positions (nodes and particles); the
    /// clock advances right after.
    Integrate,
    /// Diagnostics, then recording to MCAP.
    Record,
}

impl SimSet {
    /// How many stages a step has.
    pub const COUNT: usize = 7;
    /// Every stage, in the order a step runs them.
    pub const ALL: [SimSet; Self::COUNT] = [
        SimSet::NeighbourGrid,
        SimSet::KernelSums,
        SimSet::StressUpdate,
        SimSet::ErosionDeletion,
        SimSet::Contact,
        SimSet::Integrate,
        SimSet::Record,
    ];

    /// The stage's place in [`SimSet::ALL`] (and in the per-stage counters).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The stage's name, as `kerf check` and `kerf play` print it.
    pub fn name(self) -> &'static str {
        match self {
            SimSet::NeighbourGrid => "NeighbourGrid",
            SimSet::KernelSums => "KernelSums",
            SimSet::StressUpdate => "StressUpdate",
            SimSet::ErosionDeletion => "ErosionDeletion",
            SimSet::Contact => "Contact",
            SimSet::Integrate => "Integrate",
            SimSet::Record => "Record",
        }
    }
}

/// The schedule that runs one step.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Step;

/// Parts of a stage, run in the order [`StagePart::BY_STAGE`] lists them, so that a method
/// orders its systems by where they belong rather than by the name of another module's
/// function.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StagePart {
    /// NeighbourGrid, first: inlets feed and outlets remove particles (the particle set is
    /// then fixed for the step).
    OpenBoundaries,
    /// NeighbourGrid: the FE surface the water sees (faces, their velocities and grid).
    FluidSurface,
    /// NeighbourGrid: the particles' cell grid, images and neighbour lists.
    FluidNeighbours,
    /// Contact, first: prescribed nodal forces, then gravity on FE nodes.
    BodyForces,
    /// Contact: penalty contact between bodies (solid on solid, water on FE faces).
    BodyContact,
    /// Contact, last: rigid walls (a kinematic wall's prediction sees every other force).
    Walls,
    /// Integrate: FE nodes (central difference).
    SolidMotion,
    /// Integrate: SPH particles (leapfrog), after the nodes (both write body summaries).
    FluidMotion,
    /// Record, first: the energy balance and hourglass checks (skipped once the step failed).
    Diagnostics,
    /// Record: measurements and user probes, which log through the recorder.
    Probes,
    /// Record, last: kerf writes the step.
    Recording,
}

impl StagePart {
    /// Each stage that has parts, and its parts in order.
    pub const BY_STAGE: [(SimSet, &'static [StagePart]); 4] = [
        (
            SimSet::NeighbourGrid,
            &[
                StagePart::OpenBoundaries,
                StagePart::FluidSurface,
                StagePart::FluidNeighbours,
            ],
        ),
        (
            SimSet::Contact,
            &[
                StagePart::BodyForces,
                StagePart::BodyContact,
                StagePart::Walls,
            ],
        ),
        (
            SimSet::Integrate,
            &[StagePart::SolidMotion, StagePart::FluidMotion],
        ),
        (
            SimSet::Record,
            &[
                StagePart::Diagnostics,
                StagePart::Probes,
                StagePart::Recording,
            ],
        ),
    ];
}

/// The timer systems just before and after each stage.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StageTimer {
    /// Just before the stage: starts its clock.
    Start(SimSet),
    /// Just after the stage: books its time.
    End(SimSet),
}

/// A method kerf runs (a kind of body or interaction): when a spawned World needs it, and
/// the systems it adds to the stages (`add_systems` may read the World for optional
/// parts). A new method is one module and one entry in [`METHODS`], like salva's list of
/// force models.
#[derive(Clone, Copy)]
pub struct Method {
    /// What `kerf check` and the docs call it.
    pub name: &'static str,
    /// Whether the spawned World has what the method works on.
    pub needed: fn(&World) -> bool,
    /// Adds the method's systems (and the optional ones the World needs) to the step.
    pub add_systems: fn(&World, &mut Schedule),
}

impl std::fmt::Debug for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Method").field("name", &self.name).finish()
    }
}

/// Every method, in the order their systems are added.
pub const METHODS: [Method; 5] = [
    crate::solid::METHOD,
    crate::solid::loads::METHOD,
    crate::contact::bodies::METHOD,
    crate::contact::wall::METHOD,
    crate::sph::METHOD,
];

/// Adds the systems of every method the World needs; returns their names.
pub fn add_needed_methods(world: &World, schedule: &mut Schedule) -> Vec<&'static str> {
    let mut added = Vec::new();
    for method in &METHODS {
        if (method.needed)(world) {
            (method.add_systems)(world, schedule);
            added.push(method.name);
        }
    }
    added
}

/// Run condition: the step has not failed. Every stage but Record carries it, so the
/// stages after a failing one are skipped and the state recorded is what it left.
pub fn no_failure(failure: Res<Failure>) -> bool {
    !failure.is_set()
}

/// Chains the stages and their parts in order, puts a timer before and after every stage
/// and the failure guard on them, and adds the bookkeeping every scene needs: clearing
/// forces before the first stage, choosing the time step between ErosionDeletion and
/// Contact, advancing the clock after Integrate, and the diagnostics.
pub fn configure_stages(schedule: &mut Schedule) {
    for pair in SimSet::ALL.windows(2) {
        schedule.configure_sets(pair[0].before(pair[1]));
    }
    for set in SimSet::ALL {
        if set != SimSet::Record {
            schedule.configure_sets(set.run_if(no_failure));
        }
    }
    for (stage, parts) in StagePart::BY_STAGE {
        for (i, part) in parts.iter().enumerate() {
            schedule.configure_sets(part.in_set(stage));
            if let Some(next) = parts.get(i + 1) {
                schedule.configure_sets(part.before(*next));
            }
        }
    }
    schedule.configure_sets(StagePart::Diagnostics.run_if(no_failure));

    let mut previous_end = None;
    for set in SimSet::ALL {
        let (start, end) = (StageTimer::Start(set), StageTimer::End(set));
        schedule.configure_sets((start.before(set), end.after(set)));
        if let Some(previous) = previous_end {
            schedule.configure_sets(start.after(previous));
        }
        previous_end = Some(end);
        schedule.add_systems((|mut t: ResMut<StageTimings>| t.start_stage()).in_set(start));
        schedule.add_systems((move |mut t: ResMut<StageTimings>| t.end_stage(set)).in_set(end));
    }

    schedule.add_systems(crate::clock::begin_step.before(StageTimer::Start(SimSet::NeighbourGrid)));
    schedule.add_systems(
        crate::time_step::choose_time_step
            .after(StageTimer::End(SimSet::ErosionDeletion))
            .before(StageTimer::Start(SimSet::Contact)),
    );
    schedule.add_systems(
        crate::clock::advance_clock
            .run_if(no_failure)
            .after(StageTimer::End(SimSet::Integrate))
            .before(StageTimer::Start(SimSet::Record)),
    );
    schedule.add_systems(
        crate::diagnostics::energy_and_hourglass_checks.in_set(StagePart::Diagnostics),
    );
}
