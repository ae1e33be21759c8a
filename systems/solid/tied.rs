//! Tied (hanging) nodes: where a mesh coarsens 2:1 across a face, the fine side's nodes at the
//! midpoints of the coarse edges and at the centres of the coarse faces are not corners of
//! the coarse elements. Each is tied to the coarse corners it lies between, its motion their
//! mean (weight 1/2 on an edge, 1/4 on a face). The coarse face is bilinear, so the fine
//! faces on it follow it exactly: the mesh stays conforming (no gap, no overlap).
//!
//! In the explicit update the constraint is applied as the master-slave rule of multipoint
//! constraints (Belytschko, Liu, Moran, "Nonlinear Finite Elements", 2nd ed., sect. 6.4.4;
//! LS-DYNA's constrained nodes): a tied node's mass (at the start) and its force (each step)
//! go to its masters with the same weights, the masters are integrated, and the tied node
//! takes the weighted mean of their velocities and positions. The force moved is the
//! virtual-work equivalent (`f . v` is unchanged), so the energy balance holds.

use glam::DVec3;

use crate::components::{Force, Position, Velocity};

/// One tied node: its slot and the two or four corner nodes whose mean it follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TiedNode {
    /// The tied node.
    pub node: u32,
    /// Its masters; the first `count` are used.
    pub masters: [u32; 4],
    /// 2 (on a coarse edge) or 4 (on a coarse face).
    pub count: u8,
}

impl TiedNode {
    /// The masters in use.
    pub fn masters(&self) -> &[u32] {
        &self.masters[..self.count as usize]
    }

    /// The weight of each master (`1 / count`: an exact midpoint or face centre).
    pub fn weight(&self) -> f64 {
        1.0 / self.count as f64
    }

    /// The same tie with every node index mapped by `f` (`None` when a node is dropped).
    pub fn remapped(&self, f: impl Fn(u32) -> Option<u32>) -> Option<Self> {
        let mut t = *self;
        t.node = f(self.node)?;
        for m in t.masters.iter_mut().take(self.count as usize) {
            *m = f(*m)?;
        }
        Some(t)
    }

    /// The same tie in a numbering shifted by `base` (a mesh appended after `base` nodes).
    pub fn shifted(&self, base: u32) -> Self {
        self.remapped(|n| Some(n + base))
            .expect("a shift keeps every node")
    }

    /// The weighted mean of `values` over the masters.
    pub fn mean_of(&self, values: impl Fn(usize) -> DVec3) -> DVec3 {
        let sum = self
            .masters()
            .iter()
            .fold(DVec3::ZERO, |s, &m| s + values(m as usize));
        sum * self.weight()
    }
}

/// Which unshared element faces of a mesh lie on a tied interface (inside the body, so never
/// part of its surface): a coarse face whose four corners are the masters of a face-centre
/// tie, and a fine face that has a face-centre tied node as a corner (the four fine faces
/// around that node on the interface; the fine faces across the interface through it are
/// shared between fine elements anyway).
#[derive(Clone, Debug, Default)]
pub struct TiedFaces {
    centres: std::collections::HashSet<u32>,
    coarse: std::collections::HashSet<[u32; 4]>,
}

impl TiedFaces {
    /// Indexes the face-centre ties of `ties`.
    pub fn new(ties: &[TiedNode]) -> Self {
        let mut index = Self::default();
        for t in ties.iter().filter(|t| t.count == 4) {
            index.centres.insert(t.node);
            let mut corners = t.masters;
            corners.sort_unstable();
            index.coarse.insert(corners);
        }
        index
    }

    /// Whether the unshared face with these four nodes lies on a tied interface.
    pub fn hides(&self, face: [u32; 4]) -> bool {
        if self.centres.is_empty() {
            return false;
        }
        let mut sorted = face;
        sorted.sort_unstable();
        self.coarse.contains(&sorted) || face.iter().any(|n| self.centres.contains(n))
    }
}

/// Moves each tied node's mass to its masters (once, at the start; masses by node slot).
/// The tied node keeps none: its motion is its masters'.
pub fn transfer_masses(ties: &[TiedNode], mass: &mut [f64]) {
    for t in ties {
        let share = mass[t.node as usize] * t.weight();
        for &m in t.masters() {
            mass[m as usize] += share;
        }
        mass[t.node as usize] = 0.0;
    }
}

/// Moves each tied node's force to its masters: the total force and the internal and
/// contact parts kept beside it for the energy balance (by node slot), in the ties' order (a
/// fixed order: the same sums for any thread count). A master may be shared by several
/// ties, so this runs serially; the ties are the interface nodes only, a small part of a
/// mesh.
pub fn transfer_forces(
    ties: &[TiedNode],
    total: &mut [Force],
    internal: &mut [DVec3],
    contact: &mut [DVec3],
) {
    for t in ties {
        let n = t.node as usize;
        let w = t.weight();
        let (f, fi, fc) = (total[n].0 * w, internal[n] * w, contact[n] * w);
        for &m in t.masters() {
            let m = m as usize;
            total[m].0 += f;
            internal[m] += fi;
            contact[m] += fc;
        }
        (total[n].0, internal[n], contact[n]) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
    }
}

/// Sets each tied node's velocity and position to the mean of its masters' (by node slot).
/// Masters are never tied themselves (the generator guarantees it), so the order does not
/// matter.
pub fn follow_masters(ties: &[TiedNode], velocity: &mut [Velocity], position: &mut [Position]) {
    for t in ties {
        velocity[t.node as usize].0 = t.mean_of(|m| velocity[m].0);
        position[t.node as usize].0 = t.mean_of(|m| position[m].0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A node on the middle of an edge 0-1 and one at the centre of a face 0-1-2-3.
    fn ties() -> Vec<TiedNode> {
        vec![
            TiedNode {
                node: 4,
                masters: [0, 1, 0, 0],
                count: 2,
            },
            TiedNode {
                node: 5,
                masters: [0, 1, 2, 3],
                count: 4,
            },
        ]
    }

    #[test]
    fn masses_and_forces_move_to_the_masters_and_sum_is_kept() {
        let mut mass = vec![1.0, 1.0, 1.0, 1.0, 0.5, 0.4];
        transfer_masses(&ties(), &mut mass);
        assert_eq!(mass, vec![1.35, 1.35, 1.1, 1.1, 0.0, 0.0]);
        let mut force = vec![Force::default(); 6];
        force[4].0 = DVec3::new(2.0, 0.0, 0.0);
        force[5].0 = DVec3::new(0.0, 4.0, 0.0);
        let mut internal: Vec<DVec3> = force.iter().map(|f| 0.5 * f.0).collect();
        let mut contact = vec![DVec3::ZERO; 6];
        transfer_forces(&ties(), &mut force, &mut internal, &mut contact);
        assert_eq!(force[0].0, DVec3::new(1.0, 1.0, 0.0));
        assert_eq!(force[2].0, DVec3::new(0.0, 1.0, 0.0));
        assert_eq!(force[4].0, DVec3::ZERO);
        assert_eq!(internal[0], DVec3::new(0.5, 0.5, 0.0));
        let total: DVec3 = force.iter().map(|f| f.0).sum();
        assert_eq!(total, DVec3::new(2.0, 4.0, 0.0));
    }

    #[test]
    fn tied_nodes_follow_their_masters() {
        let values = [
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            DVec3::ONE,
            DVec3::splat(9.0),
            DVec3::splat(9.0),
        ];
        let mut v: Vec<Velocity> = values.iter().map(|&p| Velocity(p)).collect();
        let mut x: Vec<Position> = values.iter().map(|&p| Position(p)).collect();
        follow_masters(&ties(), &mut v, &mut x);
        assert_eq!(v[4].0, DVec3::new(0.5, 0.5, 0.0));
        assert_eq!(x[5].0, DVec3::splat(0.5));
    }

    #[test]
    fn interface_faces_are_recognised() {
        let faces = TiedFaces::new(&ties());
        assert!(faces.hides([3, 2, 1, 0]));
        assert!(faces.hides([0, 4, 5, 7]));
        assert!(!faces.hides([0, 1, 6, 7]));
    }
}
