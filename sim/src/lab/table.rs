//! The paper's Table 1 from the table sweep: the built-in sweep behind `paddysim table`
//! and its cells turned into the table beside the paper's values. The command and the
//! Python package both build the table here, so `paddysim table --json` and
//! `paddysim.table()` give the same records.

use crate::lab::sweep::{self, CellSummary, SweepFile, SweepPlan};
use reports::table::{SeedMetrics, SimCell, Table};
use std::path::Path;

/// The built-in table sweep ([`scenarios::builtin::TABLE1_SWEEP`]) with `seeds` seeds per
/// cell (a count of 0 is refused when it is planned).
pub fn sweep_file(seeds: u32) -> Result<SweepFile, String> {
    let mut file: SweepFile = serde_json::from_str(scenarios::builtin::TABLE1_SWEEP)
        .map_err(|e| format!("built-in table sweep: {e}"))?;
    file.seeds = seeds;
    Ok(file)
}

/// The table sweep planned with `seeds` seeds per cell: where `paddysim table --seeds`
/// enters, once; the runs, the table and the page read the count from the plan.
pub fn plan(seeds: u32) -> Result<SweepPlan, String> {
    sweep::plan(&sweep_file(seeds)?, Path::new("."))
        .map_err(|e| format!("built-in table sweep: {e}"))
}

fn value(c: &CellSummary, path: &str) -> f64 {
    c.values
        .iter()
        .find(|(p, _)| p == path)
        .and_then(|(_, v)| v.as_f64())
        .unwrap_or(f64::NAN)
}

/// The table from the sweep's per-cell summaries, beside the paper's Table 1.
pub fn build(cells: &[CellSummary]) -> Table {
    let sim_cells: Vec<SimCell> = cells
        .iter()
        .map(|c| SimCell {
            speed_mps: value(c, "run.speed_mps"),
            lt_m: value(c, "controller.guidance.lt_m"),
            kp: value(c, "controller.guidance.kp"),
            ki: value(c, "controller.guidance.ki"),
            kd: value(c, "controller.guidance.kd"),
            rms: c.xte_rms,
            max_min: c.xte_max_min,
            true_rms: c.true_rms,
            true_max_min: c.true_max_min,
            off_track_share: c.off_track_share(),
            off_track_m: c.off_track_m,
            per_seed: c
                .per_seed
                .iter()
                .map(|r| SeedMetrics {
                    seed: r.seed,
                    rms_m: r.xte_rms_m,
                    max_min_m: r.xte_max_min_m,
                    true_rms_m: r.true_rms_m,
                    true_max_min_m: r.true_max_min_m,
                })
                .collect(),
        })
        .collect();
    reports::table::build(&sim_cells, &reports::paper::table1())
}
