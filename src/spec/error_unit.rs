//! The unit an RMS error is written in (`rms_unit` in summary.json, a
//! fit's report and tolerance.json): one type for every command, below
//! both the designs and the fits that report it.

use serde::{Serialize, Serializer};

use super::design::Channel;

/// The unit of a design's RMS target error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorUnit {
    /// Travel, m.
    Metre,
    /// Speed, m/s.
    MetrePerSecond,
    /// Acceleration, m/s².
    MetrePerSecond2,
    /// An angle, rad.
    Radian,
    /// Angular speed, rad/s.
    RadianPerSecond,
    /// Angular acceleration, rad/s².
    RadianPerSecond2,
    /// The static force ratio Fr/Fv.
    ForceRatio,
    /// Targets of several units or weights: each residual in its SI unit
    /// times its weight.
    Weighted,
}

impl ErrorUnit {
    /// A channel's SI unit.
    pub fn of(channel: Channel) -> ErrorUnit {
        match channel {
            Channel::X => ErrorUnit::Metre,
            Channel::V => ErrorUnit::MetrePerSecond,
            Channel::A => ErrorUnit::MetrePerSecond2,
            Channel::Theta | Channel::Phi => ErrorUnit::Radian,
            Channel::Omega => ErrorUnit::RadianPerSecond,
            Channel::ThetaDdot => ErrorUnit::RadianPerSecond2,
        }
    }

    /// As written in summary.json's `rms_unit`.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorUnit::Metre => "m",
            ErrorUnit::MetrePerSecond => "m/s",
            ErrorUnit::MetrePerSecond2 => "m/s²",
            ErrorUnit::Radian => "rad",
            ErrorUnit::RadianPerSecond => "rad/s",
            ErrorUnit::RadianPerSecond2 => "rad/s²",
            ErrorUnit::ForceRatio => "Fr/Fv",
            ErrorUnit::Weighted => "weighted",
        }
    }

    /// An error in a table's unit (cohort.csv): mm, mm/s and mm/s² for
    /// travel, the SI unit otherwise (rad stays rad).
    pub fn in_table(self, value: f64) -> (f64, &'static str) {
        match self {
            ErrorUnit::Metre => (1000.0 * value, "mm"),
            ErrorUnit::MetrePerSecond => (1000.0 * value, "mm/s"),
            ErrorUnit::MetrePerSecond2 => (1000.0 * value, "mm/s²"),
            other => (value, other.as_str()),
        }
    }

    /// The factor and unit a person reads a value in this unit in: mm,
    /// mm/s and mm/s² for travel, mrad for an angle, the SI unit otherwise
    /// (what [`ErrorUnit::describe`] and every plot and table of an RMS
    /// error but cohort.csv's show).
    pub fn shown(self) -> (f64, &'static str) {
        match self {
            ErrorUnit::Metre => (1e3, "mm"),
            ErrorUnit::MetrePerSecond => (1e3, "mm/s"),
            ErrorUnit::MetrePerSecond2 => (1e3, "mm/s²"),
            ErrorUnit::Radian => (1e3, "mrad"),
            other => (1.0, other.as_str()),
        }
    }

    /// An error in this unit as a person reads it: mm for travel, degrees
    /// beside radians, the SI unit otherwise.
    pub fn describe(self, value: f64) -> String {
        match self {
            ErrorUnit::Metre => format!("{:.3} mm", value * 1000.0),
            ErrorUnit::MetrePerSecond => format!("{:.2} mm/s", value * 1000.0),
            ErrorUnit::MetrePerSecond2 => format!("{:.2} mm/s²", value * 1000.0),
            ErrorUnit::Radian => {
                format!("{:.2} mrad ({:.3}°)", value * 1000.0, value.to_degrees())
            }
            ErrorUnit::RadianPerSecond | ErrorUnit::RadianPerSecond2 | ErrorUnit::ForceRatio => {
                format!("{value:.4e} {}", self.as_str())
            }
            ErrorUnit::Weighted => {
                format!("{value:.4e} (weighted: each target in its SI unit times its weight)")
            }
        }
    }
}

impl std::fmt::Display for ErrorUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for ErrorUnit {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channels_sharing_a_unit_share_an_error_unit() {
        assert_eq!(ErrorUnit::of(Channel::Theta), ErrorUnit::of(Channel::Phi));
        assert_ne!(ErrorUnit::of(Channel::X), ErrorUnit::of(Channel::V));
        for c in Channel::ALL {
            assert_eq!(ErrorUnit::of(c).as_str(), c.unit());
        }
    }
}
