//! Prescribed nodal forces (a scene's `loads`): constant forces added to [`Force`] in the
//! Contact stage, before the walls, so that kinematic walls see them in their prediction.
//! They are a sparse resource rather than a component, so loaded nodes stay in the same
//! table as the others.

use bevy_ecs::prelude::*;
use glam::DVec3;

use crate::SimSet;
use crate::components::*;
use crate::contact::wall::rigid_walls;

/// Constant external forces on nodes (N).
#[derive(Resource, Clone, Debug, Default)]
pub struct NodalLoads {
    pub entries: Vec<(Entity, DVec3)>,
}

/// Adds the load system to the Contact stage, ordered before the walls.
pub fn add_to_schedule(schedule: &mut Schedule) {
    schedule.add_systems(apply_loads.in_set(SimSet::Contact).before(rigid_walls));
}

/// Adds each load to its node's [`Force`].
pub fn apply_loads(loads: Res<NodalLoads>, mut nodes: Query<&mut Force, With<FeNode>>) {
    for (entity, force) in &loads.entries {
        if let Ok(mut f) = nodes.get_mut(*entity) {
            f.0 += *force;
        }
    }
}

/// Adds the gravity system (the body force `m g` on FE nodes) to the Contact stage, ordered
/// before the walls.
pub fn add_gravity_to_schedule(schedule: &mut Schedule) {
    schedule.add_systems(apply_gravity.in_set(SimSet::Contact).before(rigid_walls));
}

/// Adds `m g` to every FE node's [`Force`]. (SPH particles get gravity in their
/// [`Acceleration`] from the KernelSums stage.)
pub fn apply_gravity(
    gravity: Res<crate::resources::Gravity>,
    mut nodes: Query<(&Mass, &mut Force), With<FeNode>>,
) {
    let g = gravity.0;
    for (m, mut f) in nodes.iter_mut() {
        f.0 += m.0 * g;
    }
}
