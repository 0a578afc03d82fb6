//! The subcommands, one module each (the binary's glue: files, terminal, exit codes):
//! `run`, `replay`, `config`, `bench`, `scenarios`, `schema`, `sweep` (with `merge`),
//! `table`, `tune`, `check`, `validate` and `report` (which also draws the HTML page of
//! the others' results); and what they share: the figures written beside results
//! (`figures`), output directories (`outdir`), what produced a directory (`provenance`),
//! files written whole or not at all (`atomic`), a sweep's `plan.json` (`plan_file`),
//! counts given on the command line (`args`), progress (`progress`), missing figures
//! printed as such (`format`), an unwritable stdout or stderr (`output`) and Ctrl-C's last
//! word (`interrupt`).

pub mod args;
pub mod atomic;
pub mod bench;
pub mod check;
pub mod config;
pub mod figures;
pub mod format;
pub mod interrupt;
pub mod outdir;
pub mod output;
pub mod plan_file;
pub mod progress;
pub mod provenance;
pub mod replay;
pub mod report;
pub mod run;
pub mod scenarios;
pub mod schema;
pub mod sweep;
pub mod table;
pub mod tune;
pub mod validate;

/// The command ran but its verdict is a failure (the gate found a regression, a merge is
/// partial): not an input error, so the process exits with 1, not 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Failed(pub String);
