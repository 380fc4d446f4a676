//! Cohort design: one wheel per manifest row (a person and side), each from
//! a problem template filled with the row and with the stance phases found in
//! the row's force-plate recording.
//!
//! A manifest is a CSV with a header; `id`, `side` and `recording` (a CSV of
//! `t` s and `fv` N, relative to the manifest) are required, and every column
//! is a placeholder `{{column}}` in the template. The batch adds, from the
//! recording's stances ([`crate::gait`]):
//!
//! | placeholder | value |
//! |---|---|
//! | `{{recording}}` | the recording's path, resolved against the manifest |
//! | `{{scenarios}}` | a JSON array with one load case per kept stance (the recording with `time_offset` at the stance's start), equal weights |
//! | `{{stance_count}}` | how many stances were kept |
//! | `{{first_stance_s}}` | the first kept stance's start, s |
//! | `{{stance_s}}` | the shortest kept stance, s (the run's duration) |
//! | `{{target_end_s}}` | `stance_s` less 0.02 s, floored to 0.02 s (the last target time) |
//!
//! With `per_step`, each kept stance is a row of its own (`<id>-<side>-step<k>`,
//! the scenarios then hold that stance alone): "gait cycle instances".
//!
//! Each row's outputs go to `DIR/<id>-<side>/` through one
//! [`crate::output::Output`], so a failing row writes nothing;
//! `inputs.hash` there (FNV-1a of the row, the template and the
//! recording's bytes) lets a rerun skip rows whose inputs have not changed.
//!
//! **Bounds.** A manifest holds at most [`MAX_ROWS`] rows, counted while it
//! is read (a longer one is refused before any row is checked); its checks
//! are linear in its size. A row reads and parses its recording once, and
//! designs over at most [`MAX_STANCES`] stances (the rest are dropped with
//! their reason); each stance's load case holds only the samples of its own
//! run. Rows run in chunks, so memory holds one chunk's problems.

mod cohort;
mod job;
mod lock;
mod manifest;
mod merge;
mod names;
mod row;
mod steps;
mod template;

pub use cohort::{pairs, run_cohort, BatchInfo, CohortInputs, CohortRun, CohortSettings};
pub use job::{input_files, jobs, person_of, recording_of, Job, MAX_INPUT_FILES, MAX_STANCES};
pub use lock::BatchLock;
pub use manifest::{read_manifest, Manifest, ManifestRow, MAX_ROWS, REQUIRED};
pub use merge::{merge, read_table, relative, Merged};
pub use names::{check_row_name, DERIVED, INFO, LOCK, MARKER, MAX_NAME_BYTES, RESERVED};
pub use row::run_job;
pub use template::{check_template, placeholders};

pub use crate::report::cohort::{RowResult, RowStatus};

use crate::error::{field_error, Result};

/// `<K>/<N>`: run every N-th row starting at K (0 ≤ K < N).
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let bad = || {
        field_error(
            "shard",
            format!("expected K/N with 0 ≤ K < N (e.g. 0/16), got '{text}'"),
        )
    };
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k >= n || n > MAX_ROWS {
        return Err(bad());
    }
    Ok((k, n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::cohort::{parse_table, split_csv, table_csv, TABLE_COLUMNS};

    #[test]
    fn placeholders_are_found_once_each_in_order() {
        let t = r#"{"a": {{x}}, "b": "{{y}}", "c": {{x}}}"#;
        assert_eq!(placeholders(t), vec!["x".to_string(), "y".to_string()]);
    }

    #[test]
    fn table_lines_round_trip_through_the_csv_reader() {
        let r = RowResult {
            stances: "2 kept, 1 dropped (0.00–0.30 s: cut, really)".into(),
            ..RowResult::failed(
                3,
                "-1-left".into(),
                String::new(),
                "=HYPERLINK(\"x\"), bad".into(),
                0.5,
            )
        };
        let cells = split_csv(&r.csv_line());
        assert_eq!(cells.len(), TABLE_COLUMNS.len());
        let at = |c: &str| &cells[TABLE_COLUMNS.iter().position(|k| *k == c).unwrap()];
        // Text a spreadsheet would evaluate is neutralised, numbers of a failed row empty.
        assert_eq!(at("name"), "'-1-left");
        assert!(at("error").starts_with("'="), "{}", at("error"));
        assert_eq!(at("rms"), "");
        assert_eq!(at("mass_kg"), "");
        let back = parse_table(&table_csv(std::slice::from_ref(&r)), "t.csv").unwrap();
        assert_eq!(back, vec![r]);
        assert_eq!(parse_shard("2/3").unwrap(), (2, 3));
        assert!(parse_shard("3/3").is_err() && parse_shard("x").is_err());
    }
}
