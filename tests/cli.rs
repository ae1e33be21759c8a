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
        "StressUpdate: kerf_systems::stress_update::hex8_stress_update",
        "NeighbourGrid: (not scheduled",
    ] {
        assert!(out.contains(needle), "missing '{needle}' in:\n{out}");
    }
}

#[test]
fn run_then_play_in_every_form() {
    let rec = out_path("cli_run");
    let rec_s = rec.to_str().unwrap();
    let (code, out, err) = kerf(&[
        "run",
        "-q",
        "scenes/validation/s1_bar_impact.ron",
        "--out",
        rec_s,
    ]);
    assert_eq!(code, Some(0), "{err}");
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
    let (code, out, _) = kerf(&[
        "run",
        "-q",
        "scenes/validation/unstable_time_step.ron",
        "--out",
        rec.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(3), "numerical failure: {out}");
    assert!(out.contains("FAILED (unstable_time_step) at step 0"));
    let (code, _, err) = kerf(&["run", "no/such/scene.ron"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no/such/scene.ron") && err.contains("cannot read"));
    let (code, _, err) = kerf(&["play", "no/such/run.mcap"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no/such/run.mcap"));
}
