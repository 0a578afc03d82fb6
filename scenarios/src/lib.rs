//! Scenario schema and the built-in scenario library of paddysim.
//!
//! A scenario file is JSON read into [`Scenario`] (every field has a default, unknown
//! fields are errors), then checked by [`validate()`]. Errors name the field's path and the
//! bad value, for example `terrain.ditches[1].depth_m = -0.2: must be > 0`.

pub mod builtin;
pub mod driver;
pub mod json;
pub mod scenario;
pub mod sensors;
pub mod terrain;
pub mod validate;

pub use scenario::Scenario;
pub use validate::{parse, read, validate, ScenarioError};
