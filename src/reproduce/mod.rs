//! Reproducing the paper: its four cases under several readings of its
//! equations, compared with its reported numbers and its digitised figures.
//! `report.rs` writes the outcome (tables, plots, README).

pub mod carried;
pub mod cross;
pub mod cross_report;
mod curves;
pub mod inverse;
pub mod report;
pub mod rig;
pub mod rig_report;

use std::path::{Path, PathBuf};

pub use curves::Curves;

use crate::error::Result;
use crate::friction::Treatment;
use crate::model::ModelKind;
use crate::problem::{IntegratorKind, IntegratorSpec, Problem, ProblemSpec};
use crate::spec::design::Channel;
use crate::trajectory::{run_problem, sample, SimOutput, TrajectoryRow};

/// RMS difference between a run's channel and a curve, over the curve's
/// samples within the run (shifted by `offset` s), and how many there were.
pub fn rms(
    rows: &[TrajectoryRow],
    curve: &[(f64, f64)],
    channel: Channel,
    offset: f64,
) -> Option<(f64, usize)> {
    let diffs: Vec<f64> = curve
        .iter()
        .filter_map(|(t, y)| sample(rows, t - offset, channel).map(|s| s - y))
        .collect();
    (!diffs.is_empty()).then(|| {
        (
            (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt(),
            diffs.len(),
        )
    })
}

/// One reading of one case.
pub struct Variant {
    /// The paper's case (`paper_ks1`, …).
    pub case: &'static str,
    /// Folder name of the reading.
    pub slug: String,
    /// The reading, in words.
    pub label: String,
    /// The case's problem under this reading.
    pub problem: Problem,
    /// Which equations of motion.
    pub model: ModelKind,
}

/// A finished variant.
pub struct Outcome {
    /// The reading run.
    pub variant: Variant,
    /// Its rows and summary.
    pub output: SimOutput,
    /// RMS against each digitised column compared: (column, rms, n).
    pub fits: Vec<(String, f64, usize)>,
}

fn load_spec(dir: &Path, file: &str) -> Result<ProblemSpec> {
    crate::io::read_json(&dir.join(file))
}

fn variant(
    case: &'static str,
    slug: &str,
    label: &str,
    dir: &Path,
    spec: ProblemSpec,
    model: ModelKind,
) -> Result<Variant> {
    let origin = format!(
        "{} (variant {slug})",
        dir.join(format!("{case}.json")).display()
    );
    let problem = Problem::from_spec(spec, dir, &origin)?;
    Ok(Variant {
        case,
        slug: slug.into(),
        label: label.into(),
        problem,
        model,
    })
}

fn with(spec: &ProblemSpec, change: impl FnOnce(&mut ProblemSpec)) -> ProblemSpec {
    let mut s = spec.clone();
    change(&mut s);
    s
}

fn set_friction(spec: &mut ProblemSpec, treatment: Treatment) {
    let friction = match &mut spec.setup {
        crate::model::SetupSpec::Platform(p) => &mut p.friction,
        crate::model::SetupSpec::Ground(g) => &mut g.friction,
    };
    if let Some(f) = friction {
        f.treatment = treatment;
    }
    if treatment == Treatment::Paper {
        spec.integrator = Some(IntegratorSpec {
            method: IntegratorKind::Rk4,
            dt: Some(0.002),
            rtol: None,
            atol: None,
        });
    }
}

/// The readings reproduced, from the shipped problem files in `dir`.
pub fn variants(dir: &Path) -> Result<Vec<Variant>> {
    let mut list = ks1_variants(dir, &load_spec(dir, "paper_ks1.json")?)?;
    list.extend(ks2_variants(dir, &load_spec(dir, "paper_ks2.json")?)?);
    let paper = ModelKind::Paper;
    let exact = ModelKind::Exact;
    for case in ["board_back", "board_front"] {
        let spec = load_spec(dir, &format!("{case}.json"))?;
        list.push(variant(
            case,
            "paper",
            "paper eq 30, stick-slip, moving start",
            dir,
            spec.clone(),
            paper,
        )?);
        list.push(variant(
            case,
            "exact",
            "exact Lagrangian, stick-slip, moving start",
            dir,
            spec,
            exact,
        )?);
    }
    Ok(list)
}

/// With carrier inertia, m_app(R cos ψ)².
fn carrier(s: &ProblemSpec) -> ProblemSpec {
    with(s, |s| s.model_options.carrier_inertia = true)
}

/// With stick–slip friction.
fn stick(s: &ProblemSpec) -> ProblemSpec {
    with(s, |s| set_friction(s, Treatment::StickSlip))
}

/// KS1's readings: the paper's model, with carrier inertia and the paper's
/// scheme, and the exact Lagrangian.
fn ks1_variants(dir: &Path, ks1: &ProblemSpec) -> Result<Vec<Variant>> {
    let (paper, exact) = (ModelKind::Paper, ModelKind::Exact);
    Ok(vec![
        variant(
            "paper_ks1",
            "paper",
            "paper eqs 19/22, stick-slip",
            dir,
            ks1.clone(),
            paper,
        )?,
        variant(
            "paper_ks1",
            "paper-carrier",
            "paper + carrier inertia m_app(R cos ψ)²",
            dir,
            carrier(ks1),
            paper,
        )?,
        variant(
            "paper_ks1",
            "paper-carrier-scheme",
            "paper + carrier inertia, paper's sign(0)=0 RK4 0.002 s",
            dir,
            with(&carrier(ks1), |s| set_friction(s, Treatment::Paper)),
            paper,
        )?,
        variant(
            "paper_ks1",
            "exact",
            "exact Lagrangian, stick-slip",
            dir,
            ks1.clone(),
            exact,
        )?,
    ])
}

/// KS2's readings: releases at 3.6, 3.7 and 4.9 under each friction
/// treatment, the printed eq 29, and the exact Lagrangian.
fn ks2_variants(dir: &Path, ks2: &ProblemSpec) -> Result<Vec<Variant>> {
    let (paper, exact) = (ModelKind::Paper, ModelKind::Exact);
    Ok(vec![
        variant(
            "paper_ks2",
            "paper-3.6-scheme",
            "paper, θ₀ = 3.6, paper's sign(0)=0 RK4 0.002 s",
            dir,
            ks2.clone(),
            paper,
        )?,
        variant(
            "paper_ks2",
            "paper-3.6-stick",
            "paper, θ₀ = 3.6, stick-slip",
            dir,
            stick(ks2),
            paper,
        )?,
        variant(
            "paper_ks2",
            "paper-3.6-smooth",
            "paper, θ₀ = 3.6, smooth friction (ε = 0.01 m/s)",
            dir,
            with(ks2, |s| set_friction(s, Treatment::Smooth)),
            paper,
        )?,
        variant(
            "paper_ks2",
            "paper-carrier-3.7",
            "paper + carrier inertia, θ₀ = 3.7, stick-slip",
            dir,
            with(&carrier(&stick(ks2)), |s| s.start.theta = 3.7),
            paper,
        )?,
        variant(
            "paper_ks2",
            "paper-4.9",
            "paper, θ₀ = 4.9 (the text's release), stick-slip",
            dir,
            with(&stick(ks2), |s| s.start.theta = 4.9),
            paper,
        )?,
        variant(
            "paper_ks2",
            "printed-eq29-4.9",
            "printed eq 29 R = 5 in·exp(−0.71 cos θ), θ₀ = 4.9, stick-slip",
            dir,
            with(&stick(ks2), |s| {
                s.shape.formula = Some("5.0*0.0254*exp(-0.71*cos(theta))".into());
                s.start.theta = 4.9;
            }),
            paper,
        )?,
        variant(
            "paper_ks2",
            "exact-3.7",
            "exact Lagrangian, θ₀ = 3.7, stick-slip",
            dir,
            with(&stick(ks2), |s| s.start.theta = 3.7),
            exact,
        )?,
    ])
}

const FIG8: [(&str, Channel); 6] = [
    ("x_model_m", Channel::X),
    ("v_model_m_s", Channel::V),
    ("a_model_m_s2", Channel::A),
    ("x_measured_m", Channel::X),
    ("v_measured_m_s", Channel::V),
    ("a_measured_m_s2", Channel::A),
];

/// Run every variant and compare with the digitised figures in `data`.
pub fn run_all(dir: &Path, data: &Path, progress: &dyn Fn(&str)) -> Result<Vec<Outcome>> {
    let fig8 = |case: &str| {
        Curves::read(&data.join(format!("fig8_{}.csv", case.trim_start_matches("paper_"))))
    };
    let fig14 = Curves::read(&data.join("fig14_board.csv"))?;
    let mut out = Vec::new();
    for v in variants(dir)? {
        progress(&format!("{} / {}", v.case, v.slug));
        let output = run_problem(&v.problem, Some(v.model))?;
        let fits = if v.case.starts_with("paper_ks") {
            let curves = fig8(v.case)?;
            FIG8.iter()
                .filter_map(|(col, ch)| {
                    rms(&output.rows, &curves.points(col), *ch, 0.0)
                        .map(|(e, n)| (col.to_string(), e, n))
                })
                .collect()
        } else {
            let which = if v.case == "board_back" {
                "back"
            } else {
                "front"
            };
            let col = format!("a_sim_{which}_KS_boost_m_s2");
            let points = fig14.points(&col);
            let offset = points.first().map_or(0.0, |p| p.0);
            rms(&output.rows, &points, Channel::A, offset)
                .map(|(e, n)| vec![(col, e, n)])
                .unwrap_or_default()
        };
        out.push(Outcome {
            variant: v,
            output,
            fits,
        });
    }
    Ok(out)
}

/// KS1 and KS2 for the cross-validation: the shipped problems with Fig 8's
/// measured curves.
pub fn cross_cases(dir: &Path, data: &Path) -> Result<(cross::Case, cross::Case)> {
    let fig = |case: &str| Curves::read(&data.join(format!("fig8_{case}.csv")));
    let ks1 = variant(
        "paper_ks1",
        "cross",
        "",
        dir,
        load_spec(dir, "paper_ks1.json")?,
        ModelKind::Paper,
    )?;
    let ks2 = variant(
        "paper_ks2",
        "cross",
        "",
        dir,
        load_spec(dir, "paper_ks2.json")?,
        ModelKind::Paper,
    )?;
    Ok((
        cross::Case::from_figure("KS1", ks1.problem, &fig("ks1")?)?,
        cross::Case::from_figure("KS2", ks2.problem, &fig("ks2")?)?,
    ))
}

/// Where each variant's files go.
pub fn variant_dir(root: &Path, v: &Variant) -> PathBuf {
    root.join(v.case).join(&v.slug)
}
