//! Command-line arguments the commands share: the flag that names a library
//! setting, and lists of angles.

use crate::error::Result;

/// Library errors name their settings (`measured`, `rate_hz`); on the
/// command line those are flags of `A`, each with the setting's name as its
/// id (clap's id is the field's name), so an error that names no file and
/// whose field is the id of one of `A`'s flags is placed at that flag
/// instead (`rate_hz` → `--rate-hz: …`; a position inside the flag's value
/// reads `--r (line 1, column 5): …`).
pub(crate) fn with_flags<A: clap::Args>(e: crate::error::Error) -> crate::error::Error {
    match e {
        crate::error::Error::Input(mut i) if i.origin.is_empty() => {
            let command = A::augment_args(clap::Command::new(""));
            let long = command
                .get_arguments()
                .find(|a| a.get_id().as_str() == i.field)
                .and_then(|a| a.get_long());
            if let Some(long) = long {
                i.origin = format!("--{long}");
                i.field.clear();
            }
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
