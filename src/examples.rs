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

/// One side of a synthetic walk: 100 Hz samples (forces to 0.1 N, the
/// files' resolution) and each stance's (start s, duration s).
#[derive(Debug, Clone, PartialEq)]
pub struct Walk {
    /// Times, s.
    pub t: Vec<f64>,
    /// Vertical ground reaction, N.
    pub fv: Vec<f64>,
    /// Each stance's start and duration, s.
    pub stances: Vec<(f64, f64)>,
}

/// A continuous force-plate recording of one side of `person` walking:
/// 100 Hz, 0.3 s of standing off the plate, then `steps` stances (0.6 s
/// ± 3 %, 1.1 s cycle) with ±5 N noise; on a paretic side the peaks are 20 %
/// lower and the stance 15 % longer.
pub fn walk(person: &Person, side: &str, steps: usize, noise: &mut Noise) -> Walk {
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
    let (mut t, mut fv) = (Vec::new(), Vec::new());
    for k in 0..=(total * 100.0).round() as usize {
        let time = k as f64 / 100.0;
        let f: f64 = stances
            .iter()
            .map(|(s, d)| load * stance_force(person.body_mass_kg, time - s, *d))
            .sum();
        let f = (f + 5.0 * (2.0 * noise.uniform() - 1.0)).max(0.0);
        t.push(time);
        // The value a CSV reader gets back, so every format holds the same numbers.
        fv.push(format!("{f:.1}").parse().unwrap_or(f));
    }
    Walk { t, fv, stances }
}

/// [`walk`] as a CSV of `t` s and `fv` N.
pub fn walk_csv(person: &Person, side: &str, steps: usize, noise: &mut Noise) -> String {
    csv_of(&walk(person, side, steps, noise))
}

fn csv_of(w: &Walk) -> String {
    let mut out = String::from("t,fv\n");
    for (t, f) in w.t.iter().zip(&w.fv) {
        let _ = writeln!(out, "{t:.2},{f:.1}");
    }
    out
}

/// How much later the right foot's walk starts in a two-foot file, in
/// 10 ms samples: half a cycle, so the feet alternate as in walking.
const RIGHT_DELAY: usize = 55;

/// Both sides' walks on one time axis, the right foot's [`RIGHT_DELAY`]
/// later (the shorter padded with 0 N).
fn both(left: &Walk, right: &Walk) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = left.t.len().max(right.t.len() + RIGHT_DELAY);
    let t: Vec<f64> = (0..n).map(|k| k as f64 / 100.0).collect();
    let mut fl = left.fv.clone();
    fl.resize(n, 0.0);
    let mut fr = vec![0.0; RIGHT_DELAY];
    fr.extend(&right.fv);
    fr.resize(n, 0.0);
    (t, fl, fr)
}

/// A person's walk as a C3D file: an instrumented split-belt treadmill,
/// plate 1 under the left foot and plate 2 under the right (type 2, six
/// channels each, Fz scaled by 0.5 N per unit, z down as AMTI's), 100 Hz,
/// with a Foot Strike and a Foot Off event per stance (context Left/Right);
/// the right foot half a cycle after the left.
pub fn walk_c3d(left: &Walk, right: &Walk) -> Vec<u8> {
    use crate::recording::c3d_write::{c3d_bytes, level_plate, C3dSpec, Channel, Event};
    use crate::recording::{EventKind, Side};
    let (_, fl, fr) = both(left, right);
    let mut channels = Vec::new();
    for (p, f) in [fl, fr].iter().enumerate() {
        for (j, name) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().enumerate() {
            channels.push(Channel {
                label: format!("{name}{}", p + 1),
                unit: if j < 3 { "N" } else { "Nmm" }.into(),
                scale: if j == 2 { 0.5 } else { 1.0 },
                offset: 0,
                values: if j == 2 {
                    f.clone()
                } else {
                    vec![0.0; f.len()]
                },
            });
        }
    }
    let mut events = Vec::new();
    let delay = RIGHT_DELAY as f64 / 100.0;
    for (side, w, shift) in [(Side::Left, left, 0.0), (Side::Right, right, delay)] {
        for &(s, d) in &w.stances {
            let s = s + shift;
            events.push(Event {
                time_s: s,
                side: Some(side),
                kind: EventKind::FootStrike,
            });
            events.push(Event {
                time_s: s + d,
                side: Some(side),
                kind: EventKind::FootOff,
            });
        }
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    c3d_bytes(&C3dSpec {
        frame_rate: 100.0,
        per_frame: 1,
        gen_scale: 1.0,
        channels,
        plates: vec![
            level_plate([1, 2, 3, 4, 5, 6], (0.0, 500.0), (0.0, 1600.0)),
            level_plate([7, 8, 9, 10, 11, 12], (500.0, 1000.0), (0.0, 1600.0)),
        ],
        events,
    })
}

/// A person's walk as an OpenSim ground-reaction file: `ground_force_vy`
/// the right foot's, `1_ground_force_vy` the left's (OpenSim's examples).
pub fn walk_mot(name: &str, left: &Walk, right: &Walk) -> String {
    let (t, fl, fr) = both(left, right);
    crate::recording::mot::mot_text(
        name,
        &t,
        &[("ground_force_vy", &fr), ("1_ground_force_vy", &fl)],
    )
}

/// Add a cohort of `n` people to `output`: recordings (four steps each
/// side) and `manifest.csv` (id, side, body_mass_kg, recording, speed_m_s,
/// ramp_s, paretic: yes on a hemiparetic person's paretic side, which asks
/// for 80 % of the speed). As CSV: `recordings/<id>-<side>.csv`; as C3D or
/// .mot: one `recordings/<id>.c3d` / `.mot` per person with both feet,
/// the same samples (the right foot's half a cycle later).
pub fn write_cohort(
    output: &mut Output,
    n: usize,
    format: crate::recording::Format,
) -> Result<Vec<String>> {
    use crate::recording::Format;
    if !(1..=MAX_COHORT).contains(&n) {
        return Err(crate::error::field_error(
            "cohort",
            format!("expected 1 to {MAX_COHORT} people, got {n}"),
        ));
    }
    let mut noise = Noise::new(20161208 + n as u64);
    let mut manifest = String::from("id,side,body_mass_kg,recording,speed_m_s,ramp_s,paretic\n");
    for person in cohort(n, 1729) {
        let walks = [
            ("left", walk(&person, "left", 4, &mut noise)),
            ("right", walk(&person, "right", 4, &mut noise)),
        ];
        let shared = match format {
            Format::Csv => None,
            Format::C3d => Some((
                format!("recordings/{}.c3d", person.id),
                walk_c3d(&walks[0].1, &walks[1].1),
            )),
            Format::Mot => Some((
                format!("recordings/{}.mot", person.id),
                walk_mot(&person.id, &walks[0].1, &walks[1].1).into_bytes(),
            )),
        };
        if let Some((file, bytes)) = &shared {
            output.add(file, bytes.clone());
        }
        for (side, w) in &walks {
            let file = match &shared {
                Some((file, _)) => file.clone(),
                None => {
                    let file = format!("recordings/{}-{side}.csv", person.id);
                    output.add(&file, csv_of(w));
                    file
                }
            };
            let paretic = person.paretic == Some(*side);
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
    let files = if format == Format::Csv { 2 * n } else { n };
    Ok(vec![
        "manifest.csv".into(),
        format!("recordings/ ({files} files)"),
    ])
}
