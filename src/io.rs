//! Reading input files, and JSON in and out.
//!
//! JSON is read with the field path of any error (`setup.friction.mu_s`) and
//! its line and column; written only when every number is finite. Outputs
//! are published by [`crate::output`].

use std::fs;
use std::path::Path;

use serde::de::DeserializeOwned;

use crate::error::{Error, InputError, Result};

mod locate;

/// Largest input file read, in bytes (a problem file is a few kB).
pub const MAX_INPUT_BYTES: u64 = 256 * 1024 * 1024;

/// Read a whole file's bytes: regular files only (a device, FIFO or folder
/// is refused before it is opened, so `/dev/zero` cannot fill memory and a
/// FIFO cannot block), at most [`MAX_INPUT_BYTES`] (also enforced while
/// reading, should the file grow).
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    use std::io::Read as _;
    let origin = path.display().to_string();
    let meta = fs::metadata(path).map_err(|e| Error::io(path.display(), &e))?;
    if !meta.is_file() {
        return Err(Error::input(
            origin,
            "",
            "expected a regular file (not a folder, device or pipe)",
        ));
    }
    let too_big = || {
        Error::input(
            path.display().to_string(),
            "",
            format!("expected a file of at most {} MB", MAX_INPUT_BYTES >> 20),
        )
    };
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_big());
    }
    let file = fs::File::open(path).map_err(|e| Error::io(path.display(), &e))?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path.display(), &e))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_big());
    }
    Ok(bytes)
}

/// Read a whole text file as [`read_bytes`] does: UTF-8, a leading
/// byte-order mark dropped.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = read_bytes(path)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::input(
            path.display().to_string(),
            "",
            format!(
                "expected UTF-8 text; byte {} is not",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// Parse JSON text into `T`, reporting the failing field path and position.
pub fn parse_json<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let field = if path == "." { String::new() } else { path };
        let (field, message) = split_nested(field, strip_position(&inner.to_string()));
        let (field, position, message) = placed(text, field, &inner, message);
        Error::Input(InputError {
            origin: origin.to_string(),
            field,
            position: Some(position),
            message,
        })
    })?;
    de.end().map_err(|e| {
        Error::input(
            origin,
            "",
            format!(
                "unexpected text after the JSON value (line {}, column {})",
                e.line(),
                e.column()
            ),
        )
    })?;
    Ok(value)
}

/// The field, position and message an error is reported with. A value
/// that does not fit (a wrong type, an unknown field) is placed at its
/// field's key in the text, where serde may have noticed it only at the end
/// of a buffered section; a syntax error keeps serde's exact position and
/// names the field it follows (a missing comma: the field before it).
fn placed(
    text: &str,
    field: String,
    inner: &serde_json::Error,
    message: String,
) -> (String, (usize, usize), String) {
    use serde_json::error::Category;
    let at = (inner.line(), inner.column());
    match inner.classify() {
        Category::Data => {
            let position = locate::field_position(text, &field).unwrap_or(at);
            (field, position, message)
        }
        Category::Syntax | Category::Eof if field.is_empty() || field.ends_with('?') => {
            match locate::context_at(text, at.0, at.1) {
                Some(before) if message.starts_with("expected `,`") => {
                    let message = format!("{message} after this field's value (a missing comma?)");
                    (before, at, message)
                }
                Some(before) => (before, at, message),
                None => (field, at, message),
            }
        }
        _ => (field, at, message),
    }
}

/// Marks an error raised by a hand-written deserializer with the field path
/// inside it, so [`parse_json`] can join it to the outer path.
pub fn nested_error(path: &str, message: &str) -> String {
    format!("\u{1}{path}\u{1}{}", strip_position(message))
}

fn split_nested(field: String, message: String) -> (String, String) {
    let Some(rest) = message.strip_prefix('\u{1}') else {
        return (field, message);
    };
    let Some((inner, text)) = rest.split_once('\u{1}') else {
        return (field, message);
    };
    let inner = inner.trim_start_matches('.');
    let joined = match (field.is_empty(), inner.is_empty()) {
        (_, true) => field,
        (true, false) => inner.to_string(),
        (false, false) => format!("{field}.{inner}"),
    };
    (joined, text.to_string())
}

/// serde_json appends " at line L column C"; we print the position ourselves.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}

/// Read and parse a JSON file.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = read_text(path)?;
    parse_json(&text, &path.display().to_string())
}

/// Serialise to pretty JSON, refusing NaN or infinity (which JSON cannot hold).
pub fn to_json_pretty<T: serde::Serialize>(value: &T) -> Result<String> {
    let v = serde_json::to_value(value)
        .map_err(|e| Error::Numerical(format!("could not serialise output: {e}")))?;
    check_finite(&v, "")?;
    serde_json::to_string_pretty(&v).map_err(|e| Error::Numerical(e.to_string()))
}

fn check_finite(v: &serde_json::Value, at: &str) -> Result<()> {
    match v {
        // serde_json turns NaN and inf into null; outputs never hold a null on purpose.
        serde_json::Value::Null => Err(Error::Numerical(format!(
            "non-finite number (NaN or inf) at {at}"
        ))),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| check_finite(x, &format!("{at}[{i}]"))),
        serde_json::Value::Object(m) => m
            .iter()
            .try_for_each(|(k, x)| check_finite(x, &format!("{at}.{k}"))),
        _ => Ok(()),
    }
}
