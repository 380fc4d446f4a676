//! A 1:1 SVG stencil: width, height and viewBox in millimetres, so printing
//! at 100 % gives a template to trace (as the paper's authors did).

use std::fmt::Write as _;

use super::cut::Cut;

/// Margin around the outline, mm.
const MARGIN: f64 = 15.0;
/// Length of the scale bar, mm.
pub const SCALE_BAR_MM: f64 = 50.0;

/// Text as XML character data: markup escaped, and control characters
/// (no XML 1.0 document may hold U+0000 … U+001F but tab and line breaks)
/// replaced by spaces, as the DXF writer does.
fn escape(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect::<String>()
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page: the outline's bounds and the page's size, mm.
struct Page {
    lo: [f64; 2],
    hi: [f64; 2],
    width: f64,
    height: f64,
}

impl Page {
    /// Room for the outline with its margins, and below it the scale bar,
    /// the label and every note.
    fn of(cut: &Cut, notes: &[String]) -> Page {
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
        Page {
            lo,
            hi,
            width,
            height,
        }
    }

    /// SVG's y runs down: (x, y) mm to (x − x_min + margin, y_max − y + margin).
    fn map(&self, p: [f64; 2]) -> (f64, f64) {
        (p[0] - self.lo[0] + MARGIN, self.hi[1] - p[1] + MARGIN)
    }

    /// Path data through `points` on the page ("Mx,y Lx,y … ").
    fn path(&self, points: &[[f64; 2]]) -> String {
        let mut path = String::new();
        for (i, p) in points.iter().enumerate() {
            let (x, y) = self.map(*p);
            let _ = write!(path, "{}{x:.4},{y:.4} ", if i == 0 { "M" } else { "L" });
        }
        path
    }

    /// Where the scale bar stands, below the outline.
    fn bar_y(&self) -> f64 {
        self.hi[1] - self.lo[1] + 2.0 * MARGIN
    }
}

/// The stencil, with `notes` (key parameters) printed under the label.
pub fn stencil(cut: &Cut, label: &str, notes: &[String]) -> String {
    let page = Page::of(cut, notes);
    let (width, height) = (page.width, page.height);
    let mut svg = String::new();
    let _ = writeln!(svg, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.3}mm" height="{height:.3}mm" viewBox="0 0 {width:.3} {height:.3}">"#
    );
    let _ = writeln!(svg, r#"<title>{}</title>"#, escape(label));
    let path = page.path(&cut.cut_points) + "Z";
    let _ = writeln!(
        svg,
        r##"<path id="outline" d="{path}" fill="none" stroke="#000" stroke-width="0.25"/>"##
    );
    axle_and_centre(&mut svg, &page, cut);
    let arrow = page.path(&cut.arrow.shaft) + &page.path(&cut.arrow.head);
    let _ = writeln!(
        svg,
        r##"<path id="travel" d="{}" fill="none" stroke="#00f" stroke-width="0.35"><title>direction of travel</title></path>"##,
        arrow.trim_end()
    );
    let (tx, ty) = page.map(cut.arrow.shaft[cut.arrow.shaft.len() / 2]);
    let _ = writeln!(
        svg,
        r##"<text x="{tx:.3}" y="{ty:.3}" fill="#00f" font-family="sans-serif" font-size="2.5" text-anchor="middle" dy="-1">travel</text>"##
    );
    scale_bar(&mut svg, page.bar_y());
    let mut y = page.bar_y() + 9.0;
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

/// The axle hole (when there is one) and the centre cross.
fn axle_and_centre(svg: &mut String, page: &Page, cut: &Cut) {
    let (cx, cy) = page.map([0.0, 0.0]);
    let arm = (0.5 * cut.min_radius).clamp(1.0, 5.0);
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
}

/// The 50 mm scale bar at height `bar_y` and its caption.
fn scale_bar(svg: &mut String, bar_y: f64) {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_become_spaces_and_markup_is_escaped() {
        assert_eq!(escape("a\u{0}b\u{7}c\nd"), "a b c d");
        assert_eq!(escape("<x & \"y\">"), "&lt;x &amp; &quot;y&quot;&gt;");
    }
}
