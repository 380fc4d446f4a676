//! KS2's calibration carried to KS1 with its uncertainty: the eq-20
//! friction fitted on KS2's measured travel (exact model), its estimates'
//! covariance taken as correlated normal inputs, and KS1 run over samples of
//! them: the band a prediction from that calibration can honestly claim,
//! and how much of KS1's measured curve falls inside it.

use std::fmt::Write as _;

use super::cross::{Case, CrossRow, CrossValidation, Law, Reading};
use crate::design::tolerance::{analyse, Band, Subject};
use crate::error::{Error, Result};
use crate::fit::{with_parameters, Parameter};
use crate::output::Output;
use crate::report::plots::Series;
use crate::report::spread::{envelope_plot, Envelope};
use crate::uncertainty::{Calibration, Nominal, Uncertainty};

/// Samples of the carried calibration.
const SAMPLES: usize = 256;

/// What the section reports.
pub struct Carried<'a> {
    /// The KS2 → KS1 calibration carried.
    pub row: &'a CrossRow,
    /// KS1's band of x under the calibration's uncertainty.
    pub band: Band,
    /// KS1's measured samples inside the band (p5–p95), and all of them.
    pub inside: (usize, usize),
    /// Samples moved onto μ ≥ 0 or μ_k ≤ μ_s.
    pub clamped: usize,
    /// Samples that stopped otherwise than the carried prediction.
    pub differently_stopped: usize,
}

/// The carried band, from the cross-validation's KS2 → KS1 eq-20 row
/// under the exact model (None when that calibration did not run).
pub fn carried<'a>(cv: &'a CrossValidation, ks1: &Case) -> Result<Option<Carried<'a>>> {
    let Some(row) = cv
        .rows
        .iter()
        .find(|r| r.reading == Reading::Exact && r.law == Law::Eq20 && r.from == "KS2")
    else {
        return Ok(None);
    };
    let values: Vec<(Parameter, f64)> = row
        .fit
        .order
        .iter()
        .filter_map(|n| n.parse::<Parameter>().ok())
        .map(|p| (p, row.fit.params[p.name()].value))
        .filter(|(p, _)| !p.is_measurement())
        .collect();
    let mut problem = with_parameters(&row.reading.apply(&ks1.problem), &values)?;
    let calibration = Calibration {
        order: &row.fit.order,
        estimates: row
            .fit
            .order
            .iter()
            .map(|n| (row.fit.params[n].value, row.fit.params[n].std))
            .collect(),
        correlation: &row.fit.correlation,
    };
    let nominal = Nominal {
        setup: &problem.setup,
        plate: &problem.plate,
        theta0: problem.theta0,
        base: &problem.base,
    };
    problem.uncertainty = Some(Uncertainty::of_calibration(
        &calibration,
        &nominal,
        SAMPLES,
        0,
    )?);
    let subject = Subject::new(&problem, None, None, "KS1 (KS2's calibration)")?;
    let analysis = analyse(&subject, 0, &|| {})?;
    let band = analysis
        .report
        .band
        .clone()
        .ok_or_else(|| Error::Numerical("the carried prediction has no band".into()))?;
    Ok(Some(Carried {
        row,
        inside: inside(&band, ks1),
        clamped: analysis.report.clamped_samples,
        differently_stopped: analysis.report.differently_stopped,
        band,
    }))
}

/// KS1's measured x samples within the band's p5–p95 at their times (the
/// band read linearly between its times; samples outside its span left
/// out), and how many were compared.
fn inside(band: &Band, ks1: &Case) -> (usize, usize) {
    let at = |v: &[f64], t: f64| -> Option<f64> {
        let i = band.t.partition_point(|x| *x <= t);
        if i == 0 || i >= band.t.len() {
            return None;
        }
        let w = (t - band.t[i - 1]) / (band.t[i] - band.t[i - 1]);
        Some(v[i - 1] + w * (v[i] - v[i - 1]))
    };
    ks1.x
        .t
        .iter()
        .zip(&ks1.x.value)
        .filter_map(|(t, x)| Some((at(&band.p5, *t)?, at(&band.p95, *t)?, *x)))
        .fold((0, 0), |(n_in, n), (lo, hi, x)| {
            (n_in + usize::from(x >= lo && x <= hi), n + 1)
        })
}

/// The section's markdown and its plot, `cross_ks1_band.svg`.
pub fn write_carried(
    output: &mut Output,
    md: &mut String,
    cv: &CrossValidation,
    ks1: &Case,
) -> Result<()> {
    let Some(c) = carried(cv, ks1)? else {
        return Ok(());
    };
    let _ = writeln!(
        md,
        "## KS2's calibration carried to KS1, with its uncertainty\n"
    );
    let estimates: Vec<String> = c
        .row
        .fit
        .order
        .iter()
        .map(|n| {
            let e = &c.row.fit.params[n];
            // A bound the fit kept prints as 0, not as the −0.0000 of a −6e-18.
            let value = if e.value.abs() < 5e-5 { 0.0 } else { e.value };
            format!("{n} = {value:.4} ± {:.4}", e.std)
        })
        .collect();
    let (n_in, n) = c.inside;
    let last = c.band.t.len().saturating_sub(1);
    let _ = writeln!(md, "The cross-validation's eq-20 calibration on KS2's measured travel (exact model, smooth friction) gives {}, with their correlation (`cross_validation.json`). Taken as correlated normal inputs (`kinshape tolerance --from-fit`: {SAMPLES} Latin-hypercube samples, {} moved onto μ ≥ 0 or μ_k ≤ μ_s where the normal approximation reached past them), KS1 run over them gives the band below: x at t = {:.2} s between {:.3} m (p5) and {:.3} m (p95), the carried prediction {:.3} m; {} samples stop otherwise than it.\n", estimates.join(", "), c.clamped, c.band.t[last], c.band.p5[last], c.band.p95[last], c.band.nominal[last], c.differently_stopped);
    let _ = writeln!(md, "**Measured KS1 samples inside the p5–p95 band: {n_in} of {n} ({:.0} %).** That is the calibration's own uncertainty only: the model's form (friction law, rig geometry) is held fixed, so a band that misses the measurement says the form, not the coefficients, is what differs.\n", 100.0 * n_in as f64 / n.max(1) as f64);
    let _ = writeln!(md, "![KS1 band](cross_ks1_band.svg)\n");
    let curve = |v: &[f64]| {
        c.band
            .t
            .iter()
            .copied()
            .zip(v.iter().copied())
            .collect::<Vec<_>>()
    };
    let measured: Vec<(f64, f64)> = ks1
        .x
        .t
        .iter()
        .copied()
        .zip(ks1.x.value.iter().copied())
        .collect();
    let svg = envelope_plot(
        "KS1 predicted from KS2's calibration, with its uncertainty",
        "t (s)",
        "x (m)",
        &[
            Series {
                label: "measured (Fig 8)",
                points: measured,
                dashed: false,
            },
            Series {
                label: "carried prediction",
                points: curve(&c.band.nominal),
                dashed: false,
            },
            Series {
                label: "median of the samples",
                points: curve(&c.band.p50),
                dashed: true,
            },
        ],
        &Envelope {
            label: "p5–p95 over the calibration's uncertainty",
            x: &c.band.t,
            lower: &c.band.p5,
            upper: &c.band.p95,
        },
    )?;
    output.add("cross_ks1_band.svg", svg);
    Ok(())
}
