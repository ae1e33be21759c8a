//! Structured hexahedral box, optionally with a refined zone: uniform cells of the fine size
//! inside the zone, growing geometrically outward to the coarse size, per axis (a tensor
//! grid, so every element is a rectangular box with Jacobian ratio 1).

use glam::DVec3;

use super::HexMesh;

/// Node coordinates along one axis on `[lo, hi]`.
///
/// Without a refined interval: uniform cells no larger than `coarse`. With `refined =
/// (rlo, rhi, fine)`: uniform cells close to `fine` on `[rlo, rhi]`, then cells growing by
/// `growth` per cell (capped at `coarse`) out to each end; each side's cell sizes are
/// scaled slightly so they end exactly on the boundary.
pub fn graded_axis(
    lo: f64,
    hi: f64,
    coarse: f64,
    refined: Option<(f64, f64, f64)>,
    growth: f64,
) -> Vec<f64> {
    let Some((rlo, rhi, fine)) = refined else {
        let n = ((hi - lo) / coarse - 1e-9).ceil().max(1.0) as usize;
        return (0..=n)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .collect();
    };
    let n_fine = ((rhi - rlo) / fine).round().max(1.0) as usize;
    let h = (rhi - rlo) / n_fine as f64;
    let mut coords: Vec<f64> = (0..=n_fine).map(|i| rlo + h * i as f64).collect();
    let grow = |distance: f64| grown_sizes(distance, h, growth, coarse, hi - lo);
    let mut x = rhi;
    for s in grow(hi - rhi) {
        x += s;
        coords.push(x);
    }
    let mut x = rlo;
    let mut left = Vec::new();
    for s in grow(rlo - lo) {
        x -= s;
        left.push(x);
    }
    left.reverse();
    left.extend(coords);
    // Snap the ends exactly.
    if let Some(first) = left.first_mut() {
        *first = lo;
    }
    if let Some(last) = left.last_mut() {
        *last = hi;
    }
    left
}

/// Sizes of the cells that fill `distance` after a cell of size `previous`: each `growth`
/// times the one before, capped at `coarse` (never below `previous`), as many as bring
/// their sum closest to `distance`, then scaled to fill it exactly. None for a distance
/// below round-off of `span` (the whole axis).
pub(super) fn grown_sizes(
    distance: f64,
    previous: f64,
    growth: f64,
    coarse: f64,
    span: f64,
) -> Vec<f64> {
    if distance <= 1e-12 * span {
        return Vec::new();
    }
    let mut sizes = Vec::new();
    let mut sum = 0.0;
    let mut s = previous;
    loop {
        s = (s * growth).min(coarse).max(previous);
        if sum + s > distance {
            if sum + s - distance < distance - sum || sizes.is_empty() {
                sizes.push(s);
                sum += s;
            }
            break;
        }
        sizes.push(s);
        sum += s;
    }
    let scale = distance / sum;
    sizes.iter().map(|s| s * scale).collect()
}

/// Box `[min, max]` with cells of `coarse` size, refined to `fine` inside `refined`
/// (`(zone_min, zone_max, fine)`), grown by `growth` per cell in between.
pub fn graded_box(
    min: DVec3,
    max: DVec3,
    coarse: f64,
    refined: Option<(DVec3, DVec3, f64)>,
    growth: f64,
) -> HexMesh {
    let axis = |a: usize| {
        graded_axis(
            min[a],
            max[a],
            coarse,
            refined.map(|(zmin, zmax, fine)| (zmin[a], zmax[a], fine)),
            growth,
        )
    };
    HexMesh::tensor_grid(&axis(0), &axis(1), &axis(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_axis_fits_the_interval() {
        let x = graded_axis(0.0, 1.0, 0.3, None, 1.2);
        assert_eq!(x.len(), 5);
        assert_eq!(x[0], 0.0);
        assert_eq!(*x.last().unwrap(), 1.0);
    }

    #[test]
    fn refined_axis_has_fine_cells_inside_and_grows_outside() {
        let x = graded_axis(-2.0, 2.0, 0.5, Some((-0.5, 0.5, 0.05)), 1.2);
        let sizes: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        // 20 fine cells in the zone.
        let inside: Vec<_> = x.iter().filter(|c| c.abs() <= 0.5 + 1e-12).collect();
        assert_eq!(inside.len(), 21);
        assert!(sizes.iter().all(|s| *s > 0.0 && *s <= 0.5 * 1.05));
        // Neighbouring cells never jump by much more than the growth ratio.
        for w in sizes.windows(2) {
            let r = w[1].max(w[0]) / w[1].min(w[0]);
            assert!(r < 1.45, "{r}");
        }
        assert_eq!(x[0], -2.0);
        assert_eq!(*x.last().unwrap(), 2.0);
    }

    #[test]
    fn graded_box_volume() {
        let m = graded_box(
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 1.0),
            0.25,
            Some((DVec3::new(0.5, 0.5, 0.25), DVec3::new(1.0, 1.0, 0.75), 0.05)),
            1.3,
        );
        assert!((m.volume() - 2.0).abs() < 1e-12);
        assert!((m.quality().min_jacobian_ratio - 1.0).abs() < 1e-12);
    }
}
