//! Scenario schema and built-in library.
