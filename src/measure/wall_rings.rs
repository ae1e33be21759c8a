//! The time-mean water pressure on a binned wall (`output.wall_pressure`) under a round jet,
//! ring by ring about the jet's axis: what F9 compares with the free-streamline solution and
//! `examples/round_jet_wall_pressure.rs` charts.
//!
//! The jet's axis runs along the wall's normal through the origin; bins are folded over the
//! two planes through the axis along the bins' own axes (at `|u|`, `|v|`), so a quarter or
//! half model and a whole one give the same rings. A ring is one bin wide: bin `(i, j)` of
//! the folded quarter (its centre at `((i + 1/2) b, (j + 1/2) b)`) belongs to ring
//! `floor(hypot(i + 1/2, j + 1/2))`.

use std::collections::BTreeMap;

use crate::record::messages::WallPressureRecord;
use crate::record::reader::RunFile;

/// One ring of bins.
#[derive(Clone, Debug, PartialEq)]
pub struct PressureRing {
    /// The ring's middle radius (m): `(k + 1/2)` bins.
    pub mid_radius_m: f64,
    /// Its bins in the folded quarter, `(i, j)`.
    pub bins: Vec<(usize, usize)>,
    /// The mean over its bins of each bin's time-mean pressure (Pa).
    pub mean_pressure_pa: f64,
}

/// The rings of a window, from the axis out.
#[derive(Clone, Debug, PartialEq)]
pub struct PressureRings {
    /// The bin edge (m).
    pub bin_m: f64,
    /// The stats records averaged.
    pub steps: usize,
    /// The rings, from the axis out.
    pub rings: Vec<PressureRing>,
}

impl PressureRings {
    /// The mean of `f(r)` (r in m from the axis) over a ring's bins, each bin sampled at
    /// 10 x 10 points: a reference averaged exactly as the bins average the wall.
    pub fn mean_over_ring(&self, ring: &PressureRing, f: impl Fn(f64) -> f64) -> f64 {
        let b = self.bin_m;
        let mut sum = 0.0;
        for &(i, j) in &ring.bins {
            for si in 0..10 {
                for sj in 0..10 {
                    let x = (i as f64 + (si as f64 + 0.5) / 10.0) * b;
                    let z = (j as f64 + (sj as f64 + 0.5) / 10.0) * b;
                    sum += f(x.hypot(z));
                }
            }
        }
        sum / (100 * ring.bins.len()) as f64
    }
}

/// Wall `wall`'s binned pressure force (N), summed over the stats records with `t0 <= time
/// < t1` and gathered by `key(bin centre (m), the step's bins)`; with the bin edge (m) and
/// the number of records summed. Errors where a record in the window has no bins for that
/// wall, or the window holds no record.
pub fn binned_wall_force<K: Ord>(
    run: &RunFile,
    wall: usize,
    (t0, t1): (f64, f64),
    key: impl Fn([f64; 3], &WallPressureRecord) -> K,
) -> Result<(BTreeMap<K, f64>, f64, usize), String> {
    let path = run.path.display();
    let mut force = BTreeMap::new();
    let (mut bin_m, mut steps) = (0.0, 0usize);
    for s in run.stats.iter().filter(|s| s.time_s >= t0 && s.time_s < t1) {
        let bins = s
            .walls
            .get(wall)
            .and_then(|w| w.pressure.as_ref())
            .ok_or(format!(
                "{path}: wall {wall} is not binned at t = {:e} s",
                s.time_s
            ))?;
        bin_m = bins.bin_m;
        steps += 1;
        for k in 0..bins.i.len() {
            *force.entry(key(bins.bin_centre(k), bins)).or_insert(0.0) +=
                bins.pressure_pa[k] * bin_m * bin_m;
        }
    }
    if steps == 0 {
        return Err(format!("{path}: no stats record in {t0:e}..{t1:e} s"));
    }
    Ok((force, bin_m, steps))
}

/// The rings of wall `wall` (its index in the scene's `walls`) whose middle lies inside
/// `r_max_m`, time-averaged over the stats records with `t0 <= time < t1`. Errors where a
/// record in the window has no bins for that wall, or the window holds no record.
pub fn wall_pressure_rings(
    run: &RunFile,
    wall: usize,
    (t0, t1): (f64, f64),
    r_max_m: f64,
) -> Result<PressureRings, String> {
    // Force (N) on each folded bin (at |u|, |v| along the bins' own axes), summed over the
    // window's steps.
    let dot = |c: [f64; 3], axis: [f64; 3]| c[0] * axis[0] + c[1] * axis[1] + c[2] * axis[2];
    let (force, bin_m, steps) = binned_wall_force(run, wall, (t0, t1), |c, bins| {
        (
            (dot(c, bins.u_axis).abs() / bins.bin_m) as usize,
            (dot(c, bins.v_axis).abs() / bins.bin_m) as usize,
        )
    })?;
    let count = (r_max_m / bin_m).round() as usize;
    let mut rings: Vec<PressureRing> = (0..count)
        .map(|k| PressureRing {
            mid_radius_m: (k as f64 + 0.5) * bin_m,
            bins: Vec::new(),
            mean_pressure_pa: 0.0,
        })
        .collect();
    for i in 0..=count {
        for j in 0..=count {
            let k = (i as f64 + 0.5).hypot(j as f64 + 0.5) as usize;
            let Some(ring) = rings.get_mut(k) else {
                continue;
            };
            let f = force.get(&(i, j)).copied().unwrap_or(0.0);
            ring.mean_pressure_pa += f / (steps as f64 * bin_m * bin_m);
            ring.bins.push((i, j));
        }
    }
    for ring in &mut rings {
        ring.mean_pressure_pa /= ring.bins.len() as f64;
    }
    Ok(PressureRings {
        bin_m,
        steps,
        rings,
    })
}
