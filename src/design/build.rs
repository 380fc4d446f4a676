//! Turning a problem file's `design` section into a [`DesignProblem`].

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use super::kinds::ConstraintKind;
use super::problem::{DesignProblem, Scenario, Target, TargetKind};
use crate::error::{field_error, Error, Result};
use crate::expr::Expr;
use crate::load::{read_load_series, Load, LoadSpec};
use crate::model::LoadCase;
use crate::numeric::spline::{SampledBasis, SplineBasis};
use crate::optim::Settings;
use crate::plate::PlateQuadrature;
use crate::problem::Problem;
use crate::shape::ShapeSpec;
use crate::shape::{load_shape, Shape};
use crate::simulate::{initial_state, simulate_at, Dynamics};
use crate::spec::design::{
    Channel, CsvTargetSpec, DesignSpec, ForceProfileSpec, SamplesSpec, TargetSpec,
};

const TAU: f64 = std::f64::consts::TAU;
/// Most knots accepted.
pub const MAX_KNOTS: usize = 256;
/// Most starts of a multi-start solve.
pub const MAX_STARTS: usize = 64;
/// Most target samples accepted.
pub const MAX_TARGET_SAMPLES: usize = 1_000_000;
/// Most constraint (and force-profile) angles accepted.
pub const MAX_CONSTRAINT_SAMPLES: usize = 20_000;
/// Most knots × constraint angles (256 knots × 2048 angles): the constraint
/// Jacobian's entries; at the cap one iteration takes about 2 s.
pub const MAX_CONSTRAINT_WORK: usize = 524_288;
/// Most residuals × design variables: the residual Jacobian's entries
/// (160 MB), each filled by a dual-number pass over the run.
pub const MAX_JACOBIAN_ENTRIES: usize = 20_000_000;
/// Largest target weight, and largest |value| of a target (SI units).
pub const MAX_WEIGHT: f64 = 1e6;
/// Largest length a radius constraint may name, m (r_min, r_max, min_curvature_radius).
pub const MAX_CONSTRAINT_LENGTH: f64 = 1000.0;
/// Largest |value| of a target, in its channel's SI unit.
pub const MAX_TARGET_VALUE: f64 = 1e6;

/// Build the design problem and its default start (the problem's shape at the knots).
pub fn build_design(
    problem: &Problem,
    spec: &DesignSpec,
    origin: &str,
) -> Result<(DesignProblem, Vec<f64>)> {
    let at = |e: Error, field: &str| e.within(origin, &format!("design.{field}"));
    let range = designed_range(problem, spec, origin)?;
    let (from, to) = (range.from, range.to);
    let n = spec.knots;
    let knots = evenly(range, n);
    let basis = Arc::new(
        if range.periodic {
            SplineBasis::periodic(&knots, TAU)
        } else {
            SplineBasis::open(&knots)
        }
        .map_err(|e| at(e, "knots"))?,
    );
    let scenarios = scenarios(problem, spec).map_err(|e| e.within(origin, "design"))?;
    let mut targets = Vec::new();
    for (i, t) in spec.targets.iter().enumerate() {
        targets.push(target(problem, t, from, to).map_err(|e| at(e, &format!("targets[{i}]")))?);
    }
    if targets.is_empty() {
        return Err(Error::input(
            origin,
            "design.targets",
            "expected at least one target",
        ));
    }
    let (times, duration) = sampled_times(&targets, problem.duration);
    check_samples(spec, origin)?;
    let constraint_angles = evenly(range, spec.constraints.samples);
    check_constraints(spec, range.periodic, (from, to)).map_err(|e| at(e, "constraints"))?;
    let mut settings = check_solver(spec).map_err(|e| e.within(origin, "design"))?;
    let points = spec.quadrature_points.clamp(1, 32);
    let dynamic = targets
        .iter()
        .any(|t| !matches!(t.kind, TargetKind::Force { .. }));
    // The plate's quadrature is the problem's: every mass of the design
    // (the max_mass margin, the report, the designed run) is by this rule.
    let mut own = problem.clone();
    own.quadrature = PlateQuadrature::new(n, points);
    let fixed_angles: Vec<f64> = spec
        .constraints
        .fixed_radii
        .iter()
        .map(|f| f.theta)
        .collect();
    let robust = super::robust::robust(problem, spec.uncertainty.as_ref(), scenarios.len())
        .map_err(|e| at(e, "uncertainty"))?;
    if robust.is_some() && spec.solver.stagnation.is_default() {
        settings.stagnation = super::robust::STAGNATION;
    }
    let design = DesignProblem {
        robust,
        problem: own,
        basis: basis.clone(),
        scenarios,
        targets,
        times,
        duration,
        sampled: Arc::new(SampledBasis::new(&basis, &constraint_angles)),
        fixed: Arc::new(SampledBasis::new(&basis, &fixed_angles)),
        constraint_angles,
        constraints: spec.constraints.clone(),
        constraint_kinds: ConstraintKind::inequalities(&spec.constraints),
        release_angle: spec.release_angle,
        dynamic,
        smoothing: spec.solver.smoothing * (n * n) as f64,
        settings,
        starts: spec.solver.starts,
    };
    check_jacobian_size(&design, origin)?;
    let mut p0: Vec<f64> = knots
        .iter()
        .map(|t| Shape::<f64>::radius(&problem.shape, *t).r.ln())
        .collect();
    if spec.release_angle {
        p0.push(problem.theta0);
    }
    Ok((design, p0))
}

/// The angles a design covers: a full turn from the start shape's first
/// angle when closed, else `from`..`to` (the shape's own by default).
#[derive(Clone, Copy)]
pub(super) struct DesignedRange {
    pub periodic: bool,
    pub from: f64,
    pub to: f64,
}

/// The designed range, and the knots' count checked against it.
fn designed_range(problem: &Problem, spec: &DesignSpec, origin: &str) -> Result<DesignedRange> {
    let domain = Shape::<f64>::domain(&problem.shape);
    let periodic = spec.periodic.unwrap_or(domain.closed);
    if periodic && !domain.closed {
        return Err(Error::input(
            origin,
            "design.periodic",
            format!(
                "a periodic (closed) design needs a closed start shape; the problem's shape is open over [{}, {}] rad: set \"periodic\": false or start from a closed shape",
                domain.from, domain.to
            ),
        ));
    }
    let from = spec.from.unwrap_or(domain.from);
    let to = spec.to.unwrap_or(if periodic {
        domain.from + TAU
    } else {
        domain.to
    });
    check_knots(spec, periodic, from, to).map_err(|e| e.within(origin, "design"))?;
    Ok(DesignedRange { periodic, from, to })
}

/// `count` angles evenly over the range: a closed range's last point is a
/// turn short of its first, an open range's is its end.
pub(super) fn evenly(range: DesignedRange, count: usize) -> Vec<f64> {
    let DesignedRange { periodic, from, to } = range;
    if periodic {
        (0..count)
            .map(|j| from + TAU * j as f64 / count as f64)
            .collect()
    } else {
        (0..count)
            .map(|j| from + (to - from) * j as f64 / (count - 1) as f64)
            .collect()
    }
}

/// The sorted union of the targets' times, and how long each run lasts: to
/// the last of them, or the problem's duration when a target is at the end.
fn sampled_times(targets: &[Target], problem_duration: f64) -> (Vec<f64>, f64) {
    let mut times: Vec<f64> = targets
        .iter()
        .flat_map(|t| match &t.kind {
            TargetKind::Series { times, .. } => times.clone(),
            TargetKind::Final { at: Some(a), .. } => vec![*a],
            _ => Vec::new(),
        })
        .collect();
    times.sort_by(|a, b| a.total_cmp(b));
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let has_final = targets
        .iter()
        .any(|t| matches!(t.kind, TargetKind::Final { at: None, .. }));
    let duration = if has_final {
        problem_duration
    } else {
        times.last().copied().unwrap_or(problem_duration)
    };
    (times, duration)
}

/// The constraint angles' count, alone and against the knots.
fn check_samples(spec: &DesignSpec, origin: &str) -> Result<()> {
    let (samples, n) = (spec.constraints.samples, spec.knots);
    if !(2..=MAX_CONSTRAINT_SAMPLES).contains(&samples) {
        return Err(Error::input(
            origin,
            "design.constraints.samples",
            format!("expected 2 to {MAX_CONSTRAINT_SAMPLES} angles, got {samples}"),
        ));
    }
    if samples * n > MAX_CONSTRAINT_WORK {
        return Err(Error::input(
            origin,
            "design.constraints.samples",
            format!(
                "expected knots × samples ≤ {MAX_CONSTRAINT_WORK}; {n} knots × {samples} angles is {}",
                n * samples
            ),
        ));
    }
    Ok(())
}

/// The residual Jacobian within [`MAX_JACOBIAN_ENTRIES`].
fn check_jacobian_size(design: &DesignProblem, origin: &str) -> Result<()> {
    let residuals = design.residual_count() * design.scenarios.len().max(1);
    let variables = design.knots() + usize::from(design.release_angle);
    if residuals.saturating_mul(variables) > MAX_JACOBIAN_ENTRIES {
        return Err(Error::input(
            origin,
            "design.targets",
            format!(
                "expected residuals × design variables ≤ {MAX_JACOBIAN_ENTRIES:e} (the Jacobian held in memory); {residuals} residuals (target samples × load cases) × {variables} variables is {:.2e}: use fewer target samples or knots",
                (residuals * variables) as f64
            ),
        ));
    }
    Ok(())
}

fn check_knots(spec: &DesignSpec, periodic: bool, from: f64, to: f64) -> Result<()> {
    let min = if periodic { 3 } else { 4 };
    if spec.knots < min || spec.knots > MAX_KNOTS {
        return Err(field_error(
            "knots",
            format!("expected {min} to {MAX_KNOTS} knots, got {}", spec.knots),
        ));
    }
    let valid_open = from.is_finite() && to.is_finite() && from < to && to - from <= TAU + 1e-9;
    if !periodic && !valid_open {
        return Err(field_error(
            "to",
            format!("expected from < to within one turn, got {from}..{to} rad"),
        ));
    }
    Ok(())
}

fn check_constraints(spec: &DesignSpec, periodic: bool, (from, to): (f64, f64)) -> Result<()> {
    let c = &spec.constraints;
    let positive = |v: Option<f64>, name: &str| match v {
        Some(x) if !(x.is_finite() && x > 0.0) => {
            Err(field_error(name, format!("expected a value > 0, got {x}")))
        }
        _ => Ok(()),
    };
    positive(c.r_min, "r_min")?;
    positive(c.r_max, "r_max")?;
    positive(c.min_curvature_radius, "min_curvature_radius")?;
    positive(c.max_mass, "max_mass")?;
    // Reported in mm: a length past this would be no number there.
    for (v, name) in [
        (c.r_min, "r_min"),
        (c.r_max, "r_max"),
        (c.min_curvature_radius, "min_curvature_radius"),
    ] {
        if let Some(x) = v.filter(|x| *x > MAX_CONSTRAINT_LENGTH) {
            return Err(field_error(
                name,
                format!(
                    "expected at most {MAX_CONSTRAINT_LENGTH} m, got {} m",
                    crate::error::short_number(x)
                ),
            ));
        }
    }
    if let (Some(a), Some(b)) = (c.r_min, c.r_max) {
        if a >= b {
            return Err(field_error(
                "r_min",
                format!("expected r_min < r_max, got {a} m ≥ {b} m"),
            ));
        }
    }
    for (i, f) in c.fixed_radii.iter().enumerate() {
        if !(f.r.is_finite() && f.r > 0.0 && f.theta.is_finite()) {
            return Err(field_error(
                format!("fixed_radii[{i}]"),
                "expected a finite angle and a radius > 0 m",
            ));
        }
        if c.r_min.is_some_and(|m| f.r < m) || c.r_max.is_some_and(|m| f.r > m) {
            return Err(field_error(
                format!("fixed_radii[{i}].r"),
                "contradicts r_min/r_max",
            ));
        }
        if !periodic && !(from..=to).contains(&f.theta) {
            return Err(field_error(
                format!("fixed_radii[{i}].theta"),
                format!(
                    "expected an angle on the designed range [{from}, {to}] rad, got {}",
                    crate::error::short_number(f.theta)
                ),
            ));
        }
        // The same angle (a full turn apart on a closed wheel) fixed twice.
        let same = |a: f64, b: f64| {
            let d = (a - b).abs();
            let d = if periodic {
                d.rem_euclid(TAU).min(TAU - d.rem_euclid(TAU))
            } else {
                d
            };
            d < 1e-9
        };
        if let Some(j) = (0..i).find(|&j| same(c.fixed_radii[j].theta, f.theta)) {
            if (c.fixed_radii[j].r - f.r).abs() > 1e-12 * f.r {
                return Err(field_error(
                    format!("fixed_radii[{i}]"),
                    format!(
                        "fixes R = {} m at θ = {} rad, where fixed_radii[{j}] fixes R = {} m",
                        f.r, f.theta, c.fixed_radii[j].r
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The solver's settings, validated once here (`Settings::try_from`), and
/// the design's own solver fields.
fn check_solver(spec: &DesignSpec) -> Result<Settings> {
    let settings = Settings::try_from(&spec.solver).map_err(|e| {
        let renamed = if e.field == "max_step" {
            " (initial_radius in older files)"
        } else {
            ""
        };
        field_error(
            format!("solver.{}", e.field),
            format!("expected {}{renamed}", e.expected),
        )
    })?;
    if !(spec.solver.smoothing.is_finite() && spec.solver.smoothing >= 0.0) {
        return Err(field_error("solver.smoothing", "expected a value ≥ 0"));
    }
    if !(1..=MAX_STARTS).contains(&spec.solver.starts) {
        return Err(field_error(
            "solver.starts",
            format!("expected 1 to {MAX_STARTS} starts"),
        ));
    }
    Ok(settings)
}

/// The load cases: each validated like the setup's loads (finite, within
/// the force cap over the run), errors naming `[k].fv`. A CSV that several
/// cases name (a batch's one recording, one case per stance) is read and
/// parsed once, and each case keeps only the samples of its own run.
fn scenarios(problem: &Problem, spec: &DesignSpec) -> Result<Vec<Scenario>> {
    if spec.scenarios.is_empty() {
        return Ok(vec![Scenario {
            name: "nominal".into(),
            weight: 1.0,
            setup: problem.setup.clone(),
            problem_load: true,
        }]);
    }
    let mut files = SeriesFiles::default();
    spec.scenarios
        .iter()
        .enumerate()
        .map(|(i, s)| {
            // 10 000 cases take seconds to check: work nobody waits for stops here.
            crate::cancel::check();
            if !(s.weight.is_finite() && s.weight > 0.0) {
                return Err(field_error(
                    format!("scenarios[{i}].weight"),
                    "expected a weight > 0",
                ));
            }
            let mut load = |spec: &Option<LoadSpec>, field: &str| {
                spec.as_ref()
                    .map(|l| {
                        files
                            .build(l, problem)
                            .map_err(|e| e.within("", &format!("scenarios[{i}].{field}")))
                    })
                    .transpose()
            };
            let case = LoadCase {
                fv: load(&s.fv, "fv")?,
                fh: load(&s.fh, "fh")?,
                axle_mass: s.axle_mass,
            };
            let within = |e: Error| e.within("", &format!("scenarios[{i}]"));
            let built = problem.setup.with_load_case(&case).map_err(within)?;
            problem.check_setup_loads(&built).map_err(within)?;
            Ok(Scenario {
                name: s.name.clone(),
                weight: s.weight,
                setup: built,
                problem_load: false,
            })
        })
        .collect()
}

/// A load file and what is read from it: (path, time column, [`crate::load::CsvLoadSpec::source_key`]).
type SeriesKey = (PathBuf, String, String);
/// A file's time and force columns, shared by the scenarios that name it.
type Columns = Arc<(Vec<f64>, Vec<f64>)>;

/// CSV load files read for the scenarios, each once: the two columns by file and column names.
#[derive(Default)]
struct SeriesFiles {
    read: HashMap<SeriesKey, Columns>,
}

impl SeriesFiles {
    /// A scenario's load; a CSV series trimmed to the run ([`trimmed`]).
    fn build(&mut self, spec: &LoadSpec, problem: &Problem) -> Result<Load> {
        let LoadSpec::Csv(c) = spec else {
            return spec.build(&problem.base);
        };
        let path = problem.base.join(&c.csv);
        let key = (path.clone(), c.time_column.clone(), c.source_key());
        let columns = match self.read.get(&key) {
            Some(columns) => columns.clone(),
            None => {
                let read = read_load_series(c, &path)
                    .map_err(|e| e.within(&path.display().to_string(), ""))?;
                let columns = Arc::new(read);
                self.read.insert(key, columns.clone());
                columns
            }
        };
        if !c.scale.is_finite() {
            return Err(field_error("scale", "expected a finite number"));
        }
        if !c.time_offset.is_finite() {
            return Err(field_error("time_offset", "expected a finite time in s"));
        }
        let (t, f) = trimmed(&columns.0, &columns.1, c.time_offset, problem.duration);
        Ok(Load::Series {
            t: t.iter().map(|v| v - c.time_offset).collect(),
            f: f.iter().map(|v| v * c.scale).collect(),
        })
    }
}

/// The samples of file times `t` that a run of `duration` s starting at the
/// file's `offset` can meet: those in [offset − m, offset + duration + m]
/// (m = 5 % of the duration) and the one either side, so the series
/// interpolates to the same values as the whole file over the run (a load
/// series is held at its end values beyond them).
fn trimmed<'a>(t: &'a [f64], f: &'a [f64], offset: f64, duration: f64) -> (&'a [f64], &'a [f64]) {
    let margin = 0.05 * duration;
    let lo = t
        .partition_point(|v| *v < offset - margin)
        .saturating_sub(1);
    let hi = (t.partition_point(|v| *v <= offset + duration + margin) + 1)
        .clamp(2.min(t.len()), t.len());
    let lo = lo.min(hi.saturating_sub(2));
    (&t[lo..hi], &f[lo..hi])
}

fn times_of(spec: &TargetSpec) -> Result<Vec<f64>> {
    let t = spec
        .times
        .ok_or_else(|| field_error("times", "expected {\"from\": s, \"to\": s, \"step\": s}"))?;
    if !(t.step.is_finite()
        && t.step > 0.0
        && t.from.is_finite()
        && t.to.is_finite()
        && t.from >= 0.0
        && t.to >= t.from)
    {
        return Err(field_error(
            "times",
            "expected 0 ≤ from ≤ to and step > 0 (s)",
        ));
    }
    let n = ((t.to - t.from) / t.step + 1e-9).floor() as usize + 1;
    if n > MAX_TARGET_SAMPLES {
        return Err(field_error(
            "times",
            format!("more than {MAX_TARGET_SAMPLES} samples"),
        ));
    }
    Ok((0..n).map(|k| t.from + t.step * k as f64).collect())
}

/// Where a target's values come from: the one source a [`TargetSpec`]
/// gives, converted once so the rest of the build matches on it.
#[derive(Clone, Copy)]
enum TargetSource<'a> {
    /// Values at times.
    Series(SeriesSource<'a>),
    /// A channel's value at the end of the run (or at a time).
    Final(f64),
    /// A static force profile.
    ForceProfile(&'a ForceProfileSpec),
}

/// Where a series target's values come from.
#[derive(Clone, Copy)]
enum SeriesSource<'a> {
    /// Values at given times.
    Samples(&'a SamplesSpec),
    /// Values from a CSV file.
    Csv(&'a CsvTargetSpec),
    /// A formula in t at the target's times.
    Formula(&'a str),
    /// A reference shape simulated at the target's times.
    Simulate(&'a ShapeSpec),
}

impl<'a> TryFrom<&'a TargetSpec> for TargetSource<'a> {
    type Error = Error;

    fn try_from(spec: &'a TargetSpec) -> Result<Self> {
        let sources = [
            spec.samples
                .as_ref()
                .map(|s| TargetSource::Series(SeriesSource::Samples(s))),
            spec.csv
                .as_ref()
                .map(|c| TargetSource::Series(SeriesSource::Csv(c))),
            spec.formula
                .as_deref()
                .map(|f| TargetSource::Series(SeriesSource::Formula(f))),
            spec.simulate
                .as_ref()
                .map(|r| TargetSource::Series(SeriesSource::Simulate(r))),
            spec.final_value.map(TargetSource::Final),
            spec.force_profile.as_ref().map(TargetSource::ForceProfile),
        ];
        let mut given = sources.into_iter().flatten();
        match (given.next(), given.next()) {
            (Some(source), None) => Ok(source),
            _ => Err(field_error(
                "",
                "expected exactly one of samples, csv, formula, simulate, final_value, force_profile",
            )),
        }
    }
}

fn target(problem: &Problem, spec: &TargetSpec, from: f64, to: f64) -> Result<Target> {
    crate::error::positive_at_most(spec.weight, "weight", "", MAX_WEIGHT)?;
    let source = TargetSource::try_from(spec)?;
    let weight = spec.weight;
    // A force profile is static: only the other sources need a channel.
    let channel = || {
        spec.channel.ok_or_else(|| {
            field_error(
                "channel",
                "expected one of x, v, a, theta, omega, theta_ddot",
            )
        })
    };
    let kind = match source {
        TargetSource::ForceProfile(f) => force_target(f, from, to)?,
        TargetSource::Final(value) => final_target(problem, channel()?, value, spec.at)?,
        TargetSource::Series(source) => {
            let channel = channel()?;
            let (times, values) = series_values(problem, spec, source, channel)?;
            check_series(problem, &times, &values)?;
            TargetKind::Series {
                channel,
                times,
                values,
            }
        }
    };
    Ok(Target { kind, weight })
}

/// Fr/Fv at evenly spaced angles over the designed range.
fn force_target(f: &ForceProfileSpec, from: f64, to: f64) -> Result<TargetKind> {
    let fr = f.fr.build().map_err(|e| e.within("", "force_profile.fr"))?;
    let fv = f.fv.build().map_err(|e| e.within("", "force_profile.fv"))?;
    let n = f.samples;
    if !(2..=MAX_CONSTRAINT_SAMPLES).contains(&n) {
        return Err(field_error(
            "force_profile.samples",
            format!("expected 2 to {MAX_CONSTRAINT_SAMPLES} angles, got {n}"),
        ));
    }
    let angles: Vec<f64> = (0..n)
        .map(|i| from + (to - from) * i as f64 / (n - 1) as f64)
        .collect();
    let mut ratio = Vec::with_capacity(n);
    for a in &angles {
        let v: f64 = fv.eval(*a);
        if !(v.is_finite() && v != 0.0) {
            return Err(field_error(
                "force_profile.fv",
                format!("Fv must not vanish; Fv({a:.4} rad) = {v} N"),
            ));
        }
        ratio.push(fr.eval(*a) / v);
    }
    Ok(TargetKind::Force { angles, ratio })
}

/// A channel's value at the end of the run, or at `at` s within it.
fn final_target(
    problem: &Problem,
    channel: Channel,
    value: f64,
    at: Option<f64>,
) -> Result<TargetKind> {
    if !(value.is_finite() && value.abs() <= MAX_TARGET_VALUE) {
        return Err(field_error(
            "final_value",
            format!(
                "expected |value| ≤ {MAX_TARGET_VALUE:e} (SI units), got {}",
                crate::error::short_number(value)
            ),
        ));
    }
    if at.is_some_and(|a| !(a.is_finite() && a >= 0.0 && a <= problem.duration)) {
        return Err(field_error(
            "at",
            format!(
                "expected a time within the run, 0 – {} s (the problem's duration)",
                problem.duration
            ),
        ));
    }
    Ok(TargetKind::Final { channel, at, value })
}

/// A series target's times and values, from its source.
fn series_values(
    problem: &Problem,
    spec: &TargetSpec,
    source: SeriesSource,
    channel: Channel,
) -> Result<(Vec<f64>, Vec<f64>)> {
    match source {
        SeriesSource::Samples(s) => {
            if s.t.len() != s.value.len() || s.t.is_empty() {
                return Err(field_error(
                    "samples",
                    "expected t and value of the same, non-zero length",
                ));
            }
            Ok((s.t.clone(), s.value.clone()))
        }
        SeriesSource::Csv(c) => crate::load::read_two_columns(
            &problem.base.join(&c.csv),
            &c.time_column,
            &c.value_column,
        ),
        SeriesSource::Formula(f) => {
            let e = Expr::parse(f, &["t"]).map_err(|e| e.within("", "formula"))?;
            let times = times_of(spec)?;
            let values = times.iter().map(|t| e.eval1(*t)).collect();
            Ok((times, values))
        }
        SeriesSource::Simulate(reference) => {
            let times = times_of(spec)?;
            let values = simulate_reference(problem, reference, channel, &times)?;
            Ok((times, values))
        }
    }
}

/// A series within the run, of bounded size, finite, at increasing times.
fn check_series(problem: &Problem, times: &[f64], values: &[f64]) -> Result<()> {
    if times.len() > MAX_TARGET_SAMPLES {
        return Err(field_error(
            "",
            format!(
                "expected at most {MAX_TARGET_SAMPLES} target samples, got {}",
                times.len()
            ),
        ));
    }
    if let Some(i) = times.iter().position(|t| *t > problem.duration + 1e-9) {
        return Err(field_error(
            format!("samples[{i}]"),
            format!(
                "target time {} s lies past the run's end, {} s (the problem's duration): shorten the target or lengthen duration",
                crate::error::short_number(times[i]),
                problem.duration
            ),
        ));
    }
    if let Some(i) = values.iter().position(|v| v.abs() > MAX_TARGET_VALUE) {
        return Err(field_error(
            format!("samples[{i}]"),
            format!(
                "expected |value| ≤ {MAX_TARGET_VALUE:e} (SI units), got {}",
                crate::error::short_number(values[i])
            ),
        ));
    }
    if let Some(i) = (0..times.len()).find(|&i| {
        !(times[i].is_finite() && values[i].is_finite())
            || times[i] < 0.0
            || (i > 0 && times[i] <= times[i - 1])
    }) {
        return Err(field_error(
            format!("samples[{i}]"),
            "expected finite values at strictly increasing times ≥ 0 s",
        ));
    }
    Ok(())
}

/// Target values from simulating a reference shape under the problem's own setup.
fn simulate_reference(
    problem: &Problem,
    reference: &crate::shape::ShapeSpec,
    channel: Channel,
    times: &[f64],
) -> Result<Vec<f64>> {
    let shape = load_shape(reference, &problem.base, "", "simulate")?;
    let shape: &dyn Shape<f64> = &shape;
    let (m, _) = problem.model_for(shape, problem.model);
    let settings = crate::simulate::RunSettings {
        stop_on_reversal: false,
        ..problem.run_settings(times.last().copied().unwrap_or(0.0))
    };
    let y0 = initial_state(m.as_ref(), problem.theta0, problem.omega0);
    let run = simulate_at(
        m.as_ref(),
        shape,
        problem.setup.friction,
        y0,
        &settings,
        times,
    );
    let dynamics = Dynamics {
        model: m.as_ref(),
        friction: problem.setup.friction,
        direction: None,
        energy: true,
    };
    Ok(times
        .iter()
        .map(|t| {
            let i = run.samples.partition_point(|s| s.t < t - 1e-9);
            let s = run.samples.get(i).unwrap_or(&run.end);
            crate::trajectory::channel_value(channel, &dynamics, shape, s)
        })
        .collect())
}
