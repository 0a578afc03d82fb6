//! `paddysim table`: the paper's Table 1, simulated, beside the paper's values.

use anyhow::{Context, Result};
use reports::table::{SimCell, SimStat};
use sim::lab::sweep::{CellSummary, SeedStat, SweepFile};
use std::path::Path;

fn stat(s: &SeedStat) -> SimStat {
    SimStat {
        n: s.n,
        mean_m: s.mean_m,
        std_m: s.std_m,
        ci95_m: s.ci95_m,
    }
}

fn value(c: &CellSummary, path: &str) -> f64 {
    c.values
        .iter()
        .find(|(p, _)| p == path)
        .and_then(|(_, v)| v.as_f64())
        .unwrap_or(f64::NAN)
}

/// Run the table sweep with `seeds` seeds into `out` and write table.{csv,json,md}, and
/// with `figures` the figures and report.html.
pub fn run(
    seeds: u32,
    out: &Path,
    json: bool,
    threads: Option<usize>,
    figures: bool,
) -> Result<()> {
    let mut file: SweepFile =
        serde_json::from_str(scenarios::builtin::TABLE1_SWEEP).context("built-in table sweep")?;
    file.seeds = seeds;
    let plan = sim::lab::sweep::plan(&file, Path::new(".")).context("built-in table sweep")?;
    let started = std::time::Instant::now();
    let cells = super::sweep::run(&plan, out, None, threads)?;
    let sim_cells: Vec<SimCell> = cells
        .iter()
        .map(|c| SimCell {
            speed_mps: value(c, "run.speed_mps"),
            lt_m: value(c, "controller.guidance.lt_m"),
            kp: value(c, "controller.guidance.kp"),
            ki: value(c, "controller.guidance.ki"),
            kd: value(c, "controller.guidance.kd"),
            rms: stat(&c.xte_rms),
            max_min: stat(&c.xte_max_min),
            true_rms: stat(&c.true_rms),
            true_max_min: stat(&c.true_max_min),
        })
        .collect();
    let table = reports::table::build(&sim_cells, &reports::paper::table1());
    let md = reports::table::markdown(&table);
    let table_json = serde_json::to_string_pretty(&table.rows)?;
    std::fs::write(out.join("table.md"), &md)
        .with_context(|| format!("cannot write {}", out.display()))?;
    std::fs::write(out.join("table.csv"), reports::table::csv(&table))
        .with_context(|| format!("cannot write {}", out.display()))?;
    std::fs::write(
        out.join("table.json"),
        format!("{}\n", serde_json::to_string_pretty(&table)?),
    )
    .with_context(|| format!("cannot write {}", out.display()))?;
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
