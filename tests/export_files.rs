//! Export: DXF read back with the DXF crate, SVG parsed as XML, STL checked
//! for watertightness, volume and its boundary loops; the crutch tip's hub,
//! the wall round the hole, kerf in the printed numbers, the travel arrow,
//! the plate's thickness, `--force`, the help, and bad input refused.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Command;

use kinshape::export::outline::{chord_deviation, polygon_area};
use kinshape::export::{cut, stl, ExportSettings, Travel};
use kinshape::shape::{shape_file_json, AnyShape, Shape};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kinshape-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn settings(kerf: f64) -> ExportSettings {
    ExportSettings {
        kerf,
        label: "test".into(),
        ..ExportSettings::default()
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
        let true_area = kinshape::plate::area(&shape) * 1e6 + c.hub_area;
        assert!(
            (area / true_area - 1.0).abs() < 1e-3,
            "{name}: area {area} mm² vs {true_area} mm²"
        );
        for p in pts.iter().filter(|p| p[0].hypot(p[1]) > 1e-9) {
            let on_hub = c.hub_radius > 0.0 && (p[0].hypot(p[1]) - c.hub_radius).abs() <= 0.02;
            assert!(
                on_curve(&shape, *p) <= 0.02 + 1e-9
                    || on_hub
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
            let tris = stl::solid(&c, 10.0).unwrap();
            assert_watertight(&tris, name);
            let volume = volume(&tris);
            let k = stl::hole_points(c.hole_radius, 0.02) as f64;
            let hole = 0.5 * k * c.hole_radius * c.hole_radius * (TAU / k).sin();
            let expected = (polygon_area(&c.cut_points) - hole) * 10.0;
            assert!(
                (volume / expected - 1.0).abs() < 1e-6,
                "{name} kerf {kerf}: volume {volume} vs {expected}"
            );
        }
    }
}

/// The same shape exports to the same STL byte for byte in two processes
/// (the side walls' order once came from a HashMap, seeded per process).
#[test]
fn stl_is_the_same_file_run_after_run() {
    let bin = env!("CARGO_BIN_EXE_kinshape");
    let dir = scratch("stl_repeat");
    let shape = dir.join("tip.json");
    let made = std::process::Command::new(bin)
        .args([
            "shape", "--fr", "0.3", "--fv", "1", "--r0", "0.05", "--from", "4.3", "--to", "5.2",
            "-o",
        ])
        .arg(&shape)
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let export = |file: &str| {
        let out = dir.join(file);
        let run = std::process::Command::new(bin)
            .arg("export")
            .arg(&shape)
            .arg("--stl")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        std::fs::read(out).unwrap()
    };
    let (first, second, third) = (export("a.stl"), export("b.stl"), export("c.stl"));
    assert!(
        first == second && second == third,
        "the STL differs between runs"
    );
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

type Tri = [[f64; 3]; 3];

fn assert_watertight(tris: &[Tri], name: &str) {
    let key = |p: [f64; 3]| {
        (
            (p[0] as f32).to_bits(),
            (p[1] as f32).to_bits(),
            (p[2] as f32).to_bits(),
        )
    };
    let mut edges = std::collections::HashMap::new();
    for t in tris {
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
}

/// Signed volume (divergence theorem), mm³.
fn volume(tris: &[Tri]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c3] = *t;
            (a[0] * (b[1] * c3[2] - b[2] * c3[1]) - a[1] * (b[0] * c3[2] - b[2] * c3[0])
                + a[2] * (b[0] * c3[1] - b[1] * c3[0]))
                / 6.0
        })
        .sum()
}

/// Triangles of a binary STL file.
fn read_stl(bytes: &[u8]) -> Vec<Tri> {
    let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 84 + 50 * n, "STL size");
    let f = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as f64;
    (0..n)
        .map(|i| {
            let base = 84 + 50 * i + 12;
            let p = |v: usize| [f(base + 12 * v), f(base + 12 * v + 4), f(base + 12 * v + 8)];
            [p(0), p(1), p(2)]
        })
        .collect()
}

/// The closed boundary loops of the STL's top face (z = top), as 2-D points.
fn top_loops(tris: &[Tri], top: f64) -> Vec<Vec<[f64; 2]>> {
    let key = |p: [f64; 3]| ((p[0] as f32).to_bits(), (p[1] as f32).to_bits());
    let mut directed = std::collections::HashMap::new();
    for t in tris
        .iter()
        .filter(|t| t.iter().all(|p| (p[2] - top).abs() < 1e-6))
    {
        for e in 0..3 {
            directed.insert((key(t[e]), key(t[(e + 1) % 3])), (t[e], t[(e + 1) % 3]));
        }
    }
    let mut next = std::collections::HashMap::new();
    for ((a, b), (pa, _)) in &directed {
        if !directed.contains_key(&(*b, *a)) {
            assert!(
                next.insert(*a, (*b, *pa)).is_none(),
                "a boundary vertex used twice"
            );
        }
    }
    let mut loops = Vec::new();
    while let Some(&start) = next.keys().next() {
        let mut at = start;
        let mut points = Vec::new();
        loop {
            let (to, p) = next
                .remove(&at)
                .expect("an open boundary: not a closed loop");
            points.push([p[0], p[1]]);
            at = to;
            if at == start {
                break;
            }
        }
        loops.push(points);
    }
    loops
}

fn polygon_distance(p: [f64; 2], poly: &[[f64; 2]]) -> f64 {
    (0..poly.len())
        .map(|i| {
            kinshape::export::outline::segment_distance(p, poly[i], poly[(i + 1) % poly.len()])
        })
        .fold(f64::MAX, f64::min)
}

fn inside(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut c = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
        {
            c = !c;
        }
    }
    c
}

/// The hole (centre, radius) lies inside the outline with this much wall, mm.
fn wall(centre: [f64; 2], r: f64, outline: &[[f64; 2]]) -> f64 {
    assert!(inside(centre, outline), "the axle is outside the outline");
    polygon_distance(centre, outline) - r
}

fn kinshape_in(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn ok(out: std::process::Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).to_string()
}

fn refused(out: std::process::Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{err}");
    err
}

/// The README's crutch tip, written by `kinshape shape` into `dir`.
fn crutch_tip(dir: &Path) {
    ok(kinshape_in(
        dir,
        &[
            "shape", "--fr", "0.3", "--fv", "1", "--r0", "0.05", "--from", "4.3", "--to", "5.2",
            "-o", "c.json",
        ],
    ));
}

/// A circle: centre and radius, mm.
type Circle = ([f64; 2], f64);

fn dxf_cut(path: &Path) -> (Vec<[f64; 2]>, Vec<Circle>, dxf::Drawing) {
    let drawing = dxf::Drawing::load_file(path).unwrap();
    let mut outline = Vec::new();
    let mut circles = Vec::new();
    for e in drawing.entities().filter(|e| e.common.layer == "CUT") {
        match &e.specific {
            dxf::entities::EntityType::LwPolyline(p) => {
                assert!(p.is_closed() && outline.is_empty(), "one closed outline");
                outline = p.vertices.iter().map(|v| [v.x, v.y]).collect();
            }
            dxf::entities::EntityType::Circle(c) => {
                circles.push(([c.center.x, c.center.y], c.radius));
            }
            _ => {}
        }
    }
    (outline, circles, drawing)
}

fn svg_points(d: &str) -> Vec<[f64; 2]> {
    d.split_whitespace()
        .filter(|t| *t != "Z")
        .map(|t| {
            let xy: Vec<f64> = t
                .trim_start_matches(['M', 'L'])
                .split(',')
                .map(|v| v.parse().unwrap())
                .collect();
            [xy[0], xy[1]]
        })
        .collect()
}

/// The SVG's outline and hole circle (page coordinates, mm).
fn svg_cut(text: &str) -> (Vec<[f64; 2]>, Option<Circle>) {
    let doc = roxmltree::Document::parse(text).unwrap();
    let by_id = |id: &str| doc.descendants().find(|n| n.attribute("id") == Some(id));
    let outline = svg_points(by_id("outline").unwrap().attribute("d").unwrap());
    let hole = by_id("axle").map(|n| {
        let f = |a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
        ([f("cx"), f("cy")], f("r"))
    });
    (outline, hole)
}

#[test]
fn the_readme_crutch_tip_exports_a_part_with_a_through_hole_and_a_wall() {
    let dir = scratch("tip");
    crutch_tip(&dir);
    for kerf in ["0", "0.2"] {
        let force = if kerf == "0" {
            "--label=tip"
        } else {
            "--force"
        };
        let out = ok(kinshape_in(
            &dir,
            &[
                "export", "c.json", "--dxf", "c.dxf", "--svg", "c.svg", "--stl", "c.stl", "--kerf",
                kerf, force,
            ],
        ));
        assert!(out.contains("hub: radius 8.00 mm"), "{out}");
        let k: f64 = kerf.parse().unwrap();

        let (outline, circles, _) = dxf_cut(&dir.join("c.dxf"));
        assert_eq!(circles.len(), 1, "DXF: one axle hole");
        let (centre, r) = circles[0];
        assert!((r - 0.5 * (8.0 - k)).abs() < 1e-9);
        let w = wall(centre, r, &outline);
        assert!(w >= 1.0, "DXF wall {w} mm");
        // The hub's default: radius 8 mm (the axle's diameter), so the part's wall is 4 mm.
        assert!((w - (4.0 + k)).abs() < 1e-6, "DXF wall {w} mm");

        let (outline, hole) = svg_cut(&std::fs::read_to_string(dir.join("c.svg")).unwrap());
        let (centre, r) = hole.expect("SVG: the axle hole");
        let w_svg = wall(centre, r, &outline);
        assert!(
            w_svg >= 1.0 && (w_svg - w).abs() < 1e-3,
            "SVG wall {w_svg} mm"
        );

        let tris = read_stl(&std::fs::read(dir.join("c.stl")).unwrap());
        assert_watertight(&tris, "tip STL");
        let loops = top_loops(&tris, 10.0);
        assert_eq!(
            loops.len(),
            2,
            "STL: the outline and a closed hole, not a notch"
        );
        let (outer, hole) = if polygon_area(&loops[0]).abs() > polygon_area(&loops[1]).abs() {
            (&loops[0], &loops[1])
        } else {
            (&loops[1], &loops[0])
        };
        assert!(
            polygon_area(outer) > 0.0 && polygon_area(hole) < 0.0,
            "loop orientation"
        );
        for p in hole {
            assert!(
                (p[0].hypot(p[1]) - r).abs() < 1e-4,
                "STL hole off its circle"
            );
        }
        let w_stl = hole
            .iter()
            .map(|p| polygon_distance(*p, outer))
            .fold(f64::MAX, f64::min);
        assert!(w_stl >= 1.0 && w_stl >= w - 1e-3, "STL wall {w_stl} mm");
        assert!(inside([0.0, 0.0], outer));
    }
}

#[test]
fn a_sector_without_a_hub_or_with_one_too_small_or_too_large_is_refused_with_its_wall() {
    let dir = scratch("hubless");
    crutch_tip(&dir);
    let err = refused(kinshape_in(
        &dir,
        &["export", "c.json", "--dxf", "c.dxf", "--hub-radius", "0"],
    ));
    assert!(
        err.contains("--hub-radius")
            && err.contains("wall of -4.00 mm")
            && err.contains("meet at the axle"),
        "{err}"
    );
    let err = refused(kinshape_in(
        &dir,
        &["export", "c.json", "--stl", "c.stl", "--hub-radius", "4.5"],
    ));
    assert!(
        err.contains("--hub-radius") && err.contains("wall of 0.50 mm"),
        "{err}"
    );
    let err = refused(kinshape_in(
        &dir,
        &["export", "c.json", "--svg", "c.svg", "--hub-radius", "50"],
    ));
    assert!(
        err.contains("--hub-radius") && err.contains("rolling edge"),
        "{err}"
    );
    for f in ["c.dxf", "c.svg", "c.stl"] {
        assert!(!dir.join(f).exists(), "{f} written by a refused export");
    }
    // The library says the same of the settings.
    let tip = formula("0.05*exp(0.3*(theta-4.3))", 4.3, 5.2);
    let s = ExportSettings {
        hub_radius: Some(0.0),
        ..ExportSettings::default()
    };
    let e = cut(&tip, &s).unwrap_err().to_string();
    assert!(e.contains("hub_radius") && e.contains("-4.00"), "{e}");
    // A wheel's hole is checked against R(θ) and its radial step alike.
    let e = cut(
        &ks1(),
        &ExportSettings {
            axle_diameter: 2.0 * (ks1_min_mm() - 0.5),
            ..ExportSettings::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("axle_diameter") && e.contains("wall of 0.50 mm"),
        "{e}"
    );
}

fn ks1_min_mm() -> f64 {
    kinshape::export::outline::min_radius_mm(&ks1())
}

#[test]
fn a_custom_hub_sets_the_wall_and_the_hub_stays_inside_the_rolling_edge() {
    let tip = formula("0.05*exp(0.3*(theta-4.3))", 4.3, 5.2);
    for hub in [5.0, 8.0, 20.0] {
        let c = cut(
            &tip,
            &ExportSettings {
                hub_radius: Some(hub),
                ..ExportSettings::default()
            },
        )
        .unwrap();
        assert!(
            (c.wall - (hub - 4.0)).abs() < 1e-9,
            "hub {hub}: wall {}",
            c.wall
        );
        // The rolling edge is the curve's alone: every vertex off the curve is inside R min.
        for (p, a) in c.outline.points.iter().zip(&c.outline.angles) {
            if a.is_none() {
                let r = p[0].hypot(p[1]);
                assert!(r >= hub && r <= hub + 0.02 + 1e-9, "hub vertex at {r}");
            }
        }
        // The hub fills the rest of the turn round the axle: the outline holds the disc.
        for k in 0..64 {
            let t = TAU * k as f64 / 64.0;
            assert!(inside(
                [0.999 * hub * t.cos(), 0.999 * hub * t.sin()],
                &c.outline.points
            ));
        }
        // Its area is the disc less the sector's share of it, to the chord
        // tolerance along the hub's arc.
        let share = 1.0 - 0.9 / TAU;
        let expected = std::f64::consts::PI * hub * hub * share;
        let slack = TAU * share * hub * 0.02;
        assert!(
            (c.hub_area - expected).abs() <= slack,
            "hub area {} vs {expected}",
            c.hub_area
        );
    }
}

#[test]
fn the_dxf_has_table_handles_metric_measurement_and_unique_handles() {
    let c = cut(
        &formula("0.05*exp(0.3*(theta-4.3))", 4.3, 5.2),
        &settings(0.2),
    )
    .unwrap();
    let bytes = kinshape::export::dxf::dxf_bytes(&c, "tip\nline two").unwrap();
    let text = String::from_utf8(bytes).unwrap();
    let lines: Vec<&str> = text.split("\r\n").collect();
    let pairs: Vec<(&str, &str)> = lines.chunks_exact(2).map(|c| (c[0].trim(), c[1])).collect();
    let header = |name: &str| {
        let i = pairs.iter().position(|p| *p == ("9", name)).unwrap();
        pairs[i + 1]
    };
    assert_eq!(header("$MEASUREMENT"), ("70", "     1"));
    assert_eq!(header("$INSUNITS").1.trim(), "4");
    let mut handles = std::collections::HashSet::new();
    for (i, (code, value)) in pairs.iter().enumerate() {
        let is_seed = i > 0 && pairs[i - 1] == ("9", "$HANDSEED");
        if (*code == "5" || *code == "105") && !is_seed {
            let h = u64::from_str_radix(value, 16).unwrap();
            assert!(handles.insert(h), "handle {value} used twice");
        }
    }
    let seed = u64::from_str_radix(header("$HANDSEED").1, 16).unwrap();
    assert!(
        handles.iter().all(|h| *h < seed),
        "$HANDSEED not past every handle"
    );
    let mut tables = 0;
    for (i, p) in pairs.iter().enumerate() {
        if *p == ("0", "TABLE") {
            tables += 1;
            assert_eq!(pairs[i + 1].0, "2");
            assert_eq!(
                pairs[i + 2].0,
                "5",
                "table {} without a handle",
                pairs[i + 1].1
            );
            assert_eq!(pairs[i + 3], ("330", "0"));
        }
    }
    assert!(tables >= 7, "{tables} tables");
    // The label's line break would have split a DXF value in two.
    assert!(pairs.iter().any(|p| p.1 == "tip line two"));
    // And the crate still reads it, in mm.
    let drawing = dxf::Drawing::load(&mut text.as_bytes()).unwrap();
    assert_eq!(
        drawing.header.drawing_units,
        dxf::enums::DrawingUnits::Metric
    );
}

#[test]
fn no_axle_hole_means_none_in_every_file() {
    let dir = scratch("nohole");
    crutch_tip(&dir);
    std::fs::write(
        dir.join("w.json"),
        shape_file_json(&ks2(), None, Some("KS2")).unwrap(),
    )
    .unwrap();
    for shape in ["c.json", "w.json"] {
        let out = ok(kinshape_in(
            &dir,
            &[
                "export",
                shape,
                "--dxf",
                "n.dxf",
                "--svg",
                "n.svg",
                "--stl",
                "n.stl",
                "--axle-diameter",
                "0",
                "--force",
            ],
        ));
        assert!(
            out.contains("axle hole: none") && !out.contains("hub:"),
            "{out}"
        );
        let (outline, circles, _) = dxf_cut(&dir.join("n.dxf"));
        assert!(circles.is_empty(), "{shape}: DXF hole");
        let svg = std::fs::read_to_string(dir.join("n.svg")).unwrap();
        assert!(svg_cut(&svg).1.is_none(), "{shape}: SVG hole");
        let tris = read_stl(&std::fs::read(dir.join("n.stl")).unwrap());
        assert_watertight(&tris, shape);
        assert_eq!(top_loops(&tris, 10.0).len(), 1, "{shape}: STL hole");
        let v = volume(&tris);
        let expected = polygon_area(&outline) * 10.0;
        assert!(
            (v / expected - 1.0).abs() < 1e-5,
            "{shape}: {v} vs {expected}"
        );
    }
}

/// The printed "R a–b mm" of the SVG's first note.
fn printed_radii(svg: &str) -> [f64; 2] {
    let at = svg.find("R ").unwrap() + 2;
    let rest = &svg[at..];
    let end = rest.find(" mm").unwrap();
    let (a, b) = rest[..end].split_once('–').unwrap();
    [a.parse().unwrap(), b.parse().unwrap()]
}

#[test]
fn kerf_is_applied_to_every_radius_printed() {
    let dir = scratch("kerf");
    std::fs::write(
        dir.join("w.json"),
        shape_file_json(&ks2(), None, Some("KS2")).unwrap(),
    )
    .unwrap();
    let part = cut(&ks2(), &settings(0.0)).unwrap();
    let [lo, hi] = part.path_radii;
    for kerf in [0.0, 0.4, 1.5] {
        let out = ok(kinshape_in(
            &dir,
            &[
                "export",
                "w.json",
                "--svg",
                "w.svg",
                "--kerf",
                &kerf.to_string(),
                "--force",
            ],
        ));
        let svg = std::fs::read_to_string(dir.join("w.svg")).unwrap();
        let [a, b] = printed_radii(&svg);
        // The cutter's path runs half the kerf outside the part, at both ends of the range.
        assert!(
            (a - (lo + 0.5 * kerf)).abs() < 0.015,
            "kerf {kerf}: R min {a}"
        );
        assert!(
            (b - (hi + 0.5 * kerf)).abs() < 0.015,
            "kerf {kerf}: R max {b}"
        );
        assert!(out.contains(&format!("R {a:.2}–{b:.2} mm")), "{out}");
        let hole = format!("hole Ø {:.2} mm", 8.0 - kerf);
        assert!(svg.contains(&hole), "kerf {kerf}: {hole}");
    }
}

#[test]
fn the_travel_arrow_runs_along_the_rim_inside_the_part_the_way_it_rolls() {
    for (name, shape) in shapes() {
        for (travel, sign) in [(Travel::Rising, 1.0), (Travel::Falling, -1.0)] {
            let c = cut(
                &shape,
                &ExportSettings {
                    travel,
                    ..ExportSettings::default()
                },
            )
            .unwrap();
            let shaft = &c.arrow.shaft;
            for p in shaft.iter().chain(&c.arrow.head) {
                assert!(
                    inside(*p, &c.outline.points),
                    "{name}: arrow outside the part"
                );
                assert!(p[0].hypot(p[1]) > c.hub_radius.max(c.hole_radius), "{name}");
            }
            // Each step turns the way of travel about the axle.
            for w in shaft.windows(2) {
                let cross = w[0][0] * w[1][1] - w[0][1] * w[1][0];
                assert!(
                    sign * cross > 0.0,
                    "{name} {travel:?}: arrow runs the wrong way"
                );
            }
            assert_eq!(
                c.arrow.head[1],
                shaft[shaft.len() - 1],
                "the head at the tip"
            );
        }
    }
    // Both drawings carry it: MARK in the DXF, id="travel" in the SVG.
    let c = cut(&ks2(), &settings(0.0)).unwrap();
    let dir = scratch("arrow");
    let path = dir.join("w.dxf");
    std::fs::write(&path, kinshape::export::dxf::dxf_bytes(&c, "w").unwrap()).unwrap();
    let (_, _, drawing) = dxf_cut(&path);
    let marks: Vec<Vec<[f64; 2]>> = drawing
        .entities()
        .filter(|e| e.common.layer == "MARK")
        .filter_map(|e| match &e.specific {
            dxf::entities::EntityType::LwPolyline(p) if !p.is_closed() => {
                Some(p.vertices.iter().map(|v| [v.x, v.y]).collect())
            }
            _ => None,
        })
        .collect();
    assert!(
        marks.iter().any(|m| m.len() == c.arrow.shaft.len()),
        "DXF arrow shaft"
    );
    assert!(marks.iter().any(|m| m.len() == 3), "DXF arrow head");
    let svg = kinshape::export::svg::stencil(&c, "w", &[]);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let arrow = doc
        .descendants()
        .find(|n| n.attribute("id") == Some("travel"))
        .expect("SVG arrow");
    assert_eq!(
        svg_points(arrow.attribute("d").unwrap()).len(),
        c.arrow.shaft.len() + 3
    );
}

/// Height of an STL, mm.
fn stl_height(path: &Path) -> f64 {
    read_stl(&std::fs::read(path).unwrap())
        .iter()
        .flatten()
        .map(|p| p[2])
        .fold(0.0, f64::max)
}

#[test]
fn the_stl_is_as_thick_as_the_problems_plate() {
    let dir = scratch("plate");
    std::fs::write(
        dir.join("w.json"),
        shape_file_json(&ks2(), None, Some("KS2")).unwrap(),
    )
    .unwrap();
    let problem = |plate: &str| {
        let mut text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs/zero_density.json"),
        )
        .unwrap();
        let at = text.find("\"plate\"").unwrap();
        let end = at + text[at..].find('}').unwrap() + 1;
        text.replace_range(at..end, &format!("\"plate\": {plate}"));
        text
    };
    std::fs::write(
        dir.join("p.json"),
        problem(r#"{"density": 1410, "thickness": 0.006}"#),
    )
    .unwrap();
    std::fs::write(
        dir.join("given.json"),
        problem(r#"{"mass": 1.0, "inertia": 0.01}"#),
    )
    .unwrap();
    let run = |args: &[&str]| {
        let mut all = vec!["export", "w.json", "--stl", "w.stl", "--force"];
        all.extend_from_slice(args);
        ok(kinshape_in(&dir, &all))
    };
    let out = run(&["--problem", "p.json"]);
    assert!(out.contains("6 mm thick (from p.json's plate)"), "{out}");
    assert!((stl_height(&dir.join("w.stl")) - 6.0).abs() < 1e-5);
    run(&["--problem", "p.json", "--thickness", "4"]);
    assert!((stl_height(&dir.join("w.stl")) - 4.0).abs() < 1e-5);
    let out = run(&["--problem", "given.json"]);
    assert!(out.contains("mass and inertia"), "{out}");
    assert!((stl_height(&dir.join("w.stl")) - 10.0).abs() < 1e-5);
    run(&[]);
    assert!((stl_height(&dir.join("w.stl")) - kinshape::export::DEFAULT_THICKNESS_MM).abs() < 1e-5);
    std::fs::write(
        dir.join("bad.json"),
        problem(r#"{"density": 1410, "thickness": -1}"#),
    )
    .unwrap();
    let err = refused(kinshape_in(
        &dir,
        &[
            "export",
            "w.json",
            "--stl",
            "x.stl",
            "--problem",
            "bad.json",
        ],
    ));
    assert!(
        err.contains("bad.json") && err.contains("thickness"),
        "{err}"
    );
    assert!(!dir.join("x.stl").exists());
}

/// `kinshape export c.json` in `dir` with `args` after it.
fn export_c(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec!["export", "c.json"];
    all.extend_from_slice(args);
    kinshape_in(dir, &all)
}

/// The problem (tests/bad_inputs/zero_density.json) with a plate and an
/// export section (hub radius 10 mm, kerf 0.2 mm, 5 mm thick), written to `dir`/p.json.
fn problem_with_a_section(dir: &Path) -> serde_json::Value {
    let mut problem: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs/zero_density.json"),
        )
        .unwrap(),
    )
    .unwrap();
    problem["plate"] = serde_json::json!({"density": 1410, "thickness": 0.012});
    problem["export"] = serde_json::json!({"hub_radius": 10, "kerf": 0.2, "thickness": 5});
    std::fs::write(dir.join("p.json"), problem.to_string()).unwrap();
    problem
}

/// With no flags, p.json's export section sets the hub, the kerf and the
/// thickness (over its plate's).
fn the_section_sets_the_defaults(dir: &Path) {
    let out = ok(export_c(
        dir,
        &["--stl", "c.stl", "--dxf", "c.dxf", "--problem", "p.json"],
    ));
    assert!(
        out.contains("hub: radius 10.00 mm (cut at 10.10 mm)"),
        "{out}"
    );
    assert!(
        out.contains("5 mm thick (from p.json's export section)"),
        "{out}"
    );
    assert!((stl_height(&dir.join("c.stl")) - 5.0).abs() < 1e-5);
    let (_, circles, _) = dxf_cut(&dir.join("c.dxf"));
    assert!(
        (circles[0].1 - 3.9).abs() < 1e-9,
        "kerf 0.2 from the section"
    );
}

/// The flags win over p.json's export section.
fn the_flags_win_over_the_section(dir: &Path) {
    let out = ok(export_c(
        dir,
        &[
            "--stl",
            "c.stl",
            "--problem",
            "p.json",
            "--hub-radius",
            "6",
            "--kerf",
            "0",
            "--thickness",
            "7",
            "--force",
        ],
    ));
    assert!(
        out.contains("hub: radius 6.00 mm (cut at 6.00 mm)"),
        "{out}"
    );
    assert!((stl_height(&dir.join("c.stl")) - 7.0).abs() < 1e-5);
}

/// Write `problem` as `dir`/bad.json and export c.json's SVG with it, refused: the error.
fn refused_with_bad_json(dir: &Path, problem: &serde_json::Value) -> String {
    std::fs::write(dir.join("bad.json"), problem.to_string()).unwrap();
    refused(export_c(dir, &["--svg", "x.svg", "--problem", "bad.json"]))
}

/// A bad section is refused naming the file and the field, by export and by simulate.
fn a_bad_section_is_refused(dir: &Path, mut problem: serde_json::Value) {
    problem["export"] = serde_json::json!({"kerf": -1});
    let err = refused_with_bad_json(dir, &problem);
    assert!(
        err.contains("bad.json") && err.contains("export.kerf"),
        "{err}"
    );
    problem["plate"] = serde_json::json!({"density": 633, "thickness": 0.0159});
    std::fs::write(dir.join("bad.json"), problem.to_string()).unwrap();
    let err = kinshape::problem::read_problem(&dir.join("bad.json"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("export.kerf"), "{err}");
    problem["export"] = serde_json::json!({"hub": 3});
    let err = refused_with_bad_json(dir, &problem);
    assert!(err.contains("bad.json") && err.contains("hub"), "{err}");
    assert!(!dir.join("x.svg").exists());
}

#[test]
fn a_problems_export_section_sets_the_defaults_and_flags_win() {
    let dir = scratch("section");
    crutch_tip(&dir);
    let problem = problem_with_a_section(&dir);
    the_section_sets_the_defaults(&dir);
    the_flags_win_over_the_section(&dir);
    a_bad_section_is_refused(&dir, problem);
}

#[test]
fn export_refuses_to_replace_files_without_force() {
    let dir = scratch("force");
    std::fs::write(
        dir.join("w.json"),
        shape_file_json(&ks2(), None, Some("KS2")).unwrap(),
    )
    .unwrap();
    std::fs::write(dir.join("mine.svg"), "my drawing").unwrap();
    let err = refused(kinshape_in(
        &dir,
        &["export", "w.json", "--dxf", "w.dxf", "--svg", "mine.svg"],
    ));
    assert!(err.contains("mine.svg") && err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("mine.svg")).unwrap(),
        "my drawing"
    );
    assert!(!dir.join("w.dxf").exists(), "nothing written");
    ok(kinshape_in(
        &dir,
        &[
            "export", "w.json", "--dxf", "w.dxf", "--svg", "mine.svg", "--force",
        ],
    ));
    assert!(std::fs::read_to_string(dir.join("mine.svg"))
        .unwrap()
        .starts_with("<?xml"));
}

#[test]
fn export_help_describes_every_flag_with_its_unit() {
    let out = ok(kinshape_in(Path::new("."), &["export", "--help"]));
    let lines: Vec<&str> = out.lines().collect();
    let flags = [
        ("--dxf", "mm"),
        ("--svg", "mm"),
        ("--stl", "mm"),
        ("--csv", "mm"),
        ("--axle-diameter", "mm"),
        ("--hub-radius", "mm"),
        ("--kerf", "mm"),
        ("--tolerance", "mm"),
        ("--thickness", "mm"),
        ("--problem", "thickness"),
        ("--travel", "rolls"),
        ("--label", "drawing"),
        ("--force", "Replace"),
    ];
    for (flag, word) in flags {
        let i = lines
            .iter()
            .position(|l| l.trim_start().starts_with(flag))
            .unwrap_or_else(|| panic!("{flag} not in the help"));
        let description = lines[i + 1].trim();
        assert!(
            !description.is_empty() && !description.starts_with('-'),
            "{flag} has no description"
        );
        assert!(description.contains(word), "{flag}: {description}");
    }
    // The defaults shown are the library's.
    assert!(out.contains(&format!("[default: {}]", kinshape::export::DEFAULT_AXLE_MM)));
    assert!(out.contains(&format!(
        "[default: {}]",
        kinshape::export::DEFAULT_TOLERANCE_MM
    )));
}
