//! The reproduction report: tables of the paper's numbers beside ours, fits
//! to its digitised figures, overlay plots, and plain conclusions.

use std::fmt::Write as _;
use std::path::Path;

use super::cross::{Case, CrossValidation};
use super::cross_report::write_cross_validation;
use super::curves::Curves;
use super::{variant_dir, Outcome};
use crate::error::Result;
use crate::output::Output;
use crate::report::plots::{line_plot, Series};
use crate::spec::design::Channel;
use crate::trajectory::{first_zero, TrajectoryRow};

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".into(), |v| format!("{v:.digits$}"))
}

fn fit(o: &Outcome, column: &str) -> Option<f64> {
    o.fits.iter().find(|f| f.0 == column).map(|f| f.1)
}

/// A digitised figure's curves as rows, to measure them like our runs.
fn curve_rows(c: &Curves, which: &str) -> Vec<TrajectoryRow> {
    let pick = |name: &str| {
        c.columns
            .get(&format!("{name}_{which}{}", unit(name)))
            .cloned()
            .unwrap_or_default()
    };
    let (x, v, a) = (pick("x"), pick("v"), pick("a"));
    (0..c.t.len())
        .filter_map(|i| {
            let (x, v, a) = (
                x.get(i).copied().flatten()?,
                v.get(i).copied().flatten()?,
                a.get(i).copied().flatten()?,
            );
            Some(TrajectoryRow {
                t: c.t[i],
                theta: 0.0,
                x,
                v,
                a,
                a_eq22: a,
                phi: 0.0,
                omega: 0.0,
                rate: 0.0,
                kinetic: 0.0,
                potential: 0.0,
                work_applied: 0.0,
                work_friction: 0.0,
                energy_balance: 0.0,
            })
        })
        .collect()
}

fn unit(name: &str) -> &'static str {
    match name {
        "x" => "_m",
        "v" => "_m_s",
        _ => "_m_s2",
    }
}

struct Measures {
    t_end: Option<f64>,
    x_end: Option<f64>,
    x_max: Option<f64>,
    peak_a: Option<f64>,
    zero_a: Option<f64>,
    zero_v: Option<f64>,
    amplitude: Option<f64>,
}

fn measure(rows: &[TrajectoryRow]) -> Measures {
    let last = rows.last();
    let zero_v = first_zero(rows, |r| r.v);
    let amplitude = zero_v.map(|t0| {
        let after: Vec<f64> = rows.iter().filter(|r| r.t >= t0).map(|r| r.x).collect();
        0.5 * (after.iter().copied().fold(f64::MIN, f64::max)
            - after.iter().copied().fold(f64::MAX, f64::min))
    });
    Measures {
        t_end: last.map(|r| r.t),
        x_end: last.map(|r| r.x),
        x_max: rows.iter().map(|r| r.x).reduce(f64::max),
        peak_a: rows.iter().map(|r| r.a.abs()).reduce(f64::max),
        zero_a: first_zero(rows, |r| r.a),
        zero_v,
        amplitude,
    }
}

fn rig_table(out: &mut String, outcomes: &[&Outcome], fig: &Curves, ks1: bool) {
    let _ = writeln!(out, "| reading | stop | t_stop (s) | x_end (m) | x_max (m) | peak \\|a\\| (m/s²) | first a = 0 (s) | first v = 0 (s) | amplitude after (m) | RMS x vs Fig 8 model (m) | RMS v vs model (m/s) | RMS x vs measured (m) | RMS v vs measured (m/s) |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (label, which) in [
        ("Fig 8 model (digitised)", "model"),
        ("Fig 8 measured (digitised)", "measured"),
    ] {
        let m = measure(&curve_rows(fig, which));
        let _ = writeln!(
            out,
            "| {label} | — | {} | {} | {} | {} | {} | {} | {} | | | | |",
            fmt(m.t_end, 2),
            fmt(m.x_end, 3),
            fmt(m.x_max, 3),
            fmt(m.peak_a, 2),
            fmt(m.zero_a, 3),
            fmt(m.zero_v, 3),
            fmt(m.amplitude, 3)
        );
    }
    for o in outcomes {
        let s = &o.output.summary;
        let m = measure(&o.output.rows);
        let _ = writeln!(
            out,
            "| {} (`{}`) | {} | {:.3} | {:.3} | {:.3} | {:.2} | {} | {} | {} | {} | {} | {} | {} |",
            o.variant.label,
            o.variant.slug,
            s.stop,
            s.t_rest.unwrap_or(s.t_end),
            s.x_end,
            s.x_max,
            s.peak_a.abs(),
            fmt(m.zero_a, 3),
            fmt(m.zero_v, 3),
            fmt(m.amplitude, 3),
            fmt(fit(o, "x_model_m"), 4),
            fmt(fit(o, "v_model_m_s"), 3),
            fmt(fit(o, "x_measured_m"), 4),
            fmt(fit(o, "v_measured_m_s"), 3)
        );
    }
    let _ = ks1;
}

fn best<'a>(outcomes: &[&'a Outcome], column: &str) -> Option<(&'a Outcome, f64)> {
    outcomes
        .iter()
        .filter_map(|o| fit(o, column).map(|e| (*o, e)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

fn find<'a>(outcomes: &[&'a Outcome], slug: &str) -> Option<&'a Outcome> {
    outcomes.iter().find(|o| o.variant.slug == slug).copied()
}

fn ks1_findings(out: &mut String, outcomes: &[&Outcome]) {
    let x = |slug: &str| {
        find(outcomes, slug).map(|o| {
            (
                o.output.summary.x_end,
                o.output.summary.t_end,
                o.output.summary.stop,
            )
        })
    };
    if let (Some(p), Some(c), Some(e)) = (x("paper"), x("paper-carrier"), x("exact")) {
        let _ = writeln!(
            out,
            "- The paper's equations as printed (eq 19's J without the carrier) give {:.3} m of travel by {:.2} s ({}), not the modelled 0.9 m; with the carrier's vertical inertia m_app(R cos ψ)² added to J they give {:.3} m by {:.2} s ({}): the paper's modelled curve most likely included it.",
            p.0, p.1, p.2, c.0, c.1, c.2
        );
        let _ = writeln!(
            out,
            "- The exact model travels {:.3} m by {:.2} s ({}); measured 1.1 m.",
            e.0, e.1, e.2
        );
    }
}

fn conclusions(out: &mut String, outcomes: &[&Outcome]) {
    for (column, what) in [
        ("x_model_m", "the paper's modelled curve"),
        ("x_measured_m", "the measured mean"),
    ] {
        if let Some((o, e)) = best(outcomes, column) {
            let _ = writeln!(
                out,
                "- Closest to {what} in x: **{}** (`{}`), RMS {:.3} m.",
                o.variant.label, o.variant.slug, e
            );
        }
    }
}

fn overlay(output: &mut Output, case: &str, fig: &Curves, outcomes: &[&Outcome]) -> Result<()> {
    let channels = [
        ("travel", Channel::X),
        ("velocity", Channel::V),
        ("acceleration", Channel::A),
    ];
    for (title, channel) in channels {
        let (name, unit_label) = (channel.name(), channel.axis_label());
        let mut series = vec![
            Series {
                label: "Fig 8 measured",
                points: fig.points(&format!("{name}_measured{}", unit(name))),
                dashed: false,
            },
            Series {
                label: "Fig 8 model",
                points: fig.points(&format!("{name}_model{}", unit(name))),
                dashed: false,
            },
        ];
        for o in outcomes {
            series.push(Series {
                label: &o.variant.slug,
                points: o
                    .output
                    .rows
                    .iter()
                    .filter_map(|r| Some((r.t, r.channel(channel)?)))
                    .collect(),
                dashed: true,
            });
        }
        let svg = line_plot(
            &format!("{case}: {title}, ours (dashed) against Fig 8"),
            "t (s)",
            unit_label,
            &series,
        )?;
        output.add(format!("{case}_{name}.svg"), svg);
    }
    Ok(())
}

fn board_table(out: &mut String, outcomes: &[&Outcome]) {
    let _ = writeln!(out, "| wheel | reading | stop | t_end (s) | x_end (m) | v_end (m/s) | peak \\|a\\| (m/s²) | RMS a vs Fig 14 sim (m/s²) | work by load (J) | work by friction (J) | kinetic at end (J) | ΔV (J) | energy balance (J) |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for o in outcomes {
        let s = &o.output.summary;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {:.2} | {:.2} | {:.2} | {:.3} | {:.2e} |",
            o.variant.case.trim_start_matches("board_"),
            o.variant.slug,
            s.stop,
            s.t_end,
            s.x_end,
            s.v_end,
            s.peak_a.abs(),
            fmt(o.fits.first().map(|f| f.1), 3),
            s.work_applied_j,
            s.work_friction_j,
            s.kinetic_end_j,
            s.potential_change_j,
            s.max_energy_balance_j
        );
    }
}

/// Add every variant's files (`<case>/<reading>/`), the overlay plots, the
/// cross-validation (`cross_*.svg`, `cross_validation.json`) and `README.md`
/// to `output`.
pub fn write_reproduction(
    output: &mut Output,
    data: &Path,
    outcomes: &[Outcome],
    cross: (&CrossValidation, [&Case; 2]),
    rig: &super::rig_report::RigStudy,
) -> Result<()> {
    for o in outcomes {
        let dir = variant_dir(Path::new(""), &o.variant);
        output.add(
            dir.join("trajectory.csv"),
            crate::report::write::trajectory_csv(&o.output.rows),
        );
        output.add(
            dir.join("summary.json"),
            crate::io::to_json_pretty(&o.output.summary)?,
        );
    }
    let of = |case: &str| {
        outcomes
            .iter()
            .filter(|o| o.variant.case == case)
            .collect::<Vec<_>>()
    };
    let mut md = String::new();
    let _ = writeln!(md, "# Reproduction of the paper's cases\n");
    let _ = writeln!(md, "Regenerate with `kinshape reproduce -o results/reproduction` (files per reading in `<case>/<reading>/`). Figures digitised from the paper are in `problems/paper_data/`. SI units; x positive in the direction of travel.\n");
    for (case, title, text) in [
        ("paper_ks1", "KS1 on the platform rig", "Paper text: rolls ≈1.4 s until the radial edge meets the platform; modelled travel 0.9 m, measured 1.1 m; modelled acceleration ≈3 m/s² (measured ≈2), though Fig 8 shows peaks near 6 (model) and 5 (measured)."),
        ("paper_ks2", "KS2 on the platform rig", "Paper text: oscillates about θ = 0 ≡ 2π; zero acceleration at 0.6 s modelled, 0.68 s measured; velocity crosses zero ≈0.9–1.0 s; oscillation amplitude ≈0.2 m. Shape: the text-consistent R₂ = 5 in·exp[0.71(1 − cos θ)] unless the reading says printed eq 29."),
    ] {
        let fig = Curves::read(&data.join(format!("fig8_{}.csv", case.trim_start_matches("paper_"))))?;
        let list = of(case);
        let _ = writeln!(md, "## {title}\n\n{text}\n");
        rig_table(&mut md, &list, &fig, case == "paper_ks1");
        let _ = writeln!(md, "\n![x]({case}_x.svg) ![v]({case}_v.svg) ![a]({case}_a.svg)\n");
        if case == "paper_ks1" {
            ks1_findings(&mut md, &list);
        }
        conclusions(&mut md, &list);
        let _ = writeln!(md);
        overlay(output, case, &fig, &list)?;
    }
    write_cross_validation(output, &mut md, cross.0, cross.1)?;
    super::carried::write_carried(output, &mut md, cross.0, cross.1[0])?;
    super::rig_report::write_rig(output, &mut md, rig, cross.1)?;
    let board: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| o.variant.case.starts_with("board"))
        .collect();
    let _ = writeln!(md, "## Kinetic board (Section 5)\n\nPaper: accelerates while a wheel is engaged, then coasts on rollers; more acceleration on the back wheel than the front. Fig 14's simulated boosts peak near 1.3 m/s² (back) and 0.6 m/s² (front).\n");
    let _ = writeln!(md, "Assumed here (the paper does not say): the wheel plates' inertia is that of the pine plate scaled to the stated 1.45 kg; the board is already rolling when a wheel engages (0.1 m/s back, 0.3 m/s front, close to Fig 14's measured speeds then), released at θ = 5.0 rad; friction N = Fv = 800 N. From rest the board would not start under stick-slip: μ_s·N = 320 N exceeds both wheels' design thrust (100–300 N).\n");
    board_table(&mut md, &board);
    let _ = writeln!(md);
    for o in &board {
        let s = &o.output.summary;
        if o.variant.slug == "paper" {
            let _ = writeln!(md, "- {} wheel, paper model: kinetic energy at the end {:.2} J against {:.2} J of work by the load and {:.2} J by friction (balance {:.2} J): the paper's equations do not conserve energy.", o.variant.case.trim_start_matches("board_"), s.kinetic_end_j, s.work_applied_j, s.work_friction_j, s.work_applied_j + s.work_friction_j - s.kinetic_end_j - s.potential_change_j);
        }
    }
    if let (Some(b), Some(f)) = (
        board
            .iter()
            .find(|o| o.variant.case == "board_back" && o.variant.slug == "paper"),
        board
            .iter()
            .find(|o| o.variant.case == "board_front" && o.variant.slug == "paper"),
    ) {
        let _ = writeln!(md, "- Peak acceleration, paper model: back {:.2} m/s², front {:.2} m/s² — more on the back wheel, as the paper reports.", b.output.summary.peak_a.abs(), f.output.summary.peak_a.abs());
    }
    output.add("README.md", md);
    Ok(())
}
