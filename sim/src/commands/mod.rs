//! The subcommands that work with files: the binary's side of sweeps and the table.

pub mod sweep;
pub mod table;
