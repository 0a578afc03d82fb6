//! Tables and figures of paddysim results.
//!
//! - [`paper`]: the paper's Table 1 (Zhang et al. 2013), embedded from `data/table1.csv`.
//! - [`stats`]: rank correlation.
//! - [`table`]: the simulated table beside the paper's, with the agreement, as markdown,
//!   CSV and JSON.
//! - [`figures`]: the same as SVG figures, one panel per speed.
//!
//! This crate only formats data it is given; it runs nothing and touches no files.

pub mod figures;
pub mod paper;
pub mod stats;
pub mod table;
