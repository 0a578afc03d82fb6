//! `paddysim table`: the paper's Table 1, simulated, beside the paper's values.

use super::atomic;
use super::provenance::Kind;
use anyhow::{Context, Result};
use std::path::Path;

/// Run the table sweep with `seeds` seeds into `out` and write table.{csv,json,md}, and
/// with `figures` the figures and report.html.
pub fn run(
    seeds: u32,
    out: &Path,
    json: bool,
    threads: Option<usize>,
    figures: bool,
) -> Result<()> {
    let file = sim::lab::table::sweep_file(seeds).map_err(anyhow::Error::msg)?;
    let plan = sim::lab::sweep::plan(&file, Path::new(".")).context("built-in table sweep")?;
    let started = std::time::Instant::now();
    let cells = super::sweep::run(&plan, out, Kind::Sweep, None, threads)?;
    let table = sim::lab::table::build(&cells);
    let md = reports::table::markdown(&table);
    let table_json = serde_json::to_string_pretty(&table.rows)?;
    atomic::write(&out.join("table.md"), &md)?;
    atomic::write(&out.join("table.csv"), reports::table::csv(&table))?;
    atomic::write(
        &out.join("table.json"),
        format!("{}\n", serde_json::to_string_pretty(&table)?),
    )?;
    if figures {
        super::figures::table_figures(out, &table)?;
        super::report::run(out)?;
    }
    eprintln!(
        "table: {} cells × {seeds} seeds in {:.1} s; written to {}",
        cells.len(),
        started.elapsed().as_secs_f64(),
        out.display()
    );
    if json {
        println!("{table_json}");
    } else {
        print!("{md}");
    }
    Ok(())
}
