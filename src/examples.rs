//! Example measurement files the program makes itself from documented
//! synthetic models (no external data), for the shipped problems and the
//! README tour. A fixed-seed generator keeps them reproducible.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Result;
use crate::output::Output;
use crate::signal::{differentiate, filtfilt_lowpass};

/// A small deterministic generator (64-bit LCG) with uniform and Gaussian draws.
pub struct Noise(u64);

impl Noise {
    /// A generator with this seed.
    pub fn new(seed: u64) -> Self {
        Noise(seed)
    }

    /// Uniform on (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Normal with standard deviation `sigma` (Box–Muller).
    pub fn gaussian(&mut self, sigma: f64) -> f64 {
        sigma * (-2.0 * self.uniform().ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos()
    }
}

/// Vertical ground reaction of a walker over one stance, N: a double hump
/// with peaks ≈ 1.1 body weight and a 0.8 BW valley at mid-stance.
pub fn stance_force(body_mass: f64, t: f64, stance: f64) -> f64 {
    let w = body_mass * crate::model::GRAVITY;
    if !(0.0..=stance).contains(&t) {
        return 0.0;
    }
    let s = std::f64::consts::PI * t / stance;
    w * (1.178 * s.sin() + 0.378 * (3.0 * s).sin())
}

/// Wii Balance Board loads under the back and front wheels while a user of
/// `weight` N rocks with a 2.6 s period: 50 Hz, quantised to 5 N (the board's
/// resolution) with ±2 N of noise.
pub fn wii_board_csv(weight: f64, seconds: f64, noise: &mut Noise) -> String {
    let mut out = String::from("t,back_N,front_N\n");
    let n = (seconds * 50.0) as usize;
    for k in 0..=n {
        let t = k as f64 / 50.0;
        let share = 0.5 + 0.45 * (std::f64::consts::TAU * t / 2.6).sin();
        let mut q = |f: f64| (((f + 4.0 * (noise.uniform() - 0.5)) / 5.0).round() * 5.0).max(0.0);
        let (back, front) = (q(weight * share), q(weight * (1.0 - share)));
        let _ = writeln!(out, "{t:.2},{back:.0},{front:.0}");
    }
    out
}

/// A force-plate stance for a 75 kg walker: 100 Hz, ±5 N noise.
pub fn stance_csv(body_mass: f64, stance: f64, noise: &mut Noise) -> String {
    let mut out = String::from("t,fv\n");
    let n = (stance * 100.0).round() as usize;
    for k in 0..=n {
        let t = k as f64 / 100.0;
        let f = (stance_force(body_mass, t, stance) + 5.0 * (2.0 * noise.uniform() - 1.0)).max(0.0);
        let _ = writeln!(out, "{t:.2},{f:.1}");
    }
    out
}

/// Motion capture of a platform at 120 Hz: x(t) from a simulated trajectory
/// plus 0.5 mm marker noise, v and a by the paper's processing (first-order
/// Butterworth 10 Hz, zero phase, then central differences).
pub fn motion_csv(t: &[f64], x: &[f64], noise: &mut Noise) -> String {
    let (t, x) = crate::signal::resample(t, x, 1.0 / 120.0);
    let measured: Vec<f64> = x.iter().map(|v| v + noise.gaussian(5e-4)).collect();
    let v = filtfilt_lowpass(&differentiate(&measured, 1.0 / 120.0), 10.0, 120.0);
    let a = differentiate(&v, 1.0 / 120.0);
    let mut out = String::from("t,x,v,a\n");
    for i in 0..t.len() {
        let _ = writeln!(
            out,
            "{:.6},{:.6},{:.6},{:.6}",
            t[i], measured[i], v[i], a[i]
        );
    }
    out
}

/// Add every example file to `output`, simulating KS1 from `problems`.
pub fn write_examples(output: &mut Output, problems: &Path) -> Result<Vec<String>> {
    let mut noise = Noise::new(20161208);
    let ks1 = crate::problem::read_problem(&problems.join("paper_ks1.json"))?;
    let run = crate::trajectory::run_problem(&ks1, Some(crate::model::ModelKind::Exact))?;
    let (t, x): (Vec<f64>, Vec<f64>) = run.rows.iter().map(|r| (r.t, r.x)).unzip();
    let files = [
        ("wii_board.csv", wii_board_csv(800.0, 6.0, &mut noise)),
        ("gems_stance.csv", stance_csv(75.0, 0.6, &mut noise)),
        ("ks1_motion.csv", motion_csv(&t, &x, &mut noise)),
    ];
    let mut names = Vec::new();
    for (name, text) in files {
        output.add(name, text);
        names.push(name.to_string());
    }
    Ok(names)
}

/// Most people in a synthetic cohort.
pub const MAX_COHORT: usize = 10_000;

/// One synthetic person: body mass, walking speed and, for some, a paretic
/// side (after a stroke: lower peak loads and longer stance on that side).
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// The person's identifier (`p001`, …).
    pub id: String,
    /// Body mass, kg.
    pub body_mass_kg: f64,
    /// Belt-like target speed of the wheel, m/s.
    pub speed_m_s: f64,
    /// "left" or "right", if hemiparetic.
    pub paretic: Option<&'static str>,
}

/// A reproducible cohort of `n` people: masses 50–110 kg, target speeds
/// 0.20–0.30 m/s, one in three hemiparetic (random side).
pub fn cohort(n: usize, seed: u64) -> Vec<Person> {
    let mut noise = Noise::new(seed);
    (0..n)
        .map(|i| {
            let body_mass_kg = (50.0 + 60.0 * noise.uniform()).round();
            let speed_m_s = ((0.20 + 0.10 * noise.uniform()) * 100.0).round() / 100.0;
            let paretic = (i % 3 == 2).then(|| {
                if noise.uniform() < 0.5 {
                    "left"
                } else {
                    "right"
                }
            });
            Person {
                id: format!("p{:03}", i + 1),
                body_mass_kg,
                speed_m_s,
                paretic,
            }
        })
        .collect()
}

/// A continuous force-plate recording of one side of `person` walking:
/// 100 Hz, 0.3 s of standing off the plate, then `steps` stances (0.6 s
/// ± 3 %, 1.1 s cycle) with ±5 N noise; on a paretic side the peaks are 20 %
/// lower and the stance 15 % longer.
pub fn walk_csv(person: &Person, side: &str, steps: usize, noise: &mut Noise) -> String {
    let paretic = person.paretic == Some(side);
    let (load, stretch) = if paretic { (0.8, 1.15) } else { (1.0, 1.0) };
    let mut stances = Vec::new();
    let mut at = 0.3;
    for _ in 0..steps {
        let stance = 0.6 * stretch * (1.0 + 0.03 * (2.0 * noise.uniform() - 1.0));
        stances.push((at, stance));
        at += 1.1 * stretch;
    }
    let total = at + 0.2;
    let mut out = String::from("t,fv\n");
    for k in 0..=(total * 100.0).round() as usize {
        let t = k as f64 / 100.0;
        let f: f64 = stances
            .iter()
            .map(|(s, d)| load * stance_force(person.body_mass_kg, t - s, *d))
            .sum();
        let f = (f + 5.0 * (2.0 * noise.uniform() - 1.0)).max(0.0);
        let _ = writeln!(out, "{t:.2},{f:.1}");
    }
    out
}

/// Add a cohort of `n` people to `output`: `recordings/<id>-<side>.csv`
/// (four steps each) and `manifest.csv` (id, side, body_mass_kg, recording,
/// speed_m_s, ramp_s, paretic: yes on a hemiparetic person's paretic side,
/// which asks for 80 % of the speed).
pub fn write_cohort(output: &mut Output, n: usize) -> Result<Vec<String>> {
    if !(1..=MAX_COHORT).contains(&n) {
        return Err(crate::error::field_error(
            "cohort",
            format!("expected 1 to {MAX_COHORT} people, got {n}"),
        ));
    }
    let mut noise = Noise::new(20161208 + n as u64);
    let mut manifest = String::from("id,side,body_mass_kg,recording,speed_m_s,ramp_s,paretic\n");
    for person in cohort(n, 1729) {
        for side in ["left", "right"] {
            let file = format!("recordings/{}-{side}.csv", person.id);
            output.add(&file, walk_csv(&person, side, 4, &mut noise));
            let paretic = person.paretic == Some(side);
            let speed = if paretic {
                0.8 * person.speed_m_s
            } else {
                person.speed_m_s
            };
            let _ = writeln!(
                manifest,
                "{},{side},{},{file},{speed:.3},0.08,{}",
                person.id,
                person.body_mass_kg,
                if paretic { "yes" } else { "no" }
            );
        }
    }
    output.add("manifest.csv", manifest);
    Ok(vec![
        "manifest.csv".into(),
        format!("recordings/ ({} files)", 2 * n),
    ])
}
