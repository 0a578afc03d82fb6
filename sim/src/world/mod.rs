//! The simulated world: the terrain and the rapier physics of the machine on it, its
//! sensors, the closed loop that drives the real controller, and what a run records.
//!
//! - [`terrain`]: the terrain as a query interface;
//! - [`crab`]: the machine's crab over the field, which its gyro does not see;
//! - [`physics`]: the rapier world (hardpan height field, chassis, three soil–tyre wheels);
//! - [`sensors`]: the RTK-GPS receiver and the attitude sensor;
//! - [`simulation`]: the closed loop as an object, [`simulation::Simulation`], advanced one
//!   physics step per call (its module doc gives the order of one step, which
//!   `Simulation::step` runs);
//! - [`start`]: where a run starts, spread over seeds where the scenario asks;
//! - [`subsystems`]: the parts of the loop with one step signature each: the sensors and
//!   the driver synchronise to the step's time, the actuator and the world advance;
//! - [`observers`]: what a run records (log, metrics, events, wheels) as observers of its
//!   steps;
//! - [`driver`]: what drives the machine: the real controller or an open-loop rig;
//! - [`run`]: the records of a run and `run()`, a loop over a `Simulation`;
//! - [`wheel_stats`]: the wheels over the metrics window, for the summary;
//! - [`events`]: rows and U-turns of a run;
//! - [`planting`]: the seedlings the planting unit plants on the rows, and their metrics
//!   (offsets from a tensed rope, neighbouring rows of adjacent passes, hill spacing);
//! - [`guard`]: the divergence guard that stops a run whose physics left its limits;
//! - [`metrics`]: RMS and max−min accumulated as the run goes, and the window they are
//!   taken over;
//! - [`iso`]: the ISO 12188-2-style report: a representative point's |XTE| interpolated
//!   from the physics steps, the GPS XTE, and the spacing of adjacent passes;
//! - [`log`]: the run log's one column list, its CSV writer and its reader;
//! - [`truth_line`]: the passes as the truth measures offsets from them, written apart
//!   from the controller's line geometry;
//! - [`rng`]: random streams derived from (seed, stream name).

pub mod crab;
pub mod driver;
pub mod events;
pub mod guard;
pub mod iso;
pub mod log;
pub mod metrics;
pub mod observers;
pub mod physics;
pub mod planting;
pub mod rng;
pub mod run;
pub mod sensors;
pub mod simulation;
pub mod start;
pub mod subsystems;
pub mod terrain;
pub mod truth_line;
pub mod wheel_stats;
