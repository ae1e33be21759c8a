//! Bodies held on a straight path until a release time: a held body moves as one piece at
//! its initial velocity whatever the forces on it (its nodes take the velocity on every
//! free axis; the reaction's work is booked as for any prescribed velocity), its elements
//! are not updated and set no time step. At the release time it goes on from that state
//! under its forces. The AWJ case's jet run-up carries the particle this way while the
//! jet's start-up shock passes and its stagnation flow forms (docs/accuracy.md).

use bevy_ecs::prelude::*;
use glam::DVec3;

use crate::resources::*;
use crate::solid::SolidWorkspace;

/// The hold of one body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hold {
    /// Time from which the body is free (s).
    pub until_s: f64,
    /// The velocity it is held at (m/s).
    pub velocity_m_s: DVec3,
    /// Whether the hold applies to this step (set at the start of each step's StressUpdate).
    pub active: bool,
}

impl Hold {
    /// A hold at `velocity_m_s` until `until_s`, active from the start.
    pub fn new(until_s: f64, velocity_m_s: DVec3) -> Self {
        Self {
            until_s,
            velocity_m_s,
            active: until_s > 0.0,
        }
    }

    /// The velocity a held body's node takes this step, if the hold applies.
    pub fn velocity(hold: &Option<Hold>) -> Option<DVec3> {
        hold.filter(|h| h.active).map(|h| h.velocity_m_s)
    }
}

/// Whether any body of the World is held: only then is [`release_held_bodies`] scheduled.
pub fn needed(world: &World) -> bool {
    world
        .resource::<SolidWorkspace>()
        .bodies
        .iter()
        .any(|b| b.hold.is_some())
}

/// Ends each hold at its release time (StressUpdate, first): from the step that starts at
/// `until_s` (a step is landed there) the body is free, and the event log says so.
pub fn release_held_bodies(
    mut ws: ResMut<SolidWorkspace>,
    clock: Res<SimClock>,
    mut events: ResMut<EventLog>,
) {
    for body in ws.bodies.iter_mut() {
        let Some(hold) = body.hold.as_mut() else {
            continue;
        };
        // A step was landed on the release time (`TimeStepControl::land_on_s`); the sum of
        // the steps may miss it by round-off.
        if hold.active && clock.time_s >= hold.until_s - 1e-6 * clock.dt_prev_s {
            hold.active = false;
            events.push(
                SimEvent::new(
                    &clock,
                    "released",
                    format!("'{}' released from its hold", body.name),
                )
                .value(hold.until_s),
            );
        }
    }
}
