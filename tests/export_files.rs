//! Export: DXF read back with the DXF crate, SVG parsed as XML, STL checked
//! for watertightness and volume, and bad input refused.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Command;

use kinshape::export::outline::{chord_deviation, polygon_area};
use kinshape::export::{cut, stl, ExportSettings};
use kinshape::shape::{shape_file_json, AnyShape, Shape};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kinshape-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn settings(kerf: f64) -> ExportSettings {
    ExportSettings {
        axle_diameter: 8.0,
        kerf,
        tolerance: 0.02,
        thickness: 10.0,
        label: "test".into(),
    }
}

fn shapes() -> Vec<(&'static str, AnyShape)> {
    vec![
        ("KS1 (step)", ks1()),
        ("KS2 (closed)", ks2()),
        ("tip sector", formula("0.05*exp(0.3*theta)", 4.3, 5.2)),
    ]
}

fn on_curve(shape: &AnyShape, p: [f64; 2]) -> f64 {
    let theta = p[1].atan2(p[0]);
    let domain = Shape::<f64>::domain(shape);
    // The angle on the shape's range, modulo a turn.
    let mut t = theta;
    while t < domain.from - 1e-9 {
        t += TAU;
    }
    while t > domain.to + 1e-9 {
        t -= TAU;
    }
    (p[0].hypot(p[1]) - Shape::<f64>::radius(shape, t).r * 1000.0).abs()
}

#[test]
fn dxf_reads_back_in_mm_closed_with_the_true_area_and_curve() {
    let dir = scratch("dxf");
    for (name, shape) in shapes() {
        let c = cut(&shape, &settings(0.0)).unwrap();
        let path = dir.join("w.dxf");
        std::fs::write(&path, kinshape::export::dxf::dxf_bytes(&c, name).unwrap()).unwrap();
        let drawing = dxf::Drawing::load_file(&path).unwrap();
        assert_eq!(
            drawing.header.default_drawing_units,
            dxf::enums::Units::Millimeters,
            "{name}"
        );
        let polys: Vec<_> = drawing
            .entities()
            .filter_map(|e| match &e.specific {
                dxf::entities::EntityType::LwPolyline(p) if e.common.layer == "CUT" => {
                    Some(p.clone())
                }
                _ => None,
            })
            .collect();
        assert_eq!(polys.len(), 1, "{name}: one outline");
        let poly = &polys[0];
        assert!(poly.is_closed(), "{name}");
        let pts: Vec<[f64; 2]> = poly.vertices.iter().map(|v| [v.x, v.y]).collect();
        let area = polygon_area(&pts);
        let true_area = kinshape::plate::area(&shape) * 1e6;
        assert!(
            (area / true_area - 1.0).abs() < 1e-3,
            "{name}: area {area} mm² vs {true_area} mm²"
        );
        for p in pts.iter().filter(|p| p[0].hypot(p[1]) > 1e-9) {
            assert!(
                on_curve(&shape, *p) <= 0.02 + 1e-9
                    || (p[1].atan2(p[0]) - Shape::<f64>::domain(&shape).from).abs() < 1e-9,
                "{name}: vertex off the curve"
            );
        }
        let angles: Vec<f64> = c.outline.angles.iter().flatten().copied().collect();
        for w in angles.windows(2) {
            assert!(
                chord_deviation(&shape, w[0], w[1]) <= 0.02 * 1.0001,
                "{name}: chord deviation"
            );
            let fine = (1..64)
                .map(|k| {
                    kinshape::export::outline::segment_distance(
                        kinshape::export::outline::curve_point(
                            &shape,
                            w[0] + (w[1] - w[0]) * k as f64 / 64.0,
                        ),
                        kinshape::export::outline::curve_point(&shape, w[0]),
                        kinshape::export::outline::curve_point(&shape, w[1]),
                    )
                })
                .fold(0.0, f64::max);
            assert!(
                fine <= 0.021,
                "{name}: chord deviation on a fine check {fine}"
            );
        }
        let circles = drawing
            .entities()
            .filter(|e| {
                matches!(e.specific, dxf::entities::EntityType::Circle(_))
                    && e.common.layer == "CUT"
            })
            .count();
        assert_eq!(circles, 1, "{name}: the axle hole");
        assert!(
            drawing.entities().any(|e| e.common.layer == "MARK"),
            "{name}: centre mark"
        );
    }
}

#[test]
fn svg_is_xml_in_mm_and_matches_the_samples() {
    for (name, shape) in shapes() {
        let c = cut(&shape, &settings(0.0)).unwrap();
        let svg = kinshape::export::svg::stencil(&c, name, &["notes & <things>".into()]);
        let doc = roxmltree::Document::parse(&svg).expect("well-formed XML");
        let root = doc.root_element();
        assert!(
            root.attribute("width").unwrap().ends_with("mm")
                && root.attribute("height").unwrap().ends_with("mm")
        );
        let view: Vec<f64> = root
            .attribute("viewBox")
            .unwrap()
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(
            (view[2]
                - root
                    .attribute("width")
                    .unwrap()
                    .trim_end_matches("mm")
                    .parse::<f64>()
                    .unwrap())
            .abs()
                < 1e-9,
            "1 user unit = 1 mm"
        );
        let path = doc
            .descendants()
            .find(|n| n.attribute("id") == Some("outline"))
            .unwrap()
            .attribute("d")
            .unwrap();
        let pts: Vec<[f64; 2]> = path
            .split_whitespace()
            .filter(|t| *t != "Z")
            .map(|t| {
                let xy: Vec<f64> = t
                    .trim_start_matches(['M', 'L'])
                    .split(',')
                    .map(|v| v.parse().unwrap())
                    .collect();
                [xy[0], xy[1]]
            })
            .collect();
        assert_eq!(pts.len(), c.cut_points.len());
        // Undo the page mapping with the first point, then every point matches the cut outline.
        let (dx, dy) = (
            pts[0][0] - c.cut_points[0][0],
            pts[0][1] + c.cut_points[0][1],
        );
        for (p, q) in pts.iter().zip(&c.cut_points) {
            assert!(
                (p[0] - dx - q[0]).abs() < 1e-3 && (dy - p[1] - q[1]).abs() < 1e-3,
                "{name}: SVG point off"
            );
        }
        assert!(
            doc.descendants()
                .any(|n| n.attribute("id") == Some("scale")),
            "50 mm scale bar"
        );
    }
}

#[test]
fn stl_is_watertight_with_the_right_volume() {
    for (name, shape) in shapes() {
        for kerf in [0.0, 0.2] {
            let c = cut(&shape, &settings(kerf)).unwrap();
            let tris = stl::solid(&c, 10.0);
            let key = |p: [f64; 3]| {
                (
                    (p[0] as f32).to_bits(),
                    (p[1] as f32).to_bits(),
                    (p[2] as f32).to_bits(),
                )
            };
            let mut edges = std::collections::HashMap::new();
            for t in &tris {
                for e in 0..3 {
                    let (a, b) = (key(t[e]), key(t[(e + 1) % 3]));
                    *edges.entry((a, b)).or_insert(0) += 1;
                }
            }
            for ((a, b), n) in &edges {
                assert_eq!(*n, 1, "{name}: a directed edge used twice");
                assert_eq!(
                    edges.get(&(*b, *a)),
                    Some(&1),
                    "{name}: edge without its twin: not watertight"
                );
            }
            let volume: f64 = tris
                .iter()
                .map(|t| {
                    let [a, b, c3] = *t;
                    (a[0] * (b[1] * c3[2] - b[2] * c3[1]) - a[1] * (b[0] * c3[2] - b[2] * c3[0])
                        + a[2] * (b[0] * c3[1] - b[1] * c3[0]))
                        / 6.0
                })
                .sum();
            let hole =
                0.5 * 256.0 * c.hole_radius * c.hole_radius * (std::f64::consts::TAU / 256.0).sin();
            let hole = if name.contains("sector") {
                hole * (5.2 - 4.3) / TAU
            } else {
                hole
            };
            let expected = (polygon_area(&c.cut_points) - hole) * 10.0;
            // A sector's radial walls run from the hole arc's ends, not along the kerf-offset
            // edges, so with kerf its volume is only close (0.5 %); everything else to 0.1 %.
            let tolerance = if name.contains("sector") && kerf > 0.0 {
                5e-3
            } else {
                1e-3
            };
            assert!(
                (volume / expected - 1.0).abs() < tolerance,
                "{name} kerf {kerf}: volume {volume} vs {expected}"
            );
        }
    }
}

#[test]
fn export_refuses_bad_input_and_writes_nothing() {
    let dir = scratch("bad");
    std::fs::write(
        dir.join("s.json"),
        shape_file_json(&ks1(), None, Some("KS1")).unwrap(),
    )
    .unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_kinshape"))
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let cases: &[(&[&str], &str)] = &[
        (
            &["export", "missing.json", "--dxf", "o.dxf"],
            "missing.json",
        ),
        (
            &["export", "s.json", "--dxf", "o.dxf", "--kerf", "-0.1"],
            "--kerf",
        ),
        (
            &["export", "s.json", "--dxf", "o.dxf", "--tolerance", "-1"],
            "--tolerance",
        ),
        (
            &[
                "export",
                "s.json",
                "--dxf",
                "o.dxf",
                "--axle-diameter",
                "200",
            ],
            "--axle-diameter",
        ),
        (&["export", "s.json"], "--dxf"),
    ];
    for (args, needle) in cases {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!dir.join("o.dxf").exists());
    }
    let ok = run(&[
        "export", "s.json", "--dxf", "o.dxf", "--svg", "o.svg", "--stl", "o.stl", "--csv", "o.csv",
    ]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    for f in ["o.dxf", "o.svg", "o.stl", "o.csv"] {
        assert!(Path::new(&dir.join(f)).exists());
    }
}
