//! `paddysim table`: the paper's Table 1, simulated, beside the paper's values.

use super::provenance::Kind;
use super::{atomic, figures, pages, sweep_dir};
use anyhow::Result;
use std::path::Path;

/// Run the table sweep with `seeds` seeds into `out` and write table.{csv,json,md}, and
/// with `figures` the figures and report.html (drawn once, from the table in memory).
pub fn run(
    seeds: u32,
    out: &Path,
    json: bool,
    threads: Option<usize>,
    figures: bool,
) -> Result<()> {
    let plan = sim::lab::table::plan(seeds).map_err(anyhow::Error::msg)?;
    let started = std::time::Instant::now();
    let cells = sweep_dir::run(&plan, out, Kind::Sweep, None, threads)?;
    let table = sim::lab::table::build(&cells);
    let md = reports::table::markdown(&table);
    atomic::write(&out.join("table.md"), &md)?;
    atomic::write(&out.join("table.csv"), reports::table::csv(&table))?;
    atomic::write(
        &out.join("table.json"),
        format!("{}\n", serde_json::to_string_pretty(&table)?),
    )?;
    if figures {
        let pngs = figures::table_figures(out, &table)?;
        pages::write_page(out, pages::table_page(&table, Some(&plan), pngs)?)?;
    }
    eprintln!(
        "table: {} cells × {} seeds in {:.1} s; written to {}",
        cells.len(),
        plan.seeds,
        started.elapsed().as_secs_f64(),
        out.display()
    );
    if json {
        println!("{}", serde_json::to_string_pretty(&table.rows)?);
    } else {
        print!("{md}");
    }
    Ok(())
}
