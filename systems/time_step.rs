//! Choosing the global time step, between ErosionDeletion and Contact: the smallest stable
//! bound any stage reported, times the scene's safety factor (or the scene's fixed step,
//! checked against that bound).

use bevy_ecs::prelude::*;

use crate::resources::*;

/// Smallest step the run accepts before calling it a collapse (s).
pub const TIME_STEP_FLOOR_S: f64 = 1e-15;

/// Picks `clock.dt_s` for this step.
pub fn choose_time_step(
    mut clock: ResMut<SimClock>,
    control: Res<TimeStepControl>,
    mut limits: ResMut<TimeStepLimits>,
    mut failure: ResMut<Failure>,
    mut events: ResMut<EventLog>,
) {
    let smallest = limits.smallest().cloned();
    limits.limits.clear();
    let Some(limit) = smallest else {
        // Nothing limits the step: no deformable element is left (all eroded, say), so only
        // free mass points move. Keep the fixed or the last step.
        if let Some(dt) = control.fixed_dt_s {
            clock.dt_s = dt;
        } else if clock.dt_prev_s > 0.0 {
            clock.dt_s = clock.dt_prev_s;
        } else {
            failure.raise(NumericalFailure {
                kind: FailureKind::TimeStepCollapse,
                step: clock.step,
                time_s: clock.time_s,
                entity: None,
                body: None,
                message: "no stage reported a stable time step and no fixed step is set".into(),
            });
        }
        return;
    };
    let where_ = limit.describe();
    if !(limit.stable_dt_s > TIME_STEP_FLOOR_S) {
        failure.raise(NumericalFailure {
            kind: FailureKind::TimeStepCollapse,
            step: clock.step,
            time_s: clock.time_s,
            entity: limit.entity,
            body: limit.body.clone(),
            message: format!(
                "stable time step collapsed to {:.3e} s at {where_}",
                limit.stable_dt_s
            ),
        });
        return;
    }
    let dt = match control.fixed_dt_s {
        Some(dt) if dt > limit.stable_dt_s => {
            let message = format!(
                "fixed time step {dt:.4e} s is above the stable limit {:.4e} s set by {where_}",
                limit.stable_dt_s
            );
            if control.allow_unstable {
                if limits.governing.is_none() {
                    events.push(SimEvent::new(&clock, "unstable_time_step", message).value(dt));
                }
            } else {
                failure.raise(NumericalFailure {
                    kind: FailureKind::UnstableTimeStep,
                    step: clock.step,
                    time_s: clock.time_s,
                    entity: limit.entity,
                    body: limit.body.clone(),
                    message,
                });
                return;
            }
            dt
        }
        Some(dt) => dt,
        None => control.safety_factor * limit.stable_dt_s,
    };
    // Land a step on the end time and on each time of `land_on_s` that it would pass
    // (unless that would leave a sliver to it).
    let now = clock.time_s;
    let dt = control
        .end_time_s
        .iter()
        .chain(&control.land_on_s)
        .fold(dt, |dt, &t| {
            if now + dt > t && t - now > 1e-3 * dt {
                t - now
            } else {
                dt
            }
        });
    clock.dt_s = dt;
    limits.governing = Some(limit);
}
