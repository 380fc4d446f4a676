//! OpenSim ground reactions: `.mot` and `.sto` files.
//!
//! A header of lines (the first is the file's name, then `key=value` lines
//! such as `version=1`, `nRows=…`, `nColumns=…`, `inDegrees=no`) closed by
//! `endheader`; then a row of column names, tab- or space-separated, the
//! first `time`; then one row of numbers per sample. The vertical ground
//! reactions are the columns ending in `ground_force_vy` (OpenSim's y is up;
//! N): `ground_force_vy`, `1_ground_force_vy`, `r_ground_force_vy`, …; each
//! is a [`ForceSignal`] named by its column.
//!
//! `nRows` and `nColumns`, when given, must match the table (a file cut
//! short is refused), times must increase, and a NaN is refused with its
//! row and column.

use super::forces::{ForceRecording, ForceSignal, Format, Side};
use crate::error::{field_error, Result};

/// The suffix of a vertical ground-reaction column.
const VERTICAL: &str = "ground_force_vy";

/// The header's counts, when it gives them.
#[derive(Debug, Default)]
struct Header {
    rows: Option<usize>,
    columns: Option<usize>,
}

/// The header's lines up to `endheader`: counts read, `inDegrees` checked.
fn read_header<'a>(lines: &mut impl Iterator<Item = (usize, &'a str)>) -> Result<Header> {
    let mut header = Header::default();
    for (n, line) in lines.by_ref() {
        let line = line.trim();
        if line.eq_ignore_ascii_case("endheader") {
            return Ok(header);
        }
        let Some((k, v)) = line.split_once('=') else {
            continue;
        };
        let (k, v) = (k.trim(), v.trim());
        let count = || {
            v.parse::<usize>().map_err(|_| {
                field_error(
                    format!("line {n} {k}"),
                    format!("'{v}': expected a whole number"),
                )
            })
        };
        match k {
            "nRows" | "datarows" => header.rows = Some(count()?),
            "nColumns" | "datacolumns" => header.columns = Some(count()?),
            "inDegrees" if !matches!(v, "yes" | "no") => {
                return Err(field_error(
                    format!("line {n} inDegrees"),
                    format!("'{v}': expected yes or no"),
                ))
            }
            _ => {}
        }
    }
    Err(field_error(
        "header",
        "no 'endheader' line: expected an OpenSim header (nRows=…, nColumns=…, inDegrees=…) closed by endheader",
    ))
}

/// Read a .mot/.sto file's vertical ground reactions. Errors name the line
/// and column (or header key) and what was expected; the caller adds the file.
pub fn read(text: &str) -> Result<ForceRecording> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty());
    let header = read_header(&mut lines)?;
    let (names, wanted) = read_names(&mut lines, &header)?;
    let (t, columns) = read_rows(lines, &header, &names, &wanted)?;
    let rate_hz = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
    let signals = wanted
        .iter()
        .zip(columns)
        .map(|(&i, fv)| ForceSignal {
            name: names[i].to_string(),
            fv,
        })
        .collect();
    Ok(ForceRecording {
        format: Format::Mot,
        t,
        rate_hz,
        signals,
        events: Vec::new(),
    })
}

/// The row of column names after `endheader` (time first, as many as the
/// header's nColumns) and the vertical ground reactions' indices among them.
fn read_names<'a>(
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
    header: &Header,
) -> Result<(Vec<&'a str>, Vec<usize>)> {
    let (names_line, names) = lines
        .next()
        .map(|(n, l)| (n, l.split_whitespace().collect::<Vec<_>>()))
        .ok_or_else(|| field_error("header", "expected a row of column names after endheader"))?;
    if !names
        .first()
        .is_some_and(|n| n.eq_ignore_ascii_case("time"))
    {
        return Err(field_error(
            format!("line {names_line}"),
            format!(
                "the first column is '{}': expected time",
                names.first().unwrap_or(&"")
            ),
        ));
    }
    if let Some(c) = header.columns.filter(|c| *c != names.len()) {
        return Err(field_error(
            "nColumns",
            format!(
                "the header says {c} columns, the names row has {}",
                names.len()
            ),
        ));
    }
    let wanted: Vec<usize> = (1..names.len())
        .filter(|&i| names[i].ends_with(VERTICAL))
        .collect();
    if wanted.is_empty() {
        return Err(field_error(
            format!("line {names_line}"),
            format!("no vertical ground-reaction column: expected one named like ground_force_vy, 1_ground_force_vy or r_ground_force_vy; the file has {}", names.join(", ")),
        ));
    }
    Ok((names, wanted))
}

/// The table: increasing times and the `wanted` columns, as many rows as
/// the header's nRows (at least two), every cell a finite number.
fn read_rows<'a>(
    lines: impl Iterator<Item = (usize, &'a str)>,
    header: &Header,
    names: &[&str],
    wanted: &[usize],
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let mut t: Vec<f64> = Vec::new();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
    for (n, line) in lines {
        if header.rows.is_some_and(|r| t.len() >= r) {
            return Err(field_error(
                format!("line {n}"),
                format!("more rows than the header's nRows={}", t.len()),
            ));
        }
        let cells: Vec<&str> = line.split_whitespace().collect();
        if cells.len() != names.len() {
            return Err(field_error(
                format!("line {n}"),
                format!(
                    "{} values: expected {} (one per column)",
                    cells.len(),
                    names.len()
                ),
            ));
        }
        let number = |i: usize| -> Result<f64> {
            cells[i]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    field_error(
                        format!("line {n} column {}", names[i]),
                        format!("'{}': expected a finite number", cells[i]),
                    )
                })
        };
        let time = number(0)?;
        if t.last().is_some_and(|p| time <= *p) {
            return Err(field_error(
                format!("line {n} column time"),
                "expected increasing times",
            ));
        }
        t.push(time);
        for (column, &i) in columns.iter_mut().zip(wanted) {
            column.push(number(i)?);
        }
    }
    if let Some(r) = header.rows.filter(|r| *r != t.len()) {
        return Err(field_error(
            "nRows",
            format!(
                "truncated: the header declares {r} rows, the file holds {}",
                t.len()
            ),
        ));
    }
    if t.len() < 2 {
        return Err(field_error(
            "",
            format!("expected at least two rows, got {}", t.len()),
        ));
    }
    Ok((t, columns))
}

/// The column of `side`'s vertical force among `names`: `r_`/`l_` prefixed
/// first, then OpenSim's example convention (`ground_force_vy` the right
/// foot's, `1_ground_force_vy` the left's); the only one if there is one.
pub fn column_for(names: &[&str], side: Side) -> Option<String> {
    if let [only] = names {
        return Some(only.to_string());
    }
    let preferred: &[&str] = match side {
        Side::Right => &["r_ground_force_vy", "R_ground_force_vy", "ground_force_vy"],
        Side::Left => &[
            "l_ground_force_vy",
            "L_ground_force_vy",
            "1_ground_force_vy",
        ],
    };
    preferred
        .iter()
        .find(|p| names.contains(p))
        .map(|p| p.to_string())
}

/// A .mot file of vertical ground reactions (`time` then the columns, N;
/// the horizontal components zero), as OpenSim writes one.
pub fn mot_text(name: &str, t: &[f64], columns: &[(&str, &[f64])]) -> String {
    use std::fmt::Write as _;
    let mut out = format!(
        "{name}\nversion=1\nnRows={}\nnColumns={}\ninDegrees=no\nendheader\ntime",
        t.len(),
        1 + 3 * columns.len()
    );
    for (c, _) in columns {
        let prefix = c.strip_suffix(VERTICAL).unwrap_or("");
        for axis in ["x", "y", "z"] {
            let _ = write!(out, "\t{prefix}ground_force_v{axis}");
        }
    }
    out.push('\n');
    for (k, time) in t.iter().enumerate() {
        let _ = write!(out, "{time:.6}");
        for (_, values) in columns {
            let _ = write!(out, "\t0\t{:.6}\t0", values[k]);
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mot_file_reads_back_its_vertical_columns_and_sides_pick_theirs() {
        let t = [0.0, 0.01, 0.02];
        let text = mot_text(
            "walk",
            &t,
            &[
                ("ground_force_vy", &[1.0, 2.0, 3.0]),
                ("1_ground_force_vy", &[4.0, 5.0, 6.0]),
            ],
        );
        let r = read(&text).unwrap();
        assert_eq!(r.signals.len(), 2);
        assert_eq!(r.signals[1].name, "1_ground_force_vy");
        assert_eq!(r.signals[1].fv, vec![4.0, 5.0, 6.0]);
        assert!((r.rate_hz - 100.0).abs() < 1e-9);
        let names = ["ground_force_vy", "1_ground_force_vy"];
        assert_eq!(
            column_for(&names, Side::Left).as_deref(),
            Some("1_ground_force_vy")
        );
        assert_eq!(
            column_for(&names, Side::Right).as_deref(),
            Some("ground_force_vy")
        );
        // Cut short: nRows says 3.
        let cut: String = text
            .lines()
            .take(text.lines().count() - 1)
            .collect::<Vec<_>>()
            .join("\n");
        assert!(read(&cut).unwrap_err().to_string().contains("truncated"));
        let nan = text.replace("\t5.000000", "\tNaN");
        let e = read(&nan).unwrap_err().to_string();
        assert!(
            e.contains("column 1_ground_force_vy") && e.contains("finite"),
            "{e}"
        );
        assert!(read("walk\nnRows=2\n")
            .unwrap_err()
            .to_string()
            .contains("endheader"));
    }
}
