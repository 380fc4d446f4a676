//! The problem file's JSON types that sit below the validated problem:
//! serde only, no validation and no physics. `problem.rs` holds the design
//! section as one of these, and `design/` builds from it, so neither
//! imports the other's module.

pub mod design;
pub mod error_unit;
pub mod uncertainty;

pub use design::DesignSpec;
pub use uncertainty::UncertaintySpec;
