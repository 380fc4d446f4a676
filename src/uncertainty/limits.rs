//! The bounds an `uncertainty` section is held to (samples, cut error): a
//! leaf, since the section's validation and the waviness law both check them.

/// Most samples a section may ask for (a tolerance analysis runs one
/// simulation per sample and load case; robust design as many per iteration).
pub const MAX_SAMPLES: usize = 4096;
/// Largest cut error accepted (an offset's half-width or σ, a waviness'
/// σ), m: larger is another shape, not a cut error.
pub const MAX_CUT_ERROR: f64 = 0.01;
