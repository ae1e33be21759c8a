//! World-wide resources the stages share: the clock, time-step limits, events and failures
//! (the per-stage timings and counts are in [`crate::counters`]).

use bevy_ecs::prelude::*;
use glam::DVec3;

/// Simulation time. During step n, `time_s` is t(n) and `dt_s` is the interval to t(n+1)
/// once the time step has been chosen (after ErosionDeletion); `dt_prev_s` is the interval
/// from t(n-1), over which the StressUpdate stage integrates the rate of deformation.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct SimClock {
    /// Steps completed before this one (the current step's number, from 0).
    pub step: u64,
    /// Time at the start of the step, t(n) (s).
    pub time_s: f64,
    /// The step being taken, t(n+1) - t(n) (s); set after ErosionDeletion.
    pub dt_s: f64,
    /// The previous step, t(n) - t(n-1) (s).
    pub dt_prev_s: f64,
}

/// How the time step is chosen.
#[derive(Resource, Clone, Debug)]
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
    /// Times a step ends on exactly (s), besides the end time: the releases of held bodies
    /// ([`crate::solid::hold`]), so that a hold lasts what the scene says, not to the next
    /// step's start.
    pub land_on_s: Vec<f64>,
}

impl Default for TimeStepControl {
    fn default() -> Self {
        Self {
            safety_factor: 0.9,
            fixed_dt_s: None,
            allow_unstable: false,
            end_time_s: None,
            land_on_s: Vec::new(),
        }
    }
}

/// One stage's stable time-step bound for this step.
#[derive(Clone, Debug)]
pub struct TimeStepLimit {
    /// The largest step this bound allows, before the safety factor (s).
    pub stable_dt_s: f64,
    /// What sets it, e.g. "hex8 element".
    pub source: &'static str,
    /// The element or particle that sets the bound, if one does.
    pub entity: Option<Entity>,
    /// The name of that entity's body.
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
    /// The bounds pushed this step (cleared at the step's start).
    pub limits: Vec<TimeStepLimit>,
    /// The bound that was used in the last step.
    pub governing: Option<TimeStepLimit>,
}

impl TimeStepLimits {
    /// Adds a bound for this step.
    pub fn push(&mut self, limit: TimeStepLimit) {
        self.limits.push(limit);
    }

    /// The bound with the smallest stable step (the first on a tie), if any.
    pub fn smallest(&self) -> Option<&TimeStepLimit> {
        self.limits
            .iter()
            .min_by(|a, b| a.stable_dt_s.total_cmp(&b.stable_dt_s))
    }
}

/// Something that happened during a run, recorded on `/events`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimEvent {
    /// The step it happened in.
    pub step: u64,
    /// Time at the start of that step (s).
    pub time_s: f64,
    /// Short machine-readable kind, e.g. "contact_begin".
    pub kind: String,
    /// What happened, in words.
    pub message: String,
    /// The body it concerns.
    pub body: Option<String>,
    /// The node, element or particle it concerns.
    pub entity: Option<Entity>,
    /// Where it happened (m).
    pub position: Option<DVec3>,
    /// A figure that goes with it (its unit is the kind's, e.g. N for a force).
    pub value: Option<f64>,
}

impl SimEvent {
    /// An event of `kind` at the clock's current step and time.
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

    /// Names the body the event concerns.
    pub fn body(mut self, body: impl Into<String>) -> Self {
        self.body = Some(body.into());
        self
    }

    /// Names the entity the event concerns.
    pub fn entity(mut self, entity: Entity) -> Self {
        self.entity = Some(entity);
        self
    }

    /// Places the event (m).
    pub fn position(mut self, p: DVec3) -> Self {
        self.position = Some(p);
        self
    }

    /// Attaches a figure to the event.
    pub fn value(mut self, v: f64) -> Self {
        self.value = Some(v);
        self
    }
}

/// Events of the current step, drained by the Record stage. User systems may push too.
#[derive(Resource, Clone, Debug, Default)]
pub struct EventLog {
    /// The events pushed this step, in the order they were pushed.
    pub events: Vec<SimEvent>,
}

impl EventLog {
    /// Adds an event for this step.
    pub fn push(&mut self, event: SimEvent) {
        self.events.push(event);
    }
}

/// What went numerically wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureKind {
    /// An element's volume reached zero or below (and erosion on inversion is off).
    InvertedElement,
    /// A stress, force, velocity or position became NaN or infinite.
    NonFinite,
    /// A fixed time step exceeds the stable limit (and `allow_unstable` is off).
    UnstableTimeStep,
    /// The stable time step fell below the scene's floor.
    TimeStepCollapse,
    /// The energy balance error exceeded the scene's limit.
    EnergyBlowUp,
    /// The hourglass energy exceeded the scene's share of the internal energy.
    Hourglassing,
}

impl FailureKind {
    /// The kind's name in `/events` and messages, e.g. "inverted_element".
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
    /// What went wrong.
    pub kind: FailureKind,
    /// The step in which it went wrong.
    pub step: u64,
    /// Time at the start of that step (s).
    pub time_s: f64,
    /// The entity where it showed first.
    pub entity: Option<Entity>,
    /// The name of that entity's body.
    pub body: Option<String>,
    /// The diagnostic, naming the step and the entity.
    pub message: String,
}

/// Set by a stage that cannot go on; the first failure of a step is kept.
#[derive(Resource, Clone, Debug, Default)]
pub struct Failure(pub Option<NumericalFailure>);

impl Failure {
    /// Keeps `failure` unless a failure was already raised this run.
    pub fn raise(&mut self, failure: NumericalFailure) {
        if self.0.is_none() {
            self.0 = Some(failure);
        }
    }

    /// Whether a failure was raised: the stages after it are skipped and the run stops.
    pub fn is_set(&self) -> bool {
        self.0.is_some()
    }
}

/// Uniform body-force acceleration on every node and particle (m/s^2), e.g. gravity
/// `(0, -9.81, 0)`, or the driving acceleration of a periodic channel flow. Absent: none.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Gravity(pub DVec3);
