//! What the elements at the crater floor go through (issue 17, item 3): damage, plastic
//! strain, stress triaxiality and plastic strain rate over time for the elements under the
//! impact that were deleted last and those left most damaged, on an AWJ case.
//!
//! ```sh
//! cargo run --release --example crater_floor_history -- scenes/awj/default.ron 30 docs/crater_floor
//! ```
//! runs the case at the given element size (um; 30 here), follows every plate element whose
//! initial centre lies within one particle size of the predicted impact point and in the top
//! three element layers (a probe in the Record stage, every step), and writes
//! `<out>_damage.png`, `<out>_plastic_strain.png`, `<out>_triaxiality.png`,
//! `<out>_strain_rate.png` and `<out>.csv`. Triaxiality is -p / sigma_vm (pressure positive
//! in compression), charted while the element flows plastically (the CSV has every step):
//! it shows in what state of stress the floor fails. With the Al 7075 constants the
//! Johnson-Cook failure strain turns negative below -0.570, so whatever fails there fails
//! through the AWJ case's failure-strain floor.

use std::path::PathBuf;

use kerf::measure::ImpactTracker;
use kerf::plot::LineChart;
use kerf::prelude::*;
use kerf::scene::schema::Channel;
use kerf::systems::components::{ElementState, InitialPosition, MaterialState, Stress};
use kerf::systems::solid::SolidWorkspace;

/// One sample of a followed element.
#[derive(Clone, Copy, Debug)]
struct Sample {
    time_s: f64,
    damage: f64,
    plastic_strain: f64,
    triaxiality: f64,
    strain_rate_1_s: f64,
    eroded: bool,
}

/// The followed elements (slots) and their histories.
#[derive(Resource, Default)]
struct Followed {
    slots: Vec<usize>,
    history: Vec<Vec<Sample>>,
}

fn follow(
    clock: Res<SimClock>,
    ws: Res<SolidWorkspace>,
    mut followed: ResMut<Followed>,
    elements: Query<(&Stress, &MaterialState, &ElementState)>,
) {
    let followed = &mut *followed;
    for (k, &e) in followed.slots.iter().enumerate() {
        let Ok((stress, material, state)) = elements.get(ws.element_entity[e]) else {
            continue;
        };
        // Once deleted its fields stay as they were: one last sample marks the deletion.
        if followed.history[k].last().is_some_and(|s| s.eroded) {
            continue;
        }
        let vm = stress.0.von_mises();
        followed.history[k].push(Sample {
            time_s: clock.time_s,
            damage: material.damage,
            plastic_strain: material.equivalent_plastic_strain,
            triaxiality: if vm > 1e-3 {
                -stress.0.pressure() / vm
            } else {
                0.0
            },
            strain_rate_1_s: material.plastic_strain_rate,
            eroded: state.eroded,
        });
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: crater_floor_history SCENE ELEMENT_SIZE_UM OUT";
    let path = PathBuf::from(args.next().ok_or(usage)?);
    let size_um: f64 = args.next().ok_or(usage)?.parse()?;
    let out = PathBuf::from(args.next().ok_or(usage)?);
    let base = SceneFile::load(&path)?;
    let (case, _) = base.awj.clone().ok_or("the scene must be an AwjCase")?;
    let mut scene = SceneFile::from_awj_case(
        &path,
        base.source.clone(),
        case.at_element_size(size_um * 1e-6),
    )?;
    scene.scene.output.channels = vec![Channel::Stats, Channel::Events];
    let mut sim = Simulation::with_options(
        scene,
        SimOptions {
            output: OutputTarget::File(out.with_extension("mcap")),
            ..Default::default()
        },
    )?;
    // The plate elements near the predicted impact point, in its top three layers.
    let tracker = sim
        .world()
        .get_resource::<ImpactTracker>()
        .ok_or("the case has no impact measurement")?
        .clone();
    let (centre, reach, top) = (
        tracker.predicted_point,
        tracker.projectile_size_m,
        tracker.surface_y - 3.0 * size_um * 1e-6,
    );
    let slots: Vec<usize> = {
        let world = sim.world();
        let ws = world.resource::<SolidWorkspace>();
        let target = ws
            .bodies
            .iter()
            .find(|b| b.name == tracker.target)
            .ok_or("no target body")?;
        target
            .elements
            .clone()
            .map(|e| e as usize)
            .filter(|&e| {
                let c = ws.connectivity[e]
                    .iter()
                    .filter_map(|&n| world.get::<InitialPosition>(ws.node_entity[n as usize]))
                    .map(|p| p.0)
                    .sum::<DVec3>()
                    / 8.0;
                c.y > top && ((c.x - centre.x).powi(2) + (c.z - centre.z).powi(2)).sqrt() < reach
            })
            .collect()
    };
    println!("following {} elements under the impact", slots.len());
    let n = slots.len();
    sim.world_mut().insert_resource(Followed {
        slots,
        history: vec![Vec::new(); n],
    });
    sim.add_probe(follow);
    let results = sim.run(|_| {})?;
    println!("{}: {}", results.status, results.reason);
    let followed = sim.world().resource::<Followed>();
    // The crater floor: the last three deleted, and the three live ones most damaged.
    let mut eroded: Vec<(f64, usize)> = followed
        .history
        .iter()
        .enumerate()
        .filter_map(|(k, h)| h.last().filter(|s| s.eroded).map(|s| (s.time_s, k)))
        .collect();
    eroded.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut live: Vec<(f64, usize)> = followed
        .history
        .iter()
        .enumerate()
        .filter_map(|(k, h)| h.last().filter(|s| !s.eroded).map(|s| (s.damage, k)))
        .collect();
    live.sort_by(|a, b| b.0.total_cmp(&a.0));
    let chosen: Vec<(usize, String)> = eroded
        .iter()
        .take(3)
        .map(|&(t, k)| (k, format!("deleted at {:.3} us", t * 1e6)))
        .chain(
            live.iter()
                .take(3)
                .map(|&(d, k)| (k, format!("left with damage {d:.2}"))),
        )
        .collect();
    let mut csv = String::from(
        "element_slot,label,time_s,damage,plastic_strain,triaxiality,plastic_strain_rate_1_s,eroded\n",
    );
    for (k, label) in &chosen {
        for s in &followed.history[*k] {
            csv.push_str(&format!(
                "{},{label},{:e},{:.5},{:.5},{:.4},{:e},{}\n",
                followed.slots[*k],
                s.time_s,
                s.damage,
                s.plastic_strain,
                s.triaxiality,
                s.strain_rate_1_s,
                s.eroded as u8
            ));
        }
    }
    let caption = format!(
        "{} at {size_um} um; {} elements followed, {} of them deleted; status {}",
        path.display(),
        n,
        eroded.len(),
        results.status
    );
    type Field = fn(&Sample) -> f64;
    let fields: [(&str, &str, Field); 4] = [
        ("damage", "Johnson-Cook damage", |s| s.damage),
        ("plastic_strain", "equivalent plastic strain", |s| {
            s.plastic_strain
        }),
        ("triaxiality", "triaxiality -p / sigma_vm", |s| {
            s.triaxiality
        }),
        ("strain_rate", "plastic strain rate (1/s)", |s| {
            s.strain_rate_1_s
        }),
    ];
    for (name, label, field) in fields {
        let series = chosen
            .iter()
            .map(|(k, l)| {
                (
                    format!("{} ({l})", followed.slots[*k]),
                    followed.history[*k]
                        .iter()
                        // Triaxiality only while the element flows: the damage grows by
                        // d(eps_p) / eps_f(triaxiality), so only then does it matter (in
                        // the elastic dent under the jet's stagnation pressure -p / sigma_vm
                        // runs to -30 on a small deviator and would fill the chart).
                        .filter(|s| name != "triaxiality" || s.strain_rate_1_s > 0.0)
                        .map(|s| (s.time_s * 1e6, field(s)))
                        .collect(),
                )
            })
            .collect();
        let chart = LineChart {
            title: format!("Crater floor: {label} of the elements under the impact"),
            x_label: "time (us)".into(),
            y_label: label.into(),
            log_x: false,
            series,
            caption: caption.clone(),
            ..Default::default()
        };
        let file = PathBuf::from(format!("{}_{name}.png", out.display()));
        chart.render().save_png(&file)?;
        println!("wrote {}", file.display());
    }
    std::fs::write(out.with_extension("csv"), csv)?;
    println!("wrote {}", out.with_extension("csv").display());
    Ok(())
}
