//! The problem template: a problem file with `{{placeholders}}`, filled
//! once per row with the row's cells and the values the batch derives.

use super::manifest::Manifest;
use super::names::{plain_name, DERIVED};
use crate::error::{Error, Result};

/// The `{{name}}` placeholders of a template, in order of first use.
pub fn placeholders(template: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for (_, name) in spans(template) {
        if !out.iter().any(|n| n == name) {
            out.push(name.to_string());
        }
    }
    out
}

/// The placeholders a template uses as JSON values outside any string
/// (`"mass": {{body_mass_kg}}`): their cells must be numbers.
pub fn numeric_placeholders(template: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let (mut in_string, mut escaped) = (false, false);
    let mut spans = spans(template).peekable();
    for (i, c) in template.char_indices() {
        if spans.peek().is_some_and(|(at, _)| *at == i) {
            let (_, name) = spans.next().unwrap_or((0, ""));
            if !in_string && !out.iter().any(|n| n == name) {
                out.push(name.to_string());
            }
        }
        match (in_string, escaped, c) {
            (true, true, _) => escaped = false,
            (true, false, '\\') => escaped = true,
            (_, false, '"') => in_string = !in_string,
            _ => {}
        }
    }
    out
}

/// Every `{{…}}` of a template: its byte offset and the text inside.
fn spans(template: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut at = 0;
    std::iter::from_fn(move || {
        let i = at + template[at..].find("{{")?;
        let j = template[i + 2..].find("}}").map(|j| i + 2 + j);
        let inner_end = j.unwrap_or(template.len());
        at = j.map_or(template.len(), |j| j + 2);
        Some((i, &template[i + 2..inner_end]))
    })
}

/// 1-based line of byte `offset`.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset].matches('\n').count() + 1
}

/// Check a template once, before any row runs: every placeholder spelled
/// `{{name}}` exactly (no spaces, closed) and known (a manifest column or
/// one the batch derives), and the template with every placeholder filled
/// (the first row's cells, sample stances) a problem file by the schema.
/// Errors name the template, its line and the placeholder or field.
pub fn check_template(template: &str, origin: &str, manifest: &Manifest) -> Result<()> {
    let known = |name: &str| {
        manifest.columns.iter().any(|c| c == name) || DERIVED.contains(&name) || name == "recording"
    };
    for (offset, inner) in spans(template) {
        let line = line_of(template, offset);
        if !template[offset + 2..].contains("}}") || inner.contains("{{") || inner.contains('\n') {
            return Err(Error::input(
                origin,
                format!("line {line}"),
                "a placeholder {{ that is never closed with }} on its line",
            ));
        }
        let at = format!("line {line}: {{{{{inner}}}}}");
        if inner.trim() != inner || inner.is_empty() || !plain_name(inner) {
            return Err(Error::input(
                origin,
                at,
                format!(
                    "expected a placeholder spelled {{{{name}}}} exactly (no spaces), such as {{{{{}}}}}",
                    inner.trim()
                ),
            ));
        }
        if !known(inner) {
            return Err(Error::input(
                origin,
                at,
                format!(
                    "unknown placeholder; expected a manifest column ({}) or one of recording, {}",
                    manifest.columns.join(", "),
                    DERIVED.join(", ")
                ),
            ));
        }
    }
    let sample = sample(template, manifest.rows.first());
    let origin = format!("{origin} (filled with the manifest's first row)");
    crate::io::parse_json::<crate::problem::ProblemSpec>(&sample, &origin)?;
    Ok(())
}

/// The template filled with a row's cells (or 0) and sample derived values
/// (no stances): a problem to check, or to read settings from.
fn sample(template: &str, row: Option<&super::manifest::ManifestRow>) -> String {
    fill(template, &|name| {
        Some(match name {
            "scenarios" => "[]".to_string(),
            "stance_count" => "1".into(),
            "first_stance_s" => "0".into(),
            "stance_s" => "0.6".into(),
            "target_end_s" => "0.58".into(),
            "recording" => "recording.csv".into(),
            column => json_escape(row.and_then(|r| r.get(column)).unwrap_or("0")),
        })
    })
}

/// The design's integration rate for `row`, Hz: 1/`integrator.dt` of the
/// template filled with the row, when it integrates with a fixed step.
pub fn design_rate_hz(template: &str, row: &super::manifest::ManifestRow) -> Option<f64> {
    let value: serde_json::Value = serde_json::from_str(&sample(template, Some(row))).ok()?;
    let dt = value.get("integrator")?.get("dt")?.as_f64()?;
    (dt.is_finite() && dt > 0.0).then(|| 1.0 / dt)
}

/// Text safe inside a JSON string.
pub(crate) fn json_escape(s: &str) -> String {
    let quoted = serde_json::to_string(s).unwrap_or_default();
    quoted[1..quoted.len().saturating_sub(1)].to_string()
}

/// The template with every `{{name}}` replaced by its value (derived values
/// as given, JSON text; cells escaped for a JSON string). One pass over the
/// template: a value is never searched for placeholders.
pub fn fill(template: &str, values: &dyn Fn(&str) -> Option<String>) -> String {
    let mut out = String::with_capacity(template.len());
    let mut rest = template;
    while let Some(i) = rest.find("{{") {
        let after = &rest[i + 2..];
        let Some(j) = after.find("}}") else { break };
        out.push_str(&rest[..i]);
        match values(&after[..j]) {
            Some(v) => out.push_str(&v),
            None => out.push_str(&rest[i..i + 2 + j + 2]),
        }
        rest = &after[j + 2..];
    }
    out.push_str(rest);
    out
}
