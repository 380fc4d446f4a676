//! Cohort design: one wheel per manifest row (a person and side), each from
//! a problem template filled with the row and with the stance phases found in
//! the row's force-plate recording.
//!
//! A manifest is a CSV with a header; `id`, `side` and `recording` (a CSV of
//! `t` s and `fv` N, relative to the manifest) are required, and every column
//! is a placeholder `{{column}}` in the template. The batch adds, from the
//! recording's stances ([`crate::gait`]):
//!
//! | placeholder | value |
//! |---|---|
//! | `{{recording}}` | the recording's path, resolved against the manifest |
//! | `{{scenarios}}` | a JSON array with one load case per kept stance (the recording with `time_offset` at the stance's start), equal weights |
//! | `{{stance_count}}` | how many stances were kept |
//! | `{{first_stance_s}}` | the first kept stance's start, s |
//! | `{{stance_s}}` | the shortest kept stance, s (the run's duration) |
//! | `{{target_end_s}}` | `stance_s` less 0.02 s, floored to 0.02 s (the last target time) |
//!
//! With `per_step`, each kept stance is a row of its own (`<id>-<side>-step<k>`,
//! the scenarios then hold that stance alone): "gait cycle instances".
//!
//! Each row's outputs go to `DIR/<id>-<side>/` through one [`Output`], so a
//! failing row writes nothing; `inputs.hash` there (FNV-1a of the row, the
//! template and the recording's bytes) lets a rerun skip rows whose inputs
//! have not changed.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{field_error, Error, Result};
use crate::gait::{stances, StanceSettings};
use crate::output::Output;

/// Most rows a manifest may hold.
pub const MAX_ROWS: usize = 100_000;

/// Columns every manifest must have.
pub const REQUIRED: [&str; 3] = ["id", "side", "recording"];

/// Placeholders the batch fills itself.
pub const DERIVED: [&str; 5] = [
    "scenarios",
    "stance_count",
    "first_stance_s",
    "stance_s",
    "target_end_s",
];

/// One manifest row: its 1-based file line and its cells by column.
#[derive(Debug, Clone)]
pub struct Row {
    /// 1-based line of the manifest file.
    pub line: usize,
    /// (column, value) for each cell, in the header's order.
    pub cells: Vec<(String, String)>,
}

impl Row {
    /// A cell by column name.
    pub fn get(&self, column: &str) -> Option<&str> {
        self.cells
            .iter()
            .find(|(c, _)| c == column)
            .map(|(_, v)| v.as_str())
    }

    /// `<id>-<side>`: the row's folder name.
    pub fn key(&self) -> String {
        format!(
            "{}-{}",
            self.get("id").unwrap_or(""),
            self.get("side").unwrap_or("")
        )
    }
}

/// A validated manifest: its rows in order and the folder recordings are relative to.
#[derive(Debug, Clone)]
pub struct Manifest {
    /// The manifest file.
    pub path: PathBuf,
    /// Its header: the column names.
    pub columns: Vec<String>,
    /// Its rows, in file order.
    pub rows: Vec<Row>,
}

fn plain_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
}

/// Read and check a manifest: the required columns, no blank or unsafe ids
/// and sides, no duplicate (id, side), every recording a readable file.
/// Errors name the manifest, the line and the column.
pub fn read_manifest(path: &Path) -> Result<Manifest> {
    let origin = path.display().to_string();
    let text = crate::io::read_text(path)?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::input(&origin, "", "expected a header row and at least one row"))?;
    let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    for required in REQUIRED {
        if !columns.iter().any(|c| c == required) {
            return Err(Error::input(
                &origin,
                required,
                format!(
                    "missing column; a manifest needs {}; the header has {}",
                    REQUIRED.join(", "),
                    columns.join(", ")
                ),
            ));
        }
    }
    if let Some(c) = columns.iter().find(|c| !plain_name(c)) {
        return Err(Error::input(
            &origin,
            "line 1",
            format!("column name '{c}': expected letters, digits, _ - ."),
        ));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let mut rows: Vec<Row> = Vec::new();
    for (i, line) in lines {
        let at = |column: &str| format!("line {} column {column}", i + 1);
        if rows.len() >= MAX_ROWS {
            return Err(Error::input(
                &origin,
                "",
                format!("more than {MAX_ROWS} rows"),
            ));
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != columns.len() {
            return Err(Error::input(
                &origin,
                format!("line {}", i + 1),
                format!("expected {} cells, got {}", columns.len(), cells.len()),
            ));
        }
        let row = Row {
            line: i + 1,
            cells: columns
                .iter()
                .cloned()
                .zip(cells.iter().map(|c| c.to_string()))
                .collect(),
        };
        for column in ["id", "side"] {
            let v = row.get(column).unwrap_or("");
            if !plain_name(v) {
                return Err(Error::input(
                    &origin,
                    at(column),
                    format!("expected a name of letters, digits, _ - . (it names the output folder), got '{v}'"),
                ));
            }
        }
        if let Some(first) = rows.iter().find(|r| r.key() == row.key()) {
            return Err(Error::input(
                &origin,
                at("id"),
                format!("{} appears twice (also on line {})", row.key(), first.line),
            ));
        }
        let recording = base.join(row.get("recording").unwrap_or(""));
        if !recording.is_file() {
            return Err(Error::input(
                &origin,
                at("recording"),
                format!("{} is not a file", recording.display()),
            ));
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(Error::input(&origin, "", "expected at least one row"));
    }
    Ok(Manifest {
        path: path.to_path_buf(),
        columns,
        rows,
    })
}

/// The `{{name}}` placeholders of a template, in order of first use.
pub fn placeholders(template: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut rest = template;
    while let Some(i) = rest.find("{{") {
        let after = &rest[i + 2..];
        let Some(j) = after.find("}}") else { break };
        let name = after[..j].trim().to_string();
        if !out.contains(&name) {
            out.push(name);
        }
        rest = &after[j + 2..];
    }
    out
}

/// Check that every placeholder of `template` is a manifest column or one
/// the batch derives.
pub fn check_template(template: &str, origin: &str, manifest: &Manifest) -> Result<()> {
    for name in placeholders(template) {
        let known = manifest.columns.contains(&name) || DERIVED.contains(&name.as_str());
        if !known {
            return Err(Error::input(
                origin,
                format!("{{{{{name}}}}}"),
                format!(
                    "unknown placeholder; expected a manifest column ({}) or one of {}",
                    manifest.columns.join(", "),
                    DERIVED.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// Text safe inside a JSON string.
fn json_escape(s: &str) -> String {
    let quoted = serde_json::to_string(s).unwrap_or_default();
    quoted[1..quoted.len().saturating_sub(1)].to_string()
}

/// One design job: a row (or one of its steps) with its filled problem.
#[derive(Debug, Clone)]
pub struct Job {
    /// Output folder name: `<id>-<side>` or `<id>-<side>-step<k>`.
    pub name: String,
    /// The manifest row it comes from.
    pub row: Row,
    /// The template filled with the row's values, as JSON.
    pub problem_json: String,
    /// FNV-1a of the inputs: the filled problem and the recording's bytes.
    pub hash: String,
    /// Stances kept and dropped, as a line for the table.
    pub stances: String,
}

/// FNV-1a, 64 bits: a hash that is the same on every machine and version.
fn fnv1a(parts: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for b in part.iter().chain(&[0xff]) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// The jobs of one row: the template filled with its cells and stances.
pub fn jobs(
    row: &Row,
    manifest: &Manifest,
    template: &str,
    settings: &StanceSettings,
    per_step: bool,
) -> Result<Vec<Job>> {
    let origin = manifest.path.display().to_string();
    let base = manifest.path.parent().unwrap_or(Path::new("."));
    let recording = base.join(row.get("recording").unwrap_or(""));
    let at = |column: &str| format!("line {} column {column}", row.line);
    // A recording that cannot be read names the manifest's line and column.
    let in_row = |e: Error| Error::input(&origin, at("recording"), e.to_string());
    let bytes =
        std::fs::read(&recording).map_err(|e| in_row(Error::io(recording.display(), &e)))?;
    let (t, fv) = crate::load::read_two_columns(&recording, "t", "fv").map_err(in_row)?;
    let seg = stances(&t, &fv, settings);
    if seg.kept.is_empty() {
        return Err(Error::input(
            &origin,
            at("recording"),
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
    let recording_text = json_escape(&absolute.display().to_string());
    let described = format!(
        "{} kept{}",
        seg.kept.len(),
        if seg.dropped.is_empty() {
            String::new()
        } else {
            format!(
                ", {} dropped ({})",
                seg.dropped.len(),
                seg.dropped
                    .iter()
                    .map(|d| format!("{:.2}–{:.2} s: {}", d.start_s, d.end_s, d.reason))
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        }
    );
    let groups: Vec<(String, Vec<crate::gait::Stance>)> = if per_step {
        seg.kept
            .iter()
            .enumerate()
            .map(|(k, s)| (format!("{}-step{}", row.key(), k + 1), vec![*s]))
            .collect()
    } else {
        vec![(row.key(), seg.kept.clone())]
    };
    let mut out = Vec::new();
    for (name, kept) in groups {
        let shortest = kept
            .iter()
            .map(|s| s.duration())
            .fold(f64::INFINITY, f64::min);
        let scenarios: Vec<serde_json::Value> = kept
            .iter()
            .map(|s| {
                serde_json::json!({
                    "name": format!("step at {:.2}–{:.2} s", s.start_s, s.end_s),
                    "fv": {"csv": absolute.display().to_string(), "force_column": "fv", "time_offset": s.start_s},
                    "weight": 1.0,
                })
            })
            .collect();
        let mut text = template.to_string();
        let derived = [
            ("scenarios", serde_json::Value::Array(scenarios).to_string()),
            ("stance_count", kept.len().to_string()),
            ("first_stance_s", format!("{}", kept[0].start_s)),
            ("stance_s", format!("{shortest}")),
            (
                "target_end_s",
                format!("{}", ((shortest - 0.02) / 0.02).floor() * 0.02),
            ),
            ("recording", recording_text.clone()),
        ];
        for (k, v) in &derived {
            text = text.replace(&format!("{{{{{k}}}}}"), v);
        }
        for (column, value) in &row.cells {
            text = text.replace(&format!("{{{{{column}}}}}"), &json_escape(value));
        }
        let hash = fnv1a(&[text.as_bytes(), &bytes]);
        out.push(Job {
            name,
            row: row.clone(),
            problem_json: text,
            hash,
            stances: described.clone(),
        });
    }
    Ok(out)
}

/// One line of cohort.csv.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RowResult {
    /// The manifest line.
    pub line: usize,
    /// Output folder name: `<id>-<side>` (or with `-step<k>`).
    pub name: String,
    /// `designed`, `unchanged` (skipped: same inputs), or `failed`.
    pub status: String,
    /// Whether the design converged with its constraints met.
    pub converged: bool,
    /// RMS target error, mm (NaN-free: 0 when failed).
    pub rms_mm: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Wall time of the row's design, s.
    pub seconds: f64,
    /// Mass of the cut wheel, kg.
    pub mass_kg: f64,
    /// Smallest radius of the wheel, mm.
    pub r_min_mm: f64,
    /// Largest radius of the wheel, mm.
    pub r_max_mm: f64,
    /// "all met" or the violated constraints.
    pub constraints: String,
    /// The stance phases found in the recording, in words.
    pub stances: String,
    /// The error of a failed row, else empty.
    pub error: String,
}

/// The header of cohort.csv.
pub const TABLE_HEADER: &str = "line,name,status,converged,rms_mm,iterations,seconds,mass_kg,r_min_mm,r_max_mm,constraints,stances,error";

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

impl RowResult {
    /// A row that failed with `error` (its stances, if found, kept).
    pub fn failed(line: usize, name: String, stances: String, error: String, seconds: f64) -> Self {
        RowResult {
            line,
            name,
            status: "failed".into(),
            converged: false,
            rms_mm: 0.0,
            iterations: 0,
            seconds,
            mass_kg: 0.0,
            r_min_mm: 0.0,
            r_max_mm: 0.0,
            constraints: String::new(),
            stances,
            error,
        }
    }

    /// Its cohort.csv line.
    pub fn csv_line(&self) -> String {
        format!(
            "{},{},{},{},{:.4},{},{:.3},{:.4},{:.2},{:.2},{},{},{}",
            self.line,
            csv_cell(&self.name),
            self.status,
            self.converged,
            self.rms_mm,
            self.iterations,
            self.seconds,
            self.mass_kg,
            self.r_min_mm,
            self.r_max_mm,
            csv_cell(&self.constraints),
            csv_cell(&self.stances),
            csv_cell(&self.error)
        )
    }
}

/// A small drawing of the wheel (an SVG polygon in a 120 px square).
fn thumbnail(shape: &crate::shape::AnyShape) -> String {
    use crate::shape::Shape;
    let domain = Shape::<f64>::domain(shape);
    let pts: Vec<(f64, f64)> = domain
        .grid(181)
        .map(|t| {
            let r = Shape::<f64>::radius(shape, t).r;
            (r * t.cos(), r * t.sin())
        })
        .chain((!domain.closed).then_some((0.0, 0.0)))
        .collect();
    let scale = pts
        .iter()
        .map(|(x, y)| x.abs().max(y.abs()))
        .fold(1e-9, f64::max);
    let mut path = String::new();
    for (i, (x, y)) in pts.iter().enumerate() {
        let _ = write!(
            path,
            "{}{:.1},{:.1} ",
            if i == 0 { "M" } else { "L" },
            60.0 + 55.0 * x / scale,
            60.0 - 55.0 * y / scale
        );
    }
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"120\" height=\"120\" viewBox=\"0 0 120 120\"><path d=\"{path}Z\" fill=\"#f4d9a8\" stroke=\"#000\"/><circle cx=\"60\" cy=\"60\" r=\"2\" fill=\"#00f\"/></svg>\n"
    )
}

/// Design one job into `dir/<name>/` (skipped when `inputs.hash` there
/// matches and not `force`). Never fails: a failure is its result's status.
pub fn run_job(job: &Job, base: &Path, dir: &Path, force: bool) -> RowResult {
    let folder = dir.join(&job.name);
    let clock = std::time::Instant::now();
    let failed = |e: &Error, seconds: f64| {
        RowResult::failed(
            job.row.line,
            job.name.clone(),
            job.stances.clone(),
            e.to_string(),
            seconds,
        )
    };
    if !force {
        let previous = std::fs::read_to_string(folder.join("inputs.hash")).ok();
        let result = std::fs::read_to_string(folder.join("row.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<RowResult>(&t).ok());
        if let (Some(h), Some(mut r)) = (previous, result) {
            if h.trim() == job.hash {
                r.status = "unchanged".into();
                r.line = job.row.line;
                return r;
            }
        }
    }
    let origin = format!("{} (line {})", job.name, job.row.line);
    let attempt = (|| -> Result<RowResult> {
        let spec: crate::problem::ProblemSpec = crate::io::parse_json(&job.problem_json, &origin)?;
        let (problem, design) = crate::problem::Problem::with_design(spec, base, &origin)?;
        let prepared = crate::design::prepare(&problem, design, &origin)?;
        let outcome = crate::design::solve_prepared(&prepared, crate::optim::Silent)?;
        let mut output = Output::folder(&folder, true)?;
        crate::design::report::write_design(&mut output, &prepared, &outcome)?;
        let settings = crate::export::ExportSettings {
            axle_diameter: 8.0,
            kerf: 0.0,
            tolerance: 0.02,
            thickness: 10.0,
            label: format!("{} wheel", job.name),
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
        output.add("thumb.svg", thumbnail(&outcome.shape));
        let s = &outcome.summary;
        let (r_min_mm, r_max_mm) = radii(&outcome.shape);
        let mass_kg = crate::plate::properties::<f64>(
            &outcome.shape,
            &prepared.design.problem.plate,
            &crate::plate::PlateQuadrature::default(),
        )
        .mass;
        let result = RowResult {
            line: job.row.line,
            name: job.name.clone(),
            status: "designed".into(),
            converged: s.converged,
            rms_mm: 1000.0 * s.rms_error,
            iterations: s.iterations,
            seconds: clock.elapsed().as_secs_f64(),
            mass_kg,
            r_min_mm,
            r_max_mm,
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
            stances: job.stances.clone(),
            error: String::new(),
        };
        output.add("row.json", crate::io::to_json_pretty(&result)?);
        output.add("inputs.hash", job.hash.clone());
        output.publish()?;
        Ok(result)
    })();
    attempt.unwrap_or_else(|e| failed(&e, clock.elapsed().as_secs_f64()))
}

/// Smallest and largest R of a shape, mm.
fn radii(shape: &crate::shape::AnyShape) -> (f64, f64) {
    crate::report::write::radius_mm(shape)
        .into_iter()
        .fold((f64::INFINITY, 0.0), |(a, b), (_, r)| (a.min(r), b.max(r)))
}

/// `<K>/<N>`: run every N-th row starting at K (0 ≤ K < N).
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let bad = || {
        field_error(
            "shard",
            format!("expected K/N with 0 ≤ K < N (e.g. 0/16), got '{text}'"),
        )
    };
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k >= n || n > MAX_ROWS {
        return Err(bad());
    }
    Ok((k, n))
}

/// index.html: one table row per result, with its drawing and report link.
/// `link` maps a result to the folder (relative to the page) holding it.
pub fn index_html(
    title: &str,
    results: &[RowResult],
    link: &dyn Fn(&RowResult) -> String,
) -> String {
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;")
    };
    let mut html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title>\n<style>body{{font-family:sans-serif;margin:1em}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 8px;text-align:left;vertical-align:middle}}.failed{{background:#fdd}}</style></head><body>\n<h1>{0}</h1>\n<p>{1} rows: {2} designed, {3} unchanged, {4} failed.</p>\n<table><tr><th>row</th><th>wheel</th><th>name</th><th>status</th><th>RMS (mm)</th><th>iterations</th><th>mass (kg)</th><th>R (mm)</th><th>constraints</th><th>stances</th></tr>\n",
        esc(title),
        results.len(),
        results.iter().filter(|r| r.status == "designed").count(),
        results.iter().filter(|r| r.status == "unchanged").count(),
        results.iter().filter(|r| r.status == "failed").count(),
    );
    for r in results {
        let folder = link(r);
        if r.status == "failed" {
            let _ = writeln!(
                html,
                "<tr class=\"failed\"><td>{}</td><td></td><td>{}</td><td>failed</td><td colspan=\"6\">{}</td></tr>",
                r.line,
                esc(&r.name),
                esc(&r.error)
            );
        } else {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td><a href=\"{f}/report.html\"><img src=\"{f}/thumb.svg\" width=\"80\" height=\"80\" alt=\"{n}\"></a></td><td><a href=\"{f}/report.html\">{n}</a></td><td>{}</td><td>{:.3}</td><td>{}</td><td>{:.3}</td><td>{:.1}–{:.1}</td><td>{}</td><td>{}</td></tr>",
                r.line,
                r.status,
                r.rms_mm,
                r.iterations,
                r.mass_kg,
                r.r_min_mm,
                r.r_max_mm,
                esc(&r.constraints),
                esc(&r.stances),
                f = esc(&folder),
                n = esc(&r.name)
            );
        }
    }
    html.push_str("</table>\n</body></html>\n");
    html
}

/// Read a cohort.csv written by a batch (its rows as results).
pub fn read_table(path: &Path) -> Result<Vec<RowResult>> {
    let text = crate::io::read_text(path)?;
    let origin = path.display().to_string();
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some(TABLE_HEADER) {
        return Err(Error::input(
            &origin,
            "line 1",
            "expected the header of a kinshape batch cohort.csv",
        ));
    }
    let folder = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for (i, line) in lines.enumerate() {
        let cells = split_csv(line);
        let name = cells.get(1).cloned().unwrap_or_default();
        // The full record is the row's own row.json; a failed row has none.
        let stored = std::fs::read_to_string(folder.join(&name).join("row.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<RowResult>(&t).ok());
        let status = cells.get(2).cloned().unwrap_or_default();
        match stored {
            Some(mut r) if status != "failed" => {
                r.status = status;
                out.push(r);
            }
            _ => out.push(RowResult::failed(
                cells.first().and_then(|c| c.parse().ok()).ok_or_else(|| {
                    Error::input(&origin, format!("line {}", i + 2), "expected a row number")
                })?,
                name,
                cells.get(11).cloned().unwrap_or_default(),
                cells.get(12).cloned().unwrap_or_default(),
                0.0,
            )),
        }
    }
    Ok(out)
}

/// Cells of one CSV line (quotes as written by [`RowResult::csv_line`]).
fn split_csv(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(std::mem::take(&mut cell)),
            _ => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

/// cohort.csv text of `results`.
pub fn table_csv(results: &[RowResult]) -> String {
    let mut out = format!("{TABLE_HEADER}\n");
    for r in results {
        out.push_str(&r.csv_line());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_are_found_once_each_in_order() {
        let t = r#"{"a": {{x}}, "b": "{{ y }}", "c": {{x}}}"#;
        assert_eq!(placeholders(t), vec!["x".to_string(), "y".to_string()]);
    }

    #[test]
    fn table_lines_round_trip_through_the_csv_splitter() {
        let r = RowResult {
            line: 3,
            name: "p1-left".into(),
            status: "failed".into(),
            converged: false,
            rms_mm: 0.0,
            iterations: 0,
            seconds: 0.5,
            mass_kg: 0.0,
            r_min_mm: 0.0,
            r_max_mm: 0.0,
            constraints: String::new(),
            stances: "2 kept, 1 dropped (0.00–0.30 s: cut, really)".into(),
            error: "p.json: \"x\", bad".into(),
        };
        let cells = split_csv(&r.csv_line());
        assert_eq!(cells.len(), TABLE_HEADER.split(',').count());
        assert_eq!(cells[11], r.stances);
        assert_eq!(cells[12], r.error);
        assert_eq!(parse_shard("2/3").unwrap(), (2, 3));
        assert!(parse_shard("3/3").is_err() && parse_shard("x").is_err());
    }
}
