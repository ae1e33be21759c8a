//! World-wide resources the stages share: the clock, time-step limits, events and failures
//! (the per-stage timings and counts are in [`crate::counters`]).

use bevy_ecs::prelude::*;
use glam::DVec3;

/// Simulation time. During step n, `time_s` is t(n) and `dt_s` is the interval to t(n+1)
/// once the time step has been chosen (after ErosionDeletion); `dt_prev_s` is the interval
/// from t(n-1), over which the StressUpdate stage integrates the rate of deformation.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct SimClock {
    pub step: u64,
    pub time_s: f64,
    pub dt_s: f64,
    pub dt_prev_s: f64,
}

/// How the time step is chosen.
#[derive(Resource, Clone, Copy, Debug)]
pub struct TimeStepControl {
    /// Fraction of the smallest stable step used (0 < f <= 1).
    pub safety_factor: f64,
    /// A fixed step instead of the adaptive one (s).
    pub fixed_dt_s: Option<f64>,
    /// Run a fixed step above the stable limit anyway (to demonstrate instability); without
    /// it kerf stops at the first step whose fixed dt exceeds the limit.
    pub allow_unstable: bool,
    /// End of the run (s): the last step is shortened to land on it.
    pub end_time_s: Option<f64>,
}

impl Default for TimeStepControl {
    fn default() -> Self {
        Self {
            safety_factor: 0.9,
            fixed_dt_s: None,
            allow_unstable: false,
            end_time_s: None,
        }
    }
}

/// One stage's stable time-step bound for this step.
#[derive(Clone, Debug)]
pub struct TimeStepLimit {
    pub stable_dt_s: f64,
    /// What sets it, e.g. "hex8 element".
    pub source: &'static str,
    pub entity: Option<Entity>,
    pub body: Option<String>,
    /// The element's or particle's index within its body (what messages name).
    pub index: Option<u32>,
}

impl TimeStepLimit {
    /// "hex8 element 66 of body 'plate'", or the source alone.
    pub fn describe(&self) -> String {
        match (&self.body, self.index) {
            (Some(b), Some(i)) => format!("{} {i} of body '{b}'", self.source),
            (Some(b), None) => format!("{} of body '{b}'", self.source),
            _ => self.source.to_string(),
        }
    }
}

/// Stable-step bounds collected during a step; the smallest one wins.
#[derive(Resource, Clone, Debug, Default)]
pub struct TimeStepLimits {
    pub limits: Vec<TimeStepLimit>,
    /// The bound that was used in the last step.
    pub governing: Option<TimeStepLimit>,
}

impl TimeStepLimits {
    pub fn push(&mut self, limit: TimeStepLimit) {
        self.limits.push(limit);
    }

    pub fn smallest(&self) -> Option<&TimeStepLimit> {
        self.limits
            .iter()
            .min_by(|a, b| a.stable_dt_s.total_cmp(&b.stable_dt_s))
    }
}

/// Something that happened during a run, recorded on `/events`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimEvent {
    pub step: u64,
    pub time_s: f64,
    /// Short machine-readable kind, e.g. "contact_begin".
    pub kind: String,
    pub message: String,
    pub body: Option<String>,
    pub entity: Option<Entity>,
    pub position: Option<DVec3>,
    pub value: Option<f64>,
}

impl SimEvent {
    pub fn new(clock: &SimClock, kind: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            step: clock.step,
            time_s: clock.time_s,
            kind: kind.into(),
            message: message.into(),
            body: None,
            entity: None,
            position: None,
            value: None,
        }
    }

    pub fn body(mut self, body: impl Into<String>) -> Self {
        self.body = Some(body.into());
        self
    }

    pub fn entity(mut self, entity: Entity) -> Self {
        self.entity = Some(entity);
        self
    }

    pub fn position(mut self, p: DVec3) -> Self {
        self.position = Some(p);
        self
    }

    pub fn value(mut self, v: f64) -> Self {
        self.value = Some(v);
        self
    }
}

/// Events of the current step, drained by the Record stage. User systems may push too.
#[derive(Resource, Clone, Debug, Default)]
pub struct EventLog {
    pub events: Vec<SimEvent>,
}

impl EventLog {
    pub fn push(&mut self, event: SimEvent) {
        self.events.push(event);
    }
}

/// What went numerically wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureKind {
    InvertedElement,
    NonFinite,
    UnstableTimeStep,
    TimeStepCollapse,
    EnergyBlowUp,
    Hourglassing,
}

impl FailureKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            FailureKind::InvertedElement => "inverted_element",
            FailureKind::NonFinite => "non_finite",
            FailureKind::UnstableTimeStep => "unstable_time_step",
            FailureKind::TimeStepCollapse => "time_step_collapse",
            FailureKind::EnergyBlowUp => "energy_blow_up",
            FailureKind::Hourglassing => "hourglassing",
        }
    }
}

/// A numerical failure: the run stops after the step in which it was raised.
#[derive(Clone, Debug, PartialEq)]
pub struct NumericalFailure {
    pub kind: FailureKind,
    pub step: u64,
    pub time_s: f64,
    pub entity: Option<Entity>,
    pub body: Option<String>,
    pub message: String,
}

/// Set by a stage that cannot go on; the first failure of a step is kept.
#[derive(Resource, Clone, Debug, Default)]
pub struct Failure(pub Option<NumericalFailure>);

impl Failure {
    pub fn raise(&mut self, failure: NumericalFailure) {
        if self.0.is_none() {
            self.0 = Some(failure);
        }
    }

    pub fn is_set(&self) -> bool {
        self.0.is_some()
    }
}

/// Uniform body-force acceleration on every node and particle (m/s^2), e.g. gravity
/// `(0, -9.81, 0)`, or the driving acceleration of a periodic channel flow. Absent: none.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Gravity(pub DVec3);
