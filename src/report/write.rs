//! Writing a run's files: trajectory.csv, summary.json and the plots.

use std::fmt::Write as _;
use std::path::Path;

use super::html::{report_html, Page, Scene};
use super::plots::{line_plot, Series};
use super::trajectory::{Row, SimOutput, Summary};
use crate::error::{Error, Result};
use crate::io::{to_json_pretty, write_atomic};
use crate::shape::{AnyShape, Shape};

/// Column names of trajectory.csv, in order.
pub const COLUMNS: &str = "t,theta,x,v,a,a_eq22,phi,omega,rate,kinetic,potential,work_applied,work_friction,energy_balance";

/// The CSV text of a trajectory.
pub fn trajectory_csv(rows: &[Row]) -> String {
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

/// Make an output folder: refuse one that already holds files unless `force`.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        let busy = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir.display(), &e))?
            .next()
            .is_some();
        if busy && !force {
            return Err(Error::input(dir.display().to_string(), "", "output folder exists and is not empty; choose another with -o or pass --force to overwrite its files"));
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display(), &e))
}

/// The plots of x, v, a and θ against t, as (file name, SVG).
pub fn plots(out: &SimOutput) -> Result<Vec<(&'static str, String)>> {
    let channel = |f: fn(&Row) -> f64| out.rows.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>();
    let model = format!("{:?} model", out.summary.model).to_lowercase();
    let one = |title: &str, unit: &str, f: fn(&Row) -> f64| {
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

/// R(θ) and the static reaction Fr(θ) = Fv R'/R of a shape, as plots.
pub fn shape_plots(shape: &AnyShape, fv: f64) -> Result<Vec<(&'static str, String)>> {
    let domain = Shape::<f64>::domain(shape);
    let grid: Vec<f64> = domain.grid(721).collect();
    let radius = grid
        .iter()
        .map(|t| (*t, Shape::<f64>::radius(shape, *t).r))
        .collect();
    let force = grid
        .iter()
        .map(|t| {
            let r = Shape::<f64>::radius(shape, *t);
            (*t, fv * r.dr / r.r)
        })
        .collect();
    Ok(vec![
        (
            "radius.svg",
            line_plot(
                "R(θ)",
                "θ (rad)",
                "R (m)",
                &[Series {
                    label: "shape",
                    points: radius,
                    dashed: false,
                }],
            )?,
        ),
        (
            "force.svg",
            line_plot(
                &format!("static reaction Fr(θ) = Fv R'/R under Fv = {fv:.1} N"),
                "θ (rad)",
                "Fr (N)",
                &[Series {
                    label: "shape",
                    points: force,
                    dashed: false,
                }],
            )?,
        ),
    ])
}

/// The summary as (quantity, value with unit) rows for the report table.
pub fn summary_table(s: &Summary) -> Vec<(String, String)> {
    let mut t = vec![
        ("model".to_string(), format!("{:?}", s.model).to_lowercase()),
        ("setup".into(), s.setup.to_string()),
        ("friction".into(), s.friction.clone()),
        ("integrator".into(), s.integrator.clone()),
        ("stop".into(), s.stop_detail.clone()),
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

/// The report page of a run: its animation and `table` and `plots` (caption, SVG).
pub fn run_page(
    title: &str,
    out: &SimOutput,
    shape: &AnyShape,
    table: Vec<(String, String)>,
    plots: Vec<(String, String)>,
) -> String {
    let scene = if out.summary.setup == "ground" {
        Scene::Ground
    } else {
        Scene::Platform
    };
    report_html(&Page {
        title,
        shape,
        rows: &out.rows,
        scene,
        travel_direction: out.summary.travel_direction,
        table,
        plots,
    })
}

/// The report page of a simulation.
pub fn simulation_page(out: &SimOutput, shape: &AnyShape, figures: &[(&str, String)]) -> String {
    let plots = figures
        .iter()
        .map(|(n, svg)| (n.trim_end_matches(".svg").to_string(), svg.clone()))
        .collect();
    run_page(
        &out.summary.name,
        out,
        shape,
        summary_table(&out.summary),
        plots,
    )
}

/// Write trajectory.csv, summary.json, the plots and report.html into `dir`.
pub fn write_simulation(dir: &Path, out: &SimOutput, shape: &AnyShape, fv: f64) -> Result<()> {
    let summary = to_json_pretty(&out.summary)?;
    let mut figures = plots(out)?;
    figures.extend(shape_plots(shape, fv)?);
    let html = simulation_page(out, shape, &figures);
    write_atomic(
        &dir.join("trajectory.csv"),
        trajectory_csv(&out.rows).as_bytes(),
    )?;
    write_atomic(&dir.join("summary.json"), summary.as_bytes())?;
    for (name, svg) in figures {
        write_atomic(&dir.join(name), svg.as_bytes())?;
    }
    write_atomic(&dir.join("report.html"), html.as_bytes())
}
