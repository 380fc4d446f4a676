//! A 1:1 SVG stencil: width, height and viewBox in millimetres, so printing
//! at 100 % gives a template to trace (as the paper's authors did).

use std::fmt::Write as _;

use super::Cut;

/// Margin around the outline, mm.
const MARGIN: f64 = 15.0;
/// Length of the scale bar, mm.
pub const SCALE_BAR_MM: f64 = 50.0;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The stencil, with `notes` (key parameters) printed under the label.
pub fn stencil(cut: &Cut, label: &str, notes: &[String]) -> String {
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in &cut.cut_points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let text_rows = 2 + notes.len();
    // Wide enough for the longest note (sans-serif at 3 mm: about 1.7 mm a character).
    let text_width = notes
        .iter()
        .map(|n| 1.7 * n.chars().count() as f64)
        .fold(0.0, f64::max);
    let width = (hi[0] - lo[0] + 2.0 * MARGIN)
        .max(170.0)
        .max(text_width + 2.0 * MARGIN);
    let height = hi[1] - lo[1] + 2.0 * MARGIN + 12.0 + 5.0 * text_rows as f64;
    // SVG's y runs down: map (x, y) mm to (x − x_min + margin, y_max − y + margin).
    let map = |p: [f64; 2]| (p[0] - lo[0] + MARGIN, hi[1] - p[1] + MARGIN);
    let mut path = String::new();
    for (i, p) in cut.cut_points.iter().enumerate() {
        let (x, y) = map(*p);
        let _ = write!(path, "{}{x:.4},{y:.4} ", if i == 0 { "M" } else { "L" });
    }
    path.push('Z');
    let (cx, cy) = map([0.0, 0.0]);
    let arm = (0.5 * cut.min_radius).clamp(1.0, 5.0);
    let mut svg = String::new();
    let _ = writeln!(svg, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.3}mm" height="{height:.3}mm" viewBox="0 0 {width:.3} {height:.3}">"#
    );
    let _ = writeln!(svg, r#"<title>{}</title>"#, escape(label));
    let _ = writeln!(
        svg,
        r##"<path id="outline" d="{path}" fill="none" stroke="#000" stroke-width="0.25"/>"##
    );
    if cut.hole_radius > 0.0 {
        let _ = writeln!(
            svg,
            r##"<circle id="axle" cx="{cx:.4}" cy="{cy:.4}" r="{:.4}" fill="none" stroke="#000" stroke-width="0.25"/>"##,
            cut.hole_radius
        );
    }
    let _ = writeln!(
        svg,
        r##"<path id="centre" d="M{:.4},{cy:.4} L{:.4},{cy:.4} M{cx:.4},{:.4} L{cx:.4},{:.4}" stroke="#00f" stroke-width="0.2"/>"##,
        cx - arm,
        cx + arm,
        cy - arm,
        cy + arm
    );
    let mut arrow = String::new();
    for (i, p) in cut.arrow.shaft.iter().enumerate() {
        let (x, y) = map(*p);
        let _ = write!(arrow, "{}{x:.4},{y:.4} ", if i == 0 { "M" } else { "L" });
    }
    for (i, p) in cut.arrow.head.iter().enumerate() {
        let (x, y) = map(*p);
        let _ = write!(arrow, "{}{x:.4},{y:.4} ", if i == 0 { "M" } else { "L" });
    }
    let _ = writeln!(
        svg,
        r##"<path id="travel" d="{}" fill="none" stroke="#00f" stroke-width="0.35"><title>direction of travel</title></path>"##,
        arrow.trim_end()
    );
    let (tx, ty) = map(cut.arrow.shaft[cut.arrow.shaft.len() / 2]);
    let _ = writeln!(
        svg,
        r##"<text x="{tx:.3}" y="{ty:.3}" fill="#00f" font-family="sans-serif" font-size="2.5" text-anchor="middle" dy="-1">travel</text>"##
    );
    let bar_y = hi[1] - lo[1] + 2.0 * MARGIN;
    let _ = writeln!(
        svg,
        r##"<path id="scale" d="M{MARGIN},{bar_y:.3} L{:.3},{bar_y:.3} M{MARGIN},{:.3} L{MARGIN},{:.3} M{:.3},{:.3} L{:.3},{:.3}" stroke="#000" stroke-width="0.3"/>"##,
        MARGIN + SCALE_BAR_MM,
        bar_y - 2.0,
        bar_y + 2.0,
        MARGIN + SCALE_BAR_MM,
        bar_y - 2.0,
        MARGIN + SCALE_BAR_MM,
        bar_y + 2.0
    );
    let _ = writeln!(
        svg,
        r#"<text x="{:.3}" y="{:.3}" font-family="sans-serif" font-size="3">50 mm (print at 100 %)</text>"#,
        MARGIN + SCALE_BAR_MM + 3.0,
        bar_y + 1.0
    );
    let mut y = bar_y + 9.0;
    let _ = writeln!(
        svg,
        r#"<text x="{MARGIN}" y="{y:.3}" font-family="sans-serif" font-size="4">{}</text>"#,
        escape(label)
    );
    for note in notes {
        y += 5.0;
        let _ = writeln!(
            svg,
            r#"<text x="{MARGIN}" y="{y:.3}" font-family="sans-serif" font-size="3">{}</text>"#,
            escape(note)
        );
    }
    svg.push_str("</svg>\n");
    svg
}
