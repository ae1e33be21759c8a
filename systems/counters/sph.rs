//! What the SPH stages did in one step.

/// The SPH stages' counts of the last step (for `/stats` and the benchmarks), kept in
/// [`crate::sph::SphWorkspace::counters`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SphCounters {
    /// Real particles.
    pub particles: u64,
    /// Ghost particles (images across walls, symmetry and periodic planes and FE faces).
    pub ghosts: u64,
    /// Neighbours summed over the real particles: the pair interactions of one force
    /// evaluation, counted as DualSPHysics does.
    pub pair_interactions: u64,
    /// Occupied cells of the neighbour grid.
    pub cells: u64,
}
