//! `report.html`: one self-contained page (no network) with the shape drawn
//! to scale, the plots inline, a summary table with units, and an animation
//! of the wheel rolling (or turning against the platform) driven by the
//! computed trajectory, with play/pause and a time slider.
//!
//! Opened as `report.html#selftest` the page plays itself for a moment and
//! writes what it saw into `#selftest` (frames advanced, script errors), which
//! the headless-browser check in `tests/browser/` reads.

use std::fmt::Write as _;

use super::swept::{swept, swept_bands};
use crate::load::Load;
use crate::shape::{AnyShape, Shape};
use crate::trajectory::TrajectoryRow;

/// Which rig the animation draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scene {
    /// The shape rolling on the ground under its axle.
    Ground,
    /// The shape under a platform it drives (the paper's rig).
    Platform,
}

/// Everything the page shows.
pub struct Page<'a> {
    /// The page title.
    pub title: &'a str,
    /// The shape drawn.
    pub shape: &'a AnyShape,
    /// The run animated and plotted.
    pub rows: &'a [TrajectoryRow],
    /// Which rig is drawn.
    pub scene: Scene,
    /// +1 if the rows' x is the raw travel, −1 if flipped (see `Summary::travel_direction`).
    pub travel_direction: f64,
    /// The vertical load on the axle, drawn as an arrow on the animation.
    pub load: Option<&'a Load>,
    /// What a maker needs first (quantity, value with unit); when given,
    /// `table` is folded below it as detail.
    pub making: Vec<(String, String)>,
    /// (quantity, value with unit).
    pub table: Vec<(String, String)>,
    /// (caption, SVG document).
    pub plots: Vec<(String, String)>,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Numbers for the page's script, finite by construction (rows are checked upstream).
fn js_array(values: impl Iterator<Item = f64>) -> String {
    let v: Vec<String> = values
        .map(|x| {
            if x.is_finite() {
                format!("{x:.6e}")
            } else {
                "0".into()
            }
        })
        .collect();
    format!("[{}]", v.join(","))
}

fn outline_mm(shape: &AnyShape) -> (Vec<f64>, Vec<f64>) {
    let domain = Shape::<f64>::domain(shape);
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for t in domain.grid(721) {
        let r = Shape::<f64>::radius(shape, t).r * 1000.0;
        xs.push(r * t.cos());
        ys.push(r * t.sin());
    }
    if !domain.closed && domain.span() < std::f64::consts::TAU - 1e-9 {
        xs.push(0.0);
        ys.push(0.0);
    }
    (xs, ys)
}

/// The outline (mm, body frame) along each θ range the run's contact swept,
/// as polylines of interleaved x, y: drawn over the wheel so a user sees
/// which part of the cut shape the motion used.
fn swept_arcs_mm(shape: &AnyShape, rows: &[TrajectoryRow]) -> Vec<Vec<f64>> {
    let bands = swept_bands(shape, swept(rows).as_slice());
    bands
        .iter()
        .map(|b| {
            let n = 240;
            (0..=n)
                .flat_map(|i| {
                    let t = b.from + (b.to - b.from) * i as f64 / n as f64;
                    let r = Shape::<f64>::radius(shape, t).r * 1000.0;
                    [r * t.cos(), r * t.sin()]
                })
                .collect()
        })
        .collect()
}

/// The page's style: plots and the animation at the column's width.
const STYLE: &str = "<style>body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}table.making td:first-child{font-weight:bold}figure{display:block;margin:1em 0}figcaption{margin-top:0.3em}canvas{border:1px solid #ccc;background:#fff;max-width:100%}.plots svg{width:100%;height:auto}details{margin:1em 0}summary{cursor:pointer;font-weight:bold}</style></head><body>\n";

/// A (quantity, value) table of class `class`.
fn push_table(html: &mut String, class: &str, rows: &[(String, String)]) {
    let _ = writeln!(
        html,
        "<table class=\"{class}\"><tr><th>quantity</th><th>value</th></tr>"
    );
    for (k, v) in rows {
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td></tr>",
            escape(k),
            escape(v)
        );
    }
    html.push_str("</table>\n");
}

/// Most animation frames in a page: a long run is shown at an even stride
/// (the page stays a few MB; the CSV keeps every sample).
pub const MAX_FRAMES: usize = 5000;

/// The page.
pub fn report_html(page: &Page) -> String {
    // The animation's frames: every `stride`-th row, and the last.
    let stride = page.rows.len().div_ceil(MAX_FRAMES).max(1);
    let last = page
        .rows
        .last()
        .filter(|_| (page.rows.len() - 1) % stride != 0);
    let frames: Vec<&TrajectoryRow> = page.rows.iter().step_by(stride).chain(last).collect();
    let (ox, oy) = outline_mm(page.shape);
    let arcs: Vec<String> = swept_arcs_mm(page.shape, page.rows)
        .into_iter()
        .map(|a| js_array(a.into_iter()))
        .collect();
    let support: Vec<f64> = frames
        .iter()
        .map(|r| {
            crate::geometry::support_distance(&Shape::<f64>::radius(page.shape, r.theta)) * 1000.0
        })
        .collect();
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n",
        escape(page.title)
    );
    html.push_str(STYLE);
    let _ = writeln!(html, "<h1>{}</h1>", escape(page.title));
    if !page.making.is_empty() {
        html.push_str("<h2>For making</h2>\n");
        push_table(&mut html, "making", &page.making);
    }
    html.push_str(
        "<h2>Motion</h2>\n<canvas id=\"scene\" width=\"1060\" height=\"440\"></canvas><br>\n<p class=\"legend\"><span style=\"color:#d35400\">━━</span> the arc of the outline the contact swept during the run (the part the motion used); <span style=\"color:#c0392b\">↓</span> the vertical load Fv on the axle (length to scale of the run's largest); <span style=\"color:#1f77b4\">→</span> the direction of travel</p>\n",
    );
    html.push_str("<button id=\"play\">play</button> <input id=\"slider\" type=\"range\" min=\"0\" value=\"0\" style=\"width:600px\"> <span id=\"clock\">t = 0.000 s</span>\n");
    html.push_str("<pre id=\"selftest\"></pre>\n");
    if page.making.is_empty() {
        html.push_str("<h2>Summary</h2>\n");
        push_table(&mut html, "summary", &page.table);
    }
    html.push_str("<h2>Plots</h2>\n<div class=\"plots\">\n");
    for (caption, svg) in &page.plots {
        let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
        let _ = writeln!(
            html,
            "<figure>{body}<figcaption>{}</figcaption></figure>",
            escape(caption)
        );
    }
    html.push_str("</div>\n");
    if !page.making.is_empty() {
        html.push_str("<details><summary>Solver and run detail</summary>\n");
        push_table(&mut html, "summary", &page.table);
        html.push_str("</details>\n");
    }
    html.push_str("<script>\n\"use strict\";\n");
    let _ = writeln!(
        html,
        "const OX = {}, OY = {};",
        js_array(ox.into_iter()),
        js_array(oy.into_iter())
    );
    let _ = writeln!(
        html,
        "const T = {}, X = {}, PHI = {}, P = {};",
        js_array(frames.iter().map(|r| r.t)),
        js_array(frames.iter().map(|r| r.x * page.travel_direction * 1000.0)),
        js_array(frames.iter().map(|r| r.phi)),
        js_array(support.into_iter())
    );
    let fv: Vec<f64> = match page.load {
        Some(load) => frames.iter().map(|r| load.eval(r.theta, r.t)).collect(),
        None => Vec::new(),
    };
    let _ = writeln!(html, "const FV = {};", js_array(fv.into_iter()));
    let _ = writeln!(html, "const GROUND = {};", page.scene == Scene::Ground);
    let _ = writeln!(html, "const SWEPT = [{}];", arcs.join(","));
    html.push_str(ANIMATION);
    html.push_str("</script>\n</body></html>\n");
    html
}

/// The page's script: draw frame k, play/pause, slider, and the self-test.
const ANIMATION: &str = r##"
let errors = 0;
window.addEventListener("error", () => { errors += 1; });
const canvas = document.getElementById("scene"), ctx = canvas.getContext("2d");
const slider = document.getElementById("slider"), clock = document.getElementById("clock"), button = document.getElementById("play");
slider.max = String(T.length - 1);
let rmax = 1; for (let i = 0; i < OX.length; i++) rmax = Math.max(rmax, Math.hypot(OX[i], OY[i]));
const xmin = Math.min(...X), xmax = Math.max(...X);
const scale = Math.min(canvas.height * 0.8 / (2 * rmax), canvas.width * 0.9 / (2 * rmax + (GROUND ? (xmax - xmin) : 0)));
let fvmax = 0; for (const f of FV) fvmax = Math.max(fvmax, Math.abs(f));
// Which way the drawing moves on screen over the run: the axle on the
// ground (drawn against world x, see draw), the platform under the shape.
const travel = X.length > 1 ? Math.sign(X[X.length - 1] - X[0]) * (GROUND ? -1 : 1) : 0;
let frame = 0, playing = false, frames_drawn = 0;
function arrow(x0, y0, x1, y1, colour) {
  const a = Math.atan2(y1 - y0, x1 - x0), h = 10;
  ctx.strokeStyle = colour; ctx.fillStyle = colour; ctx.lineWidth = 3;
  ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke();
  ctx.beginPath(); ctx.moveTo(x1, y1);
  ctx.lineTo(x1 - h * Math.cos(a - 0.4), y1 - h * Math.sin(a - 0.4));
  ctx.lineTo(x1 - h * Math.cos(a + 0.4), y1 - h * Math.sin(a + 0.4));
  ctx.closePath(); ctx.fill(); ctx.lineWidth = 1;
}
// The load Fv on the axle: pointing down for a positive (pressing) load,
// its length the share of the run's largest |Fv|.
function loadArrow(k, ax, ay) {
  if (!(FV.length > k && fvmax > 0)) return;
  const len = 90 * Math.abs(FV[k]) / fvmax, down = FV[k] >= 0;
  if (len > 1) {
    const tip = down ? ay - 6 : ay - 6 - len, tail = down ? ay - 6 - len : ay - 6;
    arrow(ax, tail, ax, tip, "#c0392b");
  }
  ctx.fillStyle = "#c0392b"; ctx.font = "14px sans-serif";
  ctx.fillText("Fv = " + FV[k].toFixed(0) + " N", ax + 8, ay - 20 - len / 2);
}
function travelArrow(groundY) {
  if (travel === 0) return;
  const y = groundY + 36, cx = canvas.width / 2;
  arrow(cx - 60 * travel, y, cx + 60 * travel, y, "#1f77b4");
  ctx.fillStyle = "#1f77b4"; ctx.font = "14px sans-serif"; ctx.textAlign = "center";
  ctx.fillText(GROUND ? "direction of travel" : "platform travel", cx, y + 20);
  ctx.textAlign = "left";
}
function draw(k) {
  frame = k;
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const groundY = canvas.height * 0.8;
  // Raw travel: the axle moves against world x on the ground (rolling as θ decreases moves it to −x).
  const ax = GROUND ? canvas.width / 2 - (X[k] - (xmin + xmax) / 2) * scale : canvas.width / 2;
  const ay = groundY - P[k] * scale;
  ctx.strokeStyle = "#444"; ctx.beginPath(); ctx.moveTo(0, groundY); ctx.lineTo(canvas.width, groundY); ctx.stroke();
  if (!GROUND) {
    // The platform moves by +x under the turning shape.
    const px = canvas.width / 2 + X[k] * scale;
    ctx.fillStyle = "#cde"; ctx.fillRect(px - rmax * scale, groundY, 2 * rmax * scale, 12);
    ctx.fillStyle = "#567"; ctx.fillRect(px - 2, groundY, 4, 12);
  }
  const c = Math.cos(PHI[k]), s = Math.sin(PHI[k]);
  ctx.fillStyle = "#f4d9a8"; ctx.strokeStyle = "#000"; ctx.beginPath();
  for (let i = 0; i < OX.length; i++) {
    const wx = c * OX[i] - s * OY[i], wy = s * OX[i] + c * OY[i];
    const px = ax + wx * scale, py = ay - wy * scale;
    if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  }
  ctx.closePath(); ctx.fill(); ctx.stroke();
  ctx.strokeStyle = "#d35400"; ctx.lineWidth = 4;
  for (const arc of SWEPT) {
    ctx.beginPath();
    for (let i = 0; i + 1 < arc.length; i += 2) {
      const wx = c * arc[i] - s * arc[i + 1], wy = s * arc[i] + c * arc[i + 1];
      const px = ax + wx * scale, py = ay - wy * scale;
      if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
    }
    ctx.stroke();
  }
  ctx.lineWidth = 1;
  ctx.fillStyle = "#00f"; ctx.beginPath(); ctx.arc(ax, ay, 3, 0, 2 * Math.PI); ctx.fill();
  loadArrow(k, ax, ay);
  travelArrow(groundY);
  // Scale bar: the drawing is to scale.
  const bar = 50 * scale; ctx.strokeStyle = "#000"; ctx.beginPath(); ctx.moveTo(20, 20); ctx.lineTo(20 + bar, 20); ctx.moveTo(20, 15); ctx.lineTo(20, 25); ctx.moveTo(20 + bar, 15); ctx.lineTo(20 + bar, 25); ctx.stroke();
  ctx.fillStyle = "#000"; ctx.font = "12px sans-serif"; ctx.fillText("50 mm", 26 + bar, 24);
  slider.value = String(k);
  clock.textContent = "t = " + T[k].toFixed(3) + " s, x = " + (X[k]).toFixed(1) + " mm" + (FV.length > k ? ", Fv = " + FV[k].toFixed(0) + " N" : "");
  frames_drawn += 1;
}
let start = null, t0 = 0;
function tick(now) {
  if (!playing) return;
  if (start === null) { start = now; t0 = T[frame]; }
  const t = t0 + (now - start) / 1000;
  let k = frame; while (k + 1 < T.length && T[k + 1] <= t) k++;
  draw(k);
  if (k + 1 >= T.length) { playing = false; button.textContent = "play"; return; }
  requestAnimationFrame(tick);
}
button.addEventListener("click", () => {
  playing = !playing; button.textContent = playing ? "pause" : "play";
  if (playing) { if (frame + 1 >= T.length) draw(0); start = null; requestAnimationFrame(tick); }
});
slider.addEventListener("input", () => { playing = false; button.textContent = "play"; draw(Number(slider.value)); });
draw(0);
if (location.hash === "#selftest") {
  button.click();
  // Drive the play loop from timers too, on a clock of its own: headless
  // browsers may not fire requestAnimationFrame under virtual time.
  let selfNow = 0;
  const drive = setInterval(() => { selfNow += 20; tick(selfNow); }, 20);
  setTimeout(() => {
    clearInterval(drive);
    document.getElementById("selftest").textContent = "selftest frame=" + frame + " frames_drawn=" + frames_drawn + " errors=" + errors + (frame > 0 && errors === 0 ? " ok" : " FAILED");
  }, 1500);
}
"##;
