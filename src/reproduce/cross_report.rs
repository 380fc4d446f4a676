//! The cross-validation section of the reproduction: the table, the
//! identifiability of each calibration, overlay plots and what limits the
//! prediction, all computed from the runs.

use std::fmt::Write as _;

use serde::Serialize;

use super::cross::{points, Case, CrossRow, CrossValidation, Law, Reading};
use crate::error::Result;
use crate::fit::IDENTIFIED_RELATIVE_STD;
use crate::output::Output;
use crate::report::plots::{line_plot, Series};
use crate::simulate::StopReason;
use crate::spec::design::Channel;

/// A value for a table, with −0 and rounding noise shown as 0.
fn num(v: f64, digits: usize) -> String {
    let v = if v.abs() < 0.5 * 10f64.powi(-(digits as i32)) {
        0.0
    } else {
        v
    };
    format!("{v:.digits$}")
}

/// "0.343 ± 0.050" or, for a parameter the data do not identify,
/// "0.033 ± 0.086 †" (± — where the data do not move it at all).
fn estimate(row: &CrossRow, name: &str) -> String {
    let e = &row.fit.params[name];
    let digits = if e.value.abs() >= 10.0 { 2 } else { 3 };
    let std = if e.std > 0.0 {
        num(e.std, digits)
    } else {
        "—".into()
    };
    format!(
        "{} = {} ± {}{}",
        name,
        num(e.value, digits),
        std,
        if e.identified { "" } else { " †" }
    )
}

/// The largest |correlation| between two different parameters, and which.
fn strongest_correlation(row: &CrossRow) -> Option<(f64, &str, &str)> {
    let c = &row.fit.correlation;
    let mut best: Option<(f64, &str, &str)> = None;
    for (i, line) in c.iter().enumerate() {
        for (j, r) in line.iter().enumerate().skip(i + 1) {
            if best.is_none_or(|b| r.abs() > b.0.abs()) {
                best = Some((*r, &row.fit.order[i], &row.fit.order[j]));
            }
        }
    }
    best
}

#[derive(Serialize)]
struct RowJson<'a> {
    reading: &'static str,
    law: &'static str,
    calibrated_on: &'static str,
    predicted: &'static str,
    fit: &'a crate::fit::FitReport,
    rms_x_calibration_m: f64,
    rms_x_predicted_m: f64,
    rms_v_predicted_m_s: f64,
    predicted_stop: &'static str,
    predicted_x_end_m: f64,
}

#[derive(Serialize)]
struct BaselineJson {
    reading: &'static str,
    case: &'static str,
    rms_x_m: f64,
    rms_v_m_s: f64,
    stop: &'static str,
    x_end_m: f64,
}

#[derive(Serialize)]
struct CrossJson<'a> {
    rows: Vec<RowJson<'a>>,
    paper_coefficients: Vec<BaselineJson>,
}

/// The section's markdown; its plots and `cross_validation.json` go into `output`.
pub fn write_cross_validation(
    output: &mut Output,
    md: &mut String,
    cv: &CrossValidation,
    cases: [&Case; 2],
) -> Result<()> {
    let _ = writeln!(
        md,
        "## Cross-validation: calibrate on one shape, predict the other\n"
    );
    let _ = writeln!(md, "Friction is calibrated on the measured travel x(t) of one shape (Fig 8, every 0.01 s, x taken from its value at t = 0: KS2's mean curve starts at 21.5 mm), then the *other* shape is simulated with those parameters and no further fitting. Both model readings use smooth friction (tanh(v/0.01 m/s)): under stick–slip a calibration meets a jump wherever static friction starts to hold. Standard errors from the Jacobian at the solution, cov = σ²(JᵀJ)⁻¹; † marks a parameter the data do not identify (standard error ≥ {:.0} % of its value, or no effect at all); σ_min/σ_max is the smallest singular value of the Jacobian in relative parameters. The friction laws beside eq 20 are documented in `src/friction.rs` (Stribeck with its own viscous coefficient, after Armstrong-Hélouvry et al. 1994; a rolling-resistance torque e·N at the contact).\n", IDENTIFIED_RELATIVE_STD * 100.0);
    let _ = writeln!(
        md,
        "**The paper's coefficients** (μ_s = 0.35, μ_k = 0.125, C_f = 9 s/m), no fitting:\n"
    );
    let _ = writeln!(
        md,
        "| reading | shape | RMS x vs measured (m) | RMS v vs measured (m/s) | stop | x_end (m) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for b in &cv.baselines {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            b.reading.label(),
            b.case,
            num(b.prediction.rms_x, 4),
            num(b.prediction.rms_v, 3),
            b.prediction.stop.tag(),
            num(b.prediction.x_end, 3)
        );
    }
    let _ = writeln!(md, "\n**Calibrated, then cross-predicted:**\n");
    let _ = writeln!(md, "| reading | law | calibrated on → predicted | fitted | RMS x on the calibration shape (m) | RMS x predicted (m) | RMS v predicted (m/s) | predicted stop, x_end (m) | σ_min/σ_max | strongest correlation | solver |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &cv.rows {
        let fitted: Vec<String> = r.fit.order.iter().map(|n| estimate(r, n)).collect();
        let corr = strongest_correlation(r)
            .map_or("—".into(), |(c, a, b)| format!("{a}–{b} {}", num(c, 2)));
        let _ = writeln!(
            md,
            "| {} | {} | {} → {} | {} | {} | {} | {} | {}, {} | {:.1e} | {} | {} in {} |",
            r.reading.label(),
            r.law.label(),
            r.from,
            r.to,
            fitted.join("; "),
            num(r.calibrated.rms_x, 4),
            num(r.predicted.rms_x, 4),
            num(r.predicted.rms_v, 3),
            r.predicted.stop.tag(),
            num(r.predicted.x_end, 3),
            r.fit.singular_values.last().copied().unwrap_or(0.0),
            corr,
            r.fit.stop_message,
            r.fit.iterations
        );
    }
    let _ = writeln!(md);
    findings(md, cv, cases);
    for case in cases {
        plots(output, cv, case)?;
        let slug = case.name.to_lowercase();
        let _ = write!(
            md,
            "![{} x](cross_{slug}_x.svg) ![{} v](cross_{slug}_v.svg) ",
            case.name, case.name
        );
    }
    let _ = writeln!(md, "\n");
    let json = cross_json(cv);
    output.add("cross_validation.json", crate::io::to_json_pretty(&json)?);
    Ok(())
}

/// cross_validation.json: every calibration and the paper's coefficients' runs.
fn cross_json(cv: &CrossValidation) -> CrossJson<'_> {
    CrossJson {
        rows: cv
            .rows
            .iter()
            .map(|r| RowJson {
                reading: r.reading.slug(),
                law: r.law.slug(),
                calibrated_on: r.from,
                predicted: r.to,
                fit: &r.fit,
                rms_x_calibration_m: r.calibrated.rms_x,
                rms_x_predicted_m: r.predicted.rms_x,
                rms_v_predicted_m_s: r.predicted.rms_v,
                predicted_stop: r.predicted.stop.tag(),
                predicted_x_end_m: r.predicted.x_end,
            })
            .collect(),
        paper_coefficients: cv
            .baselines
            .iter()
            .map(|b| BaselineJson {
                reading: b.reading.slug(),
                case: b.case,
                rms_x_m: b.prediction.rms_x,
                rms_v_m_s: b.prediction.rms_v,
                stop: b.prediction.stop.tag(),
                x_end_m: b.prediction.x_end,
            })
            .collect(),
    }
}

/// Plain statements from the numbers: the best cross-prediction, whether any
/// law beats the paper's coefficients, and what limits the prediction.
fn findings(md: &mut String, cv: &CrossValidation, cases: [&Case; 2]) {
    best_prediction(md, cv);
    each_direction(md, cv, cases);
    laws_that_earn_a_place(md, cv);
    what_limits_ks1(md, cv, cases[0]);
    what_limits_ks2(md, cv, cases);
    let _ = writeln!(md);
}

/// The paper's coefficients' RMS x on `case` under `reading`.
fn baseline(cv: &CrossValidation, reading: Reading, case: &str) -> Option<f64> {
    cv.baselines
        .iter()
        .find(|b| b.reading == reading && b.case == case)
        .map(|b| b.prediction.rms_x)
}

/// The best cross-prediction of all, beside the paper's coefficients.
fn best_prediction(md: &mut String, cv: &CrossValidation) {
    let baseline = |reading: Reading, case: &str| baseline(cv, reading, case);
    if let Some(best) = cv.best() {
        let _ = writeln!(
            md,
            "- Best cross-prediction: **{} → {}, {}, {}**: RMS x {} m, RMS v {} m/s (the paper's coefficients on {} under that reading: {} m).",
            best.from,
            best.to,
            best.reading.label(),
            best.law.label(),
            num(best.predicted.rms_x, 3),
            num(best.predicted.rms_v, 3),
            best.to,
            baseline(best.reading, best.to).map_or("—".into(), |v| num(v, 3))
        );
    }
}

/// Each direction's calibrations and best prediction.
fn each_direction(md: &mut String, cv: &CrossValidation, [ks1, ks2]: [&Case; 2]) {
    let baseline = |reading: Reading, case: &str| baseline(cv, reading, case);
    for (from, to) in [(ks1.name, ks2.name), (ks2.name, ks1.name)] {
        let rows: Vec<&CrossRow> = cv.rows.iter().filter(|r| r.from == from).collect();
        let Some(best) = rows
            .iter()
            .min_by(|a, b| a.predicted.rms_x.total_cmp(&b.predicted.rms_x))
        else {
            continue;
        };
        let paper = baseline(best.reading, to).unwrap_or(f64::NAN);
        let fit_on = rows
            .iter()
            .map(|r| r.calibrated.rms_x)
            .fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            md,
            "- {from} → {to}: calibrations follow {from} to {} m RMS, and the best predicts {to} to {} m ({}, {}), against {} m with the paper's coefficients under that reading: {}.",
            num(fit_on, 3),
            num(best.predicted.rms_x, 3),
            best.reading.label(),
            best.law.label(),
            num(paper, 3),
            if best.predicted.rms_x < paper {
                "calibrating on the other shape helps"
            } else {
                "a fit to one shape predicts the other worse than the paper's own coefficients"
            }
        );
    }
}

/// Which laws earn a place: better predictions than eq 20, in both directions.
fn laws_that_earn_a_place(md: &mut String, cv: &CrossValidation) {
    // Which laws earn a place: better predictions than eq 20, in both directions.
    for law in [Law::Viscous, Law::Rolling, Law::ReleaseAngle] {
        let gains: Vec<f64> = cv
            .rows
            .iter()
            .filter(|r| r.law == law)
            .filter_map(|r| {
                cv.rows
                    .iter()
                    .find(|e| e.law == Law::Eq20 && e.reading == r.reading && e.from == r.from)
                    .map(|e| e.predicted.rms_x - r.predicted.rms_x)
            })
            .collect();
        let better = gains.iter().filter(|g| **g > 1e-3).count();
        let _ = writeln!(
            md,
            "- {}: predicts the other shape better than eq 20 (by > 1 mm RMS) in {} of {} calibrations{}",
            law.label(),
            better,
            gains.len(),
            if better == gains.len() && !gains.is_empty() {
                "."
            } else {
                ": not added to the problem schema."
            }
        );
    }
}

/// The no-slip geometry caps KS1's travel where the corner touches.
fn what_limits_ks1(md: &mut String, cv: &CrossValidation, ks1: &Case) {
    // The no-slip geometry caps KS1's travel where the corner touches.
    let corner: Vec<(Reading, f64)> = Reading::ALL
        .iter()
        .filter_map(|reading| {
            cv.rows
                .iter()
                .filter(|r| r.reading == *reading && r.to == ks1.name)
                .map(|r| &r.predicted)
                .chain(
                    cv.baselines
                        .iter()
                        .filter(|b| b.reading == *reading && b.case == ks1.name)
                        .map(|b| &b.prediction),
                )
                .filter(|p| matches!(p.stop, StopReason::EdgeCorner { .. }))
                .map(|p| p.x_end)
                .next()
                .map(|x| (*reading, x))
        })
        .collect();
    let measured_max = ks1
        .x
        .value
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    if !corner.is_empty() {
        let list: Vec<String> = corner
            .iter()
            .map(|(r, x)| format!("{} m ({})", num(*x, 3), r.label()))
            .collect();
        let _ = writeln!(
            md,
            "- What limits KS1: rolling without slip, the contact reaches the radial edge's corner after {} of platform travel, whatever the friction; {} m was measured. No friction law can close that gap: the shape must slip or keep moving after the corner touches (the platform coasting on its bearings), which these models do not have.",
            list.join(" or "),
            num(measured_max, 3)
        );
    }
}

/// KS2, released near its balance, moves only when μ_s is low.
fn what_limits_ks2(md: &mut String, cv: &CrossValidation, [ks1, ks2]: [&Case; 2]) {
    let measured_ks2 = ks2
        .x
        .value
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let stalled: Vec<f64> = cv
        .rows
        .iter()
        .filter(|r| r.to == ks2.name)
        .map(|r| r.predicted.x_end)
        .collect();
    if let Some(max) = stalled.iter().copied().reduce(f64::max) {
        let _ = writeln!(
            md,
            "- What limits KS2: released at θ₀ = {} rad, close to where its drive balances friction, KS2 moves only when μ_s is low; the calibrations on KS1 need μ_s ≥ {} and leave KS2 at x_end ≤ {} m, against {} m measured. KS2's release is the most sensitive input of the pair.",
            num(ks2.problem.theta0, 2),
            num(
                cv.rows
                    .iter()
                    .filter(|r| r.from == ks1.name)
                    .map(|r| r.fit.params["mu_s"].value)
                    .fold(f64::INFINITY, f64::min),
                2
            ),
            num(max, 3),
            num(measured_ks2, 3)
        );
    }
}

/// x and v of one shape: measured, the paper's coefficients and the
/// cross-predictions with eq 20 under both readings, and the best law.
fn plots(output: &mut Output, cv: &CrossValidation, case: &Case) -> Result<()> {
    let slug = case.name.to_lowercase();
    let best = cv
        .rows
        .iter()
        .filter(|r| r.to == case.name && r.law != Law::Eq20)
        .min_by(|a, b| a.predicted.rms_x.total_cmp(&b.predicted.rms_x));
    for (channel, measured) in [(Channel::X, &case.x), (Channel::V, &case.v)] {
        let mut labels: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for b in cv.baselines.iter().filter(|b| b.case == case.name) {
            labels.push((
                format!("paper's coefficients, {}", b.reading.slug()),
                points(&b.prediction.rows, channel),
            ));
        }
        for r in cv
            .rows
            .iter()
            .filter(|r| r.to == case.name && r.law == Law::Eq20)
            .chain(best)
        {
            labels.push((
                format!("from {}, {}, {}", r.from, r.law.slug(), r.reading.slug()),
                points(&r.predicted.rows, channel),
            ));
        }
        let mut series = vec![Series {
            label: "measured (Fig 8)",
            points: measured
                .t
                .iter()
                .copied()
                .zip(measured.value.iter().copied())
                .collect(),
            dashed: false,
        }];
        series.extend(labels.iter().map(|(label, points)| Series {
            label,
            points: points.clone(),
            dashed: true,
        }));
        let svg = line_plot(
            &format!(
                "{}: {}, measured and cross-predicted",
                case.name,
                channel.name()
            ),
            "t (s)",
            channel.axis_label(),
            &series,
        )?;
        output.add(format!("cross_{slug}_{}.svg", channel.name()), svg);
    }
    Ok(())
}
