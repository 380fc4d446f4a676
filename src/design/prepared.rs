//! A problem's design, ready to solve: the built design problem, its
//! section as written, and the start the solver begins from.

use super::build::build_design;
use super::problem::DesignProblem;
use super::start::{Start, StartObjectives};
use super::warm_start;
use crate::error::Result;
use crate::optim::LeastSquares;
use crate::spec::DesignSpec;

/// A problem's design, ready to solve: the built design problem, its
/// section as written, and the start chosen.
pub struct Prepared {
    /// The built design problem.
    pub design: DesignProblem,
    /// The design section as written.
    pub spec: DesignSpec,
    /// The start chosen.
    pub start: Start,
}

/// Build a problem's design section (from `origin`) and choose the start.
pub fn prepare(
    problem: &crate::problem::Problem,
    design: Option<DesignSpec>,
    origin: &str,
) -> Result<Prepared> {
    let spec = design
        .ok_or_else(|| crate::error::Error::input(origin, "design", "expected a design section"))?;
    let (design, p0) = build_design(problem, &spec, origin)?;
    let start = super::admissible::rolling_start(&design, choose_start(&design, &spec, p0));
    super::admissible::refuse_hollow(&design, &start, origin)?;
    Ok(Prepared {
        design,
        spec,
        start,
    })
}

/// The problem's shape at the knots, or the KS-equation warm start when
/// asked for and better (with no more constraint violation).
pub fn choose_start(design: &DesignProblem, spec: &DesignSpec, p0: Vec<f64>) -> Start {
    let objective = |p: &[f64]| 0.5 * design.residuals(p).iter().map(|r| r * r).sum::<f64>();
    if spec.initial == crate::spec::design::Initial::WarmStart {
        if let Some(w) = warm_start::warm_start(design, &p0) {
            let (f0, fw) = (objective(&p0), objective(&w));
            // A warm start whose run fails (NaN) is no start: it is not reported.
            let objectives = StartObjectives {
                shape: Some(f0),
                warm_start: fw.is_finite().then_some(fw),
            };
            if fw < f0
                && design.constraints(&w).violation() <= design.constraints(&p0).violation() + 1e-12
            {
                return Start {
                    p: w,
                    label: "warm start from the KS equation".into(),
                    objectives,
                };
            }
            return Start {
                p: p0,
                label: "the problem's shape at the knots (better than the warm start)".into(),
                objectives,
            };
        }
    }
    Start {
        p: p0,
        label: "the problem's shape at the knots".into(),
        objectives: StartObjectives::default(),
    }
}
