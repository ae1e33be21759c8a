//! FE solids: the hex8 kernel ([`hex8`]), the dense slot workspace and the passes that
//! run it over all elements and nodes ([`SolidWorkspace::element_pass`],
//! [`SolidWorkspace::assemble_forces`], [`SolidWorkspace::node_pass`]), and the solid's
//! stages: [`hold`] and [`stress_update`] (StressUpdate), [`erosion`] (ErosionDeletion), [`loads`]
//! (prescribed forces and gravity, Contact) and [`integrate`] (Integrate).

pub mod erosion;
pub mod hex8;
pub mod hold;
pub mod integrate;
pub mod loads;
pub mod rigid;
pub mod stress_update;
pub mod tied;
mod workspace;

pub use tied::{TiedFaces, TiedNode};
pub use workspace::*;

use bevy_ecs::prelude::*;

use crate::{Method, SimSet, StagePart};

/// FE solids: the stress update where there are elements, element deletion where a body
/// can lose elements, and the node integrator.
pub const METHOD: Method = Method {
    name: "solid",
    needed: has_nodes,
    add_systems,
};

fn has_nodes(world: &World) -> bool {
    world.resource::<SolidWorkspace>().node_count() > 0
}

fn add_systems(world: &World, schedule: &mut Schedule) {
    if world.resource::<SolidWorkspace>().element_count() > 0 {
        schedule.add_systems(stress_update::hex8_stress_update.in_set(SimSet::StressUpdate));
    }
    if hold::needed(world) {
        schedule.add_systems(
            hold::release_held_bodies
                .in_set(SimSet::StressUpdate)
                .before(stress_update::hex8_stress_update),
        );
    }
    if erosion::needed(world) {
        schedule.add_systems(erosion::erode_elements.in_set(SimSet::ErosionDeletion));
    }
    schedule.add_systems(integrate::central_difference.in_set(StagePart::SolidMotion));
}
