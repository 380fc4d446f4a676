//! Names the batch keeps for itself (the files in its folder, the
//! placeholders it derives) and row names: the folder each row writes into
//! `DIR/<id>-<side>/`, checked once by one rule for a manifest and for the
//! tables a merge reads back.

/// A marker file that a folder is a batch's, so a rerun may resume into it.
pub const MARKER: &str = ".kinshape-batch";

/// The lock file a running batch holds in its folder.
pub const LOCK: &str = ".kinshape-batch.lock";

/// The name of [`BatchInfo`](super::BatchInfo)'s file in a batch folder.
pub const INFO: &str = "batch.json";

/// Placeholders the batch fills itself (besides `{{recording}}`, the row's
/// recording resolved against the manifest).
pub const DERIVED: [&str; 5] = [
    "scenarios",
    "stance_count",
    "first_stance_s",
    "stance_s",
    "target_end_s",
];

/// Names the batch itself writes in its folder: a row may not take them.
pub const RESERVED: [&str; 6] = [MARKER, LOCK, INFO, "cohort.csv", "index.html", "cohort.svg"];

/// Longest row name, bytes. A file name holds at most 255 bytes; a row's
/// folder also gets `-step<k>` (with `--per-step`), and the output writer
/// names its staging folder and lock beside it `.<name>.kinshape-…` with a
/// unique suffix: 160 bytes leaves room for both.
pub const MAX_NAME_BYTES: usize = 160;

/// An id or a side: letters, digits, `_ - .`, not starting with `.` (hidden
/// names are the batch's and the writer's own).
pub fn check_part(value: &str) -> Result<(), String> {
    if !plain_name(value) || value.starts_with('.') {
        return Err(format!(
            "expected a name of letters, digits, _ - . not starting with . (it names the output folder), got '{}'",
            value.escape_debug()
        ));
    }
    Ok(())
}

/// A row's folder name (`<id>-<side>`, or read back from a table with its
/// `-step<k>`): plain, at most [`MAX_NAME_BYTES`], none of [`RESERVED`],
/// and (for a manifest's row) not ending in the per-step suffix.
pub fn check_row_name(name: &str) -> Result<(), String> {
    check_part(name)?;
    if name.len() > MAX_NAME_BYTES {
        return Err(format!(
            "the folder name {}… is {} bytes; expected at most {MAX_NAME_BYTES} (a file name holds 255 with the suffixes the batch adds): shorten the id or side",
            &name[..24],
            name.len()
        ));
    }
    if RESERVED.iter().any(|r| r.eq_ignore_ascii_case(name)) {
        return Err(format!(
            "'{name}' is a name the batch writes itself ({}); choose another id or side",
            RESERVED.join(", ")
        ));
    }
    if step_of(name).is_some() {
        return Err(format!(
            "'{name}' ends like a per-step folder (-step<k>), which another row's steps may take; choose another id or side"
        ));
    }
    Ok(())
}

/// `k` when `name` ends in `-step<k>`.
pub fn step_of(name: &str) -> Option<usize> {
    let (_, k) = name.rsplit_once("-step")?;
    (!k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
        .then(|| k.parse().ok())
        .flatten()
}

/// A name read back from a table (a merge): a row name, or one with a `-step<k>` suffix.
pub fn check_table_name(name: &str) -> Result<(), String> {
    match name.rsplit_once("-step") {
        Some((row, _)) if step_of(name).is_some() => check_row_name(row),
        _ => check_row_name(name),
    }
}

/// Letters, digits, `_ - .`: a name that is safe as (part of) a file name.
pub fn plain_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
}
