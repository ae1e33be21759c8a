//! The step's bookkeeping around the stages: [`begin_step`] before the first (forces and
//! the step's timers cleared) and [`advance_clock`] after every integrator.

use bevy_ecs::prelude::*;
use glam::DVec3;

use crate::components::*;
use crate::counters::StageTimings;
use crate::resources::*;
use crate::solid::SolidWorkspace;

/// Runs before the first stage: clears nodal forces and the step's counters.
pub fn begin_step(
    mut forces: Query<&mut Force>,
    mut timings: ResMut<StageTimings>,
    mut ws: Option<ResMut<SolidWorkspace>>,
) {
    match forces.contiguous_iter_mut() {
        Ok(chunks) => {
            for mut f in chunks {
                f.fill(Force::default());
            }
        }
        Err(_) => {
            for mut f in forces.iter_mut() {
                f.0 = DVec3::ZERO;
            }
        }
    }
    timings.clear();
    if let Some(ws) = ws.as_mut() {
        ws.contact_force.fill(DVec3::ZERO);
    }
}

/// Advances the clock by the step's dt, after every integrator (unless the step failed).
pub fn advance_clock(mut clock: ResMut<SimClock>) {
    let dt = clock.dt_s;
    clock.time_s += dt;
    clock.step += 1;
    clock.dt_prev_s = dt;
}
