//! The paddysim simulator: the rapier world, sensors, the closed loop, metrics and the
//! batch runner behind the `paddysim` command.
//!
//! The simulator drives the real [`controller`] crate through its public event API only,
//! exactly as the machine's sensors would.

pub mod bench;
pub mod events;
pub mod figure_data;
pub mod gate;
pub mod log;
pub mod metrics;
pub mod optimize;
pub mod replay;
pub mod rng;
pub mod run;
pub mod sensors;
pub mod sweep;
pub mod synthetic;
pub mod terrain;
pub mod tune;
pub mod world;
