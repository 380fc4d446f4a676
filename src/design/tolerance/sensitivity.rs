//! Linear sensitivities: the exact derivatives of the residuals and of the
//! end values with respect to every input, by dual-number runs (as the
//! design Jacobian: [`CHUNK`] directions per run, the runs in parallel),
//! each quoted for the input's swing (one σ, or the half-width), and the
//! linear estimate of the spread they imply.

use nalgebra::{DMatrix, DVector};
use num_dual::DualSVec64;
use rayon::prelude::*;

use super::subject::Subject;
use crate::design::problem::CHUNK;
use crate::optim::rms;
use crate::shape::Waviness;

type Dual = DualSVec64<CHUNK>;

/// The derivatives at the centre of the inputs.
pub struct Jacobians {
    /// The residuals there.
    pub residuals: Vec<f64>,
    /// ∂residuals/∂(each input's change, then each waviness coefficient).
    pub residual: DMatrix<f64>,
    /// ∂ends/∂(the same).
    pub end: DMatrix<f64>,
}

/// The dual-number runs over the inputs' directions, `CHUNK` at a time.
pub fn jacobians(subject: &Subject) -> Jacobians {
    let u = &subject.uncertainty;
    let centre: Vec<f64> = u.inputs.iter().map(|i| i.shift).collect();
    let n = u.dimensions();
    let passes: Vec<(usize, Vec<Dual>, Vec<Dual>)> = (0..n.max(1))
        .step_by(CHUNK)
        .collect::<Vec<_>>()
        .into_par_iter()
        .panic_fuse() // a cancelled analysis (`crate::cancel`) skips the passes left
        .map(|start| {
            let seed = |j: usize, value: f64| {
                let d = Dual::from_re(value);
                if j >= start && j < start + CHUNK {
                    d.derivative(j - start)
                } else {
                    d
                }
            };
            let values: Vec<Dual> = centre
                .iter()
                .enumerate()
                .map(|(j, v)| seed(j, *v))
                .collect();
            let waviness = u.waviness.as_ref().map(|w| Waviness {
                coefficients: (0..w.variances.len())
                    .map(|k| seed(centre.len() + k, 0.0))
                    .collect(),
            });
            let run = subject.run_sample(&u.realise_values(&values, waviness));
            (start, run.residuals, run.ends)
        })
        .collect();
    let real = |v: &[Dual]| v.iter().map(|d| d.re).collect::<Vec<f64>>();
    let residuals = real(&passes[0].1);
    let mut residual = DMatrix::zeros(residuals.len(), n);
    let mut end = DMatrix::zeros(passes[0].2.len(), n);
    for (start, r, e) in &passes {
        for (m, v) in [(&mut residual, r), (&mut end, e)] {
            for (i, d) in v.iter().enumerate() {
                let eps = d.eps.unwrap_generic(nalgebra::Const::<CHUNK>, nalgebra::U1);
                for k in 0..CHUNK.min(n.saturating_sub(*start)) {
                    m[(i, start + k)] = eps[k];
                }
            }
        }
    }
    Jacobians {
        residuals,
        residual,
        end,
    }
}

/// The unit a sensitivity's swing is quoted in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwingUnit {
    /// A fraction of the field's value (a `relative` input).
    Fraction,
    /// The field's own unit.
    Of(crate::uncertainty::FieldUnit),
}

impl SwingUnit {
    /// As written in tolerance.json (`fraction`, or the field's unit).
    pub fn as_str(self) -> &'static str {
        match self {
            SwingUnit::Fraction => "fraction",
            SwingUnit::Of(unit) => unit.as_str(),
        }
    }

    /// A swing as a person reads it: a fraction of the value as %, metres
    /// as mm, a ratio bare, four significant digits.
    pub fn describe(self, swing: f64) -> String {
        use crate::uncertainty::FieldUnit;
        let four = |v: f64| {
            let digits = (3 - v.abs().max(1e-300).log10().floor() as i32).clamp(0, 12) as usize;
            let text = format!("{v:.digits$}");
            if text.contains('.') {
                text.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                text
            }
        };
        match self {
            SwingUnit::Fraction => format!("{} %", four(swing * 100.0)),
            SwingUnit::Of(FieldUnit::Metre) => format!("{} mm", four(swing * 1e3)),
            SwingUnit::Of(FieldUnit::Ratio) => four(swing),
            SwingUnit::Of(unit) => format!("{} {unit}", four(swing)),
        }
    }
}

impl serde::Serialize for SwingUnit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// One input's effect, to first order.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Sensitivity {
    /// The field (`setup.friction.mu_k`, `cut.waviness`, …).
    pub field: String,
    /// The change it is quoted for: one σ or the half-width, in the field's
    /// unit (a fraction of the value when `relative`); for the waviness its σ, m.
    pub swing: f64,
    /// The unit of `swing` (`fraction` for a fraction of the field's value).
    pub swing_unit: SwingUnit,
    /// The RMS error at +swing minus the nominal RMS, in the analysis'
    /// `rms_unit` (for the waviness: the expected RMS under it minus the nominal).
    pub rms_change: f64,
    /// The RMS error at −swing minus the nominal RMS.
    pub rms_change_minus: f64,
    /// The first end channel's change at +swing, in its unit (for the
    /// waviness: the standard deviation it gives the end value).
    pub end_change: f64,
    /// 1 for the input that moves the RMS error most.
    pub rank: usize,
}

impl Sensitivity {
    /// The larger RMS change either way (what the ranking and every
    /// display of an input's effect use).
    pub fn largest_change(&self) -> f64 {
        self.rms_change.abs().max(self.rms_change_minus.abs())
    }
}

/// Each input's sensitivity, ranked by the larger RMS change either way.
pub fn sensitivities(subject: &Subject, j: &Jacobians) -> Vec<Sensitivity> {
    let u = &subject.uncertainty;
    let r0 = DVector::from_column_slice(&j.residuals);
    let base = rms(&j.residuals);
    let moved = |column: usize, by: f64| -> f64 {
        let r = &r0 + j.residual.column(column) * by;
        rms(r.as_slice()) - base
    };
    let end_row = |column: usize| j.end.get((0, column)).copied().unwrap_or(0.0);
    let mut out: Vec<Sensitivity> = u
        .inputs
        .iter()
        .enumerate()
        .map(|(c, input)| {
            let swing = input.law.swing();
            Sensitivity {
                field: input.field.name(),
                swing,
                swing_unit: if input.relative {
                    SwingUnit::Fraction
                } else {
                    SwingUnit::Of(input.field.unit())
                },
                rms_change: moved(c, swing),
                rms_change_minus: moved(c, -swing),
                end_change: end_row(c) * swing,
                rank: 0,
            }
        })
        .collect();
    if let Some(w) = &u.waviness {
        let first = u.inputs.len();
        let m = j.residuals.len().max(1) as f64;
        let (mut mean_square, mut end_var) = (base * base, 0.0);
        for (k, var) in w.variances.iter().enumerate() {
            mean_square += var * j.residual.column(first + k).norm_squared() / m;
            end_var += var * end_row(first + k).powi(2);
        }
        let change = mean_square.sqrt() - base;
        out.push(Sensitivity {
            field: crate::uncertainty::Field::CutWaviness.name(),
            swing: w.sigma,
            swing_unit: SwingUnit::Of(crate::uncertainty::FieldUnit::Metre),
            rms_change: change,
            rms_change_minus: change,
            end_change: end_var.sqrt(),
            rank: 0,
        });
    }
    let mut order: Vec<usize> = (0..out.len()).collect();
    order.sort_by(|a, b| {
        out[*b]
            .largest_change()
            .total_cmp(&out[*a].largest_change())
            .then(a.cmp(b))
    });
    for (rank, i) in order.into_iter().enumerate() {
        out[i].rank = rank + 1;
    }
    out
}

/// The covariance of every direction's change: the inputs' variances (a
/// calibration's block with its correlation), then the waviness coefficients'.
pub fn covariance(subject: &Subject) -> DMatrix<f64> {
    let u = &subject.uncertainty;
    let n = u.dimensions();
    let mut cov = DMatrix::zeros(n, n);
    for (i, input) in u.inputs.iter().enumerate() {
        cov[(i, i)] = input.law.std().powi(2);
    }
    if let Some(c) = &u.correlated {
        let corr = &c.factor * c.factor.transpose();
        let len = corr.nrows();
        for a in 0..len {
            for b in 0..len {
                let (sa, sb) = (
                    u.inputs[c.start + a].law.std(),
                    u.inputs[c.start + b].law.std(),
                );
                cov[(c.start + a, c.start + b)] = corr[(a, b)] * sa * sb;
            }
        }
    }
    if let Some(w) = &u.waviness {
        for (k, var) in w.variances.iter().enumerate() {
            let i = u.inputs.len() + k;
            cov[(i, i)] = *var;
        }
    }
    cov
}

/// The linear estimate of the spread: √E[RMS²] = √((‖r₀‖² + tr(J Σ Jᵀ))/m)
/// and the first end value's standard deviation √(gᵀ Σ g).
pub fn linear_spread(j: &Jacobians, cov: &DMatrix<f64>) -> (f64, f64) {
    let m = j.residuals.len().max(1) as f64;
    let r0: f64 = j.residuals.iter().map(|r| r * r).sum();
    let trace = (&j.residual * cov * j.residual.transpose()).trace();
    let end_std = if j.end.nrows() > 0 {
        let g = j.end.row(0).transpose();
        (g.transpose() * cov * &g)[(0, 0)].max(0.0).sqrt()
    } else {
        0.0
    };
    (((r0 + trace) / m).sqrt(), end_std)
}
