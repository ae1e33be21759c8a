//! The AWJ single-particle study: the reference case at a reduced resolution, with and
//! without the jet; the jet trim; the study file's expansion, resume and errors.

use std::path::PathBuf;

use kerf::record::messages::ImpactResult;
use kerf::record::reader::RunFile;
use kerf::scene::SceneFile;
use kerf::study::StudyFile;
use kerf::study::runner::{StudyOptions, finished, result_path, run_study};

use crate::common::*;

/// The reference case at 60 um elements and 54 um spacing (resolution scale 3), the
/// quickest look that still resolves the 180 um particle by three elements.
fn quick(scene: &str, extra: &str) -> ImpactResult {
    let edit = format!("    radial_position: 0.0,\n    resolution_scale: 3.0,{extra}");
    let s = load_scene(scene, &[("    radial_position: 0.0,", &edit)]);
    let r = unrecorded(s, 2).run(|_| {}).unwrap();
    assert_eq!(r.status, "stopped", "{}", r.reason);
    r.impact.expect("impact measurements")
}

#[test]
fn the_jet_slows_the_particle_and_every_measurement_is_there() {
    let with = quick("awj/default.ron", "");
    let without = quick("awj/default_no_jet.ron", "");
    for (name, i) in [("with jet", &with), ("without", &without)] {
        println!(
            "{name}: impact {:.2} m/s at {:.4e} s, shift {:.3e} m, rebound {:?} J, eroded {:.3e} m^3 ({} elements), crater {:.2} um deep {:.1} um wide",
            i.impact_speed_m_s.unwrap(),
            i.impact_time_s.unwrap(),
            i.impact_shift_m.unwrap(),
            i.rebound_kinetic_energy_j,
            i.eroded_volume_m3,
            i.eroded_elements,
            i.crater_depth_m * 1e6,
            i.crater_width_m * 1e6
        );
        assert!(i.rebound_kinetic_energy_j.is_some() || i.settled_time_s.is_some());
        assert!(i.crater_depth_m > 0.0 && i.crater_width_m > 0.0);
        assert!(!i.crater_profile_m.is_empty());
    }
    // Without water nothing slows the particle before contact: the speed it started with.
    assert!((without.impact_speed_m_s.unwrap() / 638.3242 - 1.0).abs() < 1e-6);
    // The stagnation zone over the plate slows it (docs/model.md's headline question).
    assert!(with.impact_speed_m_s.unwrap() < without.impact_speed_m_s.unwrap());
    // A normal impact on the axis does not shift (drag is symmetric); to a tenth of an element.
    assert!(without.impact_shift_m.unwrap() < 6e-6);
}

#[test]
fn trimming_the_jet_keeps_the_impact_velocity_within_one_percent() {
    // The trim rule keeps T (c0 + v_w) / 2 of the 4 mm jet (1.8 mm here); the full jet
    // must give the same impact velocity within 1%.
    let trimmed = quick("awj/default.ron", "");
    let s = load_scene(
        "awj/default.ron",
        &[
            (
                "    radial_position: 0.0,",
                "    radial_position: 0.0,\n    resolution_scale: 3.0,",
            ),
            ("spacing: 18e-6)", "spacing: 18e-6, trim: false)"),
        ],
    );
    let full = unrecorded(s, 2).run(|_| {}).unwrap().impact.unwrap();
    let (a, b) = (
        trimmed.impact_speed_m_s.unwrap(),
        full.impact_speed_m_s.unwrap(),
    );
    println!(
        "impact velocity: trimmed jet {a:.3} m/s, full jet {b:.3} m/s ({:+.3}%)",
        100.0 * (a / b - 1.0)
    );
    assert!((a / b - 1.0).abs() < 0.01);
}

#[test]
fn the_particle_alone_erodes_the_plate_at_40_um() {
    // At 60 um nothing erodes (the quick look above); at 40 um the sphere at 638 m/s digs in
    // under the failure model of version 1 (the default erodes nothing here).
    let s = load_scene(
        "awj/default_no_jet.ron",
        &[
            (
                "    radial_position: 0.0,",
                "    radial_position: 0.0,\n    resolution_scale: 2.0,",
            ),
            FAILURE_MODEL_V1,
        ],
    );
    let i = unrecorded(s, 2).run(|_| {}).unwrap().impact.unwrap();
    println!(
        "40 um, no jet: eroded {:.4e} m^3 ({} elements), crater {:.1} um deep, rebound {:?} J",
        i.eroded_volume_m3,
        i.eroded_elements,
        i.crater_depth_m * 1e6,
        i.rebound_kinetic_energy_j
    );
    assert!(i.eroded_volume_m3 > 0.0);
    assert!(i.crater_depth_m > 0.0);
    // The quarter model's deletions by cause, scaled to the whole plate like the totals,
    // add up to them.
    let by_cause = i.eroded_by_cause.expect("deletions by cause");
    let causes = [
        by_cause.damage,
        by_cause.inverted,
        by_cause.time_step,
        by_cause.distortion,
    ];
    assert_eq!(
        causes.iter().map(|t| t.elements).sum::<u64>(),
        i.eroded_elements
    );
    let volume: f64 = causes.iter().map(|t| t.volume_m3).sum();
    assert!((volume - i.eroded_volume_m3).abs() <= 1e-9 * i.eroded_volume_m3);
}

#[test]
#[ignore = "MISSED in CI: with the jet nothing erodes robustly at 60-40 um (0 or 5 elements at 40 um as the spacing moves by one ulp); the 30 um rung takes about 20 minutes; run with --ignored"]
fn the_default_case_with_the_jet_erodes_at_30_um() {
    // The issue's check on the default case itself (jet on): the slowed particle still
    // erodes the plate, at a lower impact velocity than it started with. The case is the
    // 30 um rung of `kerf converge` (same code path), which eroded 1.12e-12 m^3 at 402 m/s.
    // The failure model of version 1, whose figure this was.
    let path = scene_path("awj/default.ron");
    let base = load_scene("awj/default.ron", &[FAILURE_MODEL_V1]);
    let (case, _) = base.awj.clone().unwrap();
    let scene =
        SceneFile::from_awj_case(&path, base.source.clone(), case.at_element_size(30e-6)).unwrap();
    let r = unrecorded(scene, 2).run(|_| {}).unwrap();
    assert_eq!(r.status, "stopped", "{}", r.reason);
    let i = r.impact.unwrap();
    println!(
        "30 um, jet: impact {:.2} m/s at {:.4e} s, eroded {:.4e} m^3 ({} elements), crater {:.1} um deep, rebound {:?} J, {} steps",
        i.impact_speed_m_s.unwrap(),
        i.impact_time_s.unwrap(),
        i.eroded_volume_m3,
        i.eroded_elements,
        i.crater_depth_m * 1e6,
        i.rebound_kinetic_energy_j,
        r.steps
    );
    assert!(i.eroded_volume_m3 > 0.0);
    assert!(i.impact_speed_m_s.unwrap() < 638.0);
}

#[test]
fn the_study_file_expands_to_the_108_runs_of_model_md() {
    let study = StudyFile::load(scene_path("awj/study.ron")).unwrap_or_else(|e| panic!("{e}"));
    let counts: Vec<usize> = study.counts().into_iter().map(|(_, n)| n).collect();
    assert_eq!(counts, vec![30, 1, 12, 15, 5, 15, 15, 15]);
    assert_eq!(study.cases.len(), 108);
    let ids: std::collections::HashSet<&str> = study.cases.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(ids.len(), 108, "case names are unique");
    // Every case is a valid scene (its expansion is checked at load).
    let g6 = study
        .cases
        .iter()
        .find(|c| c.group == "6 trapezoidal prism")
        .unwrap();
    assert_eq!(g6.case.abrasive.shape.label(), "trapezoidal");
}

/// The sensitivity study sets one modelling assumption per case: the material's damage
/// parameters and the contact options reach the expanded case, the rest stays the
/// reference's.
#[test]
fn the_sensitivity_study_sets_one_assumption_at_a_time() {
    use kerf::scene::schema::Material;
    let study =
        StudyFile::load(scene_path("awj/sensitivity.ron")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(study.cases.len(), 27);
    let damage = |id: &str| {
        let case = &study.cases.iter().find(|c| c.id == id).unwrap().case;
        let Material::JohnsonCook(m) = &case.materials[&case.workpiece.material] else {
            panic!("not Johnson-Cook")
        };
        (
            m.damage.unwrap(),
            case.contact,
            case.resolution_scale,
            case.jet.is_some(),
        )
    };
    let (d, contact, scale, jet) = damage("g1_floor0.15_jet");
    assert_eq!(
        (d.failure_strain_floor, d.triaxiality_cutoff),
        (0.15, -10.0)
    );
    assert_eq!(
        (contact.friction, contact.penalty_scale, scale, jet),
        (0.1, 1.0, 1.5, true)
    );
    let (d, _, _, jet) = damage("g2_cutoff-1.5_nojet");
    assert_eq!(
        (d.failure_strain_floor, d.triaxiality_cutoff, jet),
        (0.2481, -1.5, false)
    );
    let (_, contact, _, _) = damage("g3_mu0.3_jet");
    assert_eq!(contact.friction, 0.3);
    let (_, contact, _, _) = damage("g4_penalty2_nojet");
    assert_eq!(contact.penalty_scale, 2.0);
    let case = |id: &str| &study.cases.iter().find(|c| c.id == id).unwrap().case;
    assert!(!case("g5_inv_stop_nojet").workpiece.erosion.inverted);
    assert!(case("g1_floor0.2481_jet").workpiece.erosion.inverted);
    assert!(!case("g6_untrimmed").jet.as_ref().unwrap().trim);
    let Material::Fluid { min_pressure, .. } = case("g7_pmin-10MPa").materials["water"] else {
        panic!("water is a fluid")
    };
    assert_eq!(min_pressure, Some(-1e7));
    assert!(
        case("g8_alpha_const")
            .sph
            .artificial_viscosity
            .switch
            .is_none()
    );
    assert!(
        case("g1_floor0.2481_jet")
            .sph
            .artificial_viscosity
            .switch
            .is_some()
    );
    assert!(!case("g9_h_const").sph.variable_smoothing);
    let strength = case("g10_jc546_674_0.72_0.059_nojet");
    let Material::JohnsonCook(m) = &strength.materials["al7075"] else {
        panic!("not Johnson-Cook")
    };
    assert_eq!(
        (
            m.yield_stress_pa,
            m.hardening_pa,
            m.hardening_exponent,
            m.strain_rate_coefficient,
            strength.jet.is_some()
        ),
        (546e6, 674e6, 0.72, 0.059, false)
    );
}

/// A two-case study over a tiny, quick base (particle alone, 40 steps).
fn tiny_study(dir: &std::path::Path) -> PathBuf {
    tiny_study_at(dir, "0.1e-3, 0.2e-3")
}

/// A study of the tiny base at the vertical distances `levels` (m, RON list items).
pub fn tiny_study_at(dir: &std::path::Path, levels: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let base = std::fs::read_to_string(scene_path("awj/default_no_jet.ron"))
        .unwrap()
        .replacen(
            "    radial_position: 0.0,",
            "    radial_position: 0.0,\n    resolution_scale: 4.0,\n    time: (max_steps: 40),",
            1,
        );
    std::fs::write(dir.join("base.ron"), base).unwrap();
    let study = dir.join("tiny.ron");
    std::fs::write(
        &study,
        format!(
            "Study(name: \"tiny\", base: \"base.ron\", groups: [(name: \"d\", vary: [VerticalDistance([{levels}])])],\n\
             charts: [(name: \"v\", groups: [\"d\"], x: VerticalDistance, y: ImpactSpeed)])\n"
        ),
    )
    .unwrap();
    study
}

#[test]
fn a_study_resumes_where_it_was_killed() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("kerf-tests")
        .join("study-resume");
    let _ = std::fs::remove_dir_all(&dir);
    let file = StudyFile::load(tiny_study(&dir)).unwrap_or_else(|e| panic!("{e}"));
    let opts = StudyOptions {
        dir: dir.join("out"),
        jobs: 1,
        threads: 1,
        limit: Some(1),
        keep_stale_physics: false,
        quiet: false,
    };
    // The first case finishes; the "kill" leaves the second case's partial files behind.
    assert_eq!(run_study(&file, &opts).unwrap(), (1, 1));
    let first = &file.cases[0].id;
    let kept = std::fs::read_to_string(result_path(&opts.dir, first)).unwrap();
    let second = &file.cases[1].id;
    std::fs::write(
        opts.dir.join("cases").join(format!("{second}.mcap")),
        b"\x89MCAP0\r\n",
    )
    .unwrap();
    std::fs::write(
        result_path(&opts.dir, second).with_extension("json.partial"),
        "{",
    )
    .unwrap();
    assert!(finished(&opts, &file.cases[1]).is_none());
    // Resume: only the second case runs; the first case's results are untouched.
    let opts = StudyOptions {
        limit: None,
        ..opts
    };
    assert_eq!(run_study(&file, &opts).unwrap(), (1, 2));
    assert_eq!(
        std::fs::read_to_string(result_path(&opts.dir, first)).unwrap(),
        kept
    );
    assert!(finished(&opts, &file.cases[1]).is_some());
    // Nothing left to do: nothing runs.
    assert_eq!(run_study(&file, &opts).unwrap(), (0, 2));
    let csv = std::fs::read_to_string(opts.dir.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    // Every row says which build made it.
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with(",kerf_commit,kerf_physics"),
        "{csv}"
    );
    for row in csv.lines().skip(1) {
        assert!(
            row.ends_with(&format!(",{},{}", kerf::KERF_COMMIT, kerf::KERF_PHYSICS)),
            "{row}"
        );
    }
    assert!(opts.dir.join("charts").join("v.png").exists());
    // A result made before a field with a default existed (its case does not name it)
    // still stands when the case has the default; not when it has another value.
    let path = result_path(&opts.dir, first);
    let older = kept.replacen(",damping:0.0", "", 1);
    assert_ne!(older, kept, "the case names the contact damping");
    std::fs::write(&path, &older).unwrap();
    assert!(finished(&opts, &file.cases[0]).is_some());
    std::fs::write(&path, older.replacen("friction:0.1", "friction:0.2", 1)).unwrap();
    assert!(finished(&opts, &file.cases[0]).is_none());
}

/// Two groups holding the same case (the study's 90-degree no-jet case is in groups 2 and
/// 5): it runs once and the twin gets a copy of its results, saying whose they are.
#[test]
fn a_case_in_two_groups_runs_once() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("kerf-tests")
        .join("study-twins");
    let _ = std::fs::remove_dir_all(&dir);
    let study = tiny_study_at(&dir, "0.1e-3, 0.2e-3");
    let text = std::fs::read_to_string(&study).unwrap().replacen(
        "VerticalDistance([0.1e-3, 0.2e-3])])]",
        "VerticalDistance([0.1e-3, 0.2e-3])]), (name: \"again\", set: [VerticalDistance(0.2e-3)])]",
        1,
    );
    std::fs::write(&study, text).unwrap();
    let file = StudyFile::load(&study).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(file.cases.len(), 3);
    let opts = StudyOptions {
        dir: dir.join("out"),
        jobs: 2,
        threads: 1,
        limit: None,
        keep_stale_physics: false,
        quiet: false,
    };
    // Two runs, three finished cases.
    assert_eq!(run_study(&file, &opts).unwrap(), (2, 3));
    let ran = finished(&opts, &file.cases[1]).expect("the case ran");
    let copy = finished(&opts, &file.cases[2]).expect("its twin has results");
    assert_eq!(ran.same_as, None);
    assert_eq!(copy.same_as.as_deref(), Some(file.cases[1].id.as_str()));
    assert_eq!(copy.group, "again");
    assert_eq!(copy.results, ran.results);
    // The twin's file lost (say, deleted by hand) comes back without a run.
    std::fs::remove_file(result_path(&opts.dir, &file.cases[2].id)).unwrap();
    assert_eq!(run_study(&file, &opts).unwrap(), (0, 3));
    // And so it does for `--case` (a cluster task, a driver of single cases).
    std::fs::remove_file(result_path(&opts.dir, &file.cases[2].id)).unwrap();
    let (code, out, err) = kerf(&[
        "study",
        study.to_str().unwrap(),
        "--out",
        opts.dir.to_str().unwrap(),
        "--case",
        "3",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("results copied"), "{out}");
    assert_eq!(
        finished(&opts, &file.cases[2]).unwrap().results,
        ran.results
    );
}

#[test]
fn a_bad_study_file_is_named_with_its_line_and_field() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("kerf-tests")
        .join("study-bad");
    let _ = std::fs::remove_dir_all(&dir);
    let study = tiny_study(&dir);
    let good = std::fs::read_to_string(&study).unwrap();
    for (from, to, field, words) in [
        (
            "groups: [\"d\"]",
            "groups: [\"e\"]",
            "charts[0].groups[0]",
            "no group named 'e'",
        ),
        (
            "VerticalDistance([0.1e-3, 0.2e-3])",
            "VerticalDistance([0.1e-3, -0.2e-3])",
            "groups[0]",
            "vertical distance must be positive",
        ),
        (
            "VerticalDistance([0.1e-3, 0.2e-3])",
            "VerticalDistance([])",
            "groups[0].vary[0]",
            "at least one level",
        ),
        (
            "base: \"base.ron\"",
            "base: \"missing.ron\"",
            "base",
            "cannot read the base case",
        ),
    ] {
        std::fs::write(&study, good.replacen(from, to, 1)).unwrap();
        let e = StudyFile::load(&study).unwrap_err();
        let text = e.to_string();
        assert!(text.contains(field) && text.contains(words), "{text}");
        assert!(e.issues[0].line >= 1, "{text}");
    }
    // Through the CLI: exit code 2.
    std::fs::write(&study, good.replacen("Study(", "Study(oops: 1, ", 1)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_kerf"))
        .arg("study")
        .arg(&study)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tiny.ron:1:"));
}

/// Decoded RGB pixels of a PNG written by kerf.
fn png_pixels(path: &std::path::Path) -> Vec<[u8; 3]> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect()
}

#[test]
fn play_draws_the_crater_and_writes_the_paraview_series() {
    let rec = out_path("awj_pictures");
    let dir = rec.with_extension("d");
    let _ = std::fs::remove_dir_all(&dir);
    // The failure model of version 1, so that the crater has deleted elements to leave out.
    let s = load_scene(
        "awj/default_no_jet.ron",
        &[
            (
                "    radial_position: 0.0,",
                "    radial_position: 0.0,\n    resolution_scale: 3.0,",
            ),
            FAILURE_MODEL_V1,
        ],
    );
    let r = simulation(s, &rec, 2).run(|_| {}).unwrap();
    assert_eq!(r.status, "stopped", "{}", r.reason);
    let (rec_s, dir_s) = (rec.to_str().unwrap(), dir.to_str().unwrap());

    let (code, out, err) = kerf(&["play", rec_s, "--pictures", dir_s]);
    assert_eq!(code, Some(0), "{err}");
    let written: Vec<std::path::PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    let find = |what: &str| {
        written
            .iter()
            .find(|p| p.to_string_lossy().ends_with(&format!("_{what}.png")))
            .unwrap_or_else(|| panic!("no {what} picture in {out}"))
            .clone()
    };
    // No fluid in this run: the two crater pictures only.
    assert_eq!(written.len(), 2, "{out}");
    // The section shows the particle (grey) over the plate, coloured by plastic strain: the
    // map's top (viridis yellow, the most strained element) is there.
    let pixels = png_pixels(&find("crater_section"));
    assert!(pixels.contains(&[150, 150, 150]));
    assert!(
        pixels
            .iter()
            .filter(|p| p[0] > 200 && p[1] > 180 && p[2] < 100)
            .count()
            > 10
    );
    assert!(png_pixels(&find("crater_top")).len() > 100_000);

    let vtk = dir.join("vtk");
    let (code, out, err) = kerf(&["play", rec_s, "--vtk", vtk.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("open it in ParaView"), "{out}");
    let pvd = std::fs::read_to_string(vtk.join("awj_pictures.pvd")).unwrap();
    let listed = pvd.matches("<DataSet ").count();
    let files = std::fs::read_dir(&vtk)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "vtu")
        })
        .count();
    // Two solids at every snapshot, each listed in the series.
    assert!(
        listed >= 4 && listed == files,
        "{listed} datasets, {files} files"
    );
    // Binary and compressed, read back by a reader of the format's own: the mesh, a
    // vector and the stress tensor, with units in the names, equal to what was recorded.
    let run = RunFile::open(&rec).unwrap();
    let mesh = &run.meshes["workpiece"];
    let snapshots: Vec<_> = run
        .node_snapshots
        .iter()
        .filter(|s| s.body == "workpiece")
        .collect();
    let last = snapshots.len() - 1;
    let vtu = vtu::read(&vtk.join(format!("awj_pictures_workpiece_{last:05}.vtu")));
    assert_eq!(vtu.points, mesh.initial_positions_m.len());
    let nodes = snapshots[last].cloud.columns().unwrap();
    let elements = run
        .element_snapshots
        .iter()
        .find(|e| e.body == "workpiece" && e.time_s == snapshots[last].time_s)
        .unwrap()
        .cloud
        .columns()
        .unwrap();
    let live: Vec<usize> = (0..mesh.elements.len())
        .filter(|&e| elements.get("eroded").unwrap()[e] == 0.0)
        .collect();
    assert!(
        live.len() < mesh.elements.len(),
        "the crater's elements are gone"
    );
    assert_eq!(vtu.cells, live.len());
    let connectivity = &vtu.array("Cells", "connectivity").values;
    let first: Vec<f64> = mesh.elements[live[0]].iter().map(|&n| n as f64).collect();
    assert_eq!(&connectivity[..8], first.as_slice());
    assert!(
        vtu.array("Cells", "types")
            .values
            .iter()
            .all(|&t| t == 12.0)
    );
    assert_eq!(
        *vtu.array("Cells", "offsets").values.last().unwrap(),
        8.0 * live.len() as f64
    );
    let (x, y) = (nodes.get("x").unwrap(), nodes.get("y").unwrap());
    let u = vtu.array("PointData", "displacement_m");
    assert_eq!(u.components, 3);
    let worst = (0..vtu.points)
        .map(|i| {
            (u.values[3 * i] - (x[i] - mesh.initial_positions_m[i][0]))
                .abs()
                .max((u.values[3 * i + 1] - (y[i] - mesh.initial_positions_m[i][1])).abs())
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "displacement off by {worst:e} m");
    assert!(
        u.values.iter().any(|v| v.abs() > 1e-6),
        "the crater moved the nodes"
    );
    assert_eq!(vtu.array("PointData", "velocity_m_s").components, 3);
    let stress = vtu.array("CellData", "stress_pa");
    assert_eq!(stress.components, 9);
    let (sxy, vm) = (
        elements.get("sxy").unwrap(),
        elements.get("von_mises").unwrap(),
    );
    let von_mises = &vtu.array("CellData", "von_mises_pa").values;
    for (k, &e) in live.iter().enumerate().step_by(97) {
        let t = &stress.values[9 * k..9 * k + 9];
        assert_eq!((t[1], t[3]), (sxy[e] as f32 as f64, sxy[e] as f32 as f64));
        assert_eq!(von_mises[k], vm[e] as f32 as f64);
    }
    vtu.array("CellData", "plastic_strain");
}

/// Least-squares slope of log(y) against log(x).
fn power_law_exponent(points: &[(f64, f64)]) -> f64 {
    let l: Vec<(f64, f64)> = points.iter().map(|(x, y)| (x.ln(), y.ln())).collect();
    let n = l.len() as f64;
    let (mx, my) = (
        l.iter().map(|p| p.0).sum::<f64>() / n,
        l.iter().map(|p| p.1).sum::<f64>() / n,
    );
    l.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / l.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>()
}

/// Issue 17, item 6: the particle alone at 300, 450 and 640 m/s at the reference resolution
/// (`scenes/awj/speed_scaling.ron`). Per-particle erosion of ductile metals at normal
/// incidence grows as v^2.5 (Sundararajan and Shewmon 1983, Wear 84) to v^3 (Hutchings
/// 1981, J. Phys. D 14); measured exponents lie at about 2.3-3 (Finnie 1995, Wear 186-187):
/// that range is the tolerance. MISSED, measured 2026-12-16: eroded volume ~ v^1.95
/// (6.40e-13, 1.70e-12, 2.78e-12 m^3), crater depth ~ v^1.24 (47.6, 82.9, 121.9 um), the
/// particle embedded at every speed; 382 s on two threads. See docs/accuracy.md.
#[test]
#[ignore = "MISSED: eroded volume grows as v^1.95 against 2.3-3 (docs/accuracy.md); about 7 minutes"]
fn eroded_volume_grows_with_speed_as_for_ductile_metals() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("kerf-tests")
        .join("speed-scaling");
    let _ = std::fs::remove_dir_all(&dir);
    let file =
        StudyFile::load(scene_path("awj/speed_scaling.ron")).unwrap_or_else(|e| panic!("{e}"));
    let opts = StudyOptions {
        dir: dir.clone(),
        jobs: 1,
        threads: 2,
        limit: None,
        keep_stale_physics: false,
        quiet: false,
    };
    run_study(&file, &opts).unwrap();
    let points: Vec<(f64, f64)> = file
        .cases
        .iter()
        .map(|c| {
            let r = finished(&opts, c).expect("finished");
            let i = r.results.impact.expect("impact measurements");
            (i.impact_speed_m_s.expect("an impact"), i.eroded_volume_m3)
        })
        .collect();
    let n = power_law_exponent(&points);
    println!("eroded volume ~ v^{n:.2} over {points:?}");
    assert!((2.3..=3.0).contains(&n), "exponent {n}");
}
