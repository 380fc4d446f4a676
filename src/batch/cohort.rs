//! The cohort scheduler: a manifest's rows designed in parallel into one
//! batch folder, the table and page written at the end under the folder's lock.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::job::{fnv1a, jobs, person_of};
use super::lock::BatchLock;
use super::manifest::{read_manifest, Manifest};
use super::names::{INFO, MARKER};
use super::row::run_job;
use super::template::check_template;
use crate::error::{Error, Result};
use crate::gait::StanceSettings;
use crate::output::Output;
use crate::report::cohort::{cohort_svg, index_html, table_csv, Outline};
use crate::report::cohort::{RowResult, RowStatus};

/// How a cohort runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CohortSettings {
    /// How stances are found in the recordings.
    pub stances: StanceSettings,
    /// One design per stance instead of one over all of a row's stances.
    pub per_step: bool,
    /// Redo rows whose inputs are unchanged.
    pub force: bool,
    /// Only every N-th row from the K-th: (K, N); (0, 1) for all.
    pub shard: (usize, usize),
}

/// A manifest and its template, both checked (nothing has run yet).
#[derive(Debug, Clone)]
pub struct CohortInputs {
    /// The manifest.
    pub manifest: Manifest,
    /// The template's text.
    pub template: String,
    /// The template file.
    pub template_path: PathBuf,
    /// FNV-1a of the manifest's and the template's bytes.
    pub hashes: (String, String),
}

impl CohortInputs {
    /// Read and check a manifest and a template (exit-2 errors, nothing run).
    pub fn read(manifest: &Path, template: &Path) -> Result<CohortInputs> {
        let m = read_manifest(manifest)?;
        let text = crate::io::read_text(template)?;
        check_template(&text, &template.display().to_string(), &m)?;
        let manifest_bytes =
            std::fs::read(manifest).map_err(|e| Error::io(manifest.display(), &e))?;
        Ok(CohortInputs {
            hashes: (fnv1a(&[&manifest_bytes]), fnv1a(&[text.as_bytes()])),
            manifest: m,
            template: text,
            template_path: template.to_path_buf(),
        })
    }

    /// The folder the template's paths are relative to.
    pub fn base(&self) -> &Path {
        self.template_path.parent().unwrap_or(Path::new("."))
    }
}

/// What a batch folder came from, written as `batch.json` beside its table:
/// a merge joins only shards of one manifest, template and settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchInfo {
    /// The manifest, as given.
    pub manifest: String,
    /// FNV-1a of the manifest's bytes.
    pub manifest_hash: String,
    /// FNV-1a of the template's bytes.
    pub template_hash: String,
    /// FNV-1a of the stance settings and `per_step`.
    pub settings_hash: String,
    /// `K/N` for a shard, empty for a whole run or a merge.
    pub shard: String,
}

impl BatchInfo {
    fn new(inputs: &CohortInputs, settings: &CohortSettings) -> BatchInfo {
        let s = &settings.stances;
        let words = format!(
            "{} {} {} {} {}",
            s.on_n, s.off_n, s.min_s, s.max_s, settings.per_step
        );
        let (k, n) = settings.shard;
        BatchInfo {
            manifest: inputs.manifest.path.display().to_string(),
            manifest_hash: inputs.hashes.0.clone(),
            template_hash: inputs.hashes.1.clone(),
            settings_hash: fnv1a(&[words.as_bytes()]),
            shard: if n > 1 {
                format!("{k}/{n}")
            } else {
                String::new()
            },
        }
    }
}

/// A finished batch: every row's result, in manifest order.
#[derive(Debug, Clone)]
pub struct CohortRun {
    /// One result per job.
    pub results: Vec<RowResult>,
}

impl CohortRun {
    /// How many results have `status`.
    pub fn count(&self, status: RowStatus) -> usize {
        self.results.iter().filter(|r| r.status == status).count()
    }
}

/// Each person's wheels (rows of one id, not per-step, with a shape.json
/// in `folder_of(row)`), in manifest order: the cohort view's left against right.
pub fn pairs(
    results: &[RowResult],
    folder_of: &dyn Fn(&RowResult) -> PathBuf,
) -> Vec<(String, Vec<Outline>)> {
    let mut out: Vec<(String, Vec<Outline>)> = Vec::new();
    for r in results {
        if r.status == RowStatus::Failed || super::names::step_of(&r.name).is_some() {
            continue;
        }
        let Ok((shape, _)) = crate::shape::read_shape_file(&folder_of(r).join("shape.json")) else {
            continue;
        };
        let outline = Outline::new(&shape, &r.person.side, r.person.paretic);
        match out.iter_mut().find(|(id, _)| *id == r.person.id) {
            Some((_, list)) => list.push(outline),
            None => out.push((r.person.id.clone(), vec![outline])),
        }
    }
    out.retain(|(_, list)| list.len() >= 2);
    out
}

/// A batch folder may be resumed; any other folder that holds files is refused.
fn prepare_folder(dir: &Path) -> Result<()> {
    if dir.exists() && crate::output::is_busy(dir)? && !dir.join(MARKER).exists() {
        return Err(Error::input(
            dir.display().to_string(),
            "",
            "output folder holds files that are not a kinshape batch's; choose another with -o",
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display(), &e))?;
    Ok(())
}

/// Design every row of `inputs` (the shard's) into `dir`, in parallel on
/// rayon's pool, in chunks of 4 rows per thread (only one chunk's problems
/// are held). `sink` sees each result as its chunk finishes, with the
/// count of rows done and of all rows. A row's failure is its result; the
/// run fails (nothing designed) only when the folder cannot be used: not a
/// batch's, or another batch holds its lock. The table (cohort.csv),
/// index.html and batch.json are written at the end, under the lock.
pub fn run_cohort(
    inputs: &CohortInputs,
    dir: &Path,
    settings: &CohortSettings,
    sink: &mut dyn FnMut(&RowResult, usize, usize),
) -> Result<CohortRun> {
    prepare_folder(dir)?;
    let _lock = BatchLock::take(dir)?;
    let mut marker = Output::files();
    marker.add(
        dir.join(MARKER),
        "a kinshape batch folder: reruns resume into it\n",
    );
    marker.publish()?;
    let (k, n) = settings.shard;
    let rows: Vec<_> = inputs
        .manifest
        .rows
        .iter()
        .enumerate()
        .filter(|(i, _)| i % n == k)
        .map(|(_, r)| r)
        .collect();
    let chunk = 4 * rayon::current_num_threads().max(1);
    let mut results: Vec<RowResult> = Vec::with_capacity(rows.len());
    let mut done = 0;
    for part in rows.chunks(chunk) {
        let finished: Vec<Vec<RowResult>> = part
            .par_iter()
            .map(|row| {
                let list = jobs(
                    row,
                    &inputs.manifest,
                    &inputs.template,
                    inputs.base(),
                    &settings.stances,
                    settings.per_step,
                );
                match list {
                    Ok(list) => list
                        .iter()
                        .map(|job| run_job(job, inputs.base(), dir, settings.force))
                        .collect(),
                    Err(e) => vec![RowResult {
                        person: person_of(row),
                        ..RowResult::failed(row.line, row.key(), String::new(), e.to_string(), 0.0)
                    }],
                }
            })
            .collect();
        done += part.len();
        for r in finished.into_iter().flatten() {
            sink(&r, done, rows.len());
            results.push(r);
        }
    }
    let mut out = Output::files();
    out.add(dir.join("cohort.csv"), table_csv(&results));
    let title = format!("kinshape batch: {}", inputs.manifest.path.display());
    let pairs = pairs(&results, &|r| dir.join(&r.name));
    let page = index_html(&title, &results, &|r| r.name.clone(), &pairs);
    out.add(dir.join("index.html"), page);
    if let Some(svg) = cohort_svg(&results) {
        out.add(dir.join("cohort.svg"), svg);
    }
    out.add(
        dir.join(INFO),
        crate::io::to_json_pretty(&BatchInfo::new(inputs, settings))?,
    );
    out.publish()?;
    Ok(CohortRun { results })
}
