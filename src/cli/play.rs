//! `kerf play FILE`: read a recording back and summarise it.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::run::print_summary;
use super::thousands;
use crate::error::KerfError;
use crate::record::messages::StatsRecord;
use crate::record::reader::RunFile;

/// Says on stderr what of a recording was skipped as damaged (every mode, so a CSV or JSON
/// reader is told too).
pub fn warn_damage(run: &RunFile) {
    for d in &run.damaged {
        eprintln!("warning: {}: {d}; the rest plays", run.path.display());
    }
}

pub fn play(
    file: &Path,
    csv: Option<PathBuf>,
    json: bool,
    at: Option<f64>,
    rows: usize,
) -> Result<i32, KerfError> {
    let run = RunFile::open(file)?;
    warn_damage(&run);
    if json {
        let value = match &run.results {
            Some(r) => serde_json::to_value(r).expect("results serialise"),
            None => serde_json::json!({
                "status": "incomplete",
                "reason": run.truncated.clone().unwrap_or_default(),
                "last_stats": run.stats.last(),
            }),
        };
        println!("{}", serde_json::to_string_pretty(&value).expect("json"));
        return Ok(0);
    }
    if let Some(path) = csv {
        write_csv(&run.stats, &path)?;
        if path.as_os_str() != "-" {
            eprintln!("wrote {} stats rows to {}", run.stats.len(), path.display());
        }
        return Ok(0);
    }
    if let Some(t) = at {
        let end = run.stats.last().map_or(0.0, |s| s.time_s);
        if t > end * (1.0 + 1e-9) {
            return Err(KerfError::Usage(format!(
                "{}: --at {t:e} s is past the recording's end ({end:e} s)",
                file.display()
            )));
        }
        print_snapshot(&run, t);
        return Ok(0);
    }

    match &run.metadata {
        Some(m) => println!(
            "recording {} | kerf {}{} | scene '{}' ({}) | {} threads | started {}",
            file.display(),
            m.kerf_version,
            if m.kerf_commit.is_empty() {
                String::new()
            } else {
                format!(" (commit {})", m.kerf_commit)
            },
            m.scene,
            m.scene_file,
            m.threads,
            m.started_utc
        ),
        None => println!("recording {}", file.display()),
    }
    println!(
        "  {} messages: {} stats, {} events, {} node / {} element / {} particle snapshots, {} surface updates",
        thousands(run.message_count),
        thousands(run.stats.len()),
        run.events.len(),
        run.node_snapshots.len(),
        run.element_snapshots.len(),
        run.particle_snapshots.len(),
        run.surface_updates
    );
    if let Some(t) = &run.truncated {
        println!("  warning: incomplete recording: {t}; showing what was written");
    }
    if let Some(r) = &run.results {
        print_summary(r, None);
    }
    if !run.stats.is_empty() {
        println!("stats:");
        println!(
            "  {:>8} {:>12} {:>10} {:>12} {:>12} {:>12} {:>12} {:>9} {:>10}",
            "step",
            "time_s",
            "dt_s",
            "kinetic_j",
            "internal_j",
            "hourglass_j",
            "total_j",
            "error_%",
            "vmax_m_s"
        );
        let n = run.stats.len();
        let rows = rows.max(2).min(n);
        for k in 0..rows {
            let i = if rows == 1 {
                0
            } else {
                k * (n - 1) / (rows - 1)
            };
            let s = &run.stats[i];
            println!(
                "  {:>8} {:>12.4e} {:>10.3e} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e} {:>9.3} {:>10.4}",
                s.step,
                s.time_s,
                s.dt_s,
                s.kinetic_energy_j,
                s.internal_energy_j,
                s.hourglass_energy_j,
                s.total_energy_j,
                100.0 * s.energy_balance_error,
                s.max_speed_m_s
            );
        }
        print_fluid_table(&run.stats, rows);
        print_stage_summary(&run.stats);
    }
    if !run.events.is_empty() {
        println!("events:");
        for e in run.events.iter().take(40) {
            println!(
                "  step {:>8} t {:.6e} s  {:<26} {}",
                e.step, e.time_s, e.kind, e.message
            );
        }
        if run.events.len() > 40 {
            println!("  ... {} more", run.events.len() - 40);
        }
    }
    for (topic, values) in &run.user {
        println!("user channel {topic}: {} messages", values.len());
    }
    Ok(0)
}

fn print_snapshot(run: &RunFile, t: f64) {
    for body in run.body_names() {
        let (nodes, elements) = run.snapshot_at(&body, t);
        println!("body '{body}':");
        if let Some(s) = nodes {
            match s.cloud.columns() {
                Ok(c) => {
                    let speed = c.get("speed").unwrap_or(&[]);
                    let disp = c.get("displacement").unwrap_or(&[]);
                    let (imax, vmax) = argmax(speed);
                    let (_, dmax) = argmax(disp);
                    let y = c.get("y").unwrap_or(&[]);
                    let (ymin, ymax) = range_of(y);
                    println!(
                        "  nodes at t = {:.6e} s: {} nodes; max speed {:.4e} m/s (node {imax}); max displacement {:.4e} m; y from {:.6e} to {:.6e} m",
                        s.time_s,
                        c.len(),
                        vmax,
                        dmax,
                        ymin,
                        ymax
                    );
                }
                Err(e) => println!("  nodes: cannot decode ({e})"),
            }
        }
        if let Some(s) = elements {
            match s.cloud.columns() {
                Ok(c) => {
                    let (ivm, vm) = argmax(c.get("von_mises").unwrap_or(&[]));
                    let p = c.get("pressure").unwrap_or(&[]);
                    let (pmin, pmax) = range_of(p);
                    let (_, eq) = argmax(c.get("equivalent_strain").unwrap_or(&[]));
                    let at = |name: &str| value_at(&c, name, ivm);
                    println!(
                        "  elements at t = {:.6e} s: {} elements; max von Mises {:.4e} Pa (element {ivm} at ({:.4e}, {:.4e}, {:.4e}) m); pressure {:.4e} .. {:.4e} Pa; max equivalent strain {:.4e}",
                        s.time_s,
                        c.len(),
                        vm,
                        at("x"),
                        at("y"),
                        at("z"),
                        pmin,
                        pmax,
                        eq
                    );
                    if let (Some(ep), Some(dmg), Some(eroded)) =
                        (c.get("plastic_strain"), c.get("damage"), c.get("eroded"))
                    {
                        let (iep, max_ep) = argmax(ep);
                        let (_, max_damage) = argmax(dmg);
                        let deleted = eroded.iter().filter(|e| **e > 0.5).count();
                        println!(
                            "    max plastic strain {max_ep:.4} (element {iep}); max damage {max_damage:.4}; {deleted} elements deleted"
                        );
                    }
                }
                Err(e) => println!("  elements: cannot decode ({e})"),
            }
        }
        let particles = run.particles_at(&body, t);
        if let Some(s) = particles {
            match s.cloud.columns() {
                Ok(c) => {
                    let (imax, vmax) = argmax(c.get("speed").unwrap_or(&[]));
                    let (ip, pmax) = argmax(c.get("pressure").unwrap_or(&[]));
                    let rho = c.get("density").unwrap_or(&[]);
                    let (rmin, rmax) = range_of(rho);
                    let at = |name: &str| value_at(&c, name, ip);
                    println!(
                        "  particles at t = {:.6e} s: {} particles; max speed {:.4e} m/s (particle {imax}); max pressure {:.4e} Pa \
                         (particle {ip} at ({:.4e}, {:.4e}, {:.4e}) m); density {:.2} .. {:.2} kg/m^3",
                        s.time_s,
                        c.len(),
                        vmax,
                        pmax,
                        at("x"),
                        at("y"),
                        at("z"),
                        rmin,
                        rmax
                    );
                }
                Err(e) => println!("  particles: cannot decode ({e})"),
            }
        }
        if nodes.is_none() && elements.is_none() && particles.is_none() {
            println!("  no snapshots recorded");
        }
    }
}

/// The SPH summaries of each fluid at evenly spaced records.
fn print_fluid_table(stats: &[StatsRecord], rows: usize) {
    let Some(first) = stats.first() else { return };
    for (f, fluid) in first.fluids.iter().enumerate() {
        println!(
            "fluid '{}' ({} particles):\n  {:>8} {:>12} {:>12} {:>12} {:>12} {:>10} {:>14} {:>9}",
            fluid.name,
            fluid.particles,
            "step",
            "time_s",
            "kinetic_j",
            "max_p_pa",
            "min_p_pa",
            "rho_err_%",
            "neighbours",
            "clump_%"
        );
        let n = stats.len();
        let rows = rows.max(2).min(n);
        for k in 0..rows {
            let s = &stats[if rows == 1 {
                0
            } else {
                k * (n - 1) / (rows - 1)
            }];
            let Some(x) = s.fluids.get(f) else { continue };
            println!(
                "  {:>8} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e} {:>10.3} {:>14} {:>9.2}",
                s.step,
                s.time_s,
                x.kinetic_energy_j,
                x.max_pressure_pa,
                x.min_pressure_pa,
                100.0 * x.max_density_error,
                format!(
                    "{}/{:.1}/{}",
                    x.neighbours_min, x.neighbours_mean, x.neighbours_max
                ),
                100.0 * x.clumped_fraction
            );
        }
    }
}

/// Column `name` of row `i`, NaN where absent.
fn value_at(c: &crate::record::foxglove::Columns, name: &str, i: usize) -> f64 {
    c.get(name)
        .and_then(|v| v.get(i))
        .copied()
        .unwrap_or(f64::NAN)
}

/// Smallest and largest value.
fn range_of(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

fn argmax(v: &[f64]) -> (usize, f64) {
    v.iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(bi, bv), (i, x)| {
            if *x > bv { (i, *x) } else { (bi, bv) }
        })
}

/// All stats as CSV, one column per field of the records (`record::columns`): the run's
/// scalars, then per body, wall, body pair and fluid. A column that appears later in the
/// run (a body pair once the broad phase meets it) is blank in the rows before.
pub fn write_csv(stats: &[StatsRecord], path: &Path) -> Result<(), KerfError> {
    let mut out: Box<dyn Write> = if path.as_os_str() == "-" {
        Box::new(std::io::stdout().lock())
    } else {
        Box::new(std::io::BufWriter::new(
            std::fs::File::create(path)
                .map_err(|e| KerfError::io_in("cannot create", path.to_path_buf(), e))?,
        ))
    };
    let io = |e: std::io::Error| KerfError::io(path.to_path_buf(), e);
    let rows: Vec<Vec<(String, serde_json::Value)>> =
        stats.iter().map(crate::record::columns::leaves).collect();
    let mut header: Vec<&str> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (k, _) in rows.iter().flatten() {
        if seen.insert(k.as_str()) {
            header.push(k);
        }
    }
    let mut write = || -> std::io::Result<()> {
        if rows.is_empty() {
            return Ok(());
        }
        writeln!(out, "{}", header.join(","))?;
        for row in &rows {
            let by_name: std::collections::HashMap<&str, &serde_json::Value> =
                row.iter().map(|(k, v)| (k.as_str(), v)).collect();
            let cells: Vec<String> = header
                .iter()
                .map(|h| crate::record::columns::cell(by_name.get(h).copied()))
                .collect();
            writeln!(out, "{}", cells.join(","))?;
        }
        out.flush()
    };
    match write() {
        // A reader that stopped early (`kerf play run.mcap --csv - | head`): quietly done.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe && path.as_os_str() == "-" => Ok(()),
        r => r.map_err(io),
    }
}

/// `kerf play --wall-pressure WALL`: the wall's binned pressure along the line of bins
/// `row` across (second index with `along_v` false, first with it true), one CSV row per
/// recorded step and bin: time_s, along_m (bin centre from the wall's point), pressure_pa.
pub fn wall_pressure_csv(
    file: &Path,
    wall: &str,
    along_v: bool,
    row: i32,
) -> Result<i32, KerfError> {
    let run = RunFile::open(file)?;
    warn_damage(&run);
    let binned: Vec<(f64, &crate::record::messages::WallPressureRecord)> = run
        .stats
        .iter()
        .filter_map(|s| {
            let w = s.walls.iter().find(|w| w.name == wall)?;
            Some((s.time_s, w.pressure.as_ref()?))
        })
        .collect();
    if binned.is_empty() {
        let walls: Vec<&str> = run
            .stats
            .first()
            .map(|s| s.walls.iter().map(|w| w.name.as_str()).collect())
            .unwrap_or_default();
        return Err(KerfError::Usage(format!(
            "{}: no binned pressure of wall '{wall}' (walls recorded: {}); the scene's output.wall_pressure names the walls to bin",
            file.display(),
            if walls.is_empty() {
                "none".to_string()
            } else {
                walls.join(", ")
            }
        )));
    }
    let mut out = std::io::stdout().lock();
    let mut write = || -> std::io::Result<()> {
        writeln!(out, "time_s,along_m,pressure_pa")?;
        for (t, b) in &binned {
            let mut line: Vec<(i32, f64)> = (0..b.i.len())
                .filter(|&k| {
                    if along_v {
                        b.i[k] == row
                    } else {
                        b.j[k] == row
                    }
                })
                .map(|k| (if along_v { b.j[k] } else { b.i[k] }, b.pressure_pa[k]))
                .collect();
            line.sort_by_key(|(k, _)| *k);
            for (k, p) in line {
                writeln!(out, "{t:e},{:e},{p:e}", (k as f64 + 0.5) * b.bin_m)?;
            }
        }
        out.flush()
    };
    match write() {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(0),
        r => r.map(|_| 0).map_err(|e| KerfError::io("-", e)),
    }
}

/// Where the recorded steps' time went: each stage's mean time per step, its share of
/// kerf's stages, its work per step and the rate it did it at.
fn print_stage_summary(stats: &[StatsRecord]) {
    let n = stats.len() as f64;
    let per_step = |k: usize| -> f64 {
        stats
            .iter()
            .map(|s| s.stage_time_s.get(k).copied().unwrap_or(0.0))
            .sum::<f64>()
            / n
    };
    let stages: Vec<(kerf_systems::SimSet, f64)> = kerf_systems::SimSet::ALL
        .iter()
        .enumerate()
        .map(|(k, s)| (*s, per_step(k)))
        .collect();
    let total: f64 = stages.iter().map(|(_, t)| t).sum();
    if total <= 0.0 {
        return;
    }
    let parts: Vec<String> = stages
        .iter()
        .filter(|(_, t)| *t > 0.0)
        .map(|(s, t)| format!("{} {:.1}%", s.name(), 100.0 * t / total))
        .collect();
    println!(
        "  time in kerf's stages (recorded steps): {}",
        parts.join(", ")
    );
    let mean = |f: &dyn Fn(&StatsRecord) -> f64| stats.iter().map(f).sum::<f64>() / n;
    let step_wall = mean(&|s| s.step_wall_s);
    if step_wall > 0.0 {
        println!(
            "  per step: {:.2} ms wall, {:.2} ms ({:.1}%) of it in kerf's stages, user systems in them included (the rest: the time step's choice, the clock, diagnostics and recording)",
            1e3 * step_wall,
            1e3 * total,
            100.0 * total / step_wall
        );
    }
    let pairs = mean(&|s| s.fluids.iter().map(|f| f.pair_interactions as f64).sum());
    let particles = mean(&|s| s.fluids.iter().map(|f| f.particles as f64).sum());
    let ghosts = mean(&|s| s.fluids.iter().map(|f| f.ghosts as f64).sum());
    let elements = mean(&|s| s.counts.elements_updated as f64);
    let points = mean(&|s| s.counts.points_integrated as f64);
    let contact_points = mean(&|s| s.counts.contact_points as f64);
    let contacts = mean(&|s| s.counts.contacts as f64);
    let rate = |work: f64, t: f64| if t > 0.0 { work / t } else { 0.0 };
    let k = |x: f64| thousands(x.round() as usize);
    println!(
        "  {:<16} {:>10} {:>7}  work per step (mean)",
        "stage", "ms/step", "share"
    );
    for (stage, t) in stages.iter().filter(|(_, t)| *t > 0.0) {
        use kerf_systems::SimSet as S;
        let work = match stage {
            S::NeighbourGrid if particles > 0.0 => {
                format!("{} particles, {} ghosts", k(particles), k(ghosts))
            }
            S::KernelSums if pairs > 0.0 => format!(
                "{} pair interactions ({:.2e} pairs/s)",
                k(pairs),
                rate(pairs, *t)
            ),
            S::StressUpdate if elements > 0.0 => format!(
                "{} elements ({:.2e} element-cycles/s)",
                k(elements),
                rate(elements, *t)
            ),
            S::Contact if contact_points > 0.0 => {
                format!(
                    "{} points searched, {} in contact",
                    k(contact_points),
                    k(contacts)
                )
            }
            S::Integrate if points > 0.0 => format!(
                "{} nodes and particles ({:.2e} points/s)",
                k(points),
                rate(points, *t)
            ),
            _ => String::new(),
        };
        println!(
            "  {:<16} {:>10.3} {:>6.1}%  {work}",
            stage.name(),
            1e3 * t,
            100.0 * t / total
        );
    }
    // The benchmark figures: the work over the whole step's wall time (scenes/bench/).
    let mut whole = Vec::new();
    if pairs > 0.0 {
        whole.push(format!(
            "{:.3e} pair interactions/s, {:.3e} particle-steps/s",
            rate(pairs, step_wall),
            rate(particles, step_wall)
        ));
    }
    if elements > 0.0 && pairs == 0.0 {
        whole.push(format!(
            "{:.3e} element-cycles/s",
            rate(elements, step_wall)
        ));
    }
    if step_wall > 0.0 && !whole.is_empty() {
        println!("  whole step: {}", whole.join(", "));
    }
}
