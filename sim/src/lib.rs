//! The paddysim simulator.
