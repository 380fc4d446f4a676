//! Integrals from the release: how many times an acceleration target is
//! integrated ([`Order`]) and the trapezoidal rule that integrates a
//! target's samples and a run's alike ([`from_release`]).

use crate::scalar::Scalar;
use crate::spec::design::Channel;

/// How many times an integrated stage integrates an acceleration target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// To a rate: a to v, d²θ/dt² to ω.
    Once,
    /// To a position: a to x, d²θ/dt² to θ.
    Twice,
}

impl Order {
    /// The channel an acceleration integrates to.
    pub fn channel(self, channel: Channel) -> Channel {
        match (self, channel) {
            (Order::Once, Channel::A) => Channel::V,
            (Order::Once, Channel::ThetaDdot) => Channel::Omega,
            (Order::Twice, Channel::A) => Channel::X,
            (Order::Twice, Channel::ThetaDdot) => Channel::Theta,
            (_, other) => other,
        }
    }

    /// How many integrations: 1 or 2.
    pub fn times(self) -> u8 {
        match self {
            Order::Once => 1,
            Order::Twice => 2,
        }
    }

    /// The samples integrated this many times from the release (the
    /// trapezoidal rule, `from_release`).
    pub fn integrate<D: Scalar>(self, times: &[f64], values: &[D]) -> Option<Vec<D>> {
        let once = from_release(times, values)?;
        match self {
            Order::Once => Some(once),
            Order::Twice => from_release(times, &once),
        }
    }
}

/// ∫₀ᵗ f at each sample time by the trapezoidal rule over the samples, from a
/// value of 0 at the release (t = 0) and f(0) extrapolated linearly from the
/// first two samples: linear in the values, so the same map integrates a
/// target and a run's samples alike (on dual numbers too). `None` when the
/// samples do not start near the release (the first later than twice the
/// typical spacing) or are not increasing.
pub(super) fn from_release<D: Scalar>(times: &[f64], values: &[D]) -> Option<Vec<D>> {
    if times.len() < 3 || times.len() != values.len() {
        return None;
    }
    let spacing = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    if !(times[0] >= 0.0 && times[0] <= 2.0 * spacing && spacing > 0.0) {
        return None;
    }
    if times.windows(2).any(|w| w[1] <= w[0]) {
        return None;
    }
    let (t1, t2) = (times[0], times[1]);
    let f0 = values[0] - (values[1] - values[0]) * (t1 / (t2 - t1));
    let mut out = Vec::with_capacity(times.len());
    let (mut t, mut f, mut sum) = (0.0, f0, D::from(0.0));
    for (&tk, &fk) in times.iter().zip(values) {
        sum += (f + fk) * (0.5 * (tk - t));
        out.push(sum);
        (t, f) = (tk, fk);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_from_the_release_integrates_a_line_exactly() {
        // f = 2 + 3t sampled from t = 0.1: ∫₀ᵗ f = 2t + 1.5t², f(0) extrapolated.
        let times: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
        let values: Vec<f64> = times.iter().map(|t| 2.0 + 3.0 * t).collect();
        let got = from_release(&times, &values).unwrap();
        for (t, g) in times.iter().zip(&got) {
            assert!((g - (2.0 * t + 1.5 * t * t)).abs() < 1e-12, "{t}: {g}");
        }
    }

    #[test]
    fn twice_integrated_acceleration_converges_at_second_order() {
        // a = cos t: x = 1 − cos t from rest; the error falls 4× per halving.
        let error = |n: usize| {
            let times: Vec<f64> = (1..=n).map(|k| k as f64 / n as f64).collect();
            let a: Vec<f64> = times.iter().map(|t| t.cos()).collect();
            let v = from_release(&times, &a).unwrap();
            let x = from_release(&times, &v).unwrap();
            (x[n - 1] - (1.0 - 1f64.cos())).abs()
        };
        let (coarse, fine) = (error(50), error(100));
        assert!(fine < 1e-4 && coarse / fine > 3.5, "{coarse} → {fine}");
    }

    #[test]
    fn samples_far_from_the_release_are_not_integrated() {
        let times = [0.5, 0.6, 0.7, 0.8];
        assert!(from_release(&times, &[1.0; 4]).is_none());
    }
}
