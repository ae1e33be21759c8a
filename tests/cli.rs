//! The `kerf` command line: check, run, play (summary, CSV, JSON, snapshot figures) and
//! its exit codes.

use crate::common::*;

#[test]
fn check_describes_the_run() {
    let (code, out, err) = kerf(&["check", "scenes/quickstart.ron"]);
    assert_eq!(code, Some(0), "{err}");
    for needle in [
        "valid",
        "min Jacobian ratio",
        "time step: stable",
        "steps",
        "memory: about",
        "StressUpdate: kerf_systems::solid::stress_update::hex8_stress_update",
        "NeighbourGrid: (not scheduled",
    ] {
        assert!(out.contains(needle), "missing '{needle}' in:\n{out}");
    }
}

/// A reader that closes kerf's output early (`kerf check scene | head -1`) ends kerf
/// quietly with code 0, not with a broken-pipe panic and its backtrace.
#[test]
fn a_closed_output_pipe_ends_the_command_quietly() {
    // Closed before kerf has printed anything: checking the reference case takes seconds.
    let out = with_stdout_closed(&["check", "scenes/awj/default.ron"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}

/// Runs kerf with its standard output closed at once (a reader that went away).
fn with_stdout_closed(args: &[&str]) -> std::process::Output {
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_kerf"))
        .args(args)
        .current_dir(repo())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

/// `kerf run -q SCENE --out REC`, which must succeed; its standard output.
fn run_quietly(scene: &str, rec: &str) -> String {
    let (code, out, err) = kerf(&["run", "-q", scene, "--out", rec]);
    assert_eq!(code, Some(0), "{err}");
    out
}

/// `kerf play --csv` carries the body-on-body contact of each pair, every row as long as
/// the header.
#[test]
fn the_stats_csv_has_the_body_contact_columns() {
    let rec = out_path("cli_contact_csv");
    let rec_s = rec.to_str().unwrap();
    run_quietly("scenes/validation/c3_sliding_friction.ron", rec_s);
    let (code, csv, err) = kerf(&["play", rec_s, "--csv", "-"]);
    assert_eq!(code, Some(0), "{err}");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let force = header
        .iter()
        .position(|h| h.ends_with(".normal_force_n") && h.contains('/'))
        .unwrap_or_else(|| panic!("no contact column in {header:?}"));
    let mut peak = 0.0f64;
    for row in lines {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{row}");
        if !cells[force].is_empty() {
            peak = peak.max(cells[force].parse::<f64>().unwrap());
        }
    }
    assert!(
        peak > 0.0,
        "the block rests on the plate: {}",
        header[force]
    );
}

/// `kerf run scene | head -1`: the reader goes, the run carries on to a complete recording.
#[test]
fn a_run_whose_reader_has_gone_still_finishes_its_recording() {
    let rec = out_path("cli_closed_reader");
    let rec_s = rec.to_str().unwrap();
    let out = with_stdout_closed(&[
        "run",
        "-q",
        "scenes/validation/s1_bar_impact.ron",
        "--out",
        rec_s,
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
    let file = kerf::record::reader::RunFile::open(&rec).unwrap();
    assert_eq!(file.results.expect("the run finished").status, "stopped");
}

/// Output to a full device (`> /dev/full`, Linux): an error line and code 1, not a panic's
/// backtrace.
#[test]
fn a_full_output_device_is_an_error_not_a_panic() {
    use std::process::{Command, Stdio};
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("no /dev/full here: nothing to check");
        return;
    };
    let out = Command::new(env!("CARGO_BIN_EXE_kerf"))
        .args(["check", "scenes/quickstart.ron"])
        .current_dir(repo())
        .stdout(Stdio::from(full))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write the output"), "{err}");
}

#[test]
fn run_then_play_in_every_form() {
    let rec = out_path("cli_run");
    let rec_s = rec.to_str().unwrap();
    let out = run_quietly("scenes/validation/s1_bar_impact.ron", rec_s);
    assert!(
        out.contains("stopped: body 'bar' left contact") && out.contains("recording:"),
        "{out}"
    );

    let (code, out, _) = kerf(&["play", rec_s]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("stats:")
            && out.contains("contact_begin")
            && out.contains("time in kerf's stages")
            && out.contains("ms wall")
            && out.contains("element-cycles/s")
            && out.contains("points searched"),
        "{out}"
    );

    let (code, csv, _) = kerf(&["play", rec_s, "--csv", "-"]);
    assert_eq!(code, Some(0));
    let file = kerf::record::reader::RunFile::open(&rec).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), file.stats.len() + 1);
    assert!(lines[0].starts_with("step,time_s,dt_s") && lines[0].contains("wall.normal_force_n"));
    // The columns come from the record's fields: every field is there, with its value.
    let header: Vec<&str> = lines[0].split(',').collect();
    let last: Vec<&str> = lines.last().unwrap().split(',').collect();
    let at = |name: &str| -> f64 {
        let i = header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
        last[i].parse().unwrap()
    };
    let s = file.stats.last().unwrap();
    assert_eq!(at("kinetic_energy_j"), s.kinetic_energy_j);
    assert_eq!(at("bar.velocity_m_s[0]"), s.bodies[0].velocity_m_s[0]);
    assert_eq!(at("bar.eroded_volume_m3"), s.bodies[0].eroded_volume_m3);
    assert_eq!(
        at("counts.elements_updated"),
        s.counts.elements_updated as f64
    );
    assert_eq!(at("wall.normal_force_n"), s.walls[0].normal_force_n);

    let (code, json, _) = kerf(&["play", rec_s, "--json"]);
    assert_eq!(code, Some(0));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["status"], "stopped");
    assert_eq!(v["bodies"][0]["name"], "bar");

    let (code, out, _) = kerf(&["play", rec_s, "--at", "1.5e-6"]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("max von Mises") && out.contains("max speed"),
        "{out}"
    );
}

#[test]
fn exit_codes_say_what_went_wrong() {
    let rec = out_path("cli_unstable");
    let (code, out, err) = kerf(&[
        "run",
        "-q",
        "scenes/validation/unstable_time_step.ron",
        "--out",
        rec.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(3), "numerical failure: {out}");
    // The failure on stderr, where a script watching the run looks; the summary on stdout.
    assert!(
        err.contains("FAILED (unstable_time_step) at step 0"),
        "{err}"
    );
    assert!(!out.contains("FAILED") && out.contains("failed:"), "{out}");
    let (code, _, err) = kerf(&["run", "no/such/scene.ron"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no/such/scene.ron") && err.contains("cannot read"));
    let (code, _, err) = kerf(&["play", "no/such/run.mcap"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no/such/run.mcap"));
}

/// `kerf fidelity`: two model choices of the particle alone at 80 um, the table and the
/// chart, the reduced row compared with the whole elastic one, `kerf check` naming the
/// choice, and a second call that reruns nothing.
#[test]
fn fidelity_charts_model_choices_and_resumes() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("kerf-fidelity");
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let args = [
        "fidelity",
        "scenes/awj/default_no_jet.ron",
        "--sizes",
        "80",
        "--models",
        "elastic-full,rigid-quarter",
        "--out",
        d,
    ];
    let (code, out, err) = kerf(&args);
    assert_eq!(code, Some(0), "{out}\n{err}");
    let csv = std::fs::read_to_string(dir.join("fidelity.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert!(rows[0].contains("impact_velocity_vs_full_pct"), "{csv}");
    let quarter = rows
        .iter()
        .find(|r| r.starts_with("rigid-quarter_80um"))
        .unwrap();
    // No water: the same impact velocity as the whole elastic model, to the digits shown.
    let cells: Vec<&str> = quarter.split(',').collect();
    let dv: f64 = cells[9].parse().unwrap();
    assert!(dv.abs() < 1e-3, "{quarter}");
    assert!(std::fs::metadata(dir.join("fidelity.png")).unwrap().len() > 10_000);
    // The chart beside it as SVG, each point labelled with its element size.
    let svg = std::fs::read_to_string(dir.join("fidelity.svg")).unwrap();
    assert!(svg.contains("80 µm"), "no point label in the SVG");
    let (code, out, _) = kerf(&args);
    assert_eq!(code, Some(0));
    assert_eq!(out.matches("finished before").count(), 2, "{out}");
    // Quiet: the closing line only.
    let quiet: Vec<&str> = args.iter().copied().chain(["-q"]).collect();
    let (code, out, _) = kerf(&quiet);
    assert_eq!(code, Some(0));
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(out.starts_with("table "), "{out}");
    let (code, _, err) = kerf(&[
        "fidelity",
        "scenes/awj/default_no_jet.ron",
        "--models",
        "rigid-eighth",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("rigid-eighth"), "{err}");
    let (code, out, _) = kerf(&["check", "scenes/awj/default.ron"]);
    assert_eq!(code, Some(0));
    assert!(out.contains("model: "), "{out}");
    // The plate's failure model, in words (docs/model.md, "The failure model").
    assert!(
        out.contains("failure: Johnson-Cook indicator; no damage below a triaxiality of -0.3333")
            && out.contains("crack band, G_f 9000 J/m^2"),
        "{out}"
    );
}

/// Arguments that would do harm or mislead are refused by the parser or before anything is
/// written (exit 2): a scene given as the recording to write, a thread count of 0 or far
/// past the cores, a snapshot time past the recording or not a number, output flags that
/// exclude each other.
#[test]
fn harmful_or_misleading_arguments_are_refused() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("kerf-tests")
        .join("cli-refusals");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.ron");
    std::fs::copy(repo().join("scenes/validation/s1_bar_impact.ron"), &scene).unwrap();
    let before = std::fs::read(&scene).unwrap();
    let scene_s = scene.to_str().unwrap();
    let (code, _, err) = kerf(&["run", "-q", scene_s, "--out", scene_s]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("is not a kerf recording"), "{err}");
    assert_eq!(
        std::fs::read(&scene).unwrap(),
        before,
        "the scene was touched"
    );
    for threads in ["0", "100000"] {
        let (code, _, err) = kerf(&["run", "-q", scene_s, "--threads", threads]);
        assert_eq!(code, Some(2), "--threads {threads}: {err}");
        assert!(err.contains("--threads"), "{err}");
    }
    // A recording is written, then written over (an earlier recording may be replaced).
    let rec = dir.join("run.mcap");
    let rec_s = rec.to_str().unwrap();
    for _ in 0..2 {
        let (code, _, err) = kerf(&["run", "-q", scene_s, "--out", rec_s]);
        assert_eq!(code, Some(0), "{err}");
    }
    for at in ["1", "NaN", "-1e-6", "inf"] {
        let (code, out, err) = kerf(&["play", rec_s, &format!("--at={at}")]);
        assert_eq!(code, Some(2), "--at {at}: {out}{err}");
        assert!(err.contains("--at"), "{err}");
    }
    for flags in [
        &["--json", "--csv", "-"][..],
        &["--at", "1e-6", "--json"],
        &["--csv", "-", "--vtk", "x"],
        &["--picture-times", "1e-6"],
    ] {
        let mut args = vec!["play", rec_s];
        args.extend_from_slice(flags);
        let (code, _, err) = kerf(&args);
        assert_eq!(code, Some(2), "{flags:?}: {err}");
    }
}

/// `kerf play --wall-pressure WALL`: the F5 jet's first microseconds on the plate, the
/// binned pressure along the line of bins next to the axis as CSV (one row per recorded
/// step and bin, the bins in order along the line, the pressure the plate's); an unbinned
/// wall is refused with exit 2, naming the walls recorded.
#[test]
fn the_wall_pressure_exports_along_a_line() {
    let scene = out_path("cli_f5_short.ron");
    let source = std::fs::read_to_string(scene_path("validation/f5_jet_on_plate.ron"))
        .unwrap()
        .replace("end_time: 36e-6", "end_time: 2e-6");
    std::fs::write(&scene, source).unwrap();
    let rec = out_path("cli_f5_short");
    run_quietly(scene.to_str().unwrap(), rec.to_str().unwrap());
    let (code, out, err) = kerf(&["play", rec.to_str().unwrap(), "--wall-pressure", "plate"]);
    assert_eq!(code, Some(0), "{err}");
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("time_s,along_m,pressure_pa"));
    let rows: Vec<[f64; 3]> = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let last_t = rows.last().unwrap()[0];
    let last: Vec<&[f64; 3]> = rows.iter().filter(|r| r[0] == last_t).collect();
    assert!(last.len() > 3, "{out}");
    // Bin centres in order along the line; the jet presses the plate hardest near its axis.
    assert!(last.windows(2).all(|w| w[1][1] > w[0][1]));
    let peak = last.iter().map(|r| r[2]).fold(f64::NEG_INFINITY, f64::max);
    let at_axis = last.iter().find(|r| (r[1] - 42.5e-6).abs() < 1e-9).unwrap()[2];
    assert!(peak > 1e8 && at_axis > 0.5 * peak, "{out}");
    let (code, _, err) = kerf(&["play", rec.to_str().unwrap(), "--wall-pressure", "floor"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("'floor'") && err.contains("plate"), "{err}");
}
