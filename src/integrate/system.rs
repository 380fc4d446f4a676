//! The system every stepper and the driver integrate: a leaf they share.

/// dy/dt = f(t, y).
pub trait OdeSystem<D> {
    /// Number of state variables.
    fn dim(&self) -> usize;
    /// Write f(t, y) into `dy`.
    fn rhs(&self, t: D, y: &[D], dy: &mut [D]);
}
