//! The manifest: a CSV with a header, one row per person and side.
//!
//! Reading it costs time and memory linear in its size: lines are counted
//! while they are read and reading stops at the row cap ([`MAX_ROWS`]), so a
//! manifest over the cap is refused before any row is checked; duplicates
//! are found with a hash set.

use std::collections::{HashMap, HashSet};
use std::io::{BufRead as _, Read as _};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{Error, Result};

/// Most rows a manifest may hold.
pub const MAX_ROWS: usize = 100_000;

/// Columns every manifest must have.
pub const REQUIRED: [&str; 3] = ["id", "side", "recording"];

/// One manifest row: its 1-based file line and its cells by column.
#[derive(Debug, Clone)]
pub struct ManifestRow {
    /// 1-based line of the manifest file.
    pub line: usize,
    /// The manifest's column names (shared by every row).
    pub columns: Arc<Vec<String>>,
    /// One value per column, in the header's order.
    pub values: Vec<String>,
}

impl ManifestRow {
    /// A cell by column name.
    pub fn get(&self, column: &str) -> Option<&str> {
        let i = self.columns.iter().position(|c| c == column)?;
        self.values.get(i).map(String::as_str)
    }

    /// (column, value) for each cell, in the header's order.
    pub fn cells(&self) -> impl Iterator<Item = (&str, &str)> {
        self.columns
            .iter()
            .map(String::as_str)
            .zip(self.values.iter().map(String::as_str))
    }

    /// `<id>-<side>`: the row's folder name.
    pub fn key(&self) -> String {
        format!(
            "{}-{}",
            self.get("id").unwrap_or(""),
            self.get("side").unwrap_or("")
        )
    }
}

/// A validated manifest: its rows in order and the folder recordings are relative to.
#[derive(Debug, Clone)]
pub struct Manifest {
    /// The manifest file.
    pub path: PathBuf,
    /// Its header: the column names.
    pub columns: Arc<Vec<String>>,
    /// Its rows, in file order.
    pub rows: Vec<ManifestRow>,
}

impl Manifest {
    /// The folder the manifest's recordings are relative to.
    pub fn base(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

/// The manifest's non-blank, non-comment lines with their 1-based numbers:
/// the header and at most [`MAX_ROWS`] rows. Reading stops at the first
/// line past the cap, so a huge file is refused without being read whole.
fn data_lines(path: &Path, origin: &str) -> Result<Vec<(usize, String)>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path.display(), &e))?;
    if !meta.is_file() {
        return Err(Error::input(
            origin,
            "",
            "expected a regular file (not a folder, device or pipe)",
        ));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::io(path.display(), &e))?;
    let limit = crate::io::MAX_INPUT_BYTES;
    let mut reader = std::io::BufReader::new(file.take(limit + 1));
    let mut lines = Vec::new();
    let mut line = String::new();
    let mut number = 0;
    let mut read = 0u64;
    loop {
        line.clear();
        let n = reader.read_line(&mut line).map_err(|e| {
            Error::input(
                origin,
                format!("line {}", number + 1),
                format!("expected UTF-8 text: {e}"),
            )
        })?;
        if n == 0 {
            break;
        }
        read += n as u64;
        if read > limit {
            return Err(Error::input(
                origin,
                "",
                format!("expected a file of at most {} MB", limit >> 20),
            ));
        }
        number += 1;
        let text = line.trim_end_matches(['\n', '\r']);
        let text = if number == 1 {
            text.trim_start_matches('\u{feff}')
        } else {
            text
        };
        if text.trim().is_empty() || text.starts_with('#') {
            continue;
        }
        if lines.len() > MAX_ROWS {
            return Err(Error::input(
                origin,
                format!("line {number}"),
                format!("more than {MAX_ROWS} rows (the most a manifest may hold): split it"),
            ));
        }
        lines.push((number, text.to_string()));
    }
    Ok(lines)
}

/// The header's column names: the required ones present, each a plain name, none twice.
fn read_header(header: &str, origin: &str) -> Result<Vec<String>> {
    let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    for required in REQUIRED {
        if !columns.iter().any(|c| c == required) {
            return Err(Error::input(
                origin,
                required,
                format!(
                    "missing column; a manifest needs {}; the header has {}",
                    REQUIRED.join(", "),
                    columns.join(", ")
                ),
            ));
        }
    }
    let mut seen = HashSet::new();
    for c in &columns {
        if !super::names::plain_name(c) {
            return Err(Error::input(
                origin,
                "line 1",
                format!("column name '{c}': expected letters, digits, _ - ."),
            ));
        }
        if !seen.insert(c.as_str()) {
            return Err(Error::input(
                origin,
                format!("line 1 column {c}"),
                "appears twice in the header: a placeholder must have one value",
            ));
        }
        if super::names::DERIVED.contains(&c.as_str()) {
            return Err(Error::input(
                origin,
                format!("line 1 column {c}"),
                format!(
                    "shadows the placeholder {{{{{c}}}}} the batch derives from the recording ({}): rename the column",
                    super::names::DERIVED.join(", ")
                ),
            ));
        }
    }
    Ok(columns)
}

/// Read and check a manifest: the required columns, no duplicate or
/// shadowing column, ids and sides that make safe folder names
/// ([`super::names::check_row_name`]), no (id, side) twice (compared as
/// folder names, case-insensitively), a recording named on every row
/// (one that is missing or unreadable fails its row only, when it runs).
/// Errors name the manifest, the line and the column.
pub fn read_manifest(path: &Path) -> Result<Manifest> {
    let origin = path.display().to_string();
    let mut lines = data_lines(path, &origin)?.into_iter();
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::input(&origin, "", "expected a header row and at least one row"))?;
    let columns = Arc::new(read_header(&header, &origin)?);
    let mut rows: Vec<ManifestRow> = Vec::with_capacity(lines.len());
    let mut keys: HashMap<String, usize> = HashMap::with_capacity(lines.len());
    for (line, text) in lines {
        let at = |column: &str| format!("line {line} column {column}");
        let values: Vec<String> = text.split(',').map(|c| c.trim().to_string()).collect();
        if values.len() != columns.len() {
            return Err(Error::input(
                &origin,
                format!("line {line}"),
                format!("expected {} cells, got {}", columns.len(), values.len()),
            ));
        }
        let row = ManifestRow {
            line,
            columns: columns.clone(),
            values,
        };
        for column in ["id", "side"] {
            super::names::check_part(row.get(column).unwrap_or(""))
                .map_err(|m| Error::input(&origin, at(column), m))?;
        }
        let key = row.key();
        super::names::check_row_name(&key).map_err(|m| Error::input(&origin, at("id"), m))?;
        if let Some(first) = keys.insert(key.to_lowercase(), line) {
            return Err(Error::input(
                &origin,
                at("id"),
                format!("{key} appears twice (also on line {first}; folder names are compared ignoring case)"),
            ));
        }
        if row.get("recording").is_none_or(|r| r.is_empty()) {
            return Err(Error::input(
                &origin,
                at("recording"),
                "expected the recording's path",
            ));
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(Error::input(&origin, "", "expected at least one row"));
    }
    Ok(Manifest {
        path: path.to_path_buf(),
        columns,
        rows,
    })
}
