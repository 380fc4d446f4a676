//! One error type for the whole library.
//!
//! Every error a user can cause names where it came from (a file or a
//! command-line argument), the field inside it (`setup.friction.mu_s`) and what
//! was expected, so the binary can print it on one line and exit with code 2.

use std::fmt;

/// Where bad input came from: a file, a command-line argument, a built-in.
pub type Origin = String;

/// The library's error.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Input that does not mean anything valid: exit code 2.
    #[error("{0}")]
    Input(InputError),
    /// A file could not be read or written: exit code 2.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A computation produced something it must not (NaN, a failed solve): exit code 1.
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Bad input, with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// File path or argument name (`--fv`).
    pub origin: String,
    /// Field path inside the origin (`shape.ks.r0`), empty for a bare argument.
    pub field: String,
    /// Line and column in a JSON file, when known.
    pub position: Option<(usize, usize)>,
    /// What was wrong, phrased as what was expected.
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut place = self.origin.trim().to_string();
        if let Some((line, column)) = self.position {
            place = format!("{place} (line {line}, column {column})")
                .trim()
                .to_string();
        }
        for part in [place.as_str(), self.field.trim()] {
            if !part.is_empty() {
                write!(f, "{part}: ")?;
            }
        }
        write!(f, "{}", shorten_numbers(&self.message))
    }
}

/// A number for a message: as written when short, else in scientific
/// notation with four digits (a 309-digit 1e308 is not echoed).
pub fn short_number(v: f64) -> String {
    let plain = format!("{v}");
    let ordinary = v == 0.0 || (1e-4..1e9).contains(&v.abs());
    if plain.len() <= 12 && ordinary {
        plain
    } else if ordinary {
        let fixed = format!("{v:.6}");
        fixed
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{v:.4e}")
    }
}

/// Every run of more than 16 digits (with its sign, point and exponent) in
/// `text` rewritten by [`short_number`]: the safety net for messages that
/// echo a number the user typed.
pub fn shorten_numbers(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < bytes.len() {
        let starts_number = bytes[i].is_ascii_digit()
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'));
        if !starts_number {
            let ch = text[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
            continue;
        }
        let mut j = i;
        while j < bytes.len() && (bytes[j].is_ascii_digit() || bytes[j] == b'.') {
            j += 1;
        }
        if j < bytes.len() && (bytes[j] == b'e' || bytes[j] == b'E') {
            let mut k = j + 1;
            if k < bytes.len() && (bytes[k] == b'-' || bytes[k] == b'+') {
                k += 1;
            }
            if k < bytes.len() && bytes[k].is_ascii_digit() {
                while k < bytes.len() && bytes[k].is_ascii_digit() {
                    k += 1;
                }
                j = k;
            }
        }
        let token = &text[i..j];
        let digits = token.bytes().filter(u8::is_ascii_digit).count();
        match token.parse::<f64>() {
            Ok(v) if digits > 16 => out.push_str(&short_number(v)),
            _ => out.push_str(token),
        }
        i = j;
    }
    out
}

/// Result with the library's error.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Bad input at `field` of `origin`.
    pub fn input(
        origin: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Input(InputError {
            origin: origin.into(),
            field: field.into(),
            position: None,
            message: message.into(),
        })
    }

    /// A failed read or write of `path`.
    pub fn io(path: impl fmt::Display, err: &std::io::Error) -> Self {
        Error::Io {
            path: path.to_string(),
            message: err.to_string(),
        }
    }

    /// Exit code the binary should use: 2 for the user's input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) | Error::Io { .. } => 2,
            Error::Numerical(_) => 1,
        }
    }

    /// Prefix the field path with `parent` (`ks` + `r0` → `ks.r0`) and set the
    /// origin if it was left empty, so inner code need not know where it is.
    pub fn within(self, origin: &str, parent: &str) -> Self {
        match self {
            // An error that already names its own file (a CSV a problem refers to) keeps it.
            Error::Input(e) if !e.origin.is_empty() && e.origin != origin => Error::Input(e),
            Error::Input(mut e) => {
                e.origin = origin.to_string();
                if !parent.is_empty() {
                    e.field = if e.field.is_empty() {
                        parent.to_string()
                    } else {
                        format!("{parent}.{}", e.field)
                    };
                }
                Error::Input(e)
            }
            other => other,
        }
    }
}

/// `value` if it is finite with 0 < value ≤ `max` (in `unit`), else an
/// error naming `field` and the range: the physical caps that keep every
/// computation finite (a 1e300 kg mass is refused here, not met as NaN).
pub fn positive_at_most(value: f64, field: &str, unit: &str, max: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(value)
    } else {
        Err(field_error(
            field,
            format!(
                "expected 0 < value ≤ {}{}{unit}, got {}",
                short_number(max),
                if unit.is_empty() { "" } else { " " },
                short_number(value)
            ),
        ))
    }
}

/// Errors from inner code that knows the field but not the file.
pub fn field_error(field: impl Into<String>, message: impl Into<String>) -> Error {
    Error::input("", field, message)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_are_shortened_and_empty_places_left_out() {
        let long = format!("got {}", 1e308);
        assert_eq!(shorten_numbers(&long), "got 1.0000e308");
        assert_eq!(
            shorten_numbers("θ = 0.25 rad, 12 knots, x2"),
            "θ = 0.25 rad, 12 knots, x2"
        );
        assert_eq!(short_number(0.125), "0.125");
        let e = Error::input("", "--measured", "expected a file");
        assert_eq!(e.to_string(), "--measured: expected a file");
        let e = Error::input("p.json", "", "bad");
        assert_eq!(e.to_string(), "p.json: bad");
    }
}
