//! The subcommands that are more than a few lines of glue.

pub mod check;
pub mod figures;
pub mod report;
pub mod sweep;
pub mod table;
pub mod tune;
