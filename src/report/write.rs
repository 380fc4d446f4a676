//! Writing a run's files: trajectory.csv, summary.json and the plots.

use std::fmt::Write as _;

use crate::load::Load;

use super::html::{report_html, Page, Scene};
use super::plots::{line_plot, line_plot_with_bands, Band, Series};
use super::swept::{swept, swept_bands, SWEPT_LABEL};
use crate::error::Result;
use crate::io::to_json_pretty;
use crate::output::Output;
use crate::shape::{AnyShape, Shape};
use crate::trajectory::{SimOutput, Summary, TrajectoryRow};

/// Column names of trajectory.csv, in order.
pub const COLUMNS: &str = "t,theta,x,v,a,a_eq22,phi,omega,rate,kinetic,potential,work_applied,work_friction,energy_balance";

/// The CSV text of a trajectory.
pub fn trajectory_csv(rows: &[TrajectoryRow]) -> String {
    let mut out = String::with_capacity(rows.len() * 200);
    out.push_str(COLUMNS);
    out.push('\n');
    for r in rows {
        let values = r.values();
        let line: Vec<String> = values.iter().map(|v| format!("{v:.12e}")).collect();
        let _ = writeln!(out, "{}", line.join(","));
    }
    out
}

/// A plot: its file name, the caption the report gives it, and the SVG.
pub struct Figure {
    /// The file it is written to (`x.svg`).
    pub file: String,
    /// What it shows, in words, for the report.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

impl Figure {
    /// A figure from its parts.
    pub fn new(file: impl Into<String>, caption: impl Into<String>, svg: String) -> Self {
        Figure {
            file: file.into(),
            caption: caption.into(),
            svg,
        }
    }
}

/// What the report says a run's plot shows, by its file name (empty for
/// a name it does not know).
pub fn caption_of(file: &str) -> &'static str {
    match file {
        "x.svg" => "Travel x of the axle against time.",
        "v.svg" => "Velocity v of the axle against time.",
        "a.svg" => "Acceleration a of the axle against time.",
        "theta.svg" => "Contact angle θ (where on the outline the shape touches) against time.",
        "radius.svg" => "The outline's radius R against the angle θ, with the part of the outline the contact swept shaded.",
        "force.svg" => "The static horizontal reaction Fr the outline gives under the vertical load, against θ.",
        _ => "",
    }
}

/// The plots of x, v, a and θ against t, as (file name, SVG).
pub fn plots(out: &SimOutput) -> Result<Vec<(&'static str, String)>> {
    let channel =
        |f: fn(&TrajectoryRow) -> f64| out.rows.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>();
    let model = format!("{:?} model", out.summary.model).to_lowercase();
    let one = |title: &str, unit: &str, f: fn(&TrajectoryRow) -> f64| {
        line_plot(
            &format!("{} — {title}", out.summary.name),
            "t (s)",
            unit,
            &[Series {
                label: &model,
                points: channel(f),
                dashed: false,
            }],
        )
    };
    Ok(vec![
        ("x.svg", one("travel", "x (m)", |r| r.x)?),
        ("v.svg", one("velocity", "v (m/s)", |r| r.v)?),
        ("a.svg", one("acceleration", "a (m/s²)", |r| r.a)?),
        ("theta.svg", one("contact angle", "θ (rad)", |r| r.theta)?),
    ])
}

/// The load the static-reaction plot is drawn under: the constant load, or
/// the peak of a load that changes over the run (at t = 0 a stance load is
/// zero, and a plot under it would be a flat line).
#[derive(Debug, Clone)]
pub struct ReactionLoad {
    /// Fv (N).
    pub fv: f64,
    /// How it was chosen, for the plot's title.
    pub label: String,
    /// The load itself, for the animation's load arrow.
    pub load: Load,
}

impl ReactionLoad {
    /// From the problem's Fv at the start angle over `duration` seconds.
    pub fn of(load: &Load, theta: f64, duration: f64) -> Self {
        if let Some(c) = load.constant() {
            return ReactionLoad {
                fv: c,
                label: format!("under Fv = {c:.1} N"),
                load: load.clone(),
            };
        }
        let n = 1000;
        let (t, fv) = (0..=n)
            .map(|i| {
                let t = duration * i as f64 / n as f64;
                (t, load.eval(theta, t))
            })
            .filter(|(_, f)| f.is_finite())
            .fold((0.0f64, 0.0f64), |best, x| {
                if x.1.abs() > best.1.abs() {
                    x
                } else {
                    best
                }
            });
        ReactionLoad {
            fv,
            label: format!("at the peak load Fv = {fv:.1} N (t = {t:.3} s)"),
            load: load.clone(),
        }
    }
}

/// The static reaction Fr(θ) = Fv R'/R of each shape (label, shape) under
/// `load`, as an SVG plot, with the swept θ ranges `bands` shaded; under a
/// load that is zero throughout, the ratio Fr/Fv = R'/R instead, said in
/// the title.
pub fn reaction_plot(
    shapes: &[(&str, &dyn Shape<f64>)],
    load: &ReactionLoad,
    bands: &[Band],
) -> Result<String> {
    let Some((_, first)) = shapes.first() else {
        return Err(crate::error::Error::Numerical("no shape to plot".into()));
    };
    let grid: Vec<f64> = first.domain().grid(721).collect();
    let ratio_only = load.fv == 0.0;
    let series: Vec<Series> = shapes
        .iter()
        .enumerate()
        .map(|(i, (label, shape))| Series {
            label,
            points: grid
                .iter()
                .map(|t| {
                    let r = shape.radius(*t);
                    let ratio = r.dr / r.r;
                    (*t, if ratio_only { ratio } else { load.fv * ratio })
                })
                .collect(),
            dashed: i > 0,
        })
        .collect();
    if ratio_only {
        line_plot_with_bands(
            "static reaction ratio Fr/Fv = R'/R (the load is zero throughout)",
            "θ (rad)",
            "Fr/Fv (-)",
            &series,
            bands,
            SWEPT_LABEL,
        )
    } else {
        line_plot_with_bands(
            &format!("static reaction Fr(θ) = Fv R'/R {}", load.label),
            "θ (rad)",
            "Fr (N)",
            &series,
            bands,
            SWEPT_LABEL,
        )
    }
}

/// R(θ) in mm and the static reaction of a shape, as plots, with the θ
/// range the run `rows` swept shaded.
pub fn shape_plots(
    shape: &AnyShape,
    load: &ReactionLoad,
    rows: &[TrajectoryRow],
) -> Result<Vec<(&'static str, String)>> {
    let bands = swept_bands(shape, swept(rows).as_slice());
    Ok(vec![
        (
            "radius.svg",
            line_plot_with_bands(
                "R(θ)",
                "θ (rad)",
                "R (mm)",
                &[Series {
                    label: "shape",
                    points: radius_mm(shape),
                    dashed: false,
                }],
                &bands,
                SWEPT_LABEL,
            )?,
        ),
        (
            "force.svg",
            reaction_plot(&[("shape", shape)], load, &bands)?,
        ),
    ])
}

/// R(θ) in mm on 721 angles over the shape's domain.
pub fn radius_mm(shape: &dyn Shape<f64>) -> Vec<(f64, f64)> {
    shape
        .domain()
        .grid(721)
        .map(|t| (t, shape.radius(t).r * 1000.0))
        .collect()
}

/// The summary as (quantity, value with unit) rows for the report table.
pub fn summary_table(s: &Summary) -> Vec<(String, String)> {
    let mut t = vec![
        ("model".to_string(), format!("{:?}", s.model).to_lowercase()),
        ("setup".into(), s.setup.to_string()),
        ("friction".into(), s.friction.clone()),
        ("integrator".into(), s.integrator.clone()),
        ("stop".into(), s.stop_message.clone()),
        ("end time".into(), format!("{:.4} s", s.t_end)),
        ("travel at the end".into(), format!("{:.4} m", s.x_end)),
        (
            "contact angle at the end".into(),
            format!("{:.4} rad", s.theta_end),
        ),
        ("velocity at the end".into(), format!("{:.4} m/s", s.v_end)),
        (
            "peak |a|".into(),
            format!("{:.4} m/s² at {:.4} s", s.peak_a.abs(), s.t_peak_a),
        ),
        ("peak |v|".into(), format!("{:.4} m/s", s.peak_v.abs())),
        (
            "work by the loads".into(),
            format!("{:.4} J", s.work_applied_j),
        ),
        (
            "work by friction".into(),
            format!("{:.4} J", s.work_friction_j),
        ),
        (
            "kinetic energy at the end".into(),
            format!("{:.4} J", s.kinetic_end_j),
        ),
        (
            "worst energy balance".into(),
            format!("{:.3e} J", s.max_energy_balance_j),
        ),
        (
            "plate mass, inertia".into(),
            format!(
                "{:.4} kg, {:.4e} kg·m²",
                s.plate_mass_kg, s.plate_inertia_kg_m2
            ),
        ),
    ];
    if let Some(x) = s.t_first_zero_a {
        t.push(("first a = 0".into(), format!("{x:.4} s")));
    }
    if let Some(x) = s.t_first_zero_v {
        t.push(("first v = 0".into(), format!("{x:.4} s")));
    }
    for n in &s.notes {
        t.push(("note".into(), n.clone()));
    }
    t
}

/// The report page of a run: `making` (the maker's summary, first, when
/// given), its animation under `load`, the detail `table` and `plots`
/// (caption, SVG).
pub fn run_page(
    title: &str,
    out: &SimOutput,
    shape: &AnyShape,
    load: Option<&Load>,
    making: Vec<(String, String)>,
    table: Vec<(String, String)>,
    plots: Vec<(String, String)>,
) -> String {
    let scene = match out.summary.setup {
        crate::trajectory::SetupKind::Ground => Scene::Ground,
        crate::trajectory::SetupKind::Platform => Scene::Platform,
    };
    report_html(&Page {
        title,
        shape,
        rows: &out.rows,
        scene,
        travel_direction: out.summary.travel_direction,
        load,
        making,
        table,
        plots,
    })
}

/// The report page of a simulation under `load`.
pub fn simulation_page(
    out: &SimOutput,
    shape: &AnyShape,
    load: Option<&Load>,
    figures: &[(&str, String)],
) -> String {
    let plots = figures
        .iter()
        .map(|(n, svg)| {
            let caption = caption_of(n);
            let caption = if caption.is_empty() {
                n.trim_end_matches(".svg")
            } else {
                caption
            };
            (caption.to_string(), svg.clone())
        })
        .collect();
    run_page(
        &out.summary.name,
        out,
        shape,
        load,
        Vec::new(),
        summary_table(&out.summary),
        plots,
    )
}

/// Add trajectory.csv, summary.json, the plots and report.html to `output`.
pub fn write_simulation(
    output: &mut Output,
    out: &SimOutput,
    shape: &AnyShape,
    load: &ReactionLoad,
) -> Result<()> {
    let summary = to_json_pretty(&out.summary)?;
    let mut figures = plots(out)?;
    figures.extend(shape_plots(shape, load, &out.rows)?);
    let html = simulation_page(out, shape, Some(&load.load), &figures);
    output.add("trajectory.csv", trajectory_csv(&out.rows));
    output.add("summary.json", summary);
    for (name, svg) in figures {
        output.add(name, svg);
    }
    output.add("report.html", html);
    Ok(())
}
