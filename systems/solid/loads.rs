//! Prescribed nodal forces (a scene's `loads`): constant forces added to [`Force`] in the
//! Contact stage, before contact and the walls, so that kinematic walls see them in their
//! prediction.
//! They are a sparse resource rather than a component, so loaded nodes stay in the same
//! table as the others.

use bevy_ecs::prelude::*;
use glam::DVec3;

use crate::components::*;
use crate::resources::Gravity;
use crate::solid::SolidWorkspace;
use crate::{Method, StagePart};

/// Constant external forces on nodes (N).
#[derive(Resource, Clone, Debug, Default)]
pub struct NodalLoads {
    /// Each loaded node and its force (N).
    pub entries: Vec<(Entity, DVec3)>,
}

/// Prescribed nodal forces and gravity on FE nodes, first in the Contact stage so that
/// contact and the walls see them.
pub const METHOD: Method = Method {
    name: "loads",
    needed,
    add_systems,
};

fn has_gravity_on_nodes(world: &World) -> bool {
    world.contains_resource::<Gravity>() && world.resource::<SolidWorkspace>().node_count() > 0
}

fn needed(world: &World) -> bool {
    world.contains_resource::<NodalLoads>() || has_gravity_on_nodes(world)
}

fn add_systems(world: &World, schedule: &mut Schedule) {
    if world.contains_resource::<NodalLoads>() {
        schedule.add_systems(apply_loads.in_set(StagePart::BodyForces));
    }
    if has_gravity_on_nodes(world) {
        schedule.add_systems(
            apply_gravity
                .in_set(StagePart::BodyForces)
                .after(apply_loads),
        );
    }
}

/// Adds each load to its node's [`Force`].
pub fn apply_loads(loads: Res<NodalLoads>, mut nodes: Query<&mut Force, With<FeNode>>) {
    for (entity, force) in &loads.entries {
        if let Ok(mut f) = nodes.get_mut(*entity) {
            f.0 += *force;
        }
    }
}

/// Adds `m g` to every FE node's [`Force`]. (SPH particles get gravity in their
/// [`Acceleration`] from the KernelSums stage.)
pub fn apply_gravity(gravity: Res<Gravity>, mut nodes: Query<(&Mass, &mut Force), With<FeNode>>) {
    let g = gravity.0;
    for (m, mut f) in nodes.iter_mut() {
        f.0 += m.0 * g;
    }
}
