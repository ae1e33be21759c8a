//! Performance counters: what each stage of the last step cost and did, for `/stats`,
//! `kerf play`'s tables and the benchmarks. The schedule times the stages
//! ([`crate::stages`]); the systems count their work here.

mod sph;
mod stages;

pub use sph::SphCounters;
pub use stages::{StageCounts, StageTimings};
