//! A tolerance analysis' files: tolerance.json, tolerance.csv (one row per
//! sample), band.svg (the target with the samples' p5–p95 band), tornado.svg
//! (each input's effect on the RMS error) and report.html.

use std::fmt::Write as _;

use super::{Analysis, Subject, ToleranceReport};
use crate::error::Result;
use crate::io::to_json_pretty;
use crate::output::Output;
use crate::report::plots::Series;
use crate::report::spread::{envelope_plot, tornado_plot, Bar, Envelope};
use crate::spec::design::Channel;
use crate::spec::error_unit::ErrorUnit;

/// Add every file of the analysis to `output`.
pub fn write_tolerance(output: &mut Output, subject: &Subject, analysis: &Analysis) -> Result<()> {
    let report = &analysis.report;
    output.add("tolerance.json", to_json_pretty(report)?);
    output.add("tolerance.csv", samples_csv(subject, analysis));
    let mut plots = Vec::new();
    if let Some(svg) = band_svg(report)? {
        output.add("band.svg", svg.clone());
        plots.push(("The target, the nominal run and the p5–p95 band of the samples' runs (the median dashed).".to_string(), svg));
    }
    let tornado = tornado_svg(report)?;
    output.add("tornado.svg", tornado.clone());
    plots.push((
        "Each input's effect on the RMS error, to first order: at its low end (blue) and its high end (red), largest first.".to_string(),
        tornado,
    ));
    output.add("report.html", report_page(subject, report, plots)?);
    Ok(())
}

/// One row per sample: its inputs' values (in their units), its RMS error,
/// the end value, and whether it ran and stopped as the nominal run did.
fn samples_csv(subject: &Subject, analysis: &Analysis) -> String {
    let u = &subject.uncertainty;
    let report = &analysis.report;
    let mut out = String::from("sample");
    for input in &u.inputs {
        let _ = write!(
            out,
            ",{}_{}",
            input.field.name(),
            unit_tag(input.field.unit().as_str())
        );
    }
    if u.waviness.is_some() {
        out.push_str(",cut.waviness_rms_m");
    }
    let _ = writeln!(
        out,
        ",rms_{},end_{}_{},status",
        unit_tag(report.rms_unit.as_str()),
        report.end_channel.name(),
        unit_tag(&report.end_unit)
    );
    for (i, r) in analysis.results.iter().enumerate() {
        let _ = write!(out, "{i}");
        for (input, change) in u.inputs.iter().zip(&r.sample.changes) {
            let _ = write!(out, ",{:.9e}", input.value(*change));
        }
        if let Some(w) = &r.sample.waviness {
            let c = &w.coefficients;
            let mean_square = c[0] * c[0] + c[1..].iter().map(|x| x * x).sum::<f64>() / 2.0;
            let _ = write!(out, ",{:.6e}", mean_square.sqrt());
        }
        let status = match (r.failure, r.stopped_as_nominal) {
            (Some(why), _) => format!("failed:{why}"),
            (None, true) => "ok".into(),
            (None, false) => "stopped_differently".into(),
        };
        let cell = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.9e}"));
        let _ = writeln!(
            out,
            ",{},{},{status}",
            cell(r.rms),
            cell(r.ends.first().copied().filter(|_| r.rms.is_some()))
        );
    }
    out
}

/// A unit as a column-name suffix: `m`, `m_s`, `kg_m3`, `1`.
fn unit_tag(unit: &str) -> String {
    unit.replace('/', "_").replace('²', "2").replace('³', "3")
}

/// The target with the samples' p5–p95 band (None without a series target).
pub fn band_svg(report: &ToleranceReport) -> Result<Option<String>> {
    let Some(band) = &report.band else {
        return Ok(None);
    };
    let channel = Channel::from_name(&band.channel).unwrap_or(Channel::X);
    let (k, unit) = ErrorUnit::of(channel).shown();
    let scaled = |v: &[f64]| v.iter().map(|x| x * k).collect::<Vec<f64>>();
    let (lower, upper, p50) = (scaled(&band.p5), scaled(&band.p95), scaled(&band.p50));
    let curve = |v: &[f64]| {
        band.t
            .iter()
            .copied()
            .zip(v.iter().map(|x| x * k))
            .collect()
    };
    let series = [
        Series {
            label: "target",
            points: curve(&band.target),
            dashed: false,
        },
        Series {
            label: "nominal run",
            points: curve(&band.nominal),
            dashed: false,
        },
        Series {
            label: "median of the samples",
            points: band.t.iter().copied().zip(p50).collect(),
            dashed: true,
        },
    ];
    let svg = envelope_plot(
        &format!(
            "{} — {} as built ({} samples)",
            report.name, band.channel, report.samples
        ),
        "t (s)",
        &format!("{} ({unit})", band.channel),
        &series,
        &Envelope {
            label: "p5–p95 of the samples",
            x: &band.t,
            lower: &lower,
            upper: &upper,
        },
    )?;
    Ok(Some(svg))
}

/// Each input's first-order effect on the RMS error, largest first.
pub fn tornado_svg(report: &ToleranceReport) -> Result<String> {
    let (k, unit) = report.rms_unit.shown();
    let mut ranked: Vec<_> = report.sensitivities.iter().collect();
    ranked.sort_by_key(|s| s.rank);
    let bars: Vec<Bar> = ranked
        .iter()
        .map(|s| Bar {
            label: format!("{} ± {}", s.field, s.swing_unit.describe(s.swing)),
            low: s.rms_change_minus * k,
            high: s.rms_change * k,
        })
        .collect();
    tornado_plot(
        &format!("{} — what moves the RMS error", report.name),
        &format!("change of the RMS error ({unit})"),
        &bars,
    )
}

fn report_page(
    subject: &Subject,
    report: &ToleranceReport,
    plots: Vec<(String, String)>,
) -> Result<String> {
    let unit = report.rms_unit;
    let q = |f: fn(&super::Quantiles) -> f64| {
        report
            .rms_quantiles
            .as_ref()
            .map_or("no sample ran".to_string(), |q| unit.describe(f(q)))
    };
    let mut making = vec![
        (
            "nominal RMS error".to_string(),
            unit.describe(report.nominal_rms),
        ),
        ("RMS error, median of the samples".to_string(), q(|q| q.p50)),
        (
            "RMS error, 90 % of the samples below".to_string(),
            q(|q| q.p90),
        ),
        (
            "RMS error, 95 % of the samples below".to_string(),
            q(|q| q.p95),
        ),
        (
            "samples".to_string(),
            format!(
                "{} ({} failed, {} stopped otherwise than the nominal run)",
                report.samples, report.failed_samples, report.differently_stopped
            ),
        ),
    ];
    if let Some(top) = report.sensitivities.iter().find(|s| s.rank == 1) {
        making.push((
            "strongest input".to_string(),
            format!(
                "{} (± {} moves the RMS error by {})",
                top.field,
                top.swing_unit.describe(top.swing),
                unit.describe(top.largest_change())
            ),
        ));
    }
    let table = sensitivity_rows(report);
    let trajectory = crate::trajectory::run_problem(&subject_problem(subject), None)?;
    let scene = match subject.design.problem.setup.rig {
        crate::model::Rig::Ground => crate::report::html::Scene::Ground,
        crate::model::Rig::Platform { .. } => crate::report::html::Scene::Platform,
    };
    let page = crate::report::html::Page {
        title: &format!("{} — will it work as built?", report.name),
        shape: &subject.shape,
        rows: &trajectory.rows,
        scene,
        travel_direction: trajectory.summary.travel_direction,
        load: Some(&subject.design.problem.setup.fv),
        making,
        table,
        plots,
    };
    Ok(crate::report::html::report_html(&page))
}

/// The problem as written, with the analysed shape: the run the report animates.
fn subject_problem(subject: &Subject) -> crate::problem::Problem {
    let mut problem = subject.design.problem.clone();
    problem.shape = subject.shape.clone();
    problem
}

/// One row per input: its swing and its first-order effects.
fn sensitivity_rows(report: &ToleranceReport) -> Vec<(String, String)> {
    let mut ranked: Vec<_> = report.sensitivities.iter().collect();
    ranked.sort_by_key(|s| s.rank);
    let unit = report.rms_unit;
    let (k, end_unit) = ErrorUnit::of(report.end_channel).shown();
    let mut rows: Vec<(String, String)> = ranked
        .iter()
        .map(|s| {
            (
                format!(
                    "{}. {} ± {}",
                    s.rank,
                    s.field,
                    s.swing_unit.describe(s.swing)
                ),
                format!(
                    "RMS error {} / {} at the high / low end; {} at the end {:+.3} {end_unit}",
                    signed(unit, s.rms_change),
                    signed(unit, s.rms_change_minus),
                    report.end_channel.name(),
                    s.end_change * k
                ),
            )
        })
        .collect();
    rows.push((
        "linear estimate against the samples".into(),
        format!(
            "√E[RMS²] {} linear, {} sampled; {} at the end σ {:.3} {end_unit} linear, {:.3} {end_unit} sampled{}",
            unit.describe(report.linear.rms),
            unit.describe(report.linear.rms_sampled),
            report.end_channel.name(),
            report.linear.end_std * k,
            report.linear.end_std_sampled * k,
            if report.linear.reliable {
                ""
            } else {
                " (unreliable: some samples failed or stopped otherwise than the nominal run)"
            }
        ),
    ));
    rows
}

fn signed(unit: ErrorUnit, v: f64) -> String {
    let text = unit.describe(v.abs());
    if v < 0.0 {
        format!("−{text}")
    } else {
        format!("+{text}")
    }
}
