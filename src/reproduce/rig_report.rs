//! The reproduction's "rig as built" sections: the geometry and release
//! alone (no friction law), the resistance each measured curve implies
//! (inverse dynamics), and the declared model's cross-validation with the
//! geometry, release and measurement offsets unknown.

use std::fmt::Write as _;

use serde::Serialize;

use super::cross::{declared_both, points, Case, DeclaredFit, DeclaredRow};
use super::curves::Curves;
use super::inverse::{implied, Implied, MIN_SPEED};
use super::rig::{ks1_geometry, ks2_geometry, Ks1Geometry, Ks2Geometry};
use crate::error::Result;
use crate::fit::FitReport;
use crate::output::Output;
use crate::report::plots::{line_plot, Series};
use crate::spec::design::Channel;

/// Releases KS1's travel is tabulated for, rad.
const KS1_RELEASES: [f64; 4] = [6.0, 6.1, 6.2, std::f64::consts::TAU];
/// Points the declared model has to reach in both directions, m RMS in x.
pub const TARGET_RMS_X: f64 = 0.08;

/// Everything the rig sections report.
#[derive(Debug, Clone)]
pub struct RigStudy {
    /// KS1: travel to the corner against release and scale.
    pub ks1: Ks1Geometry,
    /// KS2: equilibrium and the measured swing.
    pub ks2: Option<Ks2Geometry>,
    /// Inverse dynamics per shape and geometry hypothesis.
    pub implied: Vec<Implied>,
    /// The declared model in both directions.
    pub declared: Vec<DeclaredRow>,
}

/// KS2's speeding-up phase: up to its first measured turning point.
fn speeding_up(study: &RigStudy) -> f64 {
    study
        .ks2
        .as_ref()
        .and_then(|g| g.turning_points.first())
        .map_or(f64::INFINITY, |p| p.0)
}

/// Compute the study from the two cases and their figures.
pub fn rig_study(ks1: &Case, ks2: &Case, fig: [&Curves; 2]) -> Result<RigStudy> {
    let measured_end = ks1.x.value.last().copied().unwrap_or(f64::NAN);
    let g1 = ks1_geometry(&ks1.problem, &KS1_RELEASES, measured_end);
    let raw = |f: &Curves, c: &str| f.points(c);
    let g2 = ks2_geometry(
        &ks2.problem,
        &raw(fig[1], "x_measured_m"),
        &raw(fig[1], "v_measured_m_s"),
    );
    let mut hyps: Vec<(&'static str, &Case, &Curves, f64, f64)> =
        vec![("KS1", ks1, fig[0], 1.0, ks1.problem.theta0)];
    if let Some((t0, _, x)) = g1.travel.iter().find(|t| t.0 == ks1.problem.theta0) {
        hyps.push(("KS1", ks1, fig[0], g1.scale_for(*x), *t0));
    }
    if let Some((t0, _, x)) = g1.travel.last() {
        hyps.push(("KS1", ks1, fig[0], g1.scale_for(*x), *t0));
    }
    hyps.push(("KS2", ks2, fig[1], 1.0, ks2.problem.theta0));
    if let Some(t0) = g2.as_ref().and_then(|g| g.release_for_measured) {
        hyps.push(("KS2", ks2, fig[1], 1.0, t0));
    }
    let mut list = Vec::new();
    for (name, case, f, s, t0) in hyps {
        let cols = ["x_measured_m", "v_measured_m_s", "a_measured_m_s2"].map(|c| f.points(c));
        list.push(implied(
            name,
            &case.problem,
            (s, t0),
            [&cols[0], &cols[1], &cols[2]],
        )?);
    }
    Ok(RigStudy {
        ks1: g1,
        ks2: g2,
        implied: list,
        declared: declared_both(ks1, ks2)?,
    })
}

fn geometry(md: &mut String, s: &RigStudy) {
    let _ = writeln!(
        md,
        "## The rig as built: geometry and release, no friction law\n"
    );
    let _ = writeln!(md, "Without slip the platform moves p = R sin ψ per radian of body rotation and the body turns κ = 1 + ψ' per radian of contact angle, so the travel between two contact angles is X = ∫ p κ dθ, whatever the friction. A shape scaled by s on R has the same ψ, κ and corner angles, so it travels s·X: **KS1's end point fixes s·X(θ₀), not s and θ₀ apart.**\n");
    let _ = writeln!(md, "| KS1 release θ₀ (rad) | contact at the corner (rad) | no-slip travel X (m) | scale s for the measured {:.3} m |", s.ks1.measured_end);
    let _ = writeln!(md, "|---|---|---|---|");
    for (t0, c, x) in &s.ks1.travel {
        let _ = writeln!(
            md,
            "| {t0:.4} | {c:.4} | {x:.4} | {:.4} |",
            s.ks1.scale_for(*x)
        );
    }
    let _ = writeln!(
        md,
        "\n- dX/dθ₀ at θ₀ = 6.1: {:.3} m/rad ({:+.1} cm per 0.1 rad).",
        s.ks1.travel_per_rad,
        s.ks1.travel_per_rad * 10.0
    );
    let _ = writeln!(md, "- With the contact at π/4 (the text's \"rolled to π/4\") the radial edge's corner would be {:.3} m below the platform: the printed spiral cannot roll there; its corner touches at θ = {:.3} rad.", -s.ks1.corner_at_quarter_pi, s.ks1.travel.first().map_or(f64::NAN, |t| t.1));
    if let Some(g) = &s.ks2 {
        let _ = writeln!(md, "- KS2: the exact model's equilibrium is at θ = {:.4} rad; released at rest at θ₀ = {:.2} rad it lies {:.3} m of no-slip travel away. The measured mean starts at {:.4} m moving at {:.3} m/s (the figure's t = 0 is not the release); its turning points are {}; their midpoint, {:.3} m, is where the measured swing centres (Coulomb friction shifts that by its band).",
            g.equilibrium, g.theta0, g.travel_to_equilibrium, g.start.0, g.start.1,
            g.turning_points.iter().take(3).map(|(t, x)| format!("{x:.3} m at {t:.2} s")).collect::<Vec<_>>().join(", "),
            g.measured_equilibrium);
        match g.release_for_measured {
            Some(t0) => {
                let _ = writeln!(md, "- For the equilibrium to lie {:.3} m from the release, the printed KS2 would have to be released at θ₀ = {t0:.3} rad (or the shape be {:.3} times as large from 3.6 rad).", g.measured_equilibrium, g.measured_equilibrium / g.travel_to_equilibrium);
            }
            None => {
                let _ = writeln!(
                    md,
                    "- No release of the printed KS2 puts its equilibrium {:.3} m away.",
                    g.measured_equilibrium
                );
            }
        }
    }
    let _ = writeln!(md);
}

/// The range over the hypotheses of one shape of a statistic of its points.
fn range(s: &RigStudy, case: &str, f: &dyn Fn(&Implied) -> f64) -> (f64, f64) {
    s.implied
        .iter()
        .filter(|h| h.case == case)
        .map(f)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// What the inverse dynamics say, in two lines.
fn summary(md: &mut String, s: &RigStudy, until: f64) {
    let all = f64::INFINITY;
    let (k1, k2) = (
        range(s, "KS1", &|h| h.mean_mu(all)),
        range(s, "KS2", &|h| h.mean_mu(until)),
    );
    let (b1, b2) = (
        range(s, "KS1", &|h| h.slope_fit(all).1),
        range(s, "KS2", &|h| h.slope_fit(until).1),
    );
    let _ = writeln!(md, "\n- Mean implied μ_eff (N = Fv): KS1 {:.3}–{:.3}, KS2 {:.3}–{:.3} over the hypotheses above: the two shapes need different resistance at the same speeds under every geometry tried here.", k1.0, k1.1, k2.0, k2.1);
    let _ = writeln!(md, "- Slope of μ_eff against |q/p|: KS1 {:.3}–{:.3}, KS2 {:.3}–{:.3}. A rail friction μ_rail N_c|q| adds about μ_rail·|q/p| to μ_eff, so a common positive slope would point to it; the slope depends on the geometry hypothesis as much as on the shape.", b1.0, b1.1, b2.0, b2.1);
}

fn inverse(output: &mut Output, md: &mut String, s: &RigStudy) -> Result<()> {
    let until = speeding_up(s);
    let _ = writeln!(
        md,
        "## Inverse dynamics: the resistance each measured curve implies\n"
    );
    let _ = writeln!(md, "Each measured instant is read through the exact model: the travel fixes the contact angle (no slip, the figure's x = 0 at the release), the measured v and a fix q̇ and q̈, and the resistance is what the equation of motion lacks, Q_r = M q̈ − drive(θ, q̇). As a coefficient along the motion μ_eff = −Q_r sign(v)/(N p), with N = Fv (the paper's normal; μ_eff with the dynamic track load N_c + m_plat g in the plots' second series). Only |v| ≥ {MIN_SPEED} m/s; KS2 over its speeding-up phase (t ≤ {until:.2} s, its first turning point) for the means and lines.\n");
    let _ = writeln!(md, "| shape | scale s | θ₀ (rad) | points | mean μ_eff (N = Fv) | mean μ_eff (N_c + m_plat g) | μ_eff = a + b·\\|q/p\\|: a | b |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for h in &s.implied {
        let lim = if h.case == "KS2" {
            until
        } else {
            f64::INFINITY
        };
        let (a, b) = h.slope_fit(lim);
        let track: Vec<f64> = h
            .points
            .iter()
            .filter(|p| p.t <= lim)
            .map(|p| p.mu_track)
            .collect();
        let mean_track = track.iter().sum::<f64>() / track.len().max(1) as f64;
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.3} | {} | {:.3} | {:.3} | {:.3} | {:.3} |",
            h.case,
            h.scale,
            h.theta0,
            h.points.iter().filter(|p| p.t <= lim).count(),
            h.mean_mu(lim),
            mean_track,
            a,
            b
        );
    }
    summary(md, s, until);
    let _ = writeln!(
        md,
        "\n![μ against speed](inverse_mu_speed.svg) ![μ against |q/p|](inverse_mu_slope.svg)\n"
    );
    let labels: Vec<String> = s
        .implied
        .iter()
        .map(|h| format!("{} s = {:.3}, θ₀ = {:.3}", h.case, h.scale, h.theta0))
        .collect();
    for (file, title, xlabel, pick) in [
        (
            "inverse_mu_speed.svg",
            "implied μ_eff (N = Fv) against speed",
            "|v| (m/s)",
            0usize,
        ),
        (
            "inverse_mu_slope.svg",
            "implied μ_eff (N = Fv) against |q/p| = |dy_O/dx|",
            "|q/p|",
            1,
        ),
    ] {
        let mut series = Vec::new();
        for (h, label) in s.implied.iter().zip(&labels) {
            let mut pts: Vec<(f64, f64)> = h
                .points
                .iter()
                .map(|p| (if pick == 0 { p.v.abs() } else { p.slope }, p.mu_fv))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            series.push(Series {
                label,
                points: pts,
                dashed: h.case == "KS2",
            });
        }
        output.add(file, line_plot(title, xlabel, "μ_eff", &series)?);
    }
    Ok(())
}

fn fitted(fit: &FitReport) -> String {
    fit.order
        .iter()
        .map(|n| {
            let e = &fit.params[n];
            format!(
                "{n} = {:.4} ± {:.4}{}",
                e.value,
                e.std,
                if e.identified { "" } else { " †" }
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn strongest(fit: &FitReport) -> String {
    let mut best = (0.0, 0, 0);
    for i in 0..fit.order.len() {
        for j in 0..i {
            let c = fit.correlation[i][j];
            if c.abs() > f64::abs(best.0) {
                best = (c, i, j);
            }
        }
    }
    if fit.order.len() < 2 {
        return "—".into();
    }
    format!("{}–{} {:.2}", fit.order[best.1], fit.order[best.2], best.0)
}

/// "a–b 0.98, …": the pairs of estimates with |correlation| ≥ 0.9.
fn tied(fit: &FitReport) -> Option<String> {
    let mut out = Vec::new();
    for i in 0..fit.order.len() {
        for j in 0..i {
            let c = fit.correlation[i][j];
            if c.abs() >= 0.9 {
                out.push(format!("{}–{} {c:.2}", fit.order[i], fit.order[j]));
            }
        }
    }
    (!out.is_empty()).then(|| out.join(", "))
}

fn fit_row(md: &mut String, what: &str, r: &DeclaredRow, f: &DeclaredFit) {
    let _ = writeln!(
        md,
        "| {} → {} | {what} | {} | {:.4} | {:.3} | {}, {:.3} | {:.1e} | {} | {} in {} |",
        r.from,
        r.to,
        fitted(&f.fit),
        f.rms_x,
        f.rms_v,
        f.stop.0,
        f.stop.1,
        f.fit.singular_values.last().copied().unwrap_or(f64::NAN),
        strongest(&f.fit),
        f.fit.stop_message,
        f.fit.iterations
    );
}

fn declared(output: &mut Output, md: &mut String, s: &RigStudy, cases: [&Case; 2]) -> Result<()> {
    let _ = writeln!(
        md,
        "## Cross-validation of the declared model: the rig as built\n"
    );
    let _ = writeln!(md, "One declared model in both directions: the exact Lagrangian model with smooth friction; the track's friction eq 20 acting with the dynamic contact load N_c + m_plat g (N_c = Σ m(g + ÿ) of the carrier and plate, solved with q̈ each step); a rail friction μ_rail·N_c against the carrier's vertical motion; each shape's scale s on R and release θ₀ unknown; the measured curve's time offset τ (its t = 0 after the release) and x offset δ unknown. The rig's parameters (μ_s, μ_k, C_f, μ_rail) are calibrated with the shape's own unknowns on one shape's measured x, then carried to the other: first with the other shape as printed (s = 1, its file's θ₀, no offsets), then with only that shape's s, θ₀, τ, δ fitted to its own curve and the rig's parameters held. † marks an estimate the data do not identify (standard error ≥ 50 % of the value; for τ and δ ≥ 0.01 s or m); σ_min/σ_max is the smallest relative singular value.\n");
    let _ = writeln!(md, "| direction | fit | estimates | RMS x (m) | RMS v (m/s) | stop, x_end (m) | σ_min/σ_max | strongest correlation | solver |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for r in &s.declared {
        fit_row(md, "calibration (rig + own unknowns)", r, &r.calibration);
        let _ = writeln!(md, "| {} → {} | prediction, {} as printed | rig from {} | {:.4} | {:.3} | {}, {:.3} | | | |", r.from, r.to, r.to, r.from, r.as_printed.rms_x, r.as_printed.rms_v, r.as_printed.stop.tag(), r.as_printed.x_end);
        fit_row(
            md,
            "prediction, own s, θ₀, τ, δ fitted, rig held",
            r,
            &r.refit,
        );
    }
    let _ = writeln!(md);
    for r in &s.declared {
        let f = &r.calibration.fit;
        let loose: Vec<&str> = f
            .order
            .iter()
            .filter(|n| !f.params[*n].identified)
            .map(String::as_str)
            .collect();
        let _ = writeln!(md, "- Calibration on {}: {}; pairs the data trade against each other (|correlation| ≥ 0.9): {}.", r.from,
            if loose.is_empty() { "every estimate identified".to_string() } else { format!("not identified: {}", loose.join(", ")) },
            tied(f).unwrap_or_else(|| "none".into()));
    }
    for r in &s.declared {
        let ok = r.refit.rms_x <= TARGET_RMS_X;
        let _ = writeln!(md, "- {} → {}: as printed {:.3} m RMS x; with {}'s own geometry, release and offsets fitted and the rig held, {:.3} m ({} the {:.2} m target).", r.from, r.to, r.as_printed.rms_x, r.to, r.refit.rms_x, if ok { "within" } else { "outside" }, TARGET_RMS_X);
    }
    let both = s.declared.iter().all(|r| r.refit.rms_x <= TARGET_RMS_X);
    let printed = s
        .declared
        .iter()
        .all(|r| r.as_printed.rms_x <= TARGET_RMS_X);
    let _ = writeln!(
        md,
        "- {}",
        if printed {
            "The declared model predicts each shape from the other within the target with the shapes as printed.".to_string()
        } else if both {
            format!("As printed, the declared model does not predict the other shape within {TARGET_RMS_X:.2} m; it does once that shape's own scale, release and offsets are read from its curve. The resistance then transfers, but the geometry and release of each run are not known from the paper: they have to be measured (the cut profile's radii, the contact angle and the instant of release on the recording) before the prediction can be made without looking at the curve it predicts.")
        } else {
            format!("The data cannot decide: no declared model here predicts both directions within {TARGET_RMS_X:.2} m. The rig's friction trades against each shape's scale, release and time offset (the correlations above), so one measured x(t) per shape cannot separate a resistance law from the geometry. Needed: the cut profiles' radii (s), the contact angle at release and the instant of release on each recording (θ₀, τ), and the carrier's vertical position or the contact load against time (N_c, which separates the track's friction from the rails').")
        }
    );
    declared_plots(output, s, cases)?;
    let _ = writeln!(
        md,
        "\n![KS1](declared_ks1_x.svg) ![KS2](declared_ks2_x.svg)\n"
    );
    Ok(())
}

/// Each shape's measured x beside the declared model's curves (calibrated on
/// it, or predicted for it with its own geometry refitted).
fn declared_plots(output: &mut Output, s: &RigStudy, cases: [&Case; 2]) -> Result<()> {
    for case in cases {
        let slug = case.name.to_lowercase();
        let mut series = vec![Series {
            label: "measured (Fig 8)",
            points: case
                .x
                .t
                .iter()
                .copied()
                .zip(case.x.value.iter().copied())
                .collect(),
            dashed: false,
        }];
        let mut labels = Vec::new();
        for r in &s.declared {
            let (f, what) = if r.from == case.name {
                (&r.calibration, "calibrated")
            } else {
                (&r.refit, "predicted, own geometry refit")
            };
            let pts: Vec<(f64, f64)> = points(&f.rows, Channel::X)
                .into_iter()
                .map(|(t, x)| (t - f.offsets.0, x + f.offsets.1))
                .collect();
            labels.push((
                format!("declared model, {what} ({} → {})", r.from, r.to),
                pts,
            ));
        }
        series.extend(labels.iter().map(|(l, p)| Series {
            label: l,
            points: p.clone(),
            dashed: true,
        }));
        output.add(
            format!("declared_{slug}_x.svg"),
            line_plot(
                &format!("{}: x, measured and the declared model", case.name),
                "t (s)",
                Channel::X.axis_label(),
                &series,
            )?,
        );
    }
    Ok(())
}

/// The declared model's fits as JSON (`rig_cross_validation.json`).
#[derive(Serialize)]
struct DeclaredJson<'a> {
    from: &'a str,
    to: &'a str,
    calibration: &'a FitReport,
    predicted_as_printed_rms_x_m: f64,
    refit: &'a FitReport,
    refit_rms_x_m: f64,
}

/// Write the three sections into `md` and their plots and JSON into `output`.
pub fn write_rig(
    output: &mut Output,
    md: &mut String,
    s: &RigStudy,
    cases: [&Case; 2],
) -> Result<()> {
    geometry(md, s);
    inverse(output, md, s)?;
    declared(output, md, s, cases)?;
    let json: Vec<DeclaredJson> = s
        .declared
        .iter()
        .map(|r| DeclaredJson {
            from: r.from,
            to: r.to,
            calibration: &r.calibration.fit,
            predicted_as_printed_rms_x_m: r.as_printed.rms_x,
            refit: &r.refit.fit,
            refit_rms_x_m: r.refit.rms_x,
        })
        .collect();
    output.add(
        "rig_cross_validation.json",
        crate::io::to_json_pretty(&json)?,
    );
    Ok(())
}
