//! Command-line arguments the commands share: the flag that names a library
//! setting, and lists of angles.

use crate::error::Result;

/// The flag a library setting is given by: `rate_hz` → `--rate-hz`.
pub(crate) fn flag(setting: &str) -> String {
    format!("--{}", setting.replace('_', "-"))
}

/// Library errors name their settings (`measured`, `rate_hz`); on the
/// command line those are flags, so an error whose field is one of
/// `settings` names the flag instead.
pub(crate) fn with_flags(e: crate::error::Error, settings: &[&str]) -> crate::error::Error {
    match e {
        crate::error::Error::Input(mut i) if settings.contains(&i.field.as_str()) => {
            i.field = flag(&i.field);
            crate::error::Error::Input(i)
        }
        other => other,
    }
}

/// A comma-separated list of angles in rad (`1.0,2.5,pi`): each is a formula
/// without variables.
pub(crate) fn parse_angle_list(text: &str, origin: &str) -> Result<Vec<f64>> {
    text.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            let e = crate::expr::Expr::parse(s.trim(), &[]).map_err(|e| e.within(origin, ""))?;
            let v: f64 = e.eval(&[]);
            if v.is_finite() {
                Ok(v)
            } else {
                Err(crate::Error::input(
                    origin,
                    "",
                    format!("expected finite angles in rad, got '{s}'"),
                ))
            }
        })
        .collect()
}
