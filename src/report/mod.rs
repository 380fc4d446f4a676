//! Turning runs into things people read: trajectories with units, summaries,
//! CSV files and SVG plots.

pub mod design;
pub mod html;
pub mod plots;
pub mod trajectory;
pub mod write;

pub use trajectory::{run_problem, Row, SimOutput, Summary};
