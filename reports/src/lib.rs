//! Tables, figures and report pages of paddysim results.
//!
//! - [`paper`]: the paper's Table 1 (Zhang et al. 2013), embedded from `data/table1.csv`.
//! - [`stats`]: rank correlation.
//! - [`table`]: the simulated table beside the paper's, with the agreement, as markdown,
//!   CSV and JSON.
//! - [`trace`]: a run as plain numbers, for the figures.
//! - [`figures`]: track, offset, Table 1, sweep heatmaps, field map.
//! - [`render`]: a figure to PNG bytes or an SVG string, with the [`font`] embedded (in
//!   SVGs as glyph outlines, [`glyphs`]).
//! - [`html`]: a self-contained report page.
//!
//! This crate only formats data it is given; it runs nothing and touches no files.

pub mod figures;
pub mod font;
pub mod glyphs;
pub mod html;
pub mod paper;
pub mod render;
pub mod stats;
pub mod table;
pub mod trace;
