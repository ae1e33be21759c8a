//! What the SPH stages did in one step.

/// The SPH stages' counts of the last step (for `/stats` and the benchmarks), kept in
/// [`crate::sph::SphWorkspace::counters`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SphCounters {
    pub particles: u64,
    pub ghosts: u64,
    /// Neighbours summed over the real particles: the pair interactions of one force
    /// evaluation, counted as DualSPHysics does.
    pub pair_interactions: u64,
    pub cells: u64,
}
