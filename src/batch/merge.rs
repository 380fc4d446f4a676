//! `batch merge`: the tables of several shard folders joined into one,
//! after checking what is read back as a manifest is checked.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use super::cohort::BatchInfo;
use super::names::{check_table_name, INFO};
use crate::error::{Error, Result};
use crate::output::Output;
use crate::report::cohort::RowResult;
use crate::report::cohort::{index_html, table_csv};

/// `p` absolute and without `.`/`..` (the nearest existing ancestor resolved
/// through the file system, the rest appended), so two paths compare.
fn absolute(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    match (p.parent(), p.file_name()) {
        (Some(parent), Some(name)) => {
            let parent = if parent.as_os_str().is_empty() {
                Path::new(".")
            } else {
                parent
            };
            absolute(parent).join(name)
        }
        _ => std::env::current_dir().unwrap_or_default().join(p),
    }
}

/// `to` relative to the folder `from`, `/`-separated (for a link in a page in `from`).
pub fn relative(from: &Path, to: &Path) -> String {
    let (from, to) = (absolute(from), absolute(to));
    let a: Vec<Component> = from.components().collect();
    let b: Vec<Component> = to.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".to_string(); a.len() - common];
    parts.extend(
        b[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().to_string()),
    );
    parts.join("/")
}

/// What a merge joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Merged {
    /// Rows in the merged table.
    pub rows: usize,
    /// Folders joined.
    pub folders: usize,
}

/// A shard folder's `batch.json`.
fn info_of(dir: &Path) -> Result<BatchInfo> {
    let path = dir.join(INFO);
    if !path.is_file() {
        return Err(Error::input(
            dir.display().to_string(),
            "",
            format!("not a kinshape batch folder (no {INFO}): give the -o folders of `kinshape batch --shard`"),
        ));
    }
    crate::io::read_json(&path)
}

/// Join the cohort tables of batch folders `dirs` into `out`: every shard
/// of the same manifest, template and stance settings (their hashes in
/// batch.json compared), no row in two shards, every name and cell read
/// back checked ([`read_table`]); links in the merged index.html relative to it.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Merged> {
    let Some(first_dir) = dirs.first() else {
        return Err(Error::input(
            "kinshape batch merge",
            "",
            "expected the batch folders to join",
        ));
    };
    let first = info_of(first_dir)?;
    let target = absolute(out);
    let mut all: Vec<(RowResult, &PathBuf)> = Vec::new();
    let mut seen: HashMap<String, &PathBuf> = HashMap::new();
    for dir in dirs {
        if absolute(dir) == target {
            return Err(Error::input(
                out.display().to_string(),
                "",
                "is one of the folders being merged; choose another -o",
            ));
        }
        let info = info_of(dir)?;
        let same = (
            &info.manifest_hash,
            &info.template_hash,
            &info.settings_hash,
        ) == (
            &first.manifest_hash,
            &first.template_hash,
            &first.settings_hash,
        );
        if !same {
            return Err(Error::input(
                dir.join(INFO).display().to_string(),
                "",
                format!(
                    "a batch of another manifest, template or stance settings than {} (manifest {} vs {}, template {} vs {}): shards to merge come from one batch",
                    first_dir.display(),
                    info.manifest_hash,
                    first.manifest_hash,
                    info.template_hash,
                    first.template_hash
                ),
            ));
        }
        for r in read_table(&dir.join("cohort.csv"))? {
            if let Some(other) = seen.insert(r.name.to_lowercase(), dir) {
                return Err(Error::input(
                    dir.join("cohort.csv").display().to_string(),
                    r.name.clone(),
                    format!("also in {}: shards must not overlap", other.display()),
                ));
            }
            all.push((r, dir));
        }
    }
    all.sort_by(|a, b| a.0.line.cmp(&b.0.line).then(a.0.name.cmp(&b.0.name)));
    let links: HashMap<String, String> = all
        .iter()
        .map(|(r, d)| (r.name.clone(), relative(out, &d.join(&r.name))))
        .collect();
    let folders: HashMap<String, PathBuf> = all
        .iter()
        .map(|(r, d)| (r.name.clone(), d.join(&r.name)))
        .collect();
    let results: Vec<RowResult> = all.into_iter().map(|(r, _)| r).collect();
    let pairs = super::cohort::pairs(&results, &|r| folders[&r.name].clone());
    let mut output = Output::folder(out, true)?;
    output.add("cohort.csv", table_csv(&results));
    let page = index_html(
        "kinshape batch (merged)",
        &results,
        &|r| links.get(&r.name).cloned().unwrap_or_default(),
        &pairs,
    );
    if let Some(svg) = crate::report::cohort::cohort_svg(&results) {
        output.add("cohort.svg", svg);
    }
    output.add("index.html", page);
    let merged = BatchInfo {
        shard: String::new(),
        ..first
    };
    output.add(INFO, crate::io::to_json_pretty(&merged)?);
    output.publish()?;
    Ok(Merged {
        rows: results.len(),
        folders: dirs.len(),
    })
}

/// Read a cohort.csv written by a batch: every row's name checked by the
/// manifest's rule (an id and side, maybe with `-step<k>`), every cell by its column.
pub fn read_table(path: &std::path::Path) -> Result<Vec<RowResult>> {
    let origin = path.display().to_string();
    let text = crate::io::read_text(path)?;
    let rows = crate::report::cohort::parse_table(&text, &origin)?;
    for (i, r) in rows.iter().enumerate() {
        check_table_name(&r.name).map_err(|m| {
            crate::error::Error::input(&origin, format!("line {} column name", i + 2), m)
        })?;
    }
    Ok(rows)
}
