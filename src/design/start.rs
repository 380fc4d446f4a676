//! Where a design starts, as data: what the choice of start ([`super::prepared`])
//! and the admissibility checks ([`super::admissible`]) both read.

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
