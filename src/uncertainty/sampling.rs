//! Drawing samples: points of the unit cube (a Latin hypercube or a
//! scrambled Sobol sequence), mapped through each input's quantile.

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};

use super::distribution::standard_normal_quantile;
use super::field::Field;
use super::section::Uncertainty;
use crate::shape::Waviness;
use crate::spec::uncertainty::Sampling;

/// One sample: a change per scalar input and, with `cut.waviness`, one
/// random radius error.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The change of each of [`Uncertainty::inputs`], in its unit (a
    /// fraction of the value for a relative input).
    pub changes: Vec<f64>,
    /// The radius error's coefficients, m.
    pub waviness: Option<Waviness<f64>>,
    /// Whether a calibration's input was moved onto its physical edge.
    pub clamped: bool,
}

impl Uncertainty {
    /// The samples of set `set` (0: the section's own; 1, 2, …: fresh sets
    /// from other seeds, e.g. to check a robust design on samples it was
    /// not optimised on).
    pub fn draw(&self, set: u64) -> Vec<Sample> {
        self.draw_n(self.samples, set)
    }

    /// `n` samples of set `set`.
    pub fn draw_n(&self, n: usize, set: u64) -> Vec<Sample> {
        let seed = self
            .seed
            .wrapping_add(set.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let cube = match self.sampling {
            Sampling::Lhs => latin_hypercube(n, self.dimensions(), seed),
            Sampling::Sobol => sobol(n, self.dimensions(), seed),
        };
        cube.iter().map(|u| self.sample_at(u)).collect()
    }

    /// The sample at a point `u` of the unit cube: each independent input
    /// through its quantile, a calibration's inputs through the normal
    /// quantile and their correlation, each waviness coefficient through
    /// its normal quantile.
    fn sample_at(&self, u: &[f64]) -> Sample {
        let n = self.inputs.len();
        let mut changes: Vec<f64> = self
            .inputs
            .iter()
            .zip(u)
            .map(|(input, u)| input.shift + input.law.quantile(*u))
            .collect();
        if let Some(c) = &self.correlated {
            let z: Vec<f64> = u[c.start..n]
                .iter()
                .map(|u| standard_normal_quantile(*u))
                .collect();
            for (i, change) in changes[c.start..].iter_mut().enumerate() {
                let input = &self.inputs[c.start + i];
                let x: f64 = (0..=i).map(|j| c.factor[(i, j)] * z[j]).sum();
                *change = input.shift + input.law.std() * x;
            }
        }
        let clamped = self.clamp_to_domain(&mut changes);
        let waviness = self.waviness.as_ref().map(|w| Waviness {
            coefficients: w
                .variances
                .iter()
                .zip(&u[n..])
                .map(|(v, u)| v.sqrt() * standard_normal_quantile(*u))
                .collect(),
        });
        Sample {
            changes,
            waviness,
            clamped,
        }
    }

    /// Move each clamped input's value onto its physical edge, and a
    /// calibrated μ_k above a calibrated μ_s down to it; whether any moved.
    fn clamp_to_domain(&self, changes: &mut [f64]) -> bool {
        let mut moved = false;
        for (input, change) in self.inputs.iter().zip(changes.iter_mut()) {
            if input.clamped {
                let value = input.value(*change);
                let edge = input.field.clamp(value);
                if edge != value {
                    *change = edge - input.nominal;
                    moved = true;
                }
            }
        }
        let at = |f: Field| self.inputs.iter().position(|i| i.field == f && i.clamped);
        if let (Some(s), Some(k)) = (at(Field::MuS), at(Field::MuK)) {
            let (mu_s, mu_k) = (
                self.inputs[s].value(changes[s]),
                self.inputs[k].value(changes[k]),
            );
            if mu_k > mu_s {
                changes[k] = mu_s - self.inputs[k].nominal;
                moved = true;
            }
        }
        moved
    }
}

/// `n` points of a Latin hypercube in `dim` dimensions: in every
/// dimension one point in each of the n strata, at a uniform place inside
/// it, the strata in a random order (PCG-64 from `seed`).
fn latin_hypercube(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut points = vec![vec![0.0; dim]; n];
    let mut strata: Vec<usize> = (0..n).collect();
    for d in 0..dim {
        strata.shuffle(&mut rng);
        for (point, stratum) in points.iter_mut().zip(&strata) {
            let jitter: f64 = rng.random();
            point[d] = (*stratum as f64 + jitter) / n as f64;
        }
    }
    points
}

/// The first `n` points of an Owen-scrambled Sobol sequence (Burley 2020)
/// in `dim` ≤ 256 dimensions, scrambled by `seed`; each coordinate moved
/// to the middle of its 2⁻²⁴ cell (the sequence is in f32).
fn sobol(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    let seed = (seed ^ (seed >> 32)) as u32;
    (0..n as u32)
        .map(|i| {
            (0..dim as u32)
                .map(|d| f64::from(sobol_burley::sample(i, d, seed)) + 0.5 / f64::from(1u32 << 24))
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_latin_hypercube_has_one_point_in_every_stratum() {
        let n = 50;
        let points = latin_hypercube(n, 3, 7);
        for d in 0..3 {
            let mut seen = vec![false; n];
            for p in &points {
                let k = (p[d] * n as f64).floor() as usize;
                assert!(!seen[k], "stratum {k} twice in dimension {d}");
                seen[k] = true;
            }
        }
        assert_eq!(
            points,
            latin_hypercube(n, 3, 7),
            "the same seed, the same points"
        );
        assert_ne!(points, latin_hypercube(n, 3, 8));
    }

    #[test]
    fn sobol_points_fill_the_cube_evenly() {
        // 256 points: every one of the 16 intervals of each axis holds 16.
        let points = sobol(256, 4, 3);
        for d in 0..4 {
            let mut counts = [0; 16];
            for p in &points {
                assert!(p[d] > 0.0 && p[d] < 1.0);
                counts[(p[d] * 16.0) as usize] += 1;
            }
            assert!(counts.iter().all(|c| *c == 16), "{counts:?}");
        }
    }
}
