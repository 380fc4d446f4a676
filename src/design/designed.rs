//! The designed shape's runs after the solve: each load case simulated
//! once, and what the design reports of its motion (the swept arcs,
//! trajectory.csv, the designer's run) read from those runs, never
//! simulated again. Per-case errors and the report's achieved curves need
//! no run at all: they are the solver's own residuals at the solution
//! ([`DesignProblem::case_residuals`]).

use rayon::prelude::*;

use super::problem::DesignProblem;
use crate::error::Result;
use crate::problem::Problem;
use crate::simulate::Run;
use crate::trajectory::{Frame, Trajectory};

/// The run under the problem's own load.
#[derive(Debug, Clone)]
pub enum OwnLoad {
    /// A load case is the problem's load unchanged: its run (an index into
    /// [`DesignedRuns::cases`]).
    Case(usize),
    /// No load case is: a run of its own.
    Separate(Run<f64>),
}

/// The designed shape's runs, each made once after the solve.
#[derive(Debug, Clone)]
pub struct DesignedRuns {
    /// One run per load case, in the order of the design's scenarios
    /// (sampled at the output times and the target times, with the work
    /// integrals).
    pub cases: Vec<Run<f64>>,
    /// The run under the problem's own load (the one trajectory.csv shows).
    pub own_load: OwnLoad,
}

impl DesignedRuns {
    /// Simulate every load case once at the solution `p` (in parallel), and
    /// the problem's own load when no case is it.
    pub fn simulate(design: &DesignProblem, p: &[f64]) -> Self {
        let cases: Vec<Run<f64>> = design
            .scenarios
            .par_iter()
            .panic_fuse() // a cancelled solve (`crate::cancel`) skips the cases left
            .map(|s| design.designed_run(&s.setup, p))
            .collect();
        let own_load = match design.scenarios.iter().position(|s| s.problem_load) {
            Some(i) => OwnLoad::Case(i),
            None => OwnLoad::Separate(design.designed_run(&design.problem.setup, p)),
        };
        DesignedRuns { cases, own_load }
    }

    /// Evaluations made, in the unit of the solver's residual evaluations
    /// (each runs every load case): one, and one more when the problem's
    /// own load is not a load case.
    pub fn evaluations(&self) -> usize {
        match self.own_load {
            OwnLoad::Case(_) => 1,
            OwnLoad::Separate(_) => 2,
        }
    }

    /// The run under the problem's own load.
    pub fn own_load(&self) -> &Run<f64> {
        match &self.own_load {
            OwnLoad::Case(i) => &self.cases[*i],
            OwnLoad::Separate(run) => run,
        }
    }

    /// The run under the problem's own load as a trajectory of `designed`
    /// (the problem with the designed shape: [`super::report::designed_problem`]),
    /// x counted as the targets count it (`Frame::ThetaDecreasing`).
    pub fn trajectory<'a>(&self, designed: &'a Problem) -> Result<Trajectory<'a>> {
        crate::trajectory::of_run(designed, self.own_load().clone(), Frame::ThetaDecreasing)
    }
}
