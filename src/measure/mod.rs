//! Measurements of a run beyond the energy ledger: one body's impact on another
//! ([`impact`]: impact velocity, rebound, impact shift, the stop rule) and the crater it
//! leaves ([`mod@crater`]: depth, width and the profile of a section through the impact point,
//! by element columns; [`surface`]: displaced volume, pile-up, depth and width from the
//! interpolated deformed surface); the front of a fluid body ([`front`]: the
//! furthest point of its largest connected body of particles, spray excluded); and the
//! time-mean wall pressure under a round jet, ring by ring ([`wall_rings`]).

pub mod crater;
pub mod front;
pub mod impact;
pub mod surface;
pub mod wall_rings;

pub use crater::{Crater, TopSurface, crater};
pub use impact::{ImpactTracker, add_to_schedule, impact_result};
pub use surface::{SurfaceCrater, surface_crater};
pub use wall_rings::{PressureRing, PressureRings, wall_pressure_rings};
