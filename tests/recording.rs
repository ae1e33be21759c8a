//! MCAP recordings: what `kerf play` reads back is what was written; a run killed with
//! SIGKILL leaves a file that reads up to its last complete chunk; corrupt files are refused
//! with a clear message and exit code 2.

use std::process::Command;
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;
use kerf::record::messages::StatsRecord;
use kerf::record::reader::RunFile;
use kerf::record::systems::{RunTracker, record_stats_and_events};
use kerf::systems::SimSet;
use kerf::systems::components::{FeNode, NodeSlot, Position};
use kerf::systems::resources::SimClock;

use crate::common::*;

#[derive(Resource, Default)]
struct Captured(Vec<StatsRecord>);

/// A user system in the Record stage, after kerf's recorder: keeps a copy of every /stats
/// record as it is written.
fn capture(tracker: Res<RunTracker>, clock: Res<SimClock>, mut captured: ResMut<Captured>) {
    if let Some(s) = &tracker.last_stats
        && s.step == clock.step
    {
        captured.0.push(s.clone());
    }
}

#[test]
fn what_play_reads_back_equals_what_was_written() {
    let out = out_path("round_trip");
    let scene = load_scene("validation/s1_bar_impact.ron", &[]);
    let source = scene.source.clone();
    let mut sim = simulation(scene, &out, 2);
    sim.world_mut().init_resource::<Captured>();
    sim.add_systems(SimSet::Record, capture.after(record_stats_and_events));
    let results = sim.run(|_| {}).unwrap();
    let written = &sim.world().resource::<Captured>().0;

    let file = RunFile::open(&out).unwrap();
    assert!(file.truncated.is_none());
    assert_eq!(file.stats.len(), written.len());
    assert!(file.stats == *written, "stats differ after the round trip");
    assert_eq!(file.results.as_ref(), Some(&results));
    assert_eq!(file.scene_source.as_deref(), Some(source.as_str()));
    let meta = file.metadata.as_ref().unwrap();
    assert_eq!(meta.threads, 2);
    assert_eq!(meta.kerf_version, env!("CARGO_PKG_VERSION"));
    // The build's commit, in the metadata and the results (a 12-digit hash in a checkout).
    assert_eq!(meta.kerf_commit, kerf::KERF_COMMIT);
    assert_eq!(results.kerf_commit, kerf::KERF_COMMIT);
    let hash = kerf::KERF_COMMIT.trim_end_matches("-modified");
    assert!(
        hash == "unknown" || (hash.len() == 12 && hash.chars().all(|c| c.is_ascii_hexdigit())),
        "{}",
        kerf::KERF_COMMIT
    );
    assert!(file.events.iter().any(|e| e.kind == "contact_begin"));
    assert_eq!(file.events.last().unwrap().kind, "run_end");

    // The last node snapshot holds the final positions (packed as f32).
    let mesh = &file.meshes["bar"];
    let last = file.node_snapshots.last().unwrap();
    let cols = last.cloud.columns().unwrap();
    assert_eq!(cols.len(), mesh.initial_positions_m.len());
    let world = sim.world_mut();
    let mut q = world.query_filtered::<(&NodeSlot, &Position), With<FeNode>>();
    for (slot, p) in q.iter(world) {
        let i = slot.0 as usize;
        assert_eq!(cols.get("y").unwrap()[i], p.0.y as f32 as f64);
    }
}

#[test]
fn a_killed_run_leaves_a_readable_file() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("kerf-tests");
    std::fs::create_dir_all(&dir).unwrap();
    // The Hertz scene runs for several seconds; flush every 20 steps.
    let source = std::fs::read_to_string(scene_path("validation/s2_hertz.ron"))
        .unwrap()
        .replace(
            "output: (snapshot_every: 100)",
            "output: (snapshot_every: 100, flush_every: 20)",
        );
    let scene = dir.join("killed.ron");
    std::fs::write(&scene, source).unwrap();
    let out = out_path("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_kerf"))
        .args(["run", "--quiet", "--threads", "1"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    // Wait for a few flushed chunks, then SIGKILL.
    while std::fs::metadata(&out).map_or(0, |m| m.len()) < 400_000 {
        assert!(start.elapsed() < Duration::from_secs(60), "no data written");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();

    let file = RunFile::open(&out).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "killed run: {} bytes, {} stats, truncated: {:?}",
        std::fs::metadata(&out).unwrap().len(),
        file.stats.len(),
        file.truncated
    );
    assert!(file.truncated.is_some());
    assert!(file.results.is_none());
    assert!(file.stats.len() > 20);
    assert!(file.metadata.is_some() && file.scene_source.is_some());
    assert!(file.meshes.contains_key("sphere"));
    // Steps are consecutive up to the last complete chunk.
    for w in file.stats.windows(2) {
        assert_eq!(w[1].step, w[0].step + 1);
    }
    let play = Command::new(env!("CARGO_BIN_EXE_kerf"))
        .arg("play")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&play.stdout);
    assert_eq!(play.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("incomplete recording"));
}

fn play(path: &std::path::Path) -> (Option<i32>, String, String) {
    kerf(&["play", path.to_str().unwrap()])
}

/// Not MCAP: refused. A damaged chunk: skipped with a warning, the rest read. The header
/// alone: refused. Cut short: read to the cut.
#[test]
fn corrupt_recordings_are_refused_or_read_around_clearly() {
    let (_, _) = run(load_scene("validation/s1_bar_impact.ron", &[]), "intact");
    let intact = std::fs::read(out_path_existing("intact")).unwrap();

    // Not MCAP at all.
    let junk = out_path("junk");
    std::fs::write(&junk, b"this is not a recording at all").unwrap();
    let (code, _, err) = play(&junk);
    assert_eq!(code, Some(2));
    assert!(
        err.contains(&junk.display().to_string()) && err.contains("not an MCAP file"),
        "{err}"
    );

    // Damaged inside a chunk: flip bytes in the middle of the file (the third of its five
    // chunks). That chunk is skipped with a warning naming its time range; the others play.
    let mut damaged = intact.clone();
    let mid = damaged.len() / 2;
    for b in &mut damaged[mid..mid + 64] {
        *b ^= 0x5a;
    }
    let path = out_path("damaged");
    std::fs::write(&path, &damaged).unwrap();
    let (code, out, err) = play(&path);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains(&path.display().to_string())
            && err.contains("warning")
            && err.contains("damaged chunk with the messages from t = ")
            && err.contains("skipped"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    assert!(out.contains("stats:"), "{out}");
    let whole = kerf::record::reader::RunFile::open(out_path_existing("intact")).unwrap();
    let rest = kerf::record::reader::RunFile::open(&path).unwrap();
    assert_eq!(rest.damaged.len(), 1, "{:?}", rest.damaged);
    assert!(
        !rest.stats.is_empty() && rest.stats.len() < whole.stats.len(),
        "{} of {} stats read",
        rest.stats.len(),
        whole.stats.len()
    );
    // What was read is what was written, for the records outside the damaged chunk.
    for s in &rest.stats {
        assert!(whole.stats.contains(s));
    }

    // The MCAP header alone (a run killed at once, or a copy cut short): no messages, said
    // so, exit 2, for the summary and the CSV alike.
    let path = out_path("header_only");
    std::fs::write(&path, &intact[..40]).unwrap();
    for extra in [&[][..], &["--csv", "-"][..]] {
        let mut args = vec!["play", path.to_str().unwrap()];
        args.extend_from_slice(extra);
        let (code, out, err) = kerf(&args);
        assert_eq!(code, Some(2), "{out}{err}");
        assert!(
            err.contains(&path.display().to_string()) && err.contains("holds no messages"),
            "{err}"
        );
    }

    // Cut short: reads what is complete and says so.
    let path = out_path("cut");
    std::fs::write(&path, &intact[..intact.len() * 2 / 3]).unwrap();
    let (code, out, err) = play(&path);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("incomplete recording"), "{out}");
}

fn out_path_existing(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("kerf-tests")
        .join(format!("{name}.mcap"))
}

/// What Foxglove's JSON-schema parser takes (the rules its open-source Studio enforces when
/// it turns a channel's schema into fields): every node has one `type`, a string; an object
/// lists its `properties`; an array has an `items` schema, and that schema is not an array.
fn foxglove_rule_breaks(schema: &serde_json::Value, path: &str, out: &mut Vec<String>) {
    let Some(kind) = schema.get("type") else {
        out.push(format!("{path}: no type"));
        return;
    };
    let Some(kind) = kind.as_str() else {
        out.push(format!("{path}: type {kind} is not one type"));
        return;
    };
    match kind {
        "object" => match schema.get("properties").and_then(|p| p.as_object()) {
            Some(props) => {
                for (k, v) in props {
                    foxglove_rule_breaks(v, &format!("{path}.{k}"), out);
                }
            }
            None => out.push(format!("{path}: object without properties")),
        },
        "array" => match schema.get("items") {
            Some(items) if items.get("type").and_then(|t| t.as_str()) == Some("array") => {
                out.push(format!("{path}: array of arrays"))
            }
            Some(items) => foxglove_rule_breaks(items, &format!("{path}[]"), out),
            None => out.push(format!("{path}: array without items")),
        },
        "string" | "number" | "integer" | "boolean" => {}
        other => out.push(format!("{path}: type '{other}'")),
    }
}

/// Where a message does not match its schema: the declared type of every field present
/// (fields the schema leaves out are free, as in JSON Schema). A number may be `null`: JSON
/// has no infinity or NaN, and kerf writes those as null (documented in the schemas).
/// Fields of `value` that `schema` does not declare (object keys without a property).
fn undeclared(
    schema: &serde_json::Value,
    value: &serde_json::Value,
    path: &str,
    out: &mut Vec<String>,
) {
    match value {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                match schema["properties"].get(k) {
                    Some(s) => undeclared(s, v, &format!("{path}.{k}"), out),
                    None if !out.contains(&format!("{path}.{k}")) => {
                        out.push(format!("{path}.{k}"))
                    }
                    None => {}
                }
            }
        }
        serde_json::Value::Array(items) => {
            for v in items {
                undeclared(&schema["items"], v, &format!("{path}[]"), out);
            }
        }
        _ => {}
    }
}

fn mismatches(
    schema: &serde_json::Value,
    value: &serde_json::Value,
    path: &str,
    out: &mut Vec<String>,
) {
    use serde_json::Value as V;
    let kind = schema["type"].as_str().unwrap_or_default();
    let ok = match (kind, value) {
        ("object", V::Object(map)) => {
            if let Some(props) = schema["properties"].as_object() {
                for (k, v) in map {
                    if let Some(s) = props.get(k) {
                        mismatches(s, v, &format!("{path}.{k}"), out);
                    }
                }
            }
            true
        }
        ("array", V::Array(items)) => {
            for (i, v) in items.iter().enumerate() {
                mismatches(&schema["items"], v, &format!("{path}[{i}]"), out);
            }
            true
        }
        ("number", V::Number(_) | V::Null) => true,
        ("integer", V::Number(n)) => n.is_i64() || n.is_u64(),
        ("string", V::String(_)) | ("boolean", V::Bool(_)) => true,
        _ => false,
    };
    if !ok && out.len() < 20 {
        out.push(format!("{path}: {value} is not {kind}"));
    }
}

/// Every channel of recordings that carry them all (solids: stats, events, mesh, nodes,
/// elements, surface, results; water: particles) has a schema Foxglove's parser takes, and
/// every message matches its schema.
#[test]
fn every_channel_parses_as_foxglove_does() {
    let solid = load_scene(
        "quickstart.ron",
        &[(
            "output: (snapshot_every: 40)",
            "output: (snapshot_every: 40, channels: [Stats, Events, Mesh, Nodes, Elements, Surface])",
        )],
    );
    // The water hammer with every optional /stats field: a front and the wall's bins.
    let water = load_scene(
        "validation/f4_water_hammer.ron",
        &[
            (
                "time: (end_time: 1.6e-6)",
                "time: (end_time: 1.6e-6, max_steps: 60)",
            ),
            (
                "channels: [Stats, Events, Particles])",
                "channels: [Stats, Events, Particles], fronts: [(body: \"column\", axis: Y)], wall_pressure: [(wall: \"wall\", bin: 50e-6)])",
            ),
        ],
    );
    // The rules catch what Foxglove refused in recordings of earlier builds.
    for bad in [
        r#"{"type":"object","properties":{"body":{"type":["string","null"]}}}"#,
        r#"{"type":"object","properties":{"bodies":{"type":"array"}}}"#,
        r#"{"type":"object","properties":{"m":{"type":"array","items":{"type":"array","items":{"type":"number"}}}}}"#,
    ] {
        let mut breaks = Vec::new();
        foxglove_rule_breaks(&serde_json::from_str(bad).unwrap(), "bad", &mut breaks);
        assert_eq!(breaks.len(), 1, "{bad}: {breaks:?}");
    }
    let mut topics = std::collections::BTreeSet::new();
    for (scene, name) in [(solid, "foxglove_solid"), (water, "foxglove_water")] {
        let (_, _) = run(scene, name);
        let bytes = std::fs::read(out_path_existing(name)).unwrap();
        let mut schemas = std::collections::HashMap::new();
        for message in mcap::MessageStream::new(&bytes).unwrap() {
            let m = message.unwrap();
            let schema = m
                .channel
                .schema
                .as_ref()
                .expect("every channel has a schema");
            assert_eq!(schema.encoding, "jsonschema", "{}", m.channel.topic);
            let (parsed, validator) = schemas.entry(m.channel.topic.clone()).or_insert_with(|| {
                let v: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
                let mut breaks = Vec::new();
                foxglove_rule_breaks(&v, &schema.name, &mut breaks);
                assert!(breaks.is_empty(), "{}: {breaks:#?}", m.channel.topic);
                let validator = jsonschema::validator_for(&v)
                    .unwrap_or_else(|e| panic!("{}: not a JSON schema: {e}", m.channel.topic));
                (v, validator)
            });
            let value: serde_json::Value = serde_json::from_slice(&m.data)
                .unwrap_or_else(|e| panic!("{}: not JSON: {e}", m.channel.topic));
            let mut wrong = Vec::new();
            mismatches(parsed, &value, &m.channel.topic, &mut wrong);
            assert!(wrong.is_empty(), "{wrong:#?}");
            // And by the standard's own rules.
            let errors: Vec<String> = validator
                .iter_errors(&value)
                .take(5)
                .map(|e| format!("{} at {}", e, e.instance_path))
                .collect();
            assert!(errors.is_empty(), "{}: {errors:#?}", m.channel.topic);
            if ["/stats", "/events", "/results"].contains(&m.channel.topic.as_str()) {
                // Every field of kerf's records is declared in its schema (derived from
                // the record's struct, so one added there reaches it).
                let mut missing = Vec::new();
                undeclared(parsed, &value, &m.channel.topic, &mut missing);
                assert!(
                    missing.is_empty(),
                    "undeclared in {}: {missing:?}",
                    schema_name(&m)
                );
            }
            if m.channel.topic == "/stats" {
                // The validator does check: a time that is not a number is refused.
                let mut bad = value.clone();
                bad["time_s"] = serde_json::json!("late");
                assert!(!validator.is_valid(&bad));
            }
            topics.insert(
                m.channel
                    .topic
                    .split('/')
                    .nth(1)
                    .unwrap_or_default()
                    .to_string(),
            );
        }
    }
    for t in [
        "stats",
        "events",
        "mesh",
        "nodes",
        "elements",
        "surface",
        "particles",
        "results",
    ] {
        assert!(topics.contains(t), "no /{t} channel among {topics:?}");
    }
}

/// Every field name of a Foxglove message path (`.bodies[:]{name=="abrasive"}.x[1]`, the
/// topic cut off), and the values its filters compare with.
fn path_fields(path: &str) -> (Vec<String>, Vec<String>) {
    let (mut fields, mut filtered) = (Vec::new(), Vec::new());
    let mut rest = path;
    while !rest.is_empty() {
        let c = rest.chars().next().unwrap();
        let (end, close) = match c {
            '[' => (rest.find(']').unwrap(), true),
            '{' => (rest.find('}').unwrap(), true),
            '.' => (0, false),
            _ => (rest.find(['.', '[', '{']).unwrap_or(rest.len()), false),
        };
        if close {
            if let Some((_, value)) = rest[1..end].split_once("==") {
                filtered.push(value.trim_matches('"').to_string());
            }
            rest = &rest[end + 1..];
        } else if c == '.' {
            rest = &rest[1..];
        } else {
            fields.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    (fields, filtered)
}

fn json_has_key(v: &serde_json::Value, key: &str) -> bool {
    match v {
        serde_json::Value::Object(m) => {
            m.contains_key(key) || m.values().any(|x| json_has_key(x, key))
        }
        serde_json::Value::Array(a) => a.iter().any(|x| json_has_key(x, key)),
        _ => false,
    }
}

/// The shipped Foxglove layout (docs/foxglove/awj_layout.json) names only topics an AWJ
/// recording has, and its plots only `/stats` fields and bodies that exist; and the log
/// time scale gives every recorded step its own log time while `/stats` keeps the exact
/// simulated time.
#[test]
fn the_foxglove_layout_fits_an_awj_recording_and_every_step_has_its_own_log_time() {
    let layout: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("docs/foxglove/awj_layout.json")).unwrap(),
    )
    .unwrap();
    let s = load_scene(
        "awj/default.ron",
        &[(
            "    radial_position: 0.0,",
            "    radial_position: 0.0,\n    resolution_scale: 3.0,\n    time: (max_steps: 40),",
        )],
    );
    let name = "foxglove_layout_awj";
    let (_, _) = run(s, name);
    let bytes = std::fs::read(out_path_existing(name)).unwrap();
    let mut topics = std::collections::BTreeSet::new();
    let mut stats: Vec<(u64, serde_json::Value)> = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let m = message.unwrap();
        topics.insert(m.channel.topic.clone());
        if m.channel.topic == "/stats" {
            stats.push((m.log_time, serde_json::from_slice(&m.data).unwrap()));
        }
    }
    let bodies = ["workpiece", "abrasive", "jet"];
    let configs = layout["configById"].as_object().unwrap();
    let mut paths = 0;
    for (id, config) in configs {
        if id.starts_with("3D!") {
            for topic in config["topics"].as_object().unwrap().keys() {
                assert!(
                    topics.contains(topic),
                    "{id}: no channel {topic} in {topics:?}"
                );
            }
        }
        for p in config["paths"].as_array().into_iter().flatten() {
            let path = p["value"].as_str().unwrap();
            let topic = path.split('.').next().unwrap();
            assert!(topics.contains(topic), "{path}: no channel {topic}");
            let (fields, filtered) = path_fields(&path[topic.len()..]);
            assert!(!fields.is_empty(), "{path}");
            for f in fields {
                assert!(
                    stats.iter().any(|(_, v)| json_has_key(v, &f)),
                    "{path}: no field '{f}' in /stats"
                );
            }
            for v in filtered {
                assert!(bodies.contains(&v.as_str()), "{path}: no body '{v}'");
            }
            paths += 1;
        }
    }
    assert!(paths >= 6, "{paths} plot paths");
    // 1.6e-10 s steps at the default scale (1e7 for this run's ~2 us): each its own time.
    assert!(stats.len() >= 8);
    assert!(
        stats.windows(2).all(|w| w[1].0 > w[0].0),
        "log times repeat: {:?}",
        stats.iter().map(|s| s.0).collect::<Vec<_>>()
    );
    let run = RunFile::open(out_path_existing(name)).unwrap();
    let scale = run.metadata.as_ref().unwrap().log_time_scale;
    assert_eq!(scale, 1e7);
    for (log_time, v) in &stats {
        let t = v["time_s"].as_f64().unwrap();
        assert!(
            (*log_time as f64 / (scale * 1e9) - t).abs() <= 0.5e-9 / scale,
            "{t} s at {log_time} ns"
        );
    }
    // kerf's reader gives snapshots their simulated time back.
    let p = run.particle_snapshots.first().expect("particles recorded");
    assert!(p.time_s < 1e-6, "{} s", p.time_s);
}

/// The schema name of a message's channel.
fn schema_name(m: &mcap::Message) -> String {
    m.channel
        .schema
        .as_ref()
        .map_or_else(String::new, |s| s.name.clone())
}
