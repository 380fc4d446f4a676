//! Writing a design run: shape.json, trajectory.csv, summary.json and the
//! report: a maker's summary first, then every load case's achieved motion
//! against its target, the error in the target's unit, the designed shape
//! against the start the solver began from, with the solver's detail folded
//! below.

use super::prepared::Prepared;
use super::problem::{DesignProblem, TargetKind};
use super::summary::{describe_error, DesignOutcome};
use crate::error::Result;
use crate::io::to_json_pretty;
use crate::output::Output;
use crate::report::plots::{line_plot, line_plot_with_bands, Series};
use crate::report::swept::{swept_bands, SWEPT_LABEL};
use crate::report::write::radius_mm;
use crate::report::write::{caption_of, trajectory_csv, Figure};
use crate::shape::{shape_file_json, Shape};
use crate::spec::design::Channel;

/// A channel, its target points and its achieved points.
pub type SeriesPlot = (Channel, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// Target and achieved values (SI) of each series target under load case
/// `case` at the solution: the achieved values are the target plus the
/// solver's own residuals there ([`DesignProblem::case_residuals`]), so no
/// run is simulated for them.
pub fn scenario_series(
    design: &DesignProblem,
    outcome: &DesignOutcome,
    case: usize,
) -> Vec<SeriesPlot> {
    let r = design.case_residuals(&outcome.nominal_residuals, case);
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
                        let residual = r.get(at + k).copied().unwrap_or(f64::NAN);
                        (*t, v + residual / target.weight)
                    })
                    .collect();
                out.push((
                    *channel,
                    times.iter().copied().zip(values.iter().copied()).collect(),
                    achieved,
                ));
                at += times.len();
            }
            // Only the integrated stage's own problem has these.
            TargetKind::Integrated { times, .. } => at += times.len(),
            TargetKind::Final { .. } => at += 1,
            TargetKind::Force { .. } => {}
        }
    }
    out
}

/// One series target: its channel, its points and, per load case (name),
/// the designed shape's points (SI).
pub struct TargetCurves {
    /// The channel compared.
    pub channel: Channel,
    /// (t, target value).
    pub target: Vec<(f64, f64)>,
    /// (load case, (t, achieved value)) for every load case.
    pub achieved: Vec<(String, Vec<(f64, f64)>)>,
}

/// Every series target with the achieved curve of every load case (read
/// from the solver's residuals: no simulation).
pub fn target_curves(design: &DesignProblem, outcome: &DesignOutcome) -> Vec<TargetCurves> {
    let mut out: Vec<TargetCurves> = Vec::new();
    for (case, scenario) in design.scenarios.iter().enumerate() {
        for (i, (channel, target, achieved)) in scenario_series(design, outcome, case)
            .into_iter()
            .enumerate()
        {
            if out.len() <= i {
                out.push(TargetCurves {
                    channel,
                    target,
                    achieved: Vec::new(),
                });
            }
            out[i].achieved.push((scenario.name.clone(), achieved));
        }
    }
    out
}

/// How a channel is shown: the factor from its SI unit, the unit shown, the
/// quantity in words and its symbol.
fn shown(channel: Channel) -> (f64, &'static str, &'static str, &'static str) {
    match channel {
        Channel::X => (1000.0, "mm", "travel", "x"),
        Channel::V => (1000.0, "mm/s", "velocity", "v"),
        Channel::A => (1000.0, "mm/s²", "acceleration", "a"),
        Channel::Theta => (1000.0, "mrad", "contact angle", "θ"),
        Channel::Phi => (1000.0, "mrad", "turn", "φ"),
        Channel::Omega => (1.0, "rad/s", "contact angle rate", "dθ/dt"),
        Channel::ThetaDdot => (1.0, "rad/s²", "contact angle acceleration", "d²θ/dt²"),
    }
}

fn scaled(points: &[(f64, f64)], k: f64) -> Vec<(f64, f64)> {
    points.iter().map(|(t, v)| (*t, v * k)).collect()
}

/// The label of a load case's curve: its name when there are several.
fn case_label(name: &str, cases: usize) -> String {
    if cases > 1 {
        format!("achieved, {name}")
    } else {
        "achieved".into()
    }
}

/// A target against every load case's achieved curve, and the achieved
/// minus the target in the target's unit (mm for x).
fn target_figures(i: usize, c: &TargetCurves, outcome: &DesignOutcome) -> Result<[Figure; 2]> {
    let (k, unit, quantity, symbol) = shown(c.channel);
    let n = c.achieved.len();
    let names: Vec<&str> = c.achieved.iter().map(|(name, _)| name.as_str()).collect();
    let labels: Vec<String> = names.iter().map(|name| case_label(name, n)).collect();
    let mut series = vec![Series {
        label: "target",
        points: scaled(&c.target, k),
        dashed: false,
    }];
    series.extend(
        c.achieved
            .iter()
            .zip(&labels)
            .map(|((_, points), label)| Series {
                label,
                points: scaled(points, k),
                dashed: true,
            }),
    );
    let y_label = format!("{symbol} ({unit})");
    let plot = line_plot(
        &format!("{symbol}(t): target and achieved"),
        "t (s)",
        &y_label,
        &series,
    )?;
    let cases = if n > 1 {
        format!("under each of the {n} load cases ({})", names.join(", "))
    } else {
        "under the load".into()
    };
    let caption = format!(
        "Target {quantity} {symbol} against time (solid) and the designed shape's {symbol} {cases} (dashed)."
    );
    let ends = (
        c.target.first().map_or(0.0, |p| p.0),
        c.target.last().map_or(0.0, |p| p.0),
    );
    let mut errors = vec![Series {
        label: "target (zero error)",
        points: vec![(ends.0, 0.0), (ends.1, 0.0)],
        dashed: false,
    }];
    errors.extend(c.achieved.iter().zip(&labels).map(|((_, points), label)| {
        Series {
            label,
            points: points
                .iter()
                .zip(&c.target)
                .map(|((t, a), (_, v))| (*t, (a - v) * k))
                .collect(),
            dashed: true,
        }
    }));
    let residual = line_plot(
        &format!("{symbol}: achieved − target"),
        "t (s)",
        &format!("{symbol} error ({unit})"),
        &errors,
    )?;
    let s = &outcome.summary;
    let residual_caption = format!(
        "The designed shape's {quantity} minus the target, in {unit}, {cases}; RMS over every target and load case {} (tolerance {}).",
        describe_error(s.rms, &s.rms_unit),
        describe_error(s.rms_tolerance, &s.rms_unit)
    );
    let name = c.channel.name();
    Ok([
        Figure::new(format!("target_{i}_{name}.svg"), caption, plot),
        Figure::new(format!("error_{i}_{name}.svg"), residual_caption, residual),
    ])
}

/// The smallest and largest R of a shape on its domain, mm.
fn radius_range_mm(shape: &dyn Shape<f64>) -> (f64, f64) {
    radius_mm(shape)
        .iter()
        .map(|p| p.1)
        .filter(|r| r.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r), b.max(r))
        })
}

/// What a maker needs first: the shape's size, the plate's mass, the fit to
/// the target in its unit and whether the constraints hold.
fn making_table(design: &DesignProblem, outcome: &DesignOutcome) -> Vec<(String, String)> {
    let s = &outcome.summary;
    let plate_mass_kg = s.plate_mass_kg;
    let domain = Shape::<f64>::domain(&outcome.shape);
    let (lo, hi) = radius_range_mm(&outcome.shape);
    let mut t = vec![(
        "radius R".to_string(),
        format!(
            "{lo:.1} to {hi:.1} mm over θ = {:.2} to {:.2} rad ({}; {} knots)",
            domain.from,
            domain.to,
            if domain.closed { "closed" } else { "open" },
            s.knots
        ),
    )];
    let plate = match design.problem.plate {
        crate::plate::Plate::Uniform { density, thickness } => format!(
            "{plate_mass_kg:.3} kg ({:.1} mm thick at {density:.0} kg/m³)",
            thickness * 1000.0
        ),
        crate::plate::Plate::Given { .. } => format!("{plate_mass_kg:.3} kg (as given)"),
    };
    t.push(("plate mass".into(), plate));
    t.push((
        "fit to the target".into(),
        format!(
            "RMS error {} (tolerance {}): {}",
            describe_error(s.rms, &s.rms_unit),
            describe_error(s.rms_tolerance, &s.rms_unit),
            if s.rms <= s.rms_tolerance {
                "met"
            } else {
                "NOT met"
            }
        ),
    ));
    if s.scenarios.len() > 1 {
        let cases: Vec<String> = s
            .scenarios
            .iter()
            .map(|c| format!("{} {}", c.name, describe_error(c.rms, &s.rms_unit)))
            .collect();
        t.push(("RMS error per load case".into(), cases.join(", ")));
    }
    let broken: Vec<String> = s
        .constraints
        .iter()
        .filter(|c| !c.ok)
        .map(|c| c.describe())
        .collect();
    let constraints = if s.constraints.is_empty() {
        "none set".to_string()
    } else if broken.is_empty() {
        format!("all {} met", s.constraints.len())
    } else {
        format!("VIOLATED: {}", broken.join("; "))
    };
    t.push(("constraints".into(), constraints));
    if let Some(a) = s.release_angle {
        t.push(("release at".into(), format!("θ = {a:.3} rad")));
    }
    if let Some(r) = &s.robust {
        t.push(("designed for".into(), r.describe(s.rms_unit)));
    }
    if let Some(a) = &s.as_built {
        t.push(("as built".into(), as_built_text(a)));
    }
    t.push((
        "to cut it".into(),
        "shape.json in this folder: kinshape export shape.json --dxf wheel.dxf (or --svg, --stl)"
            .into(),
    ));
    t
}

/// The as-built line of the maker's table: the RMS quantiles over the
/// fresh samples and the strongest inputs.
fn as_built_text(a: &super::tolerance::AsBuilt) -> String {
    let unit = &a.rms_unit;
    let q = a
        .quantiles_text()
        .unwrap_or_else(|| "no sample could be run".to_string());
    let strongest: Vec<String> = a
        .strongest
        .iter()
        .map(|s| {
            format!(
                "{} ± {} ({})",
                s.field,
                s.swing_unit.describe(s.swing),
                describe_error(s.largest_change(), unit)
            )
        })
        .collect();
    format!(
        "{q} over {} fresh samples ({} failed, {} stopped otherwise); strongest inputs: {}",
        a.samples,
        a.failed_samples,
        a.differently_stopped,
        strongest.join(", ")
    )
}

/// The legend label of the start the solver began from.
fn start_label(prepared: &Prepared, outcome: &DesignOutcome) -> String {
    let starts = &outcome.summary.starts;
    match starts.iter().position(|s| s.kept) {
        Some(k) if k > 0 => format!(
            "start: {} (the result kept began from its perturbation {})",
            prepared.start.label, starts[k].label
        ),
        _ => format!("start: {}", prepared.start.label),
    }
}

/// The arcs the contact swept under the load cases, (from, to) in rad.
fn swept_arcs(outcome: &DesignOutcome) -> Vec<(f64, f64)> {
    let swept = &outcome.summary.determined.swept;
    swept.iter().map(|w| (w.from, w.to)).collect()
}

/// R(θ) of the designed shape, the start the solver began from and the
/// problem's shape as written, with every load case's swept arc shaded.
fn radius_figure(prepared: &Prepared, outcome: &DesignOutcome) -> Result<Figure> {
    let design = &prepared.design;
    let bands = swept_bands(&outcome.shape, &swept_arcs(outcome));
    let start = design.shape(&prepared.start.p);
    let label = start_label(prepared, outcome);
    let svg = line_plot_with_bands(
        "R(θ): designed, its start and the problem's shape",
        "θ (rad)",
        "R (mm)",
        &[
            Series {
                label: "designed",
                points: radius_mm(&outcome.shape),
                dashed: false,
            },
            Series {
                label: &label,
                points: radius_mm(&start),
                dashed: true,
            },
            Series {
                label: "problem's shape as written",
                points: radius_mm(&design.problem.shape),
                dashed: true,
            },
        ],
        &bands,
        SWEPT_LABEL,
    )?;
    Ok(Figure::new(
        "radius.svg",
        format!(
            "The radius R against the angle θ: the designed outline (solid), the {} the solver began from and the problem's own shape (dashed); shaded, the arcs the contact swept under the load cases (the part the targets shaped).",
            label.trim_start_matches("start: ")
        ),
        svg,
    ))
}

/// The design summary as (quantity, value with unit) rows.
fn design_table(s: &super::summary::DesignSummary) -> Vec<(String, String)> {
    let mut t = vec![
        ("converged".to_string(), s.converged.to_string()),
        ("stop".into(), s.stop_message.clone()),
        (
            "RMS target error".into(),
            format!(
                "{} (tolerance {})",
                describe_error(s.rms, &s.rms_unit),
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
    t.extend(item_rows(s));
    t.extend(determined_rows(&s.determined));
    t
}

/// One row per constraint, load case and start.
fn item_rows(s: &super::summary::DesignSummary) -> Vec<(String, String)> {
    let mut t = Vec::new();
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
                describe_error(sc.rms, &s.rms_unit)
            ),
        ));
    }
    for st in &s.starts {
        t.push((
            format!("start: {}", st.label),
            format!(
                "{}, RMS error {} in {} iterations{}{}",
                st.stop,
                describe_error(st.rms, &s.rms_unit),
                st.iterations,
                if st.feasible { "" } else { ", infeasible" },
                if st.kept { " (kept)" } else { "" }
            ),
        ));
    }
    t
}

/// What the targets shaped and what holds the rest.
fn determined_rows(d: &super::determined::Determined) -> Vec<(String, String)> {
    let mut t = Vec::new();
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

/// The designed shape as built (a fresh sample set of the problem's
/// uncertain inputs): the band of its motion and the tornado of its inputs.
fn as_built_figures(outcome: &DesignOutcome) -> Result<Vec<Figure>> {
    let Some(analysis) = &outcome.as_built else {
        return Ok(Vec::new());
    };
    let report = &analysis.report;
    let mut out = Vec::new();
    if let Some(svg) = super::tolerance::write::band_svg(report)? {
        out.push(Figure::new(
            "as_built.svg",
            format!("As built: the designed shape's runs over {} fresh samples of the problem's uncertain inputs, p5–p95 shaded, against the target.", report.samples),
            svg,
        ));
    }
    out.push(Figure::new(
        "as_built_tornado.svg",
        "As built: each uncertain input's first-order effect on the RMS error, at its low end (blue) and high end (red), largest first.",
        super::tolerance::write::tornado_svg(report)?,
    ));
    Ok(out)
}

/// Add every output of a design run to `output`; returns the designed
/// shape's run under the problem's own load (for trajectory.csv and the
/// report: the run the design made after its solve, not simulated again),
/// x counted as the targets count it: positive the way the shape rolls as
/// θ decreases (`Frame::ThetaDecreasing`), whichever way it goes. The
/// achieved curves are the solver's residuals at the solution.
pub fn write_design(
    output: &mut Output,
    prepared: &Prepared,
    outcome: &DesignOutcome,
) -> Result<crate::trajectory::SimOutput> {
    let design = &prepared.design;
    let summary = to_json_pretty(&outcome.summary)?;
    let designed = designed_problem(design, outcome);
    let trajectory = outcome.runs.trajectory(&designed)?.output()?;
    let mut figures = Vec::new();
    for (i, curves) in target_curves(design, outcome).iter().enumerate() {
        figures.extend(target_figures(i, curves, outcome)?);
    }
    figures.push(radius_figure(prepared, outcome)?);
    let bands = swept_bands(&outcome.shape, &swept_arcs(outcome));
    let load = crate::report::write::ReactionLoad::of(
        &design.problem.setup.fv,
        design.release(&outcome.p),
        design.duration,
    );
    figures.push(Figure::new(
        "force.svg",
        format!(
            "{} Shaded: the arcs the contact swept under the load cases.",
            caption_of("force.svg")
        ),
        crate::report::write::reaction_plot(&[("designed", &outcome.shape)], &load, &bands)?,
    ));
    figures.extend(as_built_figures(outcome)?);
    let mut table = design_table(&outcome.summary);
    table.extend(
        crate::report::write::summary_table(&trajectory.summary)
            .into_iter()
            .map(|(k, v)| (format!("designed shape: {k}"), v)),
    );
    let mut captions: Vec<(String, String)> = figures
        .iter()
        .map(|f| (f.caption.clone(), f.svg.clone()))
        .collect();
    for (n, svg) in crate::report::write::plots(&trajectory)? {
        captions.push((
            format!(
                "The designed shape's run under the problem's own load (the animation's run): {}",
                caption_of(n)
            ),
            svg,
        ));
    }
    let html = crate::report::write::run_page(
        &design.problem.name,
        &trajectory,
        &outcome.shape,
        Some(&designed.setup.fv),
        making_table(design, outcome),
        table,
        captions,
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
    for f in figures {
        output.add(f.file, f.svg);
    }
    Ok(trajectory)
}
