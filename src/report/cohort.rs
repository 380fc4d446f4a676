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

/// Who a row is for, from the manifest: `id` and `side`, and the optional
/// columns `body_mass_kg`, `speed_m_s` and `paretic` (yes on a hemiparetic
/// person's paretic side) that the cohort view shows.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Person {
    /// The person's id.
    pub id: String,
    /// The side: left or right.
    pub side: String,
    /// Body mass, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_mass_kg: Option<f64>,
    /// Walking speed asked for, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_m_s: Option<f64>,
    /// Whether this is the paretic side of a hemiparetic person.
    pub paretic: bool,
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
    /// Why the design's solver stopped: the code of summary.json's `stop`
    /// (empty when the row failed before a solve).
    #[serde(default)]
    pub stop: String,
    /// Why it stopped, in words: summary.json's `stop_message`.
    #[serde(default)]
    pub stop_message: String,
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
    /// Who the row is for.
    #[serde(flatten)]
    pub person: Person,
    /// When its design was made (UTC, ISO 8601; kept by a rerun that
    /// finds it unchanged), empty when failed.
    #[serde(default)]
    pub designed_at: String,
}

/// The columns of cohort.csv, in order.
pub const TABLE_COLUMNS: [&str; 22] = [
    "line",
    "name",
    "id",
    "side",
    "body_mass_kg",
    "speed_m_s",
    "paretic",
    "status",
    "converged",
    "stop",
    "stop_message",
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
    "designed_at",
];

impl RowResult {
    /// A row that failed with `error` (its stances, if found, kept).
    pub fn failed(line: usize, name: String, stances: String, error: String, seconds: f64) -> Self {
        RowResult {
            line,
            name,
            status: RowStatus::Failed,
            converged: false,
            stop: String::new(),
            stop_message: String::new(),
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
            person: Person::default(),
            designed_at: String::new(),
        }
    }

    /// Its cohort.csv cells, in [`TABLE_COLUMNS`] order.
    fn cells(&self) -> [String; 22] {
        let num =
            |v: Option<f64>, digits: usize| v.map_or(String::new(), |v| format!("{v:.digits$}"));
        let p = &self.person;
        [
            self.line.to_string(),
            text_cell(&self.name),
            text_cell(&p.id),
            text_cell(&p.side),
            p.body_mass_kg.map_or(String::new(), |v| v.to_string()),
            p.speed_m_s.map_or(String::new(), |v| v.to_string()),
            if p.paretic { "yes" } else { "no" }.to_string(),
            self.status.to_string(),
            self.converged.to_string(),
            text_cell(&self.stop),
            text_cell(&self.stop_message),
            num(self.rms, 4),
            text_cell(&self.rms_unit),
            self.iterations.map_or(String::new(), |i| i.to_string()),
            format!("{:.3}", self.seconds),
            // Every digit: the same number as the design's summary.json.
            self.mass_kg.map_or(String::new(), |v| v.to_string()),
            num(self.r_min_mm, 2),
            num(self.r_max_mm, 2),
            text_cell(&self.constraints),
            text_cell(&self.stances),
            text_cell(&self.error),
            text_cell(&self.designed_at),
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
    if let Some(missing) = TABLE_COLUMNS
        .iter()
        .find(|c| !index.contains_key(*c) && !ADDED_COLUMNS.contains(c))
    {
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

/// Columns added after the first cohort.csv files were written: a table
/// without them (from an older kinshape) still reads back, their cells empty.
const ADDED_COLUMNS: [&str; 2] = ["stop", "stop_message"];

/// One line's cells, read by column name.
struct Cells<'a> {
    cells: Vec<String>,
    index: &'a HashMap<&'a str, usize>,
    at: usize,
    origin: &'a str,
}

impl Cells<'_> {
    fn text(&self, column: &str) -> String {
        let cell = self.index.get(column).and_then(|&i| self.cells.get(i));
        untext(cell.cloned().unwrap_or_default())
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
            stop: self.text("stop"),
            stop_message: self.text("stop_message"),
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
            person: Person {
                id: self.text("id"),
                side: self.text("side"),
                body_mass_kg: self.number("body_mass_kg")?,
                speed_m_s: self.number("speed_m_s")?,
                paretic: self.text("paretic") == "yes",
            },
            designed_at: self.text("designed_at"),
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

/// A wheel's outline for the cohort view: its points (mm, axle at the
/// origin) and R (mm) at the angles of its range.
#[derive(Debug, Clone)]
pub struct Outline {
    /// The side: left or right.
    pub side: String,
    /// Whether it is a paretic side.
    pub paretic: bool,
    /// (x, y) around the outline, mm.
    pub points_mm: Vec<(f64, f64)>,
    /// The shape's range of θ, rad.
    pub range: (f64, f64),
    /// The shape, for R at any angle of its range.
    pub shape: crate::shape::AnyShape,
}

impl Outline {
    /// A shape's outline: 181 points over its range (an open shape closed through the axle).
    pub fn new(shape: &crate::shape::AnyShape, side: &str, paretic: bool) -> Outline {
        use crate::shape::Shape;
        let domain = Shape::<f64>::domain(shape);
        let points_mm = domain
            .grid(181)
            .map(|t| {
                let r = 1000.0 * Shape::<f64>::radius(shape, t).r;
                (r * t.cos(), r * t.sin())
            })
            .chain((!domain.closed).then_some((0.0, 0.0)))
            .collect();
        Outline {
            side: side.to_string(),
            paretic,
            points_mm,
            range: (domain.from, domain.to),
            shape: shape.clone(),
        }
    }
}

/// Left against right: RMS of R_a(θ) − R_b(θ) over the angles both wheels
/// cover (361 angles), mm; none when their ranges do not overlap.
pub fn asymmetry_mm(a: &Outline, b: &Outline) -> Option<f64> {
    use crate::shape::Shape;
    let (from, to) = (a.range.0.max(b.range.0), a.range.1.min(b.range.1));
    if to.partial_cmp(&from) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let n = 361;
    let sum: f64 = (0..n)
        .map(|i| {
            let t = from + (to - from) * i as f64 / (n - 1) as f64;
            let d = Shape::<f64>::radius(&a.shape, t).r - Shape::<f64>::radius(&b.shape, t).r;
            d * d
        })
        .sum();
    Some(1000.0 * (sum / n as f64).sqrt())
}

/// An SVG path through points mapped by `map`.
fn path_of(points: &[(f64, f64)], map: &dyn Fn(f64, f64) -> (f64, f64)) -> String {
    use std::fmt::Write as _;
    let mut d = String::new();
    for (i, (x, y)) in points.iter().enumerate() {
        let (u, v) = map(*x, *y);
        let _ = write!(d, "{}{u:.1},{v:.1} ", if i == 0 { "M" } else { "L" });
    }
    d.push('Z');
    d
}

/// A small drawing of one wheel (an SVG polygon in a 120 px square).
pub fn thumbnail(outline: &Outline) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"120\" height=\"120\" viewBox=\"0 0 120 120\"><path d=\"{}\" fill=\"#f4d9a8\" stroke=\"#000\"/><circle cx=\"60\" cy=\"60\" r=\"2\" fill=\"#00f\"/></svg>\n",
        overlay_paths(std::slice::from_ref(outline), 60.0, 55.0)[0].1
    )
}

/// Each outline's path, all on one scale, centred at (c, c) with the
/// largest radius `half` px.
fn overlay_paths(outlines: &[Outline], c: f64, half: f64) -> Vec<(&Outline, String)> {
    let scale = outlines
        .iter()
        .flat_map(|o| o.points_mm.iter())
        .map(|(x, y)| x.abs().max(y.abs()))
        .fold(1e-9, f64::max);
    outlines
        .iter()
        .map(|o| {
            (
                o,
                path_of(&o.points_mm, &|x, y| {
                    (c + half * x / scale, c - half * y / scale)
                }),
            )
        })
        .collect()
}

/// One person's wheels overlaid (left blue, right orange, a paretic side
/// dashed), with the asymmetry figure.
fn pair_svg(outlines: &[Outline]) -> String {
    let colour = |side: &str| if side == "left" { "#1f77b4" } else { "#ff7f0e" };
    let mut svg = String::from("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"160\" height=\"160\" viewBox=\"0 0 160 160\">");
    for (o, d) in overlay_paths(outlines, 80.0, 74.0) {
        svg.push_str(&format!(
            "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"{}><title>{}{}</title></path>",
            colour(&o.side),
            if o.paretic { " stroke-dasharray=\"4 2\"" } else { "" },
            escape_html(&o.side),
            if o.paretic { " (paretic)" } else { "" }
        ));
    }
    svg.push_str("<circle cx=\"80\" cy=\"80\" r=\"2\" fill=\"#000\"/></svg>");
    svg
}

/// The cohort plot: each wheel's R range (R max − R min, mm) against the
/// person's body mass; left ○, right □, a paretic side filled red.
pub fn cohort_svg(results: &[RowResult]) -> Option<String> {
    let points: Vec<(f64, f64, &RowResult)> = results
        .iter()
        .filter_map(|r| {
            let m = r.person.body_mass_kg?;
            Some((m, r.r_max_mm? - r.r_min_mm?, r))
        })
        .collect();
    if points.is_empty() {
        return None;
    }
    let range = |v: &dyn Fn(&(f64, f64, &RowResult)) -> f64| {
        let (lo, hi) = points
            .iter()
            .map(v)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        let pad = ((hi - lo) * 0.08).max(1e-6 + 0.05 * hi.abs());
        (lo - pad, hi + pad)
    };
    let (x0, x1) = range(&|p| p.0);
    let (y0, y1) = range(&|p| p.1);
    let (w, h, l, b) = (560.0, 320.0, 60.0, 40.0);
    let px = |x: f64| l + (w - l - 10.0) * (x - x0) / (x1 - x0);
    let py = |y: f64| h - b - (h - b - 10.0) * (y - y0) / (y1 - y0);
    let mut svg = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\"><rect x=\"{l}\" y=\"10\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999\"/>", w - l - 10.0, h - b - 10.0);
    for k in 0..=4 {
        let (x, y) = (
            x0 + (x1 - x0) * k as f64 / 4.0,
            y0 + (y1 - y0) * k as f64 / 4.0,
        );
        svg.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{x:.0}</text><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{y:.1}</text>",
            px(x), h - b + 16.0, l - 4.0, py(y) + 4.0
        ));
    }
    svg.push_str(&format!("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">body mass (kg)</text><text transform=\"translate(14 {}) rotate(-90)\" text-anchor=\"middle\">R max − R min (mm)</text>", (l + w) / 2.0, h - 6.0, (h - b) / 2.0));
    for (m, r, row) in &points {
        let (x, y) = (px(*m), py(*r));
        let fill = if row.person.paretic {
            "#d62728"
        } else {
            "none"
        };
        let title = format!(
            "<title>{} ({} kg, {:.1} mm)</title>",
            escape_html(&row.name),
            m,
            r
        );
        if row.person.side == "right" {
            svg.push_str(&format!("<rect class=\"right\" x=\"{:.1}\" y=\"{:.1}\" width=\"8\" height=\"8\" fill=\"{fill}\" stroke=\"#000\">{title}</rect>", x - 4.0, y - 4.0));
        } else {
            svg.push_str(&format!("<circle class=\"left\" cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"4.5\" fill=\"{fill}\" stroke=\"#000\">{title}</circle>"));
        }
    }
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"26\">○ left  □ right  filled red: paretic side</text></svg>\n",
        l + 8.0
    ));
    Some(svg)
}

/// The script that sorts a table by the column whose header is clicked
/// (numbers as numbers, by each cell's data-v when it has one).
const SORT_SCRIPT: &str = "document.querySelectorAll('table.sortable th').forEach((th,i)=>th.addEventListener('click',()=>{const b=th.closest('table').tBodies[0];const asc=th.dataset.dir!=='asc';th.dataset.dir=asc?'asc':'desc';const v=r=>{const c=r.cells[i];const s=c.dataset.v!==undefined?c.dataset.v:c.textContent;const n=parseFloat(s);return isNaN(n)?s:n;};[...b.rows].sort((p,q)=>{const x=v(p),y=v(q);const d=(typeof x==='number'&&typeof y==='number')?x-y:String(x).localeCompare(String(y));return asc?d:-d;}).forEach(r=>b.appendChild(r));}));";

/// The page's table header cells.
const INDEX_COLUMNS: [&str; 17] = [
    "row",
    "wheel",
    "name",
    "id",
    "side",
    "body mass (kg)",
    "speed (m/s)",
    "paretic",
    "status",
    "RMS",
    "iterations",
    "mass (kg)",
    "R min (mm)",
    "R max (mm)",
    "constraints",
    "designed at",
    "stances or error",
];

/// One table row of index.html.
fn index_row(r: &RowResult, folder: &str) -> String {
    let esc = escape_html;
    let num = |v: Option<f64>, d: usize| match v {
        Some(v) => format!("<td data-v=\"{v}\">{v:.d$}</td>"),
        None => "<td data-v=\"\"></td>".to_string(),
    };
    let failed = r.status == RowStatus::Failed;
    let f = esc(&relative_href(folder));
    let n = esc(&r.name);
    let wheel = if failed {
        "<td></td>".to_string()
    } else {
        format!("<td><a href=\"{f}/report.html\"><img src=\"{f}/thumb.svg\" width=\"80\" height=\"80\" alt=\"{n}\"></a></td>")
    };
    let name = if failed {
        format!("<td>{n}</td>")
    } else {
        format!("<td><a href=\"{f}/report.html\">{n}</a></td>")
    };
    let p = &r.person;
    format!(
        "<tr{}><td>{}</td>{wheel}{name}<td>{}</td><td>{}</td>{}{}<td>{}</td><td>{}</td>{}<td data-v=\"{}\">{}</td>{}{}{}<td>{}</td><td>{}</td><td>{}</td></tr>\n",
        if failed { " class=\"failed\"" } else { "" },
        r.line,
        esc(&p.id),
        esc(&p.side),
        num(p.body_mass_kg, 1),
        num(p.speed_m_s, 3),
        if p.paretic { "yes" } else { "" },
        r.status,
        match r.rms {
            Some(v) => format!("<td data-v=\"{v}\">{v:.3} {}</td>", esc(&r.rms_unit)),
            None => "<td data-v=\"\"></td>".into(),
        },
        r.iterations.map_or(String::new(), |i| i.to_string()),
        r.iterations.map_or(String::new(), |i| i.to_string()),
        num(r.mass_kg, 3),
        num(r.r_min_mm, 1),
        num(r.r_max_mm, 1),
        esc(&r.constraints),
        esc(&r.designed_at),
        esc(if failed { &r.error } else { &r.stances }),
    )
}

/// index.html: a sortable table with one row per result (its drawing, the
/// person's body mass, side and speed, and the design's numbers), then each
/// person's left and right wheels overlaid with their asymmetry, then the
/// cohort plot. `link` maps a result to the folder (relative to the page,
/// `/`-separated) holding it; `pairs` are each person's outlines.
pub fn index_html(
    title: &str,
    results: &[RowResult],
    link: &dyn Fn(&RowResult) -> String,
    pairs: &[(String, Vec<Outline>)],
) -> String {
    let esc = escape_html;
    let count = |s: RowStatus| results.iter().filter(|r| r.status == s).count();
    let mut html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title>\n<style>body{{font-family:sans-serif;margin:1em}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 8px;text-align:left;vertical-align:middle}}th{{cursor:pointer;background:#eee}}.failed{{background:#fdd}}.pairs{{display:flex;flex-wrap:wrap;gap:12px}}figure{{margin:0;text-align:center}}</style></head><body>\n<h1>{0}</h1>\n<p>{1} rows: {2} designed, {3} unchanged, {4} failed. Click a column's header to sort by it.</p>\n<table class=\"sortable\" id=\"rows\"><thead><tr>{5}</tr></thead><tbody>\n",
        esc(title),
        results.len(),
        count(RowStatus::Designed),
        count(RowStatus::Unchanged),
        count(RowStatus::Failed),
        INDEX_COLUMNS.iter().map(|c| format!("<th>{}</th>", esc(c))).collect::<String>(),
    );
    for r in results {
        html.push_str(&index_row(r, &link(r)));
    }
    html.push_str("</tbody></table>\n");
    if !pairs.is_empty() {
        html.push_str("<h2>Left against right</h2>\n<p>Each person's wheels on one scale (left blue, right orange, a paretic side dashed); the figure is the RMS difference of R over the angles both cover.</p>\n<div class=\"pairs\" id=\"pairs\">\n");
        for (id, outlines) in pairs {
            let figure = match outlines.as_slice() {
                [a, b] => asymmetry_mm(a, b).map_or("ranges do not overlap".to_string(), |d| {
                    format!("asymmetry {d:.2} mm RMS")
                }),
                _ => String::new(),
            };
            html.push_str(&format!(
                "<figure>{}<figcaption>{}: {}</figcaption></figure>\n",
                pair_svg(outlines),
                esc(id),
                esc(&figure)
            ));
        }
        html.push_str("</div>\n");
    }
    if let Some(svg) = cohort_svg(results) {
        html.push_str("<h2>The cohort</h2>\n<figure id=\"cohort-plot\">");
        html.push_str(&svg);
        html.push_str("<figcaption>R range of each wheel against body mass (also cohort.svg)</figcaption></figure>\n");
    }
    html.push_str(&format!("<script>{SORT_SCRIPT}</script>\n</body></html>\n"));
    html
}

/// The current time, UTC, as ISO 8601 to the second (`2026-12-17T14:03:30Z`).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    iso_utc(secs)
}

/// Seconds since 1970-01-01T00:00:00Z as ISO 8601 UTC.
fn iso_utc(secs: u64) -> String {
    let (days, rest) = ((secs / 86_400) as i64, secs % 86_400);
    // Days since 1970-01-01 to a civil date (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(r: &str) -> crate::shape::AnyShape {
        let spec: crate::shape::ShapeSpec = serde_json::from_str(&format!(
            r#"{{"formula": "{r}", "from": 0, "to": 6.283185307179586}}"#
        ))
        .unwrap();
        crate::shape::build_shape(&spec, std::path::Path::new(".")).unwrap()
    }

    #[test]
    fn asymmetry_is_the_rms_radius_difference_over_the_common_range() {
        let (a, b) = (circle("0.05"), circle("0.05 + 0.01*sin(theta)"));
        let left = Outline::new(&a, "left", false);
        assert!(asymmetry_mm(&left, &left).unwrap().abs() < 1e-12);
        // RMS of 10 sin θ over a full turn (361 angles, both ends): 10/√2 mm.
        let d = asymmetry_mm(&left, &Outline::new(&b, "right", true)).unwrap();
        assert!((d - 10.0 / 2f64.sqrt()).abs() < 0.03, "{d}");
    }

    #[test]
    fn links_stay_relative_and_escaped() {
        assert_eq!(relative_href("../s1/p-1"), "../s1/p-1");
        assert_eq!(
            relative_href("javascript:alert(1)"),
            "javascript%3Aalert%281%29"
        );
        assert_eq!(relative_href("/etc"), ".//etc");
        assert_eq!(escape_html("<a href='x'>"), "&lt;a href=&#39;x&#39;&gt;");
    }

    #[test]
    fn the_civil_date_is_iso_8601() {
        assert_eq!(iso_utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(iso_utc(951_825_600), "2000-02-29T12:00:00Z");
        assert_eq!(iso_utc(1_798_761_599), "2026-12-31T23:59:59Z");
        let now = utc_now();
        assert_eq!(now.len(), 20, "{now}");
        assert!(
            now.starts_with("20") && now.ends_with('Z') && &now[10..11] == "T",
            "{now}"
        );
    }

    #[test]
    fn a_table_from_before_the_stop_columns_still_reads_back() {
        let r = RowResult {
            stop: "target_reached".into(),
            stop_message: "target reached, RMS 0.4 mm".into(),
            ..RowResult::failed(2, "p1-left".into(), String::new(), String::new(), 0.5)
        };
        let text = table_csv(std::slice::from_ref(&r));
        let back = parse_table(&text, "cohort.csv").unwrap();
        assert_eq!(back, vec![r.clone()]);
        // The same table as an older kinshape wrote it: no stop columns.
        let keep: Vec<usize> = (0..TABLE_COLUMNS.len())
            .filter(|&i| !ADDED_COLUMNS.contains(&TABLE_COLUMNS[i]))
            .collect();
        let old: Vec<String> = text
            .lines()
            .map(|l| {
                let cells = split_csv(l);
                keep.iter()
                    .map(|&i| cells[i].clone())
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect();
        let back = parse_table(&old.join("\n"), "cohort.csv").unwrap();
        assert_eq!(back[0].stop, "");
        assert_eq!(back[0].stop_message, "");
        assert_eq!(back[0].name, "p1-left");
        // Any other column missing is still refused.
        let no_rms = text.replacen(",rms,", ",rmz,", 1);
        assert!(parse_table(&no_rms, "cohort.csv").is_err());
    }
}
