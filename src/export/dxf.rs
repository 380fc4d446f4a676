//! DXF (R2000, millimetres, metric): the outline (hub included) as one
//! closed LWPOLYLINE and the axle hole as a CIRCLE on layer CUT; the centre
//! mark, the travel arrow and the label on MARK.
//!
//! The `dxf` crate writes its symbol tables without handles of their own
//! (ezdxf's `audit()` then fixes seven "invalid table head handle"s), so
//! the saved text is mended here: each TABLE head gets a fresh handle above
//! every handle in the file and owner 0, and $HANDSEED moves past them.

use dxf::entities::{Circle, Entity, EntityType, Line, LwPolyline, Text};
use dxf::enums::{AcadVersion, DrawingUnits, Units};
use dxf::tables::Layer;
use dxf::{Color, Drawing, LwPolylineVertex, Point};

use super::cut::Cut;
use crate::error::{Error, Result};

fn on(layer: &str, specific: EntityType) -> Entity {
    let mut e = Entity::new(specific);
    e.common.layer = layer.to_string();
    e
}

/// The drawing for a cut.
pub fn drawing(cut: &Cut, label: &str) -> Drawing {
    let mut d = Drawing::new();
    // A new drawing is R12, which silently drops LWPOLYLINE on save.
    d.header.version = AcadVersion::R2000;
    d.header.default_drawing_units = Units::Millimeters;
    // $MEASUREMENT: metric, beside $INSUNITS mm (its default is imperial).
    d.header.drawing_units = DrawingUnits::Metric;
    d.add_layer(Layer {
        name: "CUT".into(),
        color: Color::from_index(1),
        ..Default::default()
    });
    d.add_layer(Layer {
        name: "MARK".into(),
        color: Color::from_index(5),
        ..Default::default()
    });
    d.add_entity(on("CUT", polyline(&cut.cut_points, true)));
    if cut.hole_radius > 0.0 {
        d.add_entity(on(
            "CUT",
            EntityType::Circle(Circle {
                center: Point::new(0.0, 0.0, 0.0),
                radius: cut.hole_radius,
                ..Default::default()
            }),
        ));
    }
    let arm = (0.5 * cut.min_radius).clamp(1.0, 5.0);
    for (a, b) in [((-arm, 0.0), (arm, 0.0)), ((0.0, -arm), (0.0, arm))] {
        d.add_entity(on(
            "MARK",
            EntityType::Line(Line::new(
                Point::new(a.0, a.1, 0.0),
                Point::new(b.0, b.1, 0.0),
            )),
        ));
    }
    d.add_entity(on("MARK", polyline(&cut.arrow.shaft, false)));
    d.add_entity(on("MARK", polyline(&cut.arrow.head, false)));
    let mid = cut.arrow.shaft[cut.arrow.shaft.len() / 2];
    d.add_entity(on("MARK", text([mid[0], mid[1]], 2.5, "TRAVEL")));
    let label = printable(label);
    if !label.is_empty() {
        // Half way out from the axle, under the arrow's middle.
        let at = [0.55 * mid[0], 0.55 * mid[1]];
        d.add_entity(on("MARK", text(at, 3.0, &label)));
    }
    d
}

fn polyline(points: &[[f64; 2]], closed: bool) -> EntityType {
    let vertices = points
        .iter()
        .map(|p| LwPolylineVertex {
            x: p[0],
            y: p[1],
            ..Default::default()
        })
        .collect();
    let mut poly = LwPolyline {
        vertices,
        ..Default::default()
    };
    poly.set_is_closed(closed);
    EntityType::LwPolyline(poly)
}

fn text(at: [f64; 2], height: f64, value: &str) -> EntityType {
    EntityType::Text(Text {
        location: Point::new(at[0], at[1], 0.0),
        text_height: height,
        value: value.to_string(),
        ..Default::default()
    })
}

/// A label on one line: a DXF value cannot hold a line break or other
/// control characters.
fn printable(label: &str) -> String {
    label
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect::<String>()
        .trim()
        .to_string()
}

/// The DXF file's bytes.
pub fn dxf_bytes(cut: &Cut, label: &str) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    drawing(cut, label)
        .save(&mut bytes)
        .map_err(|e| Error::Numerical(format!("could not write DXF: {e}")))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| Error::Numerical(format!("the DXF writer wrote non-UTF-8 text: {e}")))?;
    Ok(with_table_handles(&text).into_bytes())
}

/// The DXF text with a handle (and owner 0) in every TABLE head, numbered
/// above every handle already in the file, and $HANDSEED after them.
pub fn with_table_handles(text: &str) -> String {
    let lines: Vec<&str> = text.split('\n').map(|l| l.trim_end_matches('\r')).collect();
    let mut pairs: Vec<(String, String)> = lines
        .chunks_exact(2)
        .map(|c| (c[0].to_string(), c[1].to_string()))
        .collect();
    // Every handle in use (code 5, and 105 in DIMSTYLE), $HANDSEED's own value included.
    let handle = |(code, value): &(String, String)| match code.trim() {
        "5" | "105" => u64::from_str_radix(value.trim(), 16).ok(),
        _ => None,
    };
    let mut next = pairs.iter().filter_map(handle).max().unwrap_or(0) + 1;
    let mut out: Vec<(String, String)> = Vec::with_capacity(pairs.len() + 32);
    let mut iter = pairs.drain(..).peekable();
    while let Some(pair) = iter.next() {
        let head = pair.0.trim() == "0" && pair.1 == "TABLE";
        out.push(pair);
        if head {
            if let Some(name) = iter.next() {
                out.push(name);
            }
            out.push(("  5".into(), format!("{next:X}")));
            out.push(("330".into(), "0".into()));
            next += 1;
        }
    }
    if let Some(i) = out
        .iter()
        .position(|(c, v)| c.trim() == "9" && v == "$HANDSEED")
    {
        if let Some(seed) = out.get_mut(i + 1) {
            seed.1 = format!("{next:X}");
        }
    }
    let mut text = String::with_capacity(out.len() * 12);
    for (code, value) in out {
        text.push_str(&code);
        text.push_str("\r\n");
        text.push_str(&value);
        text.push_str("\r\n");
    }
    text
}
