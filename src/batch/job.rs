//! A row's jobs: its recording read and segmented once, its template filled.

use std::path::{Path, PathBuf};

use super::manifest::{Manifest, ManifestRow};
use super::steps::{csv_steps, recording_steps, row_options, LoadSource, RecordingNote, Steps};
use super::template::{design_rate_hz, fill, json_escape};
use crate::error::{Error, Result};
use crate::gait::{Dropped, Segmentation, Stance, StanceSettings};
use crate::recording::Format;
use crate::report::cohort::Person;

/// Most stances one row designs over (or, with `per_step`, designs one
/// wheel each for): the first ones in time are kept, the rest dropped with
/// this reason in the table, as too short or too long ones are. Each stance
/// is a load case simulated at every solver iteration, so the cap bounds a
/// row's time and memory whatever the recording's length.
pub const MAX_STANCES: usize = 32;

/// One design job: a row (or one of its steps) with its filled problem.
#[derive(Debug, Clone)]
pub struct Job {
    /// Output folder name: `<id>-<side>` or `<id>-<side>-step<k>`.
    pub name: String,
    /// The manifest row it comes from.
    pub row: ManifestRow,
    /// The template filled with the row's values, as JSON.
    pub problem_json: String,
    /// FNV-1a of the inputs: the filled problem, the recording's bytes and
    /// every other file the problem names ([`input_files`]), by content.
    pub hash: String,
    /// The stances it designs over, in time order (for error messages).
    pub stances: Vec<Stance>,
    /// Where each stance's load is read from, in the same order.
    pub sources: Vec<LoadSource>,
    /// How a C3D or .mot recording was read (for row.json).
    pub note: Option<RecordingNote>,
    /// Stances kept and dropped, as a line for the table.
    pub described: String,
    /// Who it is for.
    pub person: Person,
}

/// The person a row is for: its id and side, and the optional columns
/// `body_mass_kg`, `speed_m_s` (numbers) and `paretic` (yes/no).
pub fn person_of(row: &ManifestRow) -> Person {
    let number = |c: &str| {
        row.get(c)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite())
    };
    Person {
        id: row.get("id").unwrap_or("").to_string(),
        side: row.get("side").unwrap_or("").to_string(),
        body_mass_kg: number("body_mass_kg"),
        speed_m_s: number("speed_m_s"),
        paretic: row
            .get("paretic")
            .is_some_and(|v| matches!(v.to_ascii_lowercase().as_str(), "yes" | "true" | "1")),
    }
}

/// The row's cells that must be numbers are: `body_mass_kg` and
/// `speed_m_s` (shown in the table) when given, and every column the
/// template uses as a number. Errors name the line and column.
fn check_numbers(row: &ManifestRow, template: &str, origin: &str) -> Result<()> {
    let numeric = super::template::numeric_placeholders(template);
    for (column, value) in row.cells() {
        let shown = matches!(column, "body_mass_kg" | "speed_m_s") && !value.is_empty();
        if !(shown || numeric.iter().any(|n| n == column)) {
            continue;
        }
        if !value.parse::<f64>().is_ok_and(f64::is_finite) {
            let unit = match column {
                "body_mass_kg" => " (kg)",
                "speed_m_s" => " (m/s)",
                _ => "",
            };
            return Err(Error::input(
                origin,
                format!("line {} column {column}", row.line),
                format!("expected a number{unit}, got '{}'", value.escape_debug()),
            ));
        }
    }
    Ok(())
}

/// FNV-1a, 64 bits: a hash that is the same on every machine and version.
pub(crate) fn fnv1a(parts: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for b in part.iter().chain(&[0xff]) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// The recording of a row, resolved against the manifest.
pub fn recording_of(row: &ManifestRow, manifest: &Manifest) -> PathBuf {
    manifest.base().join(row.get("recording").unwrap_or(""))
}

/// The row's steps in its recording (read and parsed once), at most
/// [`MAX_STANCES`] kept; with the recording's bytes for the hash. An error
/// in the file names the file; one in a row's cell (`plate`, `side`,
/// `lowpass_hz`, `force_column`) names the manifest's line and column.
fn segment(
    recording: &Path,
    row: &ManifestRow,
    template: &str,
    settings: &StanceSettings,
    manifest: &str,
) -> Result<(Vec<u8>, Steps)> {
    let at = |column: &str| format!("line {} column {column}", row.line);
    let origin = recording.display().to_string();
    let in_row = |e: Error| match e {
        Error::Input(i) if i.origin.is_empty() && CELLS.contains(&i.field.as_str()) => {
            Error::input(manifest, at(&i.field), format!("{} ({origin})", i.message))
        }
        e => Error::input(manifest, at("recording"), e.within(&origin, "").to_string()),
    };
    let opts = row_options(row, manifest)?;
    let bytes = crate::io::read_bytes(recording).map_err(in_row)?;
    let format = Format::of(recording);
    let mut steps = match format {
        Format::Csv => {
            let text = std::str::from_utf8(&bytes).map_err(|e| {
                in_row(crate::error::field_error(
                    "",
                    format!("expected UTF-8 text; byte {} is not", e.valid_up_to()),
                ))
            })?;
            let text = text.strip_prefix('\u{feff}').unwrap_or(text);
            let (t, fv) =
                crate::load::parse_two_columns(text, &origin, "t", "fv", false).map_err(in_row)?;
            csv_steps(t, fv, &opts, settings).map_err(in_row)?
        }
        _ => {
            let read = crate::recording::read_force_bytes(&bytes, format)
                .map_err(|e| in_row(e.within(&origin, "")))?;
            let side = row.get("side").unwrap_or("");
            let rate = design_rate_hz(template, row);
            recording_steps(&read, side, &opts, rate, settings).map_err(in_row)?
        }
    };
    cap(&mut steps);
    Ok((bytes, steps))
}

/// Manifest cells a recording's reading may refuse.
const CELLS: [&str; 4] = ["plate", "side", "lowpass_hz", "force_column"];

/// Keep the first [`MAX_STANCES`] stances; the rest are dropped with why.
fn cap(steps: &mut Steps) {
    let seg = &mut steps.seg;
    if seg.kept.len() > MAX_STANCES {
        steps.sources.truncate(MAX_STANCES);
        for s in seg.kept.drain(MAX_STANCES..) {
            seg.dropped.push(Dropped {
                start_s: s.start_s,
                end_s: s.end_s,
                reason: format!("beyond the first {MAX_STANCES} stances a row designs over"),
            });
        }
        seg.dropped.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    }
}

/// The table's words for a segmentation: how many kept, and each dropped
/// one with why; a low-pass cutoff, when the recording was filtered.
fn describe(seg: &Segmentation, lowpass_hz: Option<f64>) -> String {
    let mut text = format!("{} kept", seg.kept.len());
    if let Some(f) = lowpass_hz {
        text += &format!(" (low-pass {f} Hz)");
    }
    if !seg.dropped.is_empty() {
        let shown: Vec<String> = seg
            .dropped
            .iter()
            .take(8)
            .map(|d| format!("{:.2}–{:.2} s: {}", d.start_s, d.end_s, d.reason))
            .collect();
        let more = seg.dropped.len().saturating_sub(shown.len());
        text += &format!(
            ", {} dropped ({}{})",
            seg.dropped.len(),
            shown.join("; "),
            if more > 0 {
                format!("; {more} more")
            } else {
                String::new()
            }
        );
    }
    text
}

/// The jobs of one row: the template filled with its cells and stances.
///
/// `base` is the folder the template's paths are relative to.
pub fn jobs(
    row: &ManifestRow,
    manifest: &Manifest,
    template: &str,
    base: &Path,
    settings: &StanceSettings,
    per_step: bool,
) -> Result<Vec<Job>> {
    let origin = manifest.path.display().to_string();
    check_numbers(row, template, &origin)?;
    let recording = recording_of(row, manifest);
    let at = format!("line {} column recording", row.line);
    let (bytes, steps) = segment(&recording, row, template, settings, &origin)?;
    let seg = &steps.seg;
    if seg.kept.is_empty() {
        return Err(Error::input(
            &origin,
            &at,
            format!(
                "no stance phase found in {} (Fv rising through {} N and falling through {} N, {}–{} s long; {} dropped)",
                recording.display(),
                settings.on_n,
                settings.off_n,
                settings.min_s,
                settings.max_s,
                seg.dropped.len()
            ),
        ));
    }
    let absolute = std::fs::canonicalize(&recording).unwrap_or(recording.clone());
    let described = describe(seg, steps.sources.first().and_then(|s| s.lowpass_hz));
    type Group = (String, Vec<Stance>, Vec<LoadSource>);
    let groups: Vec<Group> = if per_step {
        seg.kept
            .iter()
            .zip(&steps.sources)
            .enumerate()
            .map(|(k, (s, src))| {
                (
                    format!("{}-step{}", row.key(), k + 1),
                    vec![*s],
                    vec![src.clone()],
                )
            })
            .collect()
    } else {
        vec![(row.key(), seg.kept.clone(), steps.sources.clone())]
    };
    let jobs = groups.into_iter().map(|(name, kept, sources)| {
        let text = fill(template, &|name| {
            derived(name, &kept, &sources, &absolute, row)
        });
        let mut others: Vec<Vec<u8>> = Vec::new();
        for file in input_files(&text, base, &absolute) {
            others.push(file.display().to_string().into_bytes());
            others.push(file_bytes(&file));
        }
        let mut refs: Vec<&[u8]> = vec![text.as_bytes(), &bytes];
        refs.extend(others.iter().map(Vec::as_slice));
        Job {
            name,
            row: row.clone(),
            hash: fnv1a(&refs),
            problem_json: text,
            stances: kept,
            sources,
            note: steps.note.clone(),
            described: described.clone(),
            person: person_of(row),
        }
    });
    Ok(jobs.collect())
}

/// A regular file's bytes for a hash (at most the input cap); empty for
/// anything else or a file that cannot be read: the design then fails on it.
fn file_bytes(path: &Path) -> Vec<u8> {
    let regular =
        std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.len() <= crate::io::MAX_INPUT_BYTES);
    if regular {
        std::fs::read(path).unwrap_or_default()
    } else {
        Vec::new()
    }
}

/// Largest number of files a filled problem may name for its hash.
pub const MAX_INPUT_FILES: usize = 64;

/// The files a filled problem names (every `"file"` and `"csv"` string, as
/// a shape file or a load or target CSV, resolved against `base`), other
/// than the recording, each once, sorted; at most [`MAX_INPUT_FILES`].
pub fn input_files(problem_json: &str, base: &Path, recording: &Path) -> Vec<PathBuf> {
    fn walk(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    match (k.as_str(), v) {
                        ("file" | "csv", serde_json::Value::String(s)) => out.push(s.clone()),
                        _ => walk(v, out),
                    }
                }
            }
            serde_json::Value::Array(items) => items.iter().for_each(|v| walk(v, out)),
            _ => {}
        }
    }
    let Ok(value) = serde_json::from_str::<serde_json::Value>(problem_json) else {
        return Vec::new();
    };
    let mut names = Vec::new();
    walk(&value, &mut names);
    let mut files: Vec<PathBuf> = names
        .iter()
        .map(|n| base.join(n))
        .filter(|p| p != recording)
        .collect();
    files.sort();
    files.dedup();
    files.truncate(MAX_INPUT_FILES);
    files
}

/// The value of placeholder `name` for a job over `kept` (JSON text): a
/// derived one, else the row's cell.
fn derived(
    name: &str,
    kept: &[Stance],
    sources: &[LoadSource],
    recording: &Path,
    row: &ManifestRow,
) -> Option<String> {
    let shortest = kept
        .iter()
        .map(Stance::duration)
        .fold(f64::INFINITY, f64::min);
    Some(match name {
        "scenarios" => {
            let cases: Vec<serde_json::Value> = kept
                .iter()
                .zip(sources)
                .map(|(s, src)| {
                    let mut fv = serde_json::json!({"csv": recording.display().to_string(), "time_offset": s.start_s});
                    if let (Ok(serde_json::Value::Object(more)), Some(map)) = (serde_json::to_value(src), fv.as_object_mut()) {
                        map.extend(more);
                    }
                    let on = src.plate.map_or(String::new(), |k| format!(" on plate {k}"));
                    serde_json::json!({
                        "name": format!("step at {:.2}–{:.2} s{on}", s.start_s, s.end_s),
                        "fv": fv,
                        "weight": 1.0,
                    })
                })
                .collect();
            serde_json::Value::Array(cases).to_string()
        }
        "stance_count" => kept.len().to_string(),
        "first_stance_s" => format!("{}", kept[0].start_s),
        "stance_s" => format!("{shortest}"),
        "target_end_s" => format!("{}", ((shortest - 0.02) / 0.02).floor() * 0.02),
        "recording" => json_escape(&recording.display().to_string()),
        _ => json_escape(row.get(name)?),
    })
}
