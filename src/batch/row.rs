//! One job designed into its folder, or skipped when its inputs are unchanged.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::job::Job;
use crate::error::{Error, Result};
use crate::output::Output;
use crate::report::cohort::{thumbnail, Outline, RowResult, RowStatus};

/// A row's record in its folder (`row.json`): its table line and the files it wrote.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct StoredRow {
    #[serde(flatten)]
    result: RowResult,
    /// Every file the row wrote into its folder.
    #[serde(default)]
    files: Vec<String>,
    /// The stances designed over: start and end, s, and peak load, N.
    #[serde(default, skip_deserializing)]
    steps: Vec<crate::gait::Stance>,
    /// How a C3D or .mot recording was read: rates, low-pass cutoff, plates.
    #[serde(default, skip_deserializing, skip_serializing_if = "Option::is_none")]
    recording: Option<super::steps::RecordingNote>,
}

/// The stored result of a previous run of `job` in `folder`, if its inputs
/// are unchanged (`inputs.hash` matches) and every file its `row.json`
/// lists is still there as a regular file.
fn unchanged(job: &Job, folder: &Path) -> Option<RowResult> {
    let previous = std::fs::read_to_string(folder.join("inputs.hash")).ok()?;
    if previous.trim() != job.hash {
        return None;
    }
    let text = std::fs::read_to_string(folder.join("row.json")).ok()?;
    let stored: StoredRow = serde_json::from_str(&text).ok()?;
    let complete = !stored.files.is_empty()
        && stored.files.iter().all(|f| {
            f.split('/')
                .all(|part| super::names::check_part(part).is_ok())
                && std::fs::symlink_metadata(folder.join(f)).is_ok_and(|m| m.is_file())
        });
    if !complete {
        return None;
    }
    let mut r = stored.result;
    r.status = RowStatus::Unchanged;
    r.line = job.row.line;
    Some(r)
}

/// Design one job into `dir/<name>/` (skipped when its inputs are unchanged
/// and not `force`). Never fails: a failure is its result's status.
pub fn run_job(job: &Job, base: &Path, dir: &Path, force: bool) -> RowResult {
    let folder = dir.join(&job.name);
    let clock = std::time::Instant::now();
    if std::fs::symlink_metadata(&folder).is_ok_and(|m| !m.is_dir()) {
        // A link (or a file) where the row's folder belongs is never followed or replaced.
        let e = Error::input(
            folder.display().to_string(),
            "",
            "is not a folder (a symbolic link or a file): the row's outputs are not written through it; remove it",
        );
        return RowResult {
            person: job.person.clone(),
            ..RowResult::failed(
                job.row.line,
                job.name.clone(),
                job.described.clone(),
                e.to_string(),
                0.0,
            )
        };
    }
    if !force {
        if let Some(r) = unchanged(job, &folder) {
            return r;
        }
    }
    design_job(job, base, &folder, clock).unwrap_or_else(|e| RowResult {
        person: job.person.clone(),
        ..RowResult::failed(
            job.row.line,
            job.name.clone(),
            job.described.clone(),
            in_stance(e, job).to_string(),
            clock.elapsed().as_secs_f64(),
        )
    })
}

/// An error in `design.scenarios[k]` also says which stance of the recording that is.
fn in_stance(e: Error, job: &Job) -> Error {
    let Error::Input(mut input) = e else { return e };
    let k = input
        .field
        .strip_prefix("design.scenarios[")
        .and_then(|rest| rest.split_once(']'))
        .and_then(|(k, _)| k.parse::<usize>().ok());
    if let Some(s) = k.and_then(|k| job.stances.get(k)) {
        input.message = format!(
            "{} (manifest line {}, the stance at {:.2}–{:.2} s of the recording)",
            input.message, job.row.line, s.start_s, s.end_s
        );
    }
    Error::Input(input)
}

fn design_job(
    job: &Job,
    base: &Path,
    folder: &Path,
    clock: std::time::Instant,
) -> Result<RowResult> {
    let origin = format!("{} (line {})", job.name, job.row.line);
    let spec: crate::problem::ProblemSpec = crate::io::parse_json(&job.problem_json, &origin)?;
    let (problem, design) = crate::problem::Problem::with_design(spec, base, &origin)?;
    let mut output = Output::folder(folder, true)?;
    let designed = crate::design::run_spec(
        &problem,
        design,
        &origin,
        |_| crate::optim::Silent,
        &mut output,
    )?;
    let outcome = &designed.outcome;
    let settings = crate::export::ExportSettings {
        label: format!("{} wheel", job.name),
        ..Default::default()
    };
    let paths = crate::export::ExportPaths {
        dxf: Some(PathBuf::from("wheel.dxf")),
        svg: Some(PathBuf::from("wheel.svg")),
        ..Default::default()
    };
    let (mut files, _) = crate::export::export_files(&outcome.shape, &settings, &paths)?;
    for name in ["wheel.dxf", "wheel.svg"] {
        if let Some(bytes) = files.take(name) {
            output.add(name, bytes);
        }
    }
    let outline = Outline::new(&outcome.shape, &job.person.side, job.person.paretic);
    output.add("thumb.svg", thumbnail(&outline));
    let s = &outcome.summary;
    let (r_min_mm, r_max_mm) = radii(&outcome.shape);
    // The design's one mass (its max_mass constraint's and its report's).
    let mass_kg = s.plate_mass_kg;
    let (rms, rms_unit) = s.rms_unit.in_table(s.rms);
    let result = RowResult {
        line: job.row.line,
        name: job.name.clone(),
        status: RowStatus::Designed,
        converged: s.converged,
        stop: s.stop.clone(),
        stop_message: s.stop_message.clone(),
        rms: Some(rms),
        rms_unit: rms_unit.to_string(),
        iterations: Some(s.iterations),
        seconds: clock.elapsed().as_secs_f64(),
        mass_kg: Some(mass_kg),
        r_min_mm: Some(r_min_mm),
        r_max_mm: Some(r_max_mm),
        constraints: if s.constraints_ok {
            "all met".into()
        } else {
            let violated: Vec<&str> = s
                .constraints
                .iter()
                .filter(|c| !c.ok)
                .map(|c| c.name.as_str())
                .collect();
            format!("violated: {}", violated.join(" "))
        },
        stances: job.described.clone(),
        error: String::new(),
        person: job.person.clone(),
        designed_at: crate::report::cohort::utc_now(),
    };
    output.add("inputs.hash", job.hash.clone());
    let mut files: Vec<String> = output.names().map(|p| p.display().to_string()).collect();
    files.push("row.json".into());
    let stored = StoredRow {
        result: result.clone(),
        files,
        steps: job.stances.clone(),
        recording: job.note.clone(),
    };
    output.add("row.json", crate::io::to_json_pretty(&stored)?);
    output.publish()?;
    Ok(result)
}

/// Smallest and largest R of a shape, mm.
fn radii(shape: &crate::shape::AnyShape) -> (f64, f64) {
    crate::report::write::radius_mm(shape)
        .into_iter()
        .fold((f64::INFINITY, 0.0), |(a, b), (_, r)| (a.min(r), b.max(r)))
}
