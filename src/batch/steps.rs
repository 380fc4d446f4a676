//! A row's steps in its recording: the stances that are its side's, and
//! the signal (C3D plate, .mot column) each one's load is read from.
//!
//! - **CSV** (`t`, `fv`): every stance is the row's, as before.
//! - **C3D with gait events**: each "Foot Strike" of the row's side (left
//!   or right) up to its side's next "Foot Off" is a step; its plate is the
//!   row's `plate` or, per step, the plate carrying the most load then; the
//!   step is the stance found on that plate (the threshold rule of
//!   [`crate::gait`]) that overlaps it most.
//! - **C3D without events**: the stances on the row's `plate` (or on the
//!   file's only plate) are the row's.
//! - **.mot**: the stances in the row's `force_column`, or the column of
//!   its side ([`crate::recording::mot::column_for`]).
//!
//! The optional manifest columns `plate`, `force_column` and `lowpass_hz`
//! choose and filter; a C3D or .mot recording faster than the design's
//! integration rate (1/`integrator.dt`) is resampled to it first.

use serde::Serialize;

use super::manifest::ManifestRow;
use crate::error::{Error, Result};
use crate::gait::{stances, Dropped, Segmentation, Stance, StanceSettings};
use crate::recording::{mot, EventKind, ForceRecording, Format, Processing, Side, Signal};

/// Where one stance's load comes from: the load spec's fields besides the
/// file and the time offset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadSource {
    /// The force column (`fv`, or a .mot column).
    pub force_column: String,
    /// A C3D file's plate, 1-based.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate: Option<usize>,
    /// The low-pass cutoff, Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lowpass_hz: Option<f64>,
    /// The rate the recording is resampled to, Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

/// How a row's recording was read, for its row.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingNote {
    /// `csv`, `c3d` or `mot`.
    pub format: &'static str,
    /// The file's sample rate, Hz.
    pub file_rate_hz: f64,
    /// The rate stances were found and loads read at, Hz.
    pub rate_hz: f64,
    /// The low-pass cutoff, Hz, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lowpass_hz: Option<f64>,
    /// `gait events` or `manifest side`.
    pub sides_from: &'static str,
    /// Each kept stance's signal (`plate 2`, a column), in order.
    pub signals: Vec<String>,
}

/// A row's stances and, per kept stance, its load's source.
#[derive(Debug, Clone)]
pub struct Steps {
    /// Kept and dropped stances.
    pub seg: Segmentation,
    /// One per kept stance.
    pub sources: Vec<LoadSource>,
    /// How the recording was read (C3D and .mot).
    pub note: Option<RecordingNote>,
}

/// The row's optional recording cells: `plate`, `force_column`, `lowpass_hz`.
#[derive(Debug, Clone, Default)]
pub struct RowOptions {
    /// Which plate (1-based).
    pub plate: Option<usize>,
    /// Which .mot column.
    pub force_column: Option<String>,
    /// Low-pass cutoff, Hz.
    pub lowpass_hz: Option<f64>,
}

/// Read the row's optional recording cells; an empty cell is absent.
/// Errors name the manifest's line and column.
pub fn row_options(row: &ManifestRow, origin: &str) -> Result<RowOptions> {
    let cell = |c: &str| row.get(c).map(str::trim).filter(|v| !v.is_empty());
    let at = |c: &str| format!("line {} column {c}", row.line);
    let plate = match cell("plate") {
        None => None,
        Some(v) => Some(v.parse::<usize>().ok().filter(|k| *k >= 1).ok_or_else(|| {
            Error::input(
                origin,
                at("plate"),
                format!("'{v}': expected a force plate's number, from 1"),
            )
        })?),
    };
    let lowpass_hz = match cell("lowpass_hz") {
        None => None,
        Some(v) => Some(
            v.parse::<f64>()
                .ok()
                .filter(|f| f.is_finite() && *f > 0.0)
                .ok_or_else(|| {
                    Error::input(
                        origin,
                        at("lowpass_hz"),
                        format!("'{v}': expected a cutoff > 0 Hz"),
                    )
                })?,
        ),
    };
    Ok(RowOptions {
        plate,
        force_column: cell("force_column").map(str::to_string),
        lowpass_hz,
    })
}

/// The stances of a CSV recording (t, fv), all the row's.
pub fn csv_steps(
    t: Vec<f64>,
    fv: Vec<f64>,
    opts: &RowOptions,
    settings: &StanceSettings,
) -> Result<Steps> {
    let processing = Processing {
        lowpass_hz: opts.lowpass_hz,
        rate_hz: None,
    };
    let (t, fv) = processing.apply(t, fv)?;
    let seg = stances(&t, &fv, settings);
    let source = LoadSource {
        force_column: "fv".into(),
        plate: None,
        lowpass_hz: opts.lowpass_hz,
        rate_hz: None,
    };
    Ok(Steps {
        sources: vec![source; seg.kept.len()],
        seg,
        note: None,
    })
}

/// The row's steps in a C3D or .mot recording (see the module's rules).
/// `field` errors are the caller's to place (`plate`, `side`, `force_column`).
pub fn recording_steps(
    recording: &ForceRecording,
    side: &str,
    opts: &RowOptions,
    design_rate_hz: Option<f64>,
    settings: &StanceSettings,
) -> Result<Steps> {
    let rate_hz = design_rate_hz.filter(|r| *r < recording.rate_hz * (1.0 - 1e-9));
    let processing = Processing {
        lowpass_hz: opts.lowpass_hz,
        rate_hz,
    };
    let source = |signal: &Signal| -> LoadSource {
        let (force_column, plate) = match signal {
            Signal::Column(c) => (c.clone(), None),
            Signal::Plate(k) => ("fv".to_string(), Some(*k)),
            Signal::Total => ("fv".to_string(), None),
        };
        LoadSource {
            force_column,
            plate,
            lowpass_hz: opts.lowpass_hz,
            rate_hz,
        }
    };
    // One processed signal and its stances per plate or column used.
    let mut cache: Vec<(Signal, Segmentation)> = Vec::new();
    let mut segmented = |signal: &Signal| -> Result<Segmentation> {
        if let Some((_, seg)) = cache.iter().find(|(s, _)| s == signal) {
            return Ok(seg.clone());
        }
        let fv = recording.signal(signal)?;
        let (t, fv) = processing.apply(recording.t.clone(), fv)?;
        check_sign(&t, &fv, signal, settings)?;
        let seg = stances(&t, &fv, settings);
        cache.push((signal.clone(), seg.clone()));
        Ok(seg)
    };
    let side_of = Side::parse(side);
    let events = recording.format == Format::C3d && !recording.events.is_empty();
    let (seg, signals) = if events {
        let side = side_of.ok_or_else(|| {
            crate::error::field_error("side", format!("'{side}': the recording's gait events are Left and Right; expected left or right"))
        })?;
        event_steps(recording, side, opts.plate, &mut segmented)?
    } else {
        let signal = signal_without_events(recording, side_of, opts)?;
        let seg = segmented(&signal)?;
        let signals = vec![signal; seg.kept.len()];
        (seg, signals)
    };
    let note = RecordingNote {
        format: recording.format.as_str(),
        file_rate_hz: recording.rate_hz,
        rate_hz: rate_hz.unwrap_or(recording.rate_hz),
        lowpass_hz: opts.lowpass_hz,
        sides_from: if events {
            "gait events"
        } else {
            "manifest side"
        },
        signals: signals.iter().map(|s| name_of(recording, s)).collect(),
    };
    Ok(Steps {
        sources: signals.iter().map(source).collect(),
        seg,
        note: Some(note),
    })
}

/// A signal's name in the file.
fn name_of(recording: &ForceRecording, signal: &Signal) -> String {
    match signal {
        Signal::Plate(k) => recording
            .signals
            .get(k - 1)
            .map_or(format!("plate {k}"), |s| s.name.clone()),
        Signal::Column(c) => c.clone(),
        Signal::Total => "every plate".into(),
    }
}

/// A signal whose loads are mostly negative has its plate's axes the wrong
/// way round: refused, naming the corners, instead of finding no stance.
fn check_sign(t: &[f64], fv: &[f64], signal: &Signal, s: &StanceSettings) -> Result<()> {
    let (lo, hi) = fv
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    if -lo >= s.on_n && hi < s.on_n {
        let at = fv.iter().position(|&v| v == lo).map_or(0.0, |i| t[i]);
        let (field, hint) = match signal {
            Signal::Column(c) => (format!("column {c}"), "expected the ground reaction on the foot, positive up"),
            _ => ("FORCE_PLATFORM:CORNERS".to_string(), "expected the reaction up: the corners' order sets the plate's z axis (x from corner 2 to 1, y from 4 to 1)"),
        };
        return Err(crate::error::field_error(field, format!("the vertical force is negative ({lo:.0} N at {at:.3} s) and never reaches {} N: {hint}", s.on_n)));
    }
    Ok(())
}

/// Without events: the row's plate, the only plate, or (.mot) its column.
fn signal_without_events(
    recording: &ForceRecording,
    side: Option<Side>,
    opts: &RowOptions,
) -> Result<Signal> {
    let n = recording.signals.len();
    if recording.format == Format::Mot {
        if let Some(c) = &opts.force_column {
            return Ok(Signal::Column(c.clone()));
        }
        let names: Vec<&str> = recording.signals.iter().map(|s| s.name.as_str()).collect();
        return side
            .and_then(|s| mot::column_for(&names, s))
            .map(Signal::Column)
            .ok_or_else(|| {
                crate::error::field_error(
                    "force_column",
                    format!("the recording has {}; expected a force_column column naming this side's (or r_/l_ prefixed columns, or ground_force_vy right and 1_ground_force_vy left)", names.join(", ")),
                )
            });
    }
    match (opts.plate, n) {
        (Some(k), _) => Ok(Signal::Plate(k)),
        (None, 1) => Ok(Signal::Plate(1)),
        (None, _) => Err(crate::error::field_error(
            "plate",
            format!("the recording has {n} force plates and no gait events: expected a plate column (1–{n}) saying which plate is this side's"),
        )),
    }
}

/// A side's steps from its events: each Foot Strike up to its side's next
/// Foot Off, on the row's plate or the plate most loaded then.
fn event_steps(
    recording: &ForceRecording,
    side: Side,
    plate: Option<usize>,
    segmented: &mut dyn FnMut(&Signal) -> Result<Segmentation>,
) -> Result<(Segmentation, Vec<Signal>)> {
    let mine: Vec<_> = recording.events.iter().filter(|e| e.side == side).collect();
    let end = recording.t.last().copied().unwrap_or(0.0);
    let mut kept: Vec<(Stance, Signal)> = Vec::new();
    let mut dropped = Vec::new();
    for (i, strike) in mine
        .iter()
        .enumerate()
        .filter(|(_, e)| e.kind == EventKind::FootStrike)
    {
        let off = mine[i + 1..]
            .iter()
            .take_while(|e| e.kind != EventKind::FootStrike)
            .find(|e| e.kind == EventKind::FootOff)
            .map_or(end, |e| e.time_s);
        let (from, to) = (strike.time_s, off);
        let k = match plate {
            Some(k) => k,
            None => most_loaded(recording, from, to),
        };
        let signal = Signal::Plate(k);
        let seg = segmented(&signal)?;
        let overlap = |a: f64, b: f64| (b.min(to) - a.max(from)).max(0.0);
        let best = seg
            .kept
            .iter()
            .filter(|s| overlap(s.start_s, s.end_s) > 0.0)
            .max_by(|a, b| overlap(a.start_s, a.end_s).total_cmp(&overlap(b.start_s, b.end_s)));
        match best {
            Some(s) if !kept.iter().any(|(k, _)| k.start_s == s.start_s) => kept.push((*s, signal)),
            Some(_) => {}
            None => {
                let why = seg
                    .dropped
                    .iter()
                    .find(|d| overlap(d.start_s, d.end_s) > 0.0)
                    .map_or(format!("no stance on plate {k}"), |d| d.reason.clone());
                dropped.push(Dropped {
                    start_s: from,
                    end_s: to,
                    reason: format!("{} foot strike at {from:.2} s: {why}", side.as_str()),
                });
            }
        }
    }
    kept.sort_by(|a, b| a.0.start_s.total_cmp(&b.0.start_s));
    let (stances, signals) = kept.into_iter().unzip();
    Ok((
        Segmentation {
            kept: stances,
            dropped,
        },
        signals,
    ))
}

/// The 1-based plate with the largest mean vertical force over [from, to] s.
fn most_loaded(recording: &ForceRecording, from: f64, to: f64) -> usize {
    let lo = recording.t.partition_point(|&t| t < from);
    let hi = recording
        .t
        .partition_point(|&t| t <= to)
        .max(lo + 1)
        .min(recording.t.len());
    let load = |s: &crate::recording::ForceSignal| s.fv[lo.min(hi)..hi].iter().sum::<f64>();
    recording
        .signals
        .iter()
        .enumerate()
        .max_by(|a, b| load(a.1).total_cmp(&load(b.1)))
        .map_or(1, |(i, _)| i + 1)
}
