//! Measurements of a run beyond the energy ledger: one body's impact on another
//! ([`impact`]: impact velocity, rebound, impact shift, the stop rule) and the crater it
//! leaves ([`crater`]: depth, width and the profile of a section through the impact point).

pub mod crater;
pub mod impact;

pub use crater::{Crater, crater};
pub use impact::{ImpactTracker, add_to_schedule, impact_result};
