//! Running a study: the cases not yet done, several at once; one results file per case
//! (written when the case ends, by rename, so a killed study loses only the cases in
//! flight and reruns nothing that finished); then the results table and the charts.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{Case, Chart, Metric, ParamKind, Record, StudyFile, Value, value};
use crate::error::KerfError;
use crate::plot::LineChart;
use crate::record::messages::ResultsRecord;
use crate::scene::SceneFile;
use crate::scene::awj::AwjCase;
use crate::scene::schema::Channel;
use crate::sim::{OutputTarget, SimOptions, Simulation};
use kerf_systems::solid::ErosionCause;

/// What a finished case leaves in `<dir>/cases/<id>.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CaseResult {
    pub(crate) id: String,
    /// The case's group name.
    pub group: String,
    /// The case as run (RON of its `AwjCase`, study settings applied): a result is kept
    /// only for the same case, so a study rerun at another resolution or with an edited
    /// level does not take old figures for new ones. Empty in results of older builds.
    #[serde(default)]
    pub case: String,
    /// The case whose run these results are, when this case is its twin: the same
    /// settings in another group (the study's 90-degree no-jet case is in groups 2 and 5),
    /// so the run, deterministic, was made once and its results copied.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub same_as: Option<String>,
    /// The case's `/results`.
    pub results: ResultsRecord,
}

/// Why a case's results file does not count as finished for this study and build.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Stale {
    /// Made by a build whose physics fingerprint differs (`kerf_physics`).
    Physics {
        /// The fingerprint the results were made with.
        was: String,
    },
    /// Made for other settings of the case (the study's levels or `set` changed).
    Case,
}

impl Stale {
    pub(crate) fn describe(&self) -> String {
        match self {
            Stale::Physics { was } if was.is_empty() => {
                "made by a build without a physics fingerprint".into()
            }
            Stale::Physics { was } => format!(
                "made by physics {was}, this build is {}",
                crate::KERF_PHYSICS
            ),
            Stale::Case => "made for other settings of this case".into(),
        }
    }
}

/// The RON of a case: what [`CaseResult::case`] holds.
pub fn case_key(case: &Case) -> String {
    ron::to_string(&case.case).expect("an AWJ case serialises")
}

/// Whether the case a result records (`recorded`, its RON) is the case whose key is
/// `key`: the same text, or the same case written by another build. Builds write a case
/// differently when its types change form (the materials became newtype variants around
/// the models, `JohnsonCook((..))` where older results have `JohnsonCook(..)`) or gain a
/// field with a default (a result made before it does not name it; read back, it takes
/// the default, the only value the build that ran it had). Both texts are read back in
/// the unwrapped form and written again by this build; a text that cannot be read is
/// compared as it is (and then differs: the case reruns).
fn same_case(recorded: &str, key: &str) -> bool {
    recorded == key
        || matches!((canonical_case(recorded), canonical_case(key)), (Some(a), Some(b)) if a == b)
}

/// A case's RON as this build writes it, from either form of newtype variants.
fn canonical_case(text: &str) -> Option<String> {
    let case: AwjCase = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES)
        .from_str(&unwrap_newtype_parens(text))
        .ok()?;
    ron::to_string(&case).ok()
}

/// `Name((..))` written `Name(..)`: the inner parentheses of a newtype variant around a
/// struct dropped (outside strings), the form `UNWRAP_VARIANT_NEWTYPES` reads.
fn unwrap_newtype_parens(text: &str) -> String {
    let b = text.as_bytes();
    // The index of the parenthesis that closes the one at `open`, skipping strings.
    let closing = |open: usize| {
        let (mut depth, mut in_string, mut i) = (0usize, false, open);
        while i < b.len() {
            match b[i] {
                b'\\' if in_string => i += 1,
                b'"' => in_string = !in_string,
                b'(' if !in_string => depth += 1,
                b')' if !in_string => {
                    depth -= 1;
                    if depth == 0 {
                        return Some(i);
                    }
                }
                _ => {}
            }
            i += 1;
        }
        None
    };
    let mut drop = vec![false; b.len()];
    let mut in_string = false;
    let mut i = 0;
    while i + 1 < b.len() {
        match b[i] {
            b'\\' if in_string => i += 1,
            b'"' => in_string = !in_string,
            b'(' if !in_string
                && b[i + 1] == b'('
                && i > 0
                && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_') =>
            {
                if let (Some(inner), Some(outer)) = (closing(i + 1), closing(i))
                    && outer == inner + 1
                {
                    drop[i + 1] = true;
                    drop[inner] = true;
                }
            }
            _ => {}
        }
        i += 1;
    }
    let kept: Vec<u8> = b
        .iter()
        .zip(&drop)
        .filter(|(_, d)| !**d)
        .map(|(c, _)| *c)
        .collect();
    String::from_utf8(kept).unwrap_or_else(|_| text.to_string())
}

/// Whether a finished result still stands for `case` under this build.
pub fn staleness(case: &Case, result: &CaseResult) -> Option<Stale> {
    if !same_case(&result.case, &case_key(case)) {
        return Some(Stale::Case);
    }
    if result.results.kerf_physics != crate::KERF_PHYSICS {
        return Some(Stale::Physics {
            was: result.results.kerf_physics.clone(),
        });
    }
    None
}

/// How to run a study.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// Output folder (default `runs/<study file stem>`).
    pub dir: PathBuf,
    /// Cases run at once.
    pub jobs: usize,
    /// Threads per case.
    pub threads: usize,
    /// Stop after this many new cases (timing samples; default all).
    pub limit: Option<usize>,
    /// Keep results made by another physics fingerprint (a change known to leave the
    /// figures alone, such as a refactor the tests show bit-identical). Results made for
    /// other case settings are rerun regardless.
    pub keep_stale_physics: bool,
    /// No line per case and no progress lines: only errors and the closing line.
    pub quiet: bool,
}

impl StudyOptions {
    pub(crate) fn default_for(study: &Path) -> Self {
        let stem = study
            .file_stem()
            .map_or("study".into(), |s| s.to_string_lossy().into_owned());
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self {
            dir: PathBuf::from("runs").join(stem),
            // Two cases on one thread each beat one case on two (the loops scale 1.6-1.8x).
            jobs: cores,
            threads: 1,
            limit: None,
            keep_stale_physics: false,
            quiet: false,
        }
    }
}

/// Seconds between the progress lines of a long run.
pub const PROGRESS_EVERY_S: f64 = 60.0;

/// A progress callback for `Simulation::run` that prints a line for `label` every
/// [`PROGRESS_EVERY_S`] of wall time (none when `quiet`): where the run is in simulated
/// time and steps, so a study or ladder of runs that take tens of minutes each shows it is
/// alive.
pub fn progress_lines(label: &str, quiet: bool) -> impl FnMut(&crate::Progress) + use<> {
    let label = label.to_string();
    let mut next = PROGRESS_EVERY_S;
    move |p: &crate::Progress| {
        if !quiet && p.wall_s >= next {
            next = p.wall_s + PROGRESS_EVERY_S;
            println!(
                "  {label}: step {}, t = {:.4e} of {:.4e} s ({:.0}%), {:.0} s",
                p.step,
                p.time_s,
                p.end_time_s,
                100.0 * p.time_s / p.end_time_s.max(f64::MIN_POSITIVE),
                p.wall_s
            );
        }
    }
}

/// The file holding a case's results.
pub fn result_path(dir: &Path, id: &str) -> PathBuf {
    dir.join("cases").join(format!("{id}.json"))
}

/// Reads a case's results file if there is one (whether or not it still stands).
pub fn result_file(dir: &Path, id: &str) -> Option<CaseResult> {
    let text = std::fs::read_to_string(result_path(dir, id)).ok()?;
    let mut r: CaseResult = serde_json::from_str(&text).ok()?;
    // Results of builds before the settled rebound get it by the same rule.
    if let Some(i) = r.results.impact.as_mut() {
        i.complete_rebound();
    }
    Some(r)
}

/// A case's results if it has finished with this case's settings and (unless the options
/// keep them) this build's physics.
pub fn finished(opts: &StudyOptions, case: &Case) -> Option<CaseResult> {
    let r = result_file(&opts.dir, &case.id)?;
    match staleness(case, &r) {
        None => Some(r),
        Some(Stale::Physics { .. }) if opts.keep_stale_physics => Some(r),
        Some(_) => None,
    }
}

/// The cases of the study with the same settings as `case` (itself left out): their runs
/// are the same run.
pub fn twins<'a>(study: &'a StudyFile, case: &Case) -> impl Iterator<Item = &'a Case> {
    // The settings without the case's name (which carries its id).
    let settings = |c: &Case| {
        let mut awj = c.case.clone();
        awj.name.clear();
        ron::to_string(&awj).expect("an AWJ case serialises")
    };
    let key = settings(case);
    let index = case.index;
    study
        .cases
        .iter()
        .filter(move |c| c.index != index && settings(c) == key)
}

/// Whether `case` need not run because a twin earlier in the study runs (or ran) for it.
pub fn left_to_twin(study: &StudyFile, opts: &StudyOptions, case: &Case) -> bool {
    twins(study, case).any(|t| t.index < case.index || finished(opts, t).is_some())
}

/// Gives each unfinished case whose twin has finished a copy of the twin's results (its
/// own id, group and `same_as`). Returns the number of copies written.
pub fn copy_twin_results(study: &StudyFile, opts: &StudyOptions) -> Result<usize, KerfError> {
    let mut copied = 0;
    for case in &study.cases {
        if finished(opts, case).is_none() && copy_from_twin(study, opts, case)?.is_some() {
            copied += 1;
        }
    }
    Ok(copied)
}

/// Gives `case` a copy of a finished twin's results, if it has one; the twin's id.
pub fn copy_from_twin(
    study: &StudyFile,
    opts: &StudyOptions,
    case: &Case,
) -> Result<Option<String>, KerfError> {
    let Some((twin, r)) = twins(study, case).find_map(|t| finished(opts, t).map(|r| (t, r))) else {
        return Ok(None);
    };
    let source = r.same_as.clone().unwrap_or_else(|| twin.id.clone());
    let copy = CaseResult {
        id: case.id.clone(),
        group: case.group.clone(),
        case: case_key(case),
        same_as: Some(source.clone()),
        results: r.results,
    };
    write_result(&opts.dir, &copy)?;
    Ok(Some(source))
}

/// Writes a case's results file (by rename, so a reader never sees half of it).
fn write_result(dir: &Path, result: &CaseResult) -> Result<(), KerfError> {
    let io = |path: &Path, e: std::io::Error| KerfError::io(path.to_path_buf(), e);
    let cases = dir.join("cases");
    std::fs::create_dir_all(&cases).map_err(|e| io(&cases, e))?;
    let path = result_path(dir, &result.id);
    let tmp = path.with_extension("json.partial");
    let text = serde_json::to_string_pretty(result).expect("results serialise");
    std::fs::write(&tmp, text).map_err(|e| io(&tmp, e))?;
    std::fs::rename(&tmp, &path).map_err(|e| io(&path, e))
}

/// A case as a scene, refused (the case named) when it would not fit in the memory
/// available: what running a case and sampling it for a cluster both start from.
pub fn case_scene(study: &StudyFile, case: &Case) -> Result<SceneFile, KerfError> {
    let file = SceneFile::from_awj_case(
        &study.base_path,
        study.base_source.clone(),
        case.case.clone(),
    )?;
    crate::memory::check_fits(&crate::memory::Footprint::of_scene(&file.scene))
        .map_err(|m| KerfError::Usage(format!("case {}: {m}", case.id)))?;
    Ok(file)
}

/// Runs one case to its results file.
pub fn run_case(
    study: &StudyFile,
    case: &Case,
    opts: &StudyOptions,
) -> Result<CaseResult, KerfError> {
    let io = |path: &Path, e: std::io::Error| KerfError::io(path.to_path_buf(), e);
    let cases = opts.dir.join("cases");
    std::fs::create_dir_all(&cases).map_err(|e| io(&cases, e))?;
    let mut file = case_scene(study, case)?;
    if study.study.record == Record::Results {
        file.scene.output.channels = vec![Channel::Stats, Channel::Events];
    }
    let mcap = cases.join(format!("{}.mcap", case.id));
    let mut sim = Simulation::with_options(
        file,
        SimOptions {
            threads: Some(opts.threads),
            output: OutputTarget::File(mcap),
        },
    )?;
    let results = sim.run(progress_lines(&case.id, opts.quiet))?;
    let out = CaseResult {
        id: case.id.clone(),
        group: case.group.clone(),
        case: case_key(case),
        same_as: None,
        results,
    };
    write_result(&opts.dir, &out)?;
    Ok(out)
}

/// Runs what is not done yet, then writes `results.csv` and the charts. Returns the number
/// of cases run now and the number finished in all.
pub fn run_study(study: &StudyFile, opts: &StudyOptions) -> Result<(usize, usize), KerfError> {
    copy_twin_results(study, opts)?;
    let mut stale = Vec::new();
    let unfinished: Vec<&Case> = study
        .cases
        .iter()
        .filter(|c| {
            let done = finished(opts, c);
            if done.is_none()
                && let Some(old) = result_file(&opts.dir, &c.id)
                && let Some(why) = staleness(c, &old)
            {
                stale.push(format!("{} ({})", c.id, why.describe()));
            }
            done.is_none()
        })
        .filter(|c| !left_to_twin(study, opts, c))
        .collect();
    if !stale.is_empty() {
        println!(
            "{} {} case(s) whose results no longer stand: {}{}",
            if opts.limit == Some(0) {
                "leaving out"
            } else {
                "rerunning"
            },
            stale.len(),
            stale[..stale.len().min(3)].join("; "),
            if stale.len() > 3 { "; ..." } else { "" }
        );
    }
    let twinned = study
        .cases
        .iter()
        .filter(|c| finished(opts, c).is_none() && left_to_twin(study, opts, c))
        .count();
    let done_before = study.cases.len() - unfinished.len() - twinned;
    let pending: Vec<&Case> = unfinished
        .into_iter()
        .take(opts.limit.unwrap_or(usize::MAX))
        .collect();
    println!(
        "study '{}': {} cases in {} groups; {} finished before, running {}{} ({} at once, {} thread(s) each), results in {}",
        study.study.name,
        study.cases.len(),
        study.study.groups.len(),
        done_before,
        pending.len(),
        if twinned > 0 {
            format!(" ({twinned} more are twins of these: same settings, results copied)")
        } else {
            String::new()
        },
        opts.jobs,
        opts.threads,
        opts.dir.display()
    );
    let next = AtomicUsize::new(0);
    let errors = Mutex::new(Vec::new());
    let ran = AtomicUsize::new(0);
    let started = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(case) = pending.get(i) else { break };
                    let t = Instant::now();
                    match run_case(study, case, opts) {
                        Ok(r) => {
                            let n = ran.fetch_add(1, Ordering::SeqCst) + 1;
                            if opts.quiet {
                                continue;
                            }
                            println!(
                                "[{n}/{}] {} ({}): {} in {:.1} s, {} steps; {}",
                                pending.len(),
                                case.id,
                                case.group,
                                r.results.status,
                                t.elapsed().as_secs_f64(),
                                r.results.steps,
                                summary(&r.results)
                            );
                        }
                        Err(e) => {
                            eprintln!("error: case {}: {e}", case.id);
                            errors.lock().expect("no poisoning").push(e);
                        }
                    }
                }
            });
        }
    });
    copy_twin_results(study, opts)?;
    let all: Vec<(&Case, CaseResult)> = study
        .cases
        .iter()
        .filter_map(|c| finished(opts, c).map(|r| (c, r)))
        .collect();
    std::fs::create_dir_all(&opts.dir).map_err(|e| KerfError::io(opts.dir.clone(), e))?;
    write_table(&all, &opts.dir.join("results.csv"))?;
    let charts = opts.dir.join("charts");
    std::fs::create_dir_all(&charts).map_err(|e| KerfError::io(charts.clone(), e))?;
    for chart in &study.study.charts {
        let path = charts.join(format!("{}.png", chart.name));
        crate::plot::save(&chart_of(chart, &all), &path, true)
            .map_err(|e| KerfError::io(path, e))?;
    }
    println!(
        "{} of {} cases finished ({} now, {:.1} s); table {}, {} charts in {}",
        all.len(),
        study.cases.len(),
        ran.load(Ordering::SeqCst),
        started.elapsed().as_secs_f64(),
        opts.dir.join("results.csv").display(),
        study.study.charts.len(),
        charts.display()
    );
    if let Some(e) = errors
        .into_inner()
        .expect("no poisoning")
        .into_iter()
        .next()
    {
        return Err(e);
    }
    Ok((ran.into_inner(), all.len()))
}

fn summary(r: &ResultsRecord) -> String {
    match &r.impact {
        Some(i) => format!(
            "impact {:.1} m/s, eroded {:.3e} m^3, crater {:.1} um deep",
            i.impact_speed_m_s.unwrap_or(f64::NAN),
            i.eroded_volume_m3,
            i.crater_depth_m * 1e6
        ),
        None => "no impact measurements".into(),
    }
}

/// A case's figure for a chart or the table (NaN when it did not happen).
pub fn metric(r: &ResultsRecord, m: Metric) -> f64 {
    let Some(i) = &r.impact else { return f64::NAN };
    match m {
        Metric::ImpactSpeed => i.impact_speed_m_s.unwrap_or(f64::NAN),
        Metric::ErodedVolume => i.eroded_volume_m3,
        Metric::ReboundEnergy => i.rebound_kinetic_energy_j.unwrap_or(f64::NAN),
        Metric::ImpactShift => i.impact_shift_m.unwrap_or(f64::NAN),
        Metric::CraterDepth => i.crater_depth_m,
        Metric::SurfaceCraterDepth => i.surface.as_ref().map_or(f64::NAN, |s| s.depth_m),
        Metric::DisplacedVolume => i
            .surface
            .as_ref()
            .map_or(f64::NAN, |s| s.displaced_volume_m3),
        Metric::CraterWidth => i.crater_width_m,
        Metric::WallTime => r.wall_time_s,
    }
}

fn metric_label(m: Metric) -> &'static str {
    match m {
        Metric::ImpactSpeed => "impact velocity (m/s)",
        Metric::ErodedVolume => "eroded volume (m^3)",
        Metric::ReboundEnergy => "rebound kinetic energy (J)",
        Metric::ImpactShift => "impact shift (m)",
        Metric::CraterDepth => "crater depth (m)",
        Metric::SurfaceCraterDepth => "surface crater depth (m)",
        Metric::DisplacedVolume => "displaced volume (m^3)",
        Metric::CraterWidth => "crater width (m)",
        Metric::WallTime => "wall time (s)",
    }
}

/// A chart's axis for a parameter: its label and the factor from SI to the unit a reader
/// of the field expects (mm for distances in the jet, mm/s for traverse, MPa for pump
/// pressure); the table keeps SI.
fn param_chart_unit(k: ParamKind) -> (&'static str, f64) {
    match k {
        ParamKind::VerticalDistance => ("particle vertical distance d (mm)", 1e3),
        ParamKind::RadialPosition => ("radial position R_p (mm)", 1e3),
        ParamKind::TraverseSpeed => ("traverse speed v_f (mm/s)", 1e3),
        ParamKind::PumpPressure => ("pump pressure (MPa)", 1e-6),
        k => (param_label(k), 1.0),
    }
}

/// The same for a measured figure: lengths of the crater in um.
fn metric_chart_unit(m: Metric) -> (&'static str, f64) {
    match m {
        Metric::ImpactShift => ("impact shift (um)", 1e6),
        Metric::CraterDepth => ("crater depth (um)", 1e6),
        Metric::SurfaceCraterDepth => ("surface crater depth (um)", 1e6),
        Metric::CraterWidth => ("crater width (um)", 1e6),
        m => (metric_label(m), 1.0),
    }
}

/// The parameter's symbol in a legend ("R_p 0.21 mm"); none where the value says it.
fn param_symbol(k: ParamKind) -> &'static str {
    match k {
        ParamKind::VerticalDistance => "d",
        ParamKind::RadialPosition => "R_p",
        ParamKind::ImpactAngle => "angle",
        ParamKind::TraverseSpeed => "v_f",
        ParamKind::PumpPressure => "p",
        ParamKind::ResolutionScale => "scale",
        ParamKind::FailureStrainFloor => "floor",
        ParamKind::TriaxialityCutoff => "cut-off",
        ParamKind::Friction => "mu",
        ParamKind::PenaltyScale => "penalty",
        ParamKind::TensionCutoff => "p_min",
        ParamKind::RunUp => "run-up",
        ParamKind::PlateMesh | ParamKind::NonPositiveFailureStrain => "",
        ParamKind::FractureEnergy => "G_f",
        ParamKind::ErodeInverted
        | ParamKind::JetTrim
        | ParamKind::ViscositySwitch
        | ParamKind::VariableSmoothing
        | ParamKind::WorkpieceStrength => "",
        ParamKind::Jet | ParamKind::Shape => "",
    }
}

fn param_label(k: ParamKind) -> &'static str {
    match k {
        ParamKind::VerticalDistance => "particle vertical distance d (m)",
        ParamKind::RadialPosition => "radial position R_p (m)",
        ParamKind::ImpactAngle => "impact angle (deg)",
        ParamKind::TraverseSpeed => "traverse speed v_f (m/s)",
        ParamKind::PumpPressure => "pump pressure (Pa)",
        ParamKind::Jet => "jet",
        ParamKind::Shape => "shape",
        ParamKind::ResolutionScale => "resolution scale",
        ParamKind::FailureStrainFloor => "failure-strain floor in compression",
        ParamKind::TriaxialityCutoff => "triaxiality cut-off",
        ParamKind::Friction => "particle-plate friction coefficient",
        ParamKind::PenaltyScale => "contact penalty scale",
        ParamKind::ErodeInverted => "inverted elements",
        ParamKind::JetTrim => "jet trim",
        ParamKind::TensionCutoff => "water tension cut-off (Pa)",
        ParamKind::ViscositySwitch => "artificial viscosity",
        ParamKind::VariableSmoothing => "smoothing length",
        ParamKind::WorkpieceStrength => "workpiece Johnson-Cook strength",
        ParamKind::RunUp => "jet run-up (s)",
        ParamKind::PlateMesh => "plate mesh",
        ParamKind::NonPositiveFailureStrain => "failure strain of zero or less",
        ParamKind::FractureEnergy => "fracture energy G_f (J/m^2)",
    }
}

/// The chart's lines from the finished cases.
/// Whether a finished case is drawn on a chart: one of its groups, through its filter, and
/// not failed (a failed run's figures are where it stopped, not an answer: the table keeps
/// it with status "failed", the charts leave it out).
fn charted(chart: &Chart, case: &Case, r: &CaseResult) -> bool {
    chart.groups.contains(&case.group)
        && r.results.status != "failed"
        && chart
            .filter
            .iter()
            .all(|p| p.value() == value(&case.case, p.kind()))
}

/// The chart of a study's cases, as drawn into `charts/<name>.png` and `.svg`.
pub fn chart_of(chart: &Chart, all: &[(&Case, CaseResult)]) -> LineChart {
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for (case, r) in all.iter().filter(|(c, r)| charted(chart, c, r)) {
        let Some(x) = value(&case.case, chart.x).number() else {
            continue;
        };
        let mut name = chart
            .series
            .map(|k| match param_symbol(k) {
                "" => value(&case.case, k).label(k),
                s => format!("{s} {}", value(&case.case, k).label(k)),
            })
            .unwrap_or_default();
        if chart.groups.len() > 1 || name.is_empty() {
            name = if name.is_empty() {
                case.group.clone()
            } else {
                format!("{}: {name}", case.group)
            };
        }
        let (x, y) = (
            x * param_chart_unit(chart.x).1,
            metric(&r.results, chart.y) * metric_chart_unit(chart.y).1,
        );
        match series.iter_mut().find(|(n, _)| *n == name) {
            Some((_, p)) => p.push((x, y)),
            None => series.push((name, vec![(x, y)])),
        }
    }
    let (x_label, y_label) = (param_chart_unit(chart.x).0, metric_chart_unit(chart.y).0);
    LineChart {
        // The title names the quantities; the axes carry their units.
        title: format!(
            "{} vs {}",
            y_label.split(" (").next().unwrap_or(y_label),
            x_label.split(" (").next().unwrap_or(x_label)
        ),
        x_label: x_label.into(),
        y_label: y_label.into(),
        log_x: chart.log_x,
        series,
        caption: caption(chart, all),
        empty_note: "no finished cases for this chart yet".into(),
        ..Default::default()
    }
}

/// What the chart's cases were computed with: resolution, particle model and symmetry
/// (one line: "13 cases: 30 um elements, 27 um spacing; elastic particle; quarter, half").
fn caption(chart: &Chart, all: &[(&Case, CaseResult)]) -> String {
    let mut n = 0;
    let (mut sizes, mut particles, mut parts) = (Vec::new(), Vec::new(), Vec::new());
    let add = |list: &mut Vec<String>, item: String| {
        if !list.contains(&item) {
            list.push(item);
        }
    };
    for (case, r) in all.iter().filter(|(c, r)| charted(chart, c, r)) {
        n += 1;
        let k = case.case.resolution_scale;
        let um = |m: f64| crate::plot::tick_label(m * k * 1e6);
        let size = match &case.case.jet {
            Some(jet) => format!(
                "{} um elements, {} um spacing",
                um(case.case.workpiece.element_size),
                um(jet.spacing)
            ),
            None => format!("{} um elements", um(case.case.workpiece.element_size)),
        };
        add(&mut sizes, size);
        let particle = if case.case.abrasive.rigid {
            "rigid"
        } else {
            "elastic"
        };
        add(&mut particles, format!("{particle} particle"));
        let part = r.results.model.split(' ').next().unwrap_or_default();
        add(
            &mut parts,
            if part.is_empty() {
                "whole".into()
            } else {
                part.to_string()
            },
        );
    }
    if n == 0 {
        return String::new();
    }
    format!(
        "{n} cases: {}; {}; {} model",
        sizes.join(" / "),
        particles.join(" / "),
        parts.join(", ")
    )
}

/// The parameters with a column in `results.csv`. The plate mesh has none (the studies
/// shipped pin it for all their cases; a study that varies it names it in the case ids).
const COLUMNS: [ParamKind; 19] = [
    ParamKind::VerticalDistance,
    ParamKind::RadialPosition,
    ParamKind::ImpactAngle,
    ParamKind::TraverseSpeed,
    ParamKind::PumpPressure,
    ParamKind::Jet,
    ParamKind::Shape,
    ParamKind::ResolutionScale,
    ParamKind::FailureStrainFloor,
    ParamKind::TriaxialityCutoff,
    ParamKind::Friction,
    ParamKind::PenaltyScale,
    ParamKind::ErodeInverted,
    ParamKind::JetTrim,
    ParamKind::TensionCutoff,
    ParamKind::ViscositySwitch,
    ParamKind::VariableSmoothing,
    ParamKind::WorkpieceStrength,
    ParamKind::RunUp,
];

/// A parameter's column in the results table (SI units in the name).
fn column_name(k: ParamKind) -> &'static str {
    match k {
        ParamKind::VerticalDistance => "vertical_distance_m",
        ParamKind::RadialPosition => "radial_position_m",
        ParamKind::ImpactAngle => "impact_angle_deg",
        ParamKind::TraverseSpeed => "traverse_speed_m_s",
        ParamKind::PumpPressure => "pump_pressure_pa",
        ParamKind::Jet => "jet",
        ParamKind::Shape => "shape",
        ParamKind::ResolutionScale => "resolution_scale",
        ParamKind::FailureStrainFloor => "failure_strain_floor",
        ParamKind::TriaxialityCutoff => "triaxiality_cutoff",
        ParamKind::Friction => "friction",
        ParamKind::PenaltyScale => "penalty_scale",
        ParamKind::ErodeInverted => "erode_inverted",
        ParamKind::JetTrim => "jet_trim",
        ParamKind::TensionCutoff => "water_min_pressure_pa",
        ParamKind::ViscositySwitch => "viscosity_switch",
        ParamKind::VariableSmoothing => "variable_smoothing",
        ParamKind::WorkpieceStrength => "workpiece_strength",
        ParamKind::RunUp => "jet_run_up_s",
        ParamKind::PlateMesh => "plate_mesh",
        ParamKind::NonPositiveFailureStrain => "nonpositive_failure_strain",
        ParamKind::FractureEnergy => "fracture_energy_j_m2",
    }
}

/// A text cell of the results table, quoted (its own quotes become apostrophes): a group,
/// a model or a reason may hold commas.
fn quoted(text: &str) -> String {
    format!("\"{}\"", text.replace('"', "'").replace('\n', " "))
}

/// A measured column of the results table: its name (SI units in it) and its cell from a
/// case's results.
type MeasuredColumn = (String, Box<dyn Fn(&ResultsRecord) -> String>);

/// A number cell in `{:e}` form, blank where the build or the run gave none.
fn number(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:e}"))
}

/// The columns after the parameters, in order: one list from which both the header and
/// every row are written. Blank cells are results of builds that did not measure them
/// (deletions by cause, the deformed surface) or runs that ended before the impact.
fn measured_columns() -> Vec<MeasuredColumn> {
    fn col(name: &str, cell: impl Fn(&ResultsRecord) -> String + 'static) -> MeasuredColumn {
        (name.to_string(), Box::new(cell))
    }
    let mut columns = vec![
        col("status", |r| r.status.clone()),
        col("reason", |r| quoted(&r.reason)),
        col("impact_speed_m_s", |r| {
            number(r.impact.as_ref().and_then(|i| i.impact_speed_m_s))
        }),
        col("impact_time_s", |r| {
            number(r.impact.as_ref().and_then(|i| i.impact_time_s))
        }),
        col("eroded_volume_m3", |r| {
            number(r.impact.as_ref().map(|i| i.eroded_volume_m3))
        }),
        col("eroded_elements", |r| {
            r.impact
                .as_ref()
                .map_or(String::new(), |i| i.eroded_elements.to_string())
        }),
    ];
    for cause in ErosionCause::ALL {
        let tally = move |r: &ResultsRecord| {
            r.impact
                .as_ref()
                .and_then(|i| i.eroded_by_cause)
                .map(|e| e.tally(cause))
        };
        columns.push(col(
            &format!("eroded_volume_{}_m3", cause.as_str()),
            move |r| number(tally(r).map(|t| t.volume_m3)),
        ));
        columns.push(col(
            &format!("eroded_elements_{}", cause.as_str()),
            move |r| tally(r).map_or(String::new(), |t| t.elements.to_string()),
        ));
    }
    let surface = |r: &ResultsRecord| r.impact.as_ref().and_then(|i| i.surface);
    columns.extend([
        col("rebound_kinetic_energy_j", |r| {
            number(r.impact.as_ref().and_then(|i| i.rebound_kinetic_energy_j))
        }),
        col("rebound_rule", |r| {
            r.impact
                .as_ref()
                .and_then(|i| i.rebound_rule)
                .map_or(String::new(), |rule| rule.as_str().into())
        }),
        col("final_kinetic_energy_j", |r| {
            number(r.impact.as_ref().map(|i| i.final_kinetic_energy_j))
        }),
        col("crater_depth_m", |r| {
            number(r.impact.as_ref().map(|i| i.crater_depth_m))
        }),
        col("crater_width_m", |r| {
            number(r.impact.as_ref().map(|i| i.crater_width_m))
        }),
        col("displaced_volume_m3", move |r| {
            number(surface(r).map(|c| c.displaced_volume_m3))
        }),
        col("pile_up_volume_m3", move |r| {
            number(surface(r).map(|c| c.pile_up_volume_m3))
        }),
        col("surface_crater_depth_m", move |r| {
            number(surface(r).map(|c| c.depth_m))
        }),
        col("surface_crater_width_m", move |r| {
            number(surface(r).map(|c| c.width_m))
        }),
        col("surface_crater_width_z_m", move |r| {
            number(surface(r).map(|c| c.width_z_m))
        }),
        col("surrounding_dent_m", move |r| {
            number(surface(r).map(|c| c.surrounding_dent_m))
        }),
        col("impact_shift_m", |r| {
            number(r.impact.as_ref().and_then(|i| i.impact_shift_m))
        }),
        col("model", |r| quoted(&r.model)),
        col("steps", |r| r.steps.to_string()),
        col("wall_time_s", |r| format!("{:.3}", r.wall_time_s)),
        col("threads", |r| r.threads.to_string()),
        col("kerf_commit", |r| r.kerf_commit.clone()),
        col("kerf_physics", |r| r.kerf_physics.clone()),
    ]);
    columns
}

/// The results table: one row per finished case, parameters then measurements (SI).
pub fn write_table(all: &[(&Case, CaseResult)], path: &Path) -> Result<(), KerfError> {
    let measured = measured_columns();
    let mut header = vec!["group", "case"];
    header.extend(COLUMNS.iter().map(|k| column_name(*k)));
    header.extend(measured.iter().map(|(name, _)| name.as_str()));
    let mut out = header.join(",");
    out.push('\n');
    for (case, r) in all {
        let mut row = vec![quoted(&case.group), case.id.clone()];
        for k in COLUMNS {
            row.push(match value(&case.case, k) {
                Value::Number(v) => format!("{v:e}"),
                Value::Text(s) => s,
            });
        }
        row.extend(measured.iter().map(|(_, cell)| cell(&r.results)));
        out.push_str(&row.join(","));
        out.push('\n');
    }
    std::fs::write(path, out).map_err(|e| KerfError::io(path.to_path_buf(), e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The case of a study result made before the materials became newtype variants and
    /// before the jet's `steady` and the damage's `evolution` (the first study case as the
    /// build of 17427db0 recorded it, kept in tests/data): the same case as this build's
    /// with that build's settings, which it writes differently.
    #[test]
    fn a_case_written_by_an_older_build_is_the_same_case() {
        let study = StudyFile::load("scenes/awj/study.ron").unwrap();
        let mut case = study.cases[0].clone();
        // That build's settings: 30 um and the failure model of version 1 (the default
        // reading has changed since, docs/model.md "The failure model").
        use super::super::Param;
        for p in [
            Param::ResolutionScale(1.5),
            Param::TriaxialityCutoff(-10.0),
            Param::FailureStrainFloor(0.2481),
            Param::FractureEnergy(0.0),
        ] {
            p.apply(&mut case.case).unwrap();
        }
        let key = case_key(&case);
        let older = std::fs::read_to_string(format!(
            "tests/data/study_case_{}_before_ee48192.ron",
            case.id
        ))
        .unwrap();
        let older = older.trim();
        assert!(key.contains("JohnsonCook((density:") && key.contains(",steady:false,run_up:0.0)"));
        assert!(
            older.contains("JohnsonCook(density:")
                && !older.contains("steady")
                && !older.contains("run_up")
        );
        assert!(same_case(older, &key));
        // Another value of a setting is another case, in either form.
        assert!(!same_case(
            &older.replace("friction:0.1", "friction:0.2"),
            &key
        ));
        assert!(!same_case(
            &key.replace("steady:false", "steady:true"),
            &key
        ));
        // Parentheses inside a string are not touched.
        assert_eq!(
            unwrap_newtype_parens(r#"(a:"x((y))",b:S((c:1)))"#),
            r#"(a:"x((y))",b:S(c:1))"#
        );
    }
}
