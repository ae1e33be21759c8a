//! The front of a fluid body along an axis, spray excluded: the furthest point, along the
//! axis, of the largest connected body of particles. Two particles are connected when they
//! are closer than the kernel's support at the initial smoothing length (`2 h0`), that is
//! when they interact; a droplet or a row of spray that has left the bulk by more than
//! that is not the front, however far ahead it flies. Ties between equally large bodies go
//! to the one holding the lowest particle index, so the figure is deterministic.

use std::collections::HashMap;

use glam::DVec3;

/// Union-find over particle indices (path halving, union by size).
struct Clusters {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl Clusters {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    fn root(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let p = self.parent[i as usize];
            self.parent[i as usize] = self.parent[p as usize];
            i = p;
        }
        i
    }

    fn join(&mut self, a: u32, b: u32) {
        let (mut a, mut b) = (self.root(a), self.root(b));
        if a == b {
            return;
        }
        if self.size[a as usize] < self.size[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
    }
}

/// The largest connected body of `points` (linked closer than `link_m`), as a flag per
/// point; empty input gives an empty vector.
pub fn largest_body(points: &[DVec3], link_m: f64) -> Vec<bool> {
    let n = points.len();
    if n == 0 || !(link_m > 0.0) {
        return vec![true; n];
    }
    let cell = |p: DVec3| {
        let c = (p / link_m).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        grid.entry(cell(*p)).or_default().push(i as u32);
    }
    let mut clusters = Clusters::new(n);
    let link2 = link_m * link_m;
    for (i, p) in points.iter().enumerate() {
        let (cx, cy, cz) = cell(*p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&(cx + dx, cy + dy, cz + dz)) else {
                        continue;
                    };
                    for &j in list {
                        if (j as usize) > i && points[j as usize].distance_squared(*p) < link2 {
                            clusters.join(i as u32, j);
                        }
                    }
                }
            }
        }
    }
    // The largest body; among equals the one whose lowest index is lowest.
    let mut best: Option<(u32, u32)> = None;
    let mut seen = vec![false; n];
    for i in 0..n as u32 {
        let r = clusters.root(i);
        if !seen[r as usize] {
            seen[r as usize] = true;
            let s = clusters.size[r as usize];
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((r, s));
            }
        }
    }
    let keep = best.map_or(u32::MAX, |b| b.0);
    (0..n as u32).map(|i| clusters.root(i) == keep).collect()
}

/// The furthest coordinate along `axis` (a unit vector) of the largest connected body of
/// `points`; None without points.
pub fn fluid_front(points: &[DVec3], link_m: f64, axis: DVec3) -> Option<f64> {
    let body = largest_body(points, link_m);
    points
        .iter()
        .zip(&body)
        .filter(|(_, in_body)| **in_body)
        .map(|(p, _)| p.dot(axis))
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spray_ahead_of_the_bulk_is_not_the_front() {
        // A 10 x 3 x 3 block at spacing 1, a single droplet 5 ahead and a row of two.
        let mut points = Vec::new();
        for i in 0..10 {
            for j in 0..3 {
                for k in 0..3 {
                    points.push(DVec3::new(i as f64, j as f64, k as f64));
                }
            }
        }
        points.push(DVec3::new(14.0, 0.0, 0.0));
        points.push(DVec3::new(20.0, 0.0, 0.0));
        points.push(DVec3::new(21.0, 0.0, 0.0));
        assert_eq!(fluid_front(&points, 2.4, DVec3::X), Some(9.0));
        // Linked further than the gap, the droplet joins the body (and then the row).
        assert_eq!(fluid_front(&points, 5.5, DVec3::X), Some(14.0));
        assert_eq!(fluid_front(&points, 6.5, DVec3::X), Some(21.0));
        assert_eq!(fluid_front(&[], 1.0, DVec3::X), None);
    }
}
