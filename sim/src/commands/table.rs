//! `paddysim table`: the paper's Table 1, simulated, beside the paper's values.

use super::provenance::Kind;
use super::{atomic, figures, pages, sweep_dir};
use anyhow::Result;
use std::path::Path;

/// What `paddysim table` was asked.
pub struct TableArgs<'a> {
    /// Seeds per cell (`--seeds`): it enters the plan, once ([`sim::lab::table::plan`]).
    pub seeds: u32,
    /// Output directory.
    pub out: &'a Path,
    /// Print the records as JSON instead of the Markdown table.
    pub json: bool,
    /// Worker threads (all cores when `None`).
    pub threads: Option<usize>,
    /// Draw the figures and report.html.
    pub figures: bool,
    /// Print the built-in table sweep instead.
    pub print_sweep: bool,
}

/// Run the table sweep into `out` and write table.{csv,json,md}, and with `figures` the
/// figures and report.html (drawn once, from the table in memory).
pub fn run(args: &TableArgs<'_>) -> Result<()> {
    if args.print_sweep {
        print!("{}", scenarios::builtin::TABLE1_SWEEP);
        return Ok(());
    }
    super::args::at_least_one("--seeds", u64::from(args.seeds))?;
    let threads = super::args::threads(args.threads)?;
    let out = args.out;
    let plan = sim::lab::table::plan(args.seeds).map_err(anyhow::Error::msg)?;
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
    if args.figures {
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
    if args.json {
        println!("{}", serde_json::to_string_pretty(&table.rows)?);
    } else {
        print!("{md}");
    }
    Ok(())
}
