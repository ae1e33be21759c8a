//! The abrasive particle's speed over time in several AWJ recordings (study cases), with the
//! time at which the jet's start-up shock meets the particle: a chart and a table.
//!
//! ```sh
//! cargo run --release --example speed_history -- docs/study/speed_history \
//!     docs/study/cases/g1_d0.5mm_rp0mm.mcap docs/study/cases/g1_d1.5mm_rp0mm.mcap
//! ```
//! Each argument is the recording of an AWJ case; its vertical distance d, jet speed,
//! particle speed and water sound speed are read from the case the recording carries.
//! Writes `<out>.png` and `<out>.csv` (time since the particle's release, speed along -y of
//! the body `abrasive`, per case).
//!
//! Why the shock: the jet's front starts at the plate (docs/model.md), so at t = 0 the
//! water column strikes it as a water hammer. The shock runs up the jet at `c0 - v_w` in
//! the lab frame (the reference water's `S = 0`: the shock speed is the sound speed; v_w the
//! jet speed) and meets the particle's lowest point, `d` above the plate and closing at `v_p`,
//! at `t = d / (c0 - v_w + v_p)`. The table gives that time for each case.
//!
//! A case with a jet run-up (`jet.run_up`, its recording has a `released` event at T) is
//! drawn against the time since its release (from half a microsecond before it), so that
//! it lines up with the others at the same distance; its particle starts `v_p T` higher and the shock meets it at
//! `(d + v_p T) / (c0 - v_w + v_p)`, before its release when `T > d / (c0 - v_w)`.

use std::path::PathBuf;

mod common;

use kerf::record::reader::RunFile;
use kerf::scene::SceneFile;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .ok_or("usage: speed_history OUT FILE.mcap ...")?,
    );
    let mut series = Vec::new();
    let mut csv = String::from("vertical_distance_mm,run_up_s,time_since_release_s,speed_m_s\n");
    for file in args {
        let run = RunFile::open(&file)?;
        let source = run
            .scene_source
            .clone()
            .ok_or(format!("{file}: the recording carries no scene"))?;
        let scene = SceneFile::parse(&file, source)?;
        let (case, _) = scene
            .awj
            .as_ref()
            .ok_or(format!("{file}: not the recording of an AWJ case"))?;
        let (_, sound_speed) = case
            .water()
            .ok_or(format!("{file}: the case has no water"))?;
        let (jet_speed, particle_speed) = (case.jet_speed(), case.abrasive_speed());
        let d_m = case.vertical_distance;
        let label = format!("{}", d_m * 1e3);
        let run_up_s = run
            .events
            .iter()
            .find(|e| e.kind == "released")
            .map_or(0.0, |e| e.time_s);
        let points: Vec<(f64, f64)> = run
            .stats
            .iter()
            .filter_map(|s| {
                let b = s.bodies.iter().find(|b| b.name == "abrasive")?;
                Some((s.time_s - run_up_s, -b.velocity_m_s[1]))
            })
            // Of the hold, only its last half microsecond: its speed is constant.
            .filter(|(t, _)| *t >= -0.5e-6)
            .collect();
        for (t, v) in &points {
            csv.push_str(&format!("{label},{:e},{t:e},{v:.2}\n", run_up_s));
        }
        let closing = sound_speed - jet_speed + particle_speed;
        let shock_s = (d_m + particle_speed * run_up_s) / closing - run_up_s;
        let name = if run_up_s > 0.0 {
            format!("d {label} mm, run-up {:.1} us", run_up_s * 1e6)
        } else {
            format!("d {label} mm")
        };
        println!(
            "{name}: the start-up shock meets the particle at {:.2} us (from its release)",
            shock_s * 1e6
        );
        series.push((
            format!("{name} (shock at {:.2} us)", shock_s * 1e6),
            points.iter().map(|(t, v)| (t * 1e6, *v)).collect(),
        ));
    }
    common::write_chart_and_table(
        &out,
        [
            "Abrasive particle speed on the jet axis (R_p 0, 90 deg)",
            "time since the particle's release (us)",
            "particle speed toward the plate (m/s)",
            "kerf at 30 um, quarter model; shock: (d + v_p T) / (c0 - v_w + v_p) - T, the jet's start-up water hammer meeting the particle (T the run-up)",
        ],
        series,
        &csv,
    )
}
