//! The problem template: a problem file with `{{placeholders}}`, filled
//! once per row with the row's cells and the values the batch derives.

use super::manifest::Manifest;
use crate::error::{Error, Result};

/// Placeholders the batch fills itself (besides `{{recording}}`, the row's
/// recording resolved against the manifest).
pub const DERIVED: [&str; 5] = [
    "scenarios",
    "stance_count",
    "first_stance_s",
    "stance_s",
    "target_end_s",
];

/// The `{{name}}` placeholders of a template, in order of first use.
pub fn placeholders(template: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut rest = template;
    while let Some(i) = rest.find("{{") {
        let after = &rest[i + 2..];
        let Some(j) = after.find("}}") else { break };
        let name = after[..j].trim().to_string();
        if !out.contains(&name) {
            out.push(name);
        }
        rest = &after[j + 2..];
    }
    out
}

/// Check that every placeholder of `template` is a manifest column or one
/// the batch derives.
pub fn check_template(template: &str, origin: &str, manifest: &Manifest) -> Result<()> {
    for name in placeholders(template) {
        let known = manifest.columns.contains(&name) || DERIVED.contains(&name.as_str());
        if !known {
            return Err(Error::input(
                origin,
                format!("{{{{{name}}}}}"),
                format!(
                    "unknown placeholder; expected a manifest column ({}) or one of {}",
                    manifest.columns.join(", "),
                    DERIVED.join(", ")
                ),
            ));
        }
    }
    Ok(())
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
