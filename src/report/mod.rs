//! Turning runs into things people read: CSV files, SVG plots, summary
//! tables with units and the self-contained report.html. Runs themselves
//! come from [`crate::trajectory`]; the design report is `design::report`.

pub mod cohort;
pub mod html;
pub mod plots;
pub mod spread;
pub mod swept;
pub mod write;
