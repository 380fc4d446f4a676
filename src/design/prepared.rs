//! A problem's design, ready to solve: the built design problem, its
//! section as written, and the start the solver begins from.

use super::build::build_design;
use super::problem::DesignProblem;
use super::warm_start;
use crate::error::Result;
use crate::optim::LeastSquares;
use crate::spec::DesignSpec;

/// Where a design starts: parameters, a label, and ½‖r‖² at the problem's
/// shape and at the warm start (when asked for one).
pub struct Start {
    /// The parameters: ln R at the knots (then the release angle, if designed).
    pub p: Vec<f64>,
    /// What the start is, in words.
    pub label: String,
    /// ½‖r‖² at the problem's shape and at the warm start (when made).
    pub objectives: StartObjectives,
}

/// ½‖r‖² where a design could start, as the choice of start measured them
/// (none when no warm start was asked for: the solver measures the start).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StartObjectives {
    /// At the problem's own shape.
    pub shape: Option<f64>,
    /// At the warm start from the KS equation (None: not made, or its run failed).
    pub warm_start: Option<f64>,
}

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
