//! Wall-clock time and work per stage of the last step.

use bevy_ecs::prelude::*;
use std::time::Instant;

use crate::SimSet;

/// Wall-clock seconds spent in each stage during the last step (indexed by
/// [`SimSet::index`]; everything in the stage's set, user systems included) and the work
/// kerf's FE stages did, for the per-stage counters in `/stats`. The schedule measures the
/// time itself ([`crate::stages`]): a system only adds to [`StageCounts`].
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct StageTimings {
    /// Seconds per stage, by [`SimSet::index`].
    pub seconds: [f64; SimSet::COUNT],
    /// The FE stages' work this step.
    pub counts: StageCounts,
    /// When the step began (set before the first stage): the whole step's wall time,
    /// schedule and user systems included, is measured from here.
    pub step_started: Option<Instant>,
    /// When the running stage began (between its start and end timers).
    pub stage_started: Option<Instant>,
}

/// What kerf's FE stages did in one step.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub struct StageCounts {
    /// StressUpdate: hex8 elements updated.
    pub elements_updated: u64,
    /// Integrate: FE nodes and SPH particles advanced.
    pub points_integrated: u64,
    /// Contact: points searched for contact (FE surface nodes and particles), and those
    /// found in contact.
    pub contact_points: u64,
    /// Contacts found (slaves against faces, and water images on faces).
    pub contacts: u64,
}

impl StageTimings {
    /// Starts a step: clears the timings and counts.
    pub fn clear(&mut self) {
        self.seconds = [0.0; SimSet::COUNT];
        self.counts = StageCounts::default();
        self.step_started = Some(Instant::now());
        self.stage_started = None;
    }

    /// A stage begins.
    pub fn start_stage(&mut self) {
        self.stage_started = Some(Instant::now());
    }

    /// The stage `set` ends: its time since [`StageTimings::start_stage`] is booked.
    pub fn end_stage(&mut self, set: SimSet) {
        if let Some(started) = self.stage_started.take() {
            self.seconds[set.index()] += started.elapsed().as_secs_f64();
        }
    }
}
