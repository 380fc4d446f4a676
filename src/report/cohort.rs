//! A cohort's table and page: cohort.csv (one line per designed row, read
//! back by column name) and index.html.
//!
//! Every text cell of the CSV that a spreadsheet would read as a formula
//! (starting with `=`, `+`, `-`, `@`, a tab or a carriage return: OWASP's
//! rule for CSV injection) is written with a leading `'`, which
//! spreadsheets show as text and [`parse_table`] removes again. Numbers are
//! written as numbers, and a failed row's numbers as empty cells.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// How a row of a batch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RowStatus {
    /// Designed in this run.
    Designed,
    /// Skipped: the same inputs as the design already in its folder.
    Unchanged,
    /// Failed; the error is in the table and nothing was written.
    Failed,
}

impl RowStatus {
    /// As written in cohort.csv: `designed`, `unchanged`, `failed`.
    pub fn as_str(self) -> &'static str {
        match self {
            RowStatus::Designed => "designed",
            RowStatus::Unchanged => "unchanged",
            RowStatus::Failed => "failed",
        }
    }

    /// Read back from cohort.csv.
    pub fn parse(text: &str) -> Option<RowStatus> {
        [RowStatus::Designed, RowStatus::Unchanged, RowStatus::Failed]
            .into_iter()
            .find(|s| s.as_str() == text)
    }
}

impl std::fmt::Display for RowStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One line of cohort.csv.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RowResult {
    /// The manifest line.
    pub line: usize,
    /// Output folder name: `<id>-<side>` (or with `-step<k>`).
    pub name: String,
    /// How the row ended.
    pub status: RowStatus,
    /// Whether the design converged with its constraints met.
    pub converged: bool,
    /// RMS target error, in `rms_unit` (none when failed).
    pub rms: Option<f64>,
    /// The unit of `rms`: the target's (mm for travel, mm/s for speed, rad
    /// for an angle; "weighted" when targets of several units are mixed).
    pub rms_unit: String,
    /// Solver iterations (none when failed).
    pub iterations: Option<usize>,
    /// Wall time of the row's design, s.
    pub seconds: f64,
    /// Mass of the cut wheel, kg (none when failed).
    pub mass_kg: Option<f64>,
    /// Smallest radius of the wheel, mm (none when failed).
    pub r_min_mm: Option<f64>,
    /// Largest radius of the wheel, mm (none when failed).
    pub r_max_mm: Option<f64>,
    /// "all met" or the violated constraints.
    pub constraints: String,
    /// The stance phases found in the recording, in words.
    pub stances: String,
    /// The error of a failed row, else empty.
    pub error: String,
}

/// The columns of cohort.csv, in order.
pub const TABLE_COLUMNS: [&str; 14] = [
    "line",
    "name",
    "status",
    "converged",
    "rms",
    "rms_unit",
    "iterations",
    "seconds",
    "mass_kg",
    "r_min_mm",
    "r_max_mm",
    "constraints",
    "stances",
    "error",
];

impl RowResult {
    /// A row that failed with `error` (its stances, if found, kept).
    pub fn failed(line: usize, name: String, stances: String, error: String, seconds: f64) -> Self {
        RowResult {
            line,
            name,
            status: RowStatus::Failed,
            converged: false,
            rms: None,
            rms_unit: String::new(),
            iterations: None,
            seconds,
            mass_kg: None,
            r_min_mm: None,
            r_max_mm: None,
            constraints: String::new(),
            stances,
            error,
        }
    }

    /// Its cohort.csv cells, in [`TABLE_COLUMNS`] order.
    fn cells(&self) -> [String; 14] {
        let num =
            |v: Option<f64>, digits: usize| v.map_or(String::new(), |v| format!("{v:.digits$}"));
        [
            self.line.to_string(),
            text_cell(&self.name),
            self.status.to_string(),
            self.converged.to_string(),
            num(self.rms, 4),
            text_cell(&self.rms_unit),
            self.iterations.map_or(String::new(), |i| i.to_string()),
            format!("{:.3}", self.seconds),
            num(self.mass_kg, 4),
            num(self.r_min_mm, 2),
            num(self.r_max_mm, 2),
            text_cell(&self.constraints),
            text_cell(&self.stances),
            text_cell(&self.error),
        ]
    }

    /// Its cohort.csv line.
    pub fn csv_line(&self) -> String {
        self.cells().join(",")
    }
}

/// A text cell: quoted when it holds a comma, quote or line break (line
/// breaks become spaces), and a leading `'` when a spreadsheet would take
/// it for a formula.
pub fn text_cell(s: &str) -> String {
    let s = s.replace(['\n', '\r'], " ");
    let s = if s.starts_with(['=', '+', '-', '@', '\t', '\r']) {
        format!("'{s}")
    } else {
        s
    };
    if s.contains([',', '"']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// A text cell read back: [`text_cell`]'s `'` removed.
fn untext(s: String) -> String {
    match s.strip_prefix('\'') {
        Some(rest) if rest.starts_with(['=', '+', '-', '@', '\t', '\r']) => rest.to_string(),
        _ => s,
    }
}

/// cohort.csv text of `results`.
pub fn table_csv(results: &[RowResult]) -> String {
    let mut out = TABLE_COLUMNS.join(",");
    out.push('\n');
    for r in results {
        out.push_str(&r.csv_line());
        out.push('\n');
    }
    out
}

/// Cells of one CSV line (quotes as written by [`RowResult::csv_line`]).
pub fn split_csv(line: &str) -> Vec<String> {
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

/// The rows of a cohort.csv's text (`origin` names it in errors), each
/// cell found by its column's name in the header. Every cell is checked:
/// a number where a number belongs, a known status.
pub fn parse_table(text: &str, origin: &str) -> Result<Vec<RowResult>> {
    let mut lines = text.lines();
    let header = split_csv(lines.next().unwrap_or(""));
    let index: HashMap<&str, usize> = header
        .iter()
        .enumerate()
        .map(|(i, c)| (c.trim(), i))
        .collect();
    if let Some(missing) = TABLE_COLUMNS.iter().find(|c| !index.contains_key(*c)) {
        return Err(Error::input(
            origin,
            format!("line 1 column {missing}"),
            format!(
                "missing column: expected the header of a kinshape batch cohort.csv ({})",
                TABLE_COLUMNS.join(",")
            ),
        ));
    }
    let mut out = Vec::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let row = Cells {
            cells: split_csv(line),
            index: &index,
            at: i + 2,
            origin,
        };
        out.push(row.result()?);
    }
    Ok(out)
}

/// One line's cells, read by column name.
struct Cells<'a> {
    cells: Vec<String>,
    index: &'a HashMap<&'a str, usize>,
    at: usize,
    origin: &'a str,
}

impl Cells<'_> {
    fn text(&self, column: &str) -> String {
        let i = self.index[column];
        untext(self.cells.get(i).cloned().unwrap_or_default())
    }

    fn bad(&self, column: &str, expected: &str) -> Error {
        Error::input(
            self.origin,
            format!("line {} column {column}", self.at),
            format!(
                "expected {expected}, got '{}'",
                self.text(column).escape_debug()
            ),
        )
    }

    /// A number cell: empty is none; otherwise finite and ≥ 0.
    fn number<T: std::str::FromStr + Copy + Into<f64>>(&self, column: &str) -> Result<Option<T>> {
        let text = self.text(column);
        if text.trim().is_empty() {
            return Ok(None);
        }
        match text.trim().parse::<T>() {
            Ok(v) if v.into().is_finite() && v.into() >= 0.0 => Ok(Some(v)),
            _ => Err(self.bad(column, "a number ≥ 0 or an empty cell")),
        }
    }

    fn result(&self) -> Result<RowResult> {
        let line = self
            .number::<u32>("line")?
            .ok_or_else(|| self.bad("line", "a manifest line number"))?;
        let status = RowStatus::parse(&self.text("status"))
            .ok_or_else(|| self.bad("status", "designed, unchanged or failed"))?;
        let converged = match self.text("converged").as_str() {
            "true" => true,
            "false" => false,
            _ => return Err(self.bad("converged", "true or false")),
        };
        Ok(RowResult {
            line: line as usize,
            name: self.text("name"),
            status,
            converged,
            rms: self.number("rms")?,
            rms_unit: self.text("rms_unit"),
            iterations: self.number::<u32>("iterations")?.map(|i| i as usize),
            seconds: self.number("seconds")?.unwrap_or(0.0),
            mass_kg: self.number("mass_kg")?,
            r_min_mm: self.number("r_min_mm")?,
            r_max_mm: self.number("r_max_mm")?,
            constraints: self.text("constraints"),
            stances: self.text("stances"),
            error: self.text("error"),
        })
    }
}

/// Text safe in HTML (element content and quoted attributes).
pub fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// A link to a row's folder, relative to the page: each path segment
/// percent-encoded but `/`, so it is a relative path whatever the text
/// (never a scheme such as `javascript:`, never absolute).
pub fn relative_href(folder: &str) -> String {
    let mut out = String::new();
    for (i, part) in folder.split('/').enumerate() {
        if i > 0 {
            out.push('/');
        }
        for b in part.bytes() {
            if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.' | b'~') {
                out.push(b as char);
            } else {
                out.push_str(&format!("%{b:02X}"));
            }
        }
    }
    if out.starts_with('/') || out.is_empty() {
        out.insert_str(0, "./");
    }
    out
}

/// index.html: one table row per result, with its drawing and report link.
/// `link` maps a result to the folder (relative to the page, `/`-separated)
/// holding it.
pub fn index_html(
    title: &str,
    results: &[RowResult],
    link: &dyn Fn(&RowResult) -> String,
) -> String {
    use std::fmt::Write as _;
    let esc = escape_html;
    let count = |s: RowStatus| results.iter().filter(|r| r.status == s).count();
    let mut html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title>\n<style>body{{font-family:sans-serif;margin:1em}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 8px;text-align:left;vertical-align:middle}}.failed{{background:#fdd}}</style></head><body>\n<h1>{0}</h1>\n<p>{1} rows: {2} designed, {3} unchanged, {4} failed.</p>\n<table><tr><th>row</th><th>wheel</th><th>name</th><th>status</th><th>RMS</th><th>iterations</th><th>mass (kg)</th><th>R (mm)</th><th>constraints</th><th>stances</th></tr>\n",
        esc(title),
        results.len(),
        count(RowStatus::Designed),
        count(RowStatus::Unchanged),
        count(RowStatus::Failed),
    );
    let num = |v: Option<f64>, d: usize| v.map_or(String::new(), |v| format!("{v:.d$}"));
    for r in results {
        if r.status == RowStatus::Failed {
            let _ = writeln!(
                html,
                "<tr class=\"failed\"><td>{}</td><td></td><td>{}</td><td>failed</td><td colspan=\"6\">{}</td></tr>",
                r.line,
                esc(&r.name),
                esc(&r.error)
            );
            continue;
        }
        let f = esc(&relative_href(&link(r)));
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td><a href=\"{f}/report.html\"><img src=\"{f}/thumb.svg\" width=\"80\" height=\"80\" alt=\"{n}\"></a></td><td><a href=\"{f}/report.html\">{n}</a></td><td>{}</td><td>{} {}</td><td>{}</td><td>{}</td><td>{}–{}</td><td>{}</td><td>{}</td></tr>",
            r.line,
            r.status,
            num(r.rms, 3),
            esc(&r.rms_unit),
            r.iterations.map_or(String::new(), |i| i.to_string()),
            num(r.mass_kg, 3),
            num(r.r_min_mm, 1),
            num(r.r_max_mm, 1),
            esc(&r.constraints),
            esc(&r.stances),
            n = esc(&r.name)
        );
    }
    html.push_str("</table>\n</body></html>\n");
    html
}
