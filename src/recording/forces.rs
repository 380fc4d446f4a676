//! A recording as read: its vertical ground-reaction signals on one time
//! axis, its gait events and its file's format; what every reader fills in.

use std::path::Path;

use crate::error::{field_error, Result};

/// How a recording is stored, by its file name's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A CSV with a header (`t` s and force columns), the default.
    Csv,
    /// A C3D file (`.c3d`).
    C3d,
    /// An OpenSim motion or storage file (`.mot`, `.sto`).
    Mot,
}

impl Format {
    /// The format of `path`: `.c3d` → C3D, `.mot`/`.sto` → OpenSim, anything else CSV.
    pub fn of(path: &Path) -> Format {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "c3d" => Format::C3d,
            "mot" | "sto" => Format::Mot,
            _ => Format::Csv,
        }
    }

    /// Its name in messages.
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::C3d => "c3d",
            Format::Mot => "mot",
        }
    }
}

/// A foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The left foot.
    Left,
    /// The right foot.
    Right,
}

impl Side {
    /// `left`/`right` in any case (a C3D event context is `Left`, a manifest's side `left`).
    pub fn parse(text: &str) -> Option<Side> {
        match text.trim().to_ascii_lowercase().as_str() {
            "left" => Some(Side::Left),
            "right" => Some(Side::Right),
            _ => None,
        }
    }

    /// `Left` or `Right`.
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Left => "Left",
            Side::Right => "Right",
        }
    }
}

/// What a gait event marks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// The foot meets the ground ("Foot Strike").
    FootStrike,
    /// The foot leaves it ("Foot Off").
    FootOff,
}

/// A gait event: a foot strike or foot off of one side at a time, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitEvent {
    /// When, s (on the recording's time axis).
    pub time_s: f64,
    /// Whose foot.
    pub side: Side,
    /// Strike or off.
    pub kind: EventKind,
}

/// One vertical ground-reaction signal: a force plate's or a column's, N.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceSignal {
    /// How the file names it: `plate 2`, `1_ground_force_vy`.
    pub name: String,
    /// Vertical ground reaction on the foot, N, positive up, one per time.
    pub fv: Vec<f64>,
}

/// A recording's vertical ground reactions on one uniform time axis.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceRecording {
    /// The file's format.
    pub format: Format,
    /// Sample times, s, uniform.
    pub t: Vec<f64>,
    /// Samples per second, Hz.
    pub rate_hz: f64,
    /// Each plate's (C3D) or force column's (.mot) vertical force.
    pub signals: Vec<ForceSignal>,
    /// The file's gait events (C3D), in time order; empty when it has none.
    pub events: Vec<GaitEvent>,
}

/// Which of a recording's signals a load or a stance reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Signal {
    /// Every signal summed: the whole vertical ground reaction.
    Total,
    /// The k-th signal, 1-based (a C3D force plate).
    Plate(usize),
    /// The signal of this name (a .mot column).
    Column(String),
}

impl ForceRecording {
    /// The samples of `which`, N. Errors name `field` (`plate`, `force_column`).
    pub fn signal(&self, which: &Signal) -> Result<Vec<f64>> {
        let names = || {
            self.signals
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        match which {
            Signal::Total => {
                let mut sum = vec![0.0; self.t.len()];
                for s in &self.signals {
                    sum.iter_mut().zip(&s.fv).for_each(|(a, b)| *a += b);
                }
                Ok(sum)
            }
            Signal::Plate(k) => match k.checked_sub(1).and_then(|i| self.signals.get(i)) {
                Some(s) => Ok(s.fv.clone()),
                None => Err(field_error(
                    "plate",
                    format!(
                        "no force plate {k}: the recording has {} ({}); expected 1–{}",
                        self.signals.len(),
                        names(),
                        self.signals.len()
                    ),
                )),
            },
            Signal::Column(name) => match self.signals.iter().find(|s| s.name == *name) {
                Some(s) => Ok(s.fv.clone()),
                None => Err(field_error(
                    "force_column",
                    format!(
                        "no vertical force column '{name}'; the recording has {}",
                        names()
                    ),
                )),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_follow_the_extension_and_signals_are_chosen_by_plate_or_name() {
        assert_eq!(Format::of(Path::new("a/walk.C3D")), Format::C3d);
        assert_eq!(Format::of(Path::new("grf.sto")), Format::Mot);
        assert_eq!(Format::of(Path::new("walk.csv")), Format::Csv);
        let r = ForceRecording {
            format: Format::C3d,
            t: vec![0.0, 0.01],
            rate_hz: 100.0,
            signals: vec![
                ForceSignal {
                    name: "plate 1".into(),
                    fv: vec![1.0, 2.0],
                },
                ForceSignal {
                    name: "plate 2".into(),
                    fv: vec![10.0, 20.0],
                },
            ],
            events: vec![],
        };
        assert_eq!(r.signal(&Signal::Total).unwrap(), vec![11.0, 22.0]);
        assert_eq!(r.signal(&Signal::Plate(2)).unwrap(), vec![10.0, 20.0]);
        let e = r.signal(&Signal::Plate(3)).unwrap_err().to_string();
        assert!(e.contains("plate") && e.contains("expected 1–2"), "{e}");
        assert!(r.signal(&Signal::Column("x".into())).is_err());
    }
}
