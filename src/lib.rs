#![doc = include_str!("../README.md")]
// `!(x > 0.0)` is how the checks here say "positive, and not NaN": NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod cli;
pub mod error;
pub mod measure;
pub mod mesh;
pub mod plot;
pub mod record;
pub mod scene;
pub mod sim;
pub mod study;

pub use error::KerfError;
pub use kerf_systems as systems;
pub use sim::{OutputTarget, Progress, RunStatus, SimOptions, Simulation};

/// Everything a user program needs to load a scene, add systems and run it.
pub mod prelude {
    pub use crate::KerfError;
    pub use crate::record::Recorder;
    pub use crate::scene::SceneFile;
    pub use crate::sim::{OutputTarget, Progress, RunStatus, SimOptions, Simulation};
    pub use bevy_ecs::prelude::*;
    pub use kerf_systems::prelude::*;
}
