//! Writing a design run: shape.json, trajectory.csv, summary.json and plots
//! of target against achieved.

use super::{describe_error, DesignOutcome, DesignProblem, TargetKind};
use crate::error::Result;
use crate::io::to_json_pretty;
use crate::output::Output;
use crate::report::plots::{line_plot, line_plot_with_bands, Series};
use crate::report::write::trajectory_csv;
use crate::report::write::{radius_mm, swept_bands, SWEPT_LABEL};
use crate::shape::shape_file_json;
use crate::spec::design::Channel;

/// A channel, its target points and its achieved points.
pub type SeriesPlot = (Channel, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// Target and achieved values of each series target for the first scenario.
pub fn target_series(design: &DesignProblem, outcome: &DesignOutcome) -> Vec<SeriesPlot> {
    let Some(first) = design.scenarios.first() else {
        return Vec::new();
    };
    let r = design.residuals_for(first, &outcome.p);
    let mut at = 0;
    let mut out = Vec::new();
    for target in &design.targets {
        match &target.kind {
            TargetKind::Series {
                channel,
                times,
                values,
            } => {
                let achieved = times
                    .iter()
                    .zip(values)
                    .enumerate()
                    .map(|(k, (t, v))| {
                        (
                            *t,
                            v + r.get(at + k).copied().unwrap_or(0.0) / target.weight,
                        )
                    })
                    .collect();
                out.push((
                    *channel,
                    times.iter().copied().zip(values.iter().copied()).collect(),
                    achieved,
                ));
                at += times.len();
            }
            TargetKind::Final { .. } => at += 1,
            TargetKind::Force { .. } => {}
        }
    }
    out
}

/// The design summary as (quantity, value with unit) rows.
fn design_table(s: &crate::design::DesignSummary) -> Vec<(String, String)> {
    let mut t = vec![
        ("converged".to_string(), s.converged.to_string()),
        ("stop".into(), s.stop_reason.clone()),
        (
            "RMS target error".into(),
            format!(
                "{} (tolerance {})",
                describe_error(s.rms_error, &s.rms_unit),
                describe_error(s.rms_tolerance, &s.rms_unit)
            ),
        ),
        (
            "objective at the problem's shape".into(),
            format!("{:.4e}", s.objective_initial),
        ),
        (
            "objective at the start".into(),
            format!("{:.4e} ({})", s.objective_start, s.start),
        ),
        (
            "objective at the end".into(),
            format!("{:.4e}", s.objective_final),
        ),
        (
            "iterations, simulations, Jacobians".into(),
            format!("{}, {}, {}", s.iterations, s.forward_sims, s.jacobians),
        ),
        ("wall time".into(), format!("{:.3} s", s.wall_s)),
        (
            "knots".into(),
            format!(
                "{} ({})",
                s.knots,
                if s.periodic { "periodic" } else { "open" }
            ),
        ),
    ];
    if let Some(w) = s.objective_warm_start {
        t.push(("objective at the warm start".into(), format!("{w:.4e}")));
    }
    if let Some(a) = s.release_angle {
        t.push(("release angle".into(), format!("{a:.4} rad")));
    }
    for c in &s.constraints {
        t.push((
            format!("constraint {}", c.name),
            format!(
                "{}{}{} (raw margin {:.3e})",
                c.describe(),
                if c.ok { ", met" } else { ", VIOLATED" },
                if c.binding { ", binding" } else { "" },
                c.worst
            ),
        ));
    }
    for sc in &s.scenarios {
        t.push((
            format!("scenario {}", sc.name),
            format!(
                "weight {}, RMS error {}",
                sc.weight,
                describe_error(sc.rms_error, &s.rms_unit)
            ),
        ));
    }
    for st in &s.starts {
        t.push((
            format!("start: {}", st.label),
            format!(
                "{}, RMS error {} in {} iterations{}{}",
                st.stop,
                describe_error(st.rms_error, &s.rms_unit),
                st.iterations,
                if st.feasible { "" } else { ", infeasible" },
                if st.kept { " (kept)" } else { "" }
            ),
        ));
    }
    let d = &s.determined;
    for w in &d.swept {
        t.push((
            format!("arc shaped by the targets ({})", w.scenario),
            format!("θ = {:.3} to {:.3} rad", w.from, w.to),
        ));
    }
    t.push((
        "knots shaped / free".into(),
        format!(
            "{} / {} (free at θ = {})",
            d.knots_shaped.len(),
            d.knots_free.len(),
            d.knots_free
                .iter()
                .map(|k| format!("{k:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    ));
    t.push((
        "Jacobian singular values (relative)".into(),
        format!(
            "{}; {} undetermined (< 1e-6)",
            d.singular_values
                .iter()
                .map(|v| format!("{v:.1e}"))
                .collect::<Vec<_>>()
                .join(", "),
            d.undetermined_directions
        ),
    ));
    t.push(("how the rest is fixed".into(), d.held_by.clone()));
    t
}

/// The problem with the designed shape (released at the designed angle, run
/// over the design's duration): what the designed run simulates.
pub fn designed_problem(
    design: &DesignProblem,
    outcome: &DesignOutcome,
) -> crate::problem::Problem {
    let mut problem = design.problem.clone();
    problem.shape = outcome.shape.clone();
    problem.duration = design.duration;
    if let Some(release) = outcome.summary.release_angle {
        problem.theta0 = release;
    }
    problem
}

/// Add every output of a design run to `output`; returns the designed
/// shape's run (simulated once here, for trajectory.csv and the report),
/// x counted as the targets count it: positive the way the shape rolls as
/// θ decreases (`Frame::ThetaDecreasing`), whichever way it goes.
pub fn write_design(
    output: &mut Output,
    design: &DesignProblem,
    outcome: &DesignOutcome,
) -> Result<crate::trajectory::SimOutput> {
    let summary = to_json_pretty(&outcome.summary)?;
    let designed = designed_problem(design, outcome);
    let trajectory =
        crate::trajectory::run(&designed, None, crate::trajectory::Frame::ThetaDecreasing)?
            .output()?;
    let mut plots = Vec::new();
    for (i, (channel, target, achieved)) in target_series(design, outcome).into_iter().enumerate() {
        let svg = line_plot(
            &format!("{}: target against achieved", design.problem.name),
            "t (s)",
            channel.axis_label(),
            &[
                Series {
                    label: "target",
                    points: target,
                    dashed: false,
                },
                Series {
                    label: "achieved",
                    points: achieved,
                    dashed: true,
                },
            ],
        )?;
        plots.push((format!("target_{i}_{}.svg", channel.name()), svg));
    }
    // Every load case's swept arc, so the shaded part is what the targets shaped.
    let arcs: Vec<(f64, f64)> = outcome
        .summary
        .determined
        .swept
        .iter()
        .map(|w| (w.from, w.to))
        .collect();
    let bands = swept_bands(&outcome.shape, &arcs);
    plots.push((
        "radius.svg".into(),
        line_plot_with_bands(
            "R(θ): designed against start",
            "θ (rad)",
            "R (mm)",
            &[
                Series {
                    label: "designed",
                    points: radius_mm(&outcome.shape),
                    dashed: false,
                },
                Series {
                    label: "problem's shape",
                    points: radius_mm(&design.problem.shape),
                    dashed: true,
                },
            ],
            &bands,
            SWEPT_LABEL,
        )?,
    ));
    let load = crate::report::write::ReactionLoad::of(
        &design.problem.setup.fv,
        design.release(&outcome.p),
        design.duration,
    );
    plots.push((
        "force.svg".into(),
        crate::report::write::reaction_plot(&[("designed", &outcome.shape)], &load, &bands)?,
    ));
    let mut table = design_table(&outcome.summary);
    table.extend(
        crate::report::write::summary_table(&trajectory.summary)
            .into_iter()
            .map(|(k, v)| (format!("designed shape: {k}"), v)),
    );
    let mut figures: Vec<(String, String)> = plots
        .iter()
        .map(|(n, svg)| (n.trim_end_matches(".svg").to_string(), svg.clone()))
        .collect();
    for (n, svg) in crate::report::write::plots(&trajectory)? {
        figures.push((
            format!("designed shape: {}", n.trim_end_matches(".svg")),
            svg,
        ));
    }
    let html = crate::report::write::run_page(
        &design.problem.name,
        &trajectory,
        &outcome.shape,
        table,
        figures,
    );
    output.add("report.html", html);
    output.add(
        "shape.json",
        shape_file_json(
            &outcome.shape,
            Some(&outcome.shape_spec),
            Some(&design.problem.name),
        )?,
    );
    output.add("trajectory.csv", trajectory_csv(&trajectory.rows));
    output.add("simulation.json", to_json_pretty(&trajectory.summary)?);
    output.add("summary.json", summary);
    for (name, svg) in plots {
        output.add(name, svg);
    }
    Ok(trajectory)
}
