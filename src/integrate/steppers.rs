//! One step of each method, with an interpolant over the step.

use super::system::OdeSystem;
use crate::scalar::Scalar;

/// Dormand–Prince 5(4) coefficients (Hairer, Nørsett & Wanner, Table 5.2).
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights minus 4th-order weights: the error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output coefficients (Hairer's CONTD5).
const DENSE: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// The Dormand–Prince 4th-order continuous extension at fraction s ∈ [0, 1]
/// of its step.
pub fn dopri_at<D: Scalar>(rcont: &[Vec<D>; 5], s: D) -> Vec<D> {
    let one = D::one();
    (0..rcont[0].len())
        .map(|i| {
            let [r1, r2, r3, r4, r5] = [
                rcont[0][i],
                rcont[1][i],
                rcont[2][i],
                rcont[3][i],
                rcont[4][i],
            ];
            r1 + s * (r2 + (one - s) * (r3 + s * (r4 + (one - s) * r5)))
        })
        .collect()
}

/// The cubic Hermite interpolant through the end values and slopes of a step
/// of length h, at fraction s ∈ [0, 1].
pub fn hermite_at<D: Scalar>(ends: [&[D]; 4], s: D, h: f64) -> Vec<D> {
    let [y0, f0, y1, f1] = ends;
    let one = D::one();
    let (s2, s3) = (s * s, s * s * s);
    let h00 = s3 * 2.0 - s2 * 3.0 + one;
    let h10 = s3 - s2 * 2.0 + s;
    let h01 = s2 * 3.0 - s3 * 2.0;
    let h11 = s3 - s2;
    (0..y0.len())
        .map(|i| h00 * y0[i] + h10 * f0[i] * h + h01 * y1[i] + h11 * f1[i] * h)
        .collect()
}

fn axpy<D: Scalar>(y: &[D], h: D, terms: &[(&[D], f64)]) -> Vec<D> {
    (0..y.len())
        .map(|i| {
            let mut acc = D::zero();
            for (k, a) in terms {
                if *a != 0.0 {
                    acc += k[i] * *a;
                }
            }
            y[i] + acc * h
        })
        .collect()
}

/// Buffers for allocation-free RK4 steps: the stages, and the step's end
/// state and slope (`y1`, `f1`), which the caller may swap out.
#[derive(Debug, Clone)]
pub struct Rk4Work<D> {
    k2: Vec<D>,
    k3: Vec<D>,
    k4: Vec<D>,
    stage: Vec<D>,
    /// The state at the end of the last step.
    pub y1: Vec<D>,
    /// f(t1, y1).
    pub f1: Vec<D>,
}

impl<D> Default for Rk4Work<D> {
    fn default() -> Self {
        Rk4Work {
            k2: Vec::new(),
            k3: Vec::new(),
            k4: Vec::new(),
            stage: Vec::new(),
            y1: Vec::new(),
            f1: Vec::new(),
        }
    }
}

/// `out[i] = y[i] + (Σ a_k k_k[i]) h`, summing in the order given (the
/// same rounding as the allocating form this replaces; a real h scales a
/// dual's parts as a dual with zero derivative would).
fn axpy_into<D: Scalar>(out: &mut Vec<D>, y: &[D], h: f64, terms: &[(&[D], f64)]) {
    out.clear();
    out.extend((0..y.len()).map(|i| {
        let mut acc = D::zero();
        for (k, a) in terms {
            if *a != 0.0 {
                acc += k[i] * *a;
            }
        }
        y[i] + acc * h
    }));
}

/// Classic RK4 step into `work.y1` and `work.f1` = f(t1, y1), without allocating.
pub fn rk4_into<D: Scalar>(
    sys: &dyn OdeSystem<D>,
    t: D,
    y: &[D],
    f0: &[D],
    h: f64,
    work: &mut Rk4Work<D>,
) {
    let n = y.len();
    let Rk4Work {
        k2,
        k3,
        k4,
        stage,
        y1,
        f1,
    } = work;
    for k in [&mut *k2, &mut *k3, &mut *k4, &mut *f1] {
        k.resize(n, D::zero());
    }
    axpy_into(stage, y, h, &[(f0, 0.5)]);
    sys.rhs(t + h * 0.5, stage, k2);
    axpy_into(stage, y, h, &[(k2, 0.5)]);
    sys.rhs(t + h * 0.5, stage, k3);
    axpy_into(stage, y, h, &[(k3, 1.0)]);
    sys.rhs(t + h, stage, k4);
    axpy_into(
        y1,
        y,
        h,
        &[
            (f0, 1.0 / 6.0),
            (k2, 1.0 / 3.0),
            (k3, 1.0 / 3.0),
            (k4, 1.0 / 6.0),
        ],
    );
    sys.rhs(t + h, y1, f1);
}

/// Explicit Euler step; returns y1 and f(t1, y1).
pub fn euler<D: Scalar>(
    sys: &dyn OdeSystem<D>,
    t: D,
    y: &[D],
    f0: &[D],
    h: f64,
) -> (Vec<D>, Vec<D>) {
    let y1 = axpy(y, D::from(h), &[(f0, 1.0)]);
    let mut f1 = vec![D::zero(); y.len()];
    sys.rhs(t + h, &y1, &mut f1);
    (y1, f1)
}

/// A Dormand–Prince attempt: y1, f(t1, y1) (FSAL), the scaled error norm and
/// the interpolant's coefficients (see [`dopri_at`]).
pub struct DopriStep<D> {
    pub y1: Vec<D>,
    pub f1: Vec<D>,
    pub error: f64,
    pub rcont: [Vec<D>; 5],
}

/// One Dormand–Prince 5(4) attempt of length h.
pub fn dopri<D: Scalar>(
    sys: &dyn OdeSystem<D>,
    t: D,
    y: &[D],
    f0: &[D],
    h: f64,
    rtol: f64,
    atol: f64,
) -> DopriStep<D> {
    let n = y.len();
    let hd = D::from(h);
    let mut k: Vec<Vec<D>> = vec![f0.to_vec()];
    for stage in 1..7 {
        let terms: Vec<(&[D], f64)> = (0..stage).map(|j| (k[j].as_slice(), A[stage][j])).collect();
        let ys = axpy(y, hd, &terms);
        let mut ks = vec![D::zero(); n];
        sys.rhs(t + h * C[stage], &ys, &mut ks);
        k.push(ks);
    }
    let terms: Vec<(&[D], f64)> = (0..6).map(|j| (k[j].as_slice(), A[6][j])).collect();
    let y1 = axpy(y, hd, &terms);
    let mut sum = 0.0;
    for i in 0..n {
        let e: f64 = (0..7).map(|j| E[j] * k[j][i].re()).sum::<f64>() * h;
        let scale = atol + rtol * y[i].re().abs().max(y1[i].re().abs());
        sum += (e / scale).powi(2);
    }
    let error = (sum / n as f64).sqrt();
    let r2: Vec<D> = (0..n).map(|i| y1[i] - y[i]).collect();
    let r3: Vec<D> = (0..n).map(|i| k[0][i] * h - r2[i]).collect();
    let r4: Vec<D> = (0..n).map(|i| r2[i] - k[6][i] * h - r3[i]).collect();
    let r5: Vec<D> = (0..n)
        .map(|i| (0..7).fold(D::zero(), |acc, j| acc + k[j][i] * DENSE[j]) * h)
        .collect();
    let f1 = k[6].clone();
    DopriStep {
        y1,
        f1,
        error,
        rcont: [y.to_vec(), r2, r3, r4, r5],
    }
}
