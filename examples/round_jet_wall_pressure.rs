//! The wall pressure under a round jet on a rigid plate, ring by ring, against the
//! axisymmetric free-streamline solution: a chart and a table.
//!
//! ```sh
//! cargo run --release --example round_jet_wall_pressure -- docs/accuracy/round_jet_wall_pressure \
//!     tests/data/round_jet/wall_pressure.csv 60e-6 150e-6 f9.mcap 10e-6 60e-6 f7.mcap
//! ```
//! After the output path and the reference table come triples: the time window (s) over
//! which the bins are averaged, then the recording. Each recording is of a scene whose first
//! fluid body is a round jet (a cylinder along the plate's normal through the origin) and
//! whose first wall is binned (`output.wall_pressure`); quarter and half models are folded
//! over their symmetry planes (bins at |x|, |z|). Its density, speed, radius and sound speed
//! are read from the scene the recording carries (a Mie-Gruneisen water with S = 0).
//!
//! Each ring is one bin wide, by its bin centre's distance from the axis, out to 3 a; its
//! pressure is divided by the stagnation pressure `p_s` of the compressible Bernoulli
//! equation for that equation of state, `p_s = rho0 c0^2 (1 - sqrt(1 - M^2))` (M = v / c0;
//! docs/validation.md, F5). Two reference curves per recording, each averaged over the same
//! bins as the ring (10 x 10 points a bin):
//! - the incompressible solution `P(r) = p / (1/2 rho v^2)` (tests/data/round_jet/
//!   wall_pressure.csv, computed by free_streamline.py beside it), its shape kept: `P(r)`;
//! - the same solution's wall speed `q^2 = v^2 (1 - P)` carried through the compressible
//!   Bernoulli equation: `(1 - sqrt(1 - M^2 P)) / (1 - sqrt(1 - M^2))`. This keeps the
//!   incompressible flow's geometry and corrects only the pressure-speed law; the geometry
//!   itself changes at order M^2 too, so at Mach 0.5 the curve is an estimate, not a
//!   solution. At low Mach the two curves coincide.

use std::path::PathBuf;

mod common;

use kerf::record::reader::RunFile;
use kerf::scene::SceneFile;
use kerf::scene::schema::{FluidEos, FluidShape, Material};

/// The reference table: (r / a, p / (1/2 rho v^2)) rows, linear between them, 0 beyond.
fn read_reference(path: &str) -> Result<Vec<(f64, f64)>, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.starts_with('#') || line.starts_with("r_over_a") || line.trim().is_empty() {
            continue;
        }
        let row = line
            .split_once(',')
            .and_then(|(r, p)| Some((r.trim().parse().ok()?, p.trim().parse().ok()?)))
            .ok_or(format!("{path}:{}: not two numbers: {line}", n + 1))?;
        rows.push(row);
    }
    if rows.len() < 2 {
        return Err(format!("{path}: fewer than two rows").into());
    }
    Ok(rows)
}

fn interpolate(table: &[(f64, f64)], r: f64) -> f64 {
    match table.iter().position(|&(x, _)| x >= r) {
        Some(0) => table[0].1,
        Some(k) => {
            let ((x0, p0), (x1, p1)) = (table[k - 1], table[k]);
            p0 + (p1 - p0) * (r - x0) / (x1 - x0)
        }
        None => 0.0,
    }
}

/// The jet's density (kg/m^3), speed (m/s), radius (m) and sound speed (m/s).
fn round_jet(file: &str, scene: &SceneFile) -> Result<[f64; 4], String> {
    let (jet, material) = scene
        .scene
        .first_fluid()
        .ok_or(format!("{file}: the scene has no fluid body"))?;
    let FluidShape::Cylinder { diameter, .. } = jet.shape else {
        return Err(format!("{file}: fluid '{}' is not a round jet", jet.name));
    };
    let Material::Fluid {
        density,
        eos: FluidEos::MieGruneisen {
            sound_speed, slope, ..
        },
        ..
    } = material
    else {
        return Err(format!(
            "{file}: fluid '{}' is not Mie-Gruneisen water",
            jet.name
        ));
    };
    if *slope != 0.0 {
        return Err(format!(
            "{file}: the stagnation pressure here is for S = 0; the water has S = {slope}"
        ));
    }
    let v = (jet.velocity.0.powi(2) + jet.velocity.1.powi(2) + jet.velocity.2.powi(2)).sqrt();
    Ok([*density, v, diameter / 2.0, *sound_speed])
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: round_jet_wall_pressure OUT REFERENCE.csv (T0 T1 FILE.mcap)...";
    if args.len() < 5 || !(args.len() - 2).is_multiple_of(3) {
        return Err(usage.into());
    }
    let out = PathBuf::from(&args[0]);
    let reference = read_reference(&args[1])?;
    let mut series = Vec::new();
    let mut csv = String::from(
        "jet_speed_m_s,ring_mid_r_over_a,bins,p_over_ps,incompressible_shape,bernoulli_mapped\n",
    );
    for case in args[2..].chunks(3) {
        let (t0, t1): (f64, f64) = (case[0].parse()?, case[1].parse()?);
        let file = &case[2];
        let run = RunFile::open(file)?;
        let source = run
            .scene_source
            .clone()
            .ok_or(format!("{file}: the recording carries no scene"))?;
        let scene = SceneFile::parse(file, source)?;
        let [rho0, v, a, c0] = round_jet(file, &scene)?;
        let m2 = (v / c0).powi(2);
        let p_s = rho0 * c0 * c0 * (1.0 - (1.0 - m2).sqrt());
        let rings = kerf::measure::wall_pressure_rings(&run, 0, (t0, t1), 3.0 * a)?;
        let mapped = |p: f64| (1.0 - (1.0 - m2 * p).sqrt()) / (1.0 - (1.0 - m2).sqrt());
        let mut kerf_line = Vec::new();
        let (mut shape_line, mut mapped_line) = (Vec::new(), Vec::new());
        for ring in &rings.rings {
            let r = ring.mid_radius_m / a;
            let m = ring.mean_pressure_pa / p_s;
            let e = rings.mean_over_ring(ring, |r| interpolate(&reference, r / a));
            let b = rings.mean_over_ring(ring, |r| mapped(interpolate(&reference, r / a)));
            csv.push_str(&format!(
                "{v},{r:.4},{},{m:.5},{e:.5},{b:.5}\n",
                ring.bins.len()
            ));
            kerf_line.push((r, m));
            shape_line.push((r, e));
            mapped_line.push((r, b));
        }
        let (steps, bin_m) = (rings.steps, rings.bin_m);
        let rings = rings.rings.len();
        println!(
            "{file}: {v} m/s (M {:.3}), p_s {:.4e} Pa, {steps} steps averaged, {rings} rings of {:.1} um",
            m2.sqrt(),
            p_s,
            bin_m * 1e6
        );
        series.push((
            format!(
                "kerf, {v} m/s (M {:.2}), {:.1} um bins",
                m2.sqrt(),
                bin_m * 1e6
            ),
            kerf_line,
        ));
        // Each reference curve once (averaged over the first recording's bins that have
        // it; the table has each recording's own): the incompressible one, and the mapped
        // one for a jet fast enough for it to differ from it by more than the line's width.
        let mapped_name = format!(
            "its wall speed through compressible Bernoulli, M {:.2}",
            m2.sqrt()
        );
        let drawn = |name: &str| series.iter().any(|(n, _)| n == name);
        let incompressible_name = "free-streamline solution (incompressible)";
        let (draw_shape, draw_mapped) = (
            !drawn(incompressible_name),
            m2 > 0.01 && !drawn(&mapped_name),
        );
        if draw_shape {
            series.push((incompressible_name.into(), shape_line));
        }
        if draw_mapped {
            series.push((mapped_name, mapped_line));
        }
    }
    common::write_chart_and_table(
        &out,
        [
            "Round jet on a rigid plate: wall pressure by ring",
            "distance from the jet axis r / a",
            "wall pressure / stagnation pressure p_s",
            "rings one bin wide, time-mean; references averaged over the same bins (tests/data/round_jet/wall_pressure.csv)",
        ],
        series,
        &csv,
    )
}
