//! A digitised figure ([`Curves`]) read from its CSV: what the comparisons,
//! the cross-validation and the rig study all read.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};

/// A digitised figure: named columns over time, None where not drawn.
#[derive(Debug, Clone)]
pub struct Curves {
    /// Times, s.
    pub t: Vec<f64>,
    /// Each digitised column by name, None where the figure draws nothing.
    pub columns: BTreeMap<String, Vec<Option<f64>>>,
}

impl Curves {
    /// Read a CSV with a header row; blank cells are None.
    pub fn read(path: &Path) -> Result<Curves> {
        let origin = path.display().to_string();
        let text = crate::io::read_text(path)?;
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut columns: Vec<Vec<Option<f64>>> = vec![Vec::new(); header.len()];
        for (row, line) in lines.enumerate() {
            for (i, cell) in line.split(',').enumerate().take(header.len()) {
                let cell = cell.trim();
                let v = if cell.is_empty() {
                    None
                } else {
                    Some(cell.parse::<f64>().map_err(|_| {
                        Error::input(
                            &origin,
                            format!("row {} column {}", row + 2, header[i]),
                            "expected a number",
                        )
                    })?)
                };
                columns[i].push(v);
            }
        }
        let t = columns
            .first()
            .map(|c| c.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
            .unwrap_or_default();
        Ok(Curves {
            t,
            columns: header.into_iter().zip(columns).skip(1).collect(),
        })
    }

    /// (t, value) pairs of a column where drawn.
    pub fn points(&self, name: &str) -> Vec<(f64, f64)> {
        self.columns
            .get(name)
            .map(|c| {
                self.t
                    .iter()
                    .zip(c)
                    .filter_map(|(t, v)| v.map(|v| (*t, v)))
                    .collect()
            })
            .unwrap_or_default()
    }
}
