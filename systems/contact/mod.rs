//! Stage Contact: forces between bodies and boundaries.
//!
//! - [`wall`]: rigid planar walls (kinematic or penalty) acting on FE nodes; fluids meet them
//!   as mirror planes.
//! - [`surface`]: the FE bodies' exterior faces, closest points and the broad phase.
//! - [`bodies`]: penalty contact with friction between FE bodies, and SPH particles on FE
//!   faces.

pub mod bodies;
pub mod surface;
pub mod wall;

pub use bodies::{BodyContact, ContactParams, PairContact};
pub use wall::{RigidWall, WallMethod, Walls};
