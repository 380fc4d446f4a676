//! DXF (R2000, millimetres): the outline as one closed LWPOLYLINE and the
//! axle hole as a CIRCLE on layer CUT; the centre mark and label on MARK.

use dxf::entities::{Circle, Entity, EntityType, Line, LwPolyline, Text};
use dxf::enums::{AcadVersion, Units};
use dxf::tables::Layer;
use dxf::{Color, Drawing, LwPolylineVertex, Point};

use super::Cut;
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
    let vertices = cut
        .cut_points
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
    poly.set_is_closed(true);
    d.add_entity(on("CUT", EntityType::LwPolyline(poly)));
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
    if !label.is_empty() {
        let text = Text {
            location: Point::new(cut.hole_radius + 2.0, -cut.min_radius * 0.5, 0.0),
            text_height: 3.0,
            value: label.to_string(),
            ..Default::default()
        };
        d.add_entity(on("MARK", EntityType::Text(text)));
    }
    d
}

/// The DXF file's bytes.
pub fn dxf_bytes(cut: &Cut, label: &str) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    drawing(cut, label)
        .save(&mut bytes)
        .map_err(|e| Error::Numerical(format!("could not write DXF: {e}")))?;
    Ok(bytes)
}
