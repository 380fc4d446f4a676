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
    Io { path: String, message: String },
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
        write!(f, "{}", self.origin)?;
        if let Some((line, column)) = self.position {
            write!(f, " (line {line}, column {column})")?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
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

/// Errors from inner code that knows the field but not the file.
pub fn field_error(field: impl Into<String>, message: impl Into<String>) -> Error {
    Error::input("", field, message)
}
