//! Writing figures next to a command's other output files.

use anyhow::Result;
use reports::figures::field::FieldFigure;
use reports::figures::heatmap::HeatmapFigure;
use reports::figures::offset::OffsetFigure;
use reports::figures::table::{Metric, TableFigure};
use reports::figures::track::TrackFigure;
use reports::render::{self, Figure};
use reports::table::Table;
use sim::lab::sweep::CellSummary;
use sim::world::planting::Seedling;
use sim::world::run::TickRecord;
use std::path::{Path, PathBuf};

/// Write `fig` as `dir/stem.png`.
pub fn write_png<F: Figure>(dir: &Path, stem: &str, fig: &F) -> Result<PathBuf> {
    let path = dir.join(format!("{stem}.png"));
    super::atomic::write(&path, render::png(fig)?)?;
    Ok(path)
}

/// Write `fig` as `dir/stem.svg`.
pub fn write_svg<F: Figure>(dir: &Path, stem: &str, fig: &F) -> Result<PathBuf> {
    let path = dir.join(format!("{stem}.svg"));
    super::atomic::write(&path, render::svg(fig)?)?;
    Ok(path)
}

/// A run's figures: `track.png`, `offset.png`, `field.png`.
pub fn run_figures(
    dir: &Path,
    s: &scenarios::Scenario,
    seed: u64,
    ticks: &[TickRecord],
) -> Result<Vec<PathBuf>> {
    let title = format!("{}, seed {seed}", s.name);
    let trace = sim::lab::figure_data::run_trace(s, &title, ticks);
    let map = sim::lab::figure_data::field_map(s, seed, &title, ticks);
    Ok(vec![
        write_png(dir, "track", &TrackFigure::new(&trace))?,
        write_png(dir, "offset", &OffsetFigure::new(&trace))?,
        write_png(dir, "field", &FieldFigure::new(&map))?,
    ])
}

/// The table's figures, PNG and SVG: `table_rms`, `table_max_min`. Returns the PNGs, in
/// that order, for the page ([`super::pages::table_page`]): drawn once.
pub fn table_figures(dir: &Path, table: &Table) -> Result<[Vec<u8>; 2]> {
    let mut out = [Vec::new(), Vec::new()];
    for (png, metric) in out.iter_mut().zip([Metric::Rms, Metric::MaxMin]) {
        let fig = TableFigure::new(table, metric);
        *png = render::png(&fig)?;
        super::atomic::write(&dir.join(format!("{}.png", metric.stem())), &*png)?;
        write_svg(dir, metric.stem(), &fig)?;
    }
    Ok(out)
}

/// A sweep's heatmaps, PNG and SVG, one per pair of varying parameters.
pub fn sweep_figures(dir: &Path, title: &str, cells: &[CellSummary]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for (stem, map) in sim::lab::figure_data::heatmaps(title, cells) {
        let fig = HeatmapFigure::new(&map);
        out.push(write_png(dir, &stem, &fig)?);
        out.push(write_svg(dir, &stem, &fig)?);
    }
    Ok(out)
}

/// The seedlings' figures of a run that planted, into `out`: `field.png` again with the
/// hills on it, and `seedlings-pass-K.png`, each pass's rows against their ropes (the
/// paper's Fig. 6(b)–(c)). The run draws them from its hills, `paddysim report` from
/// `seedlings.csv`. Returns how many figures were written (none without a hill).
pub fn seedling_figures(
    out: &Path,
    s: &scenarios::Scenario,
    seed: u64,
    ticks: &[TickRecord],
    seedlings: &[Seedling],
) -> Result<usize> {
    use reports::figures::seedlings::{SeedlingFigure, SeedlingPass};
    if seedlings.is_empty() {
        return Ok(0);
    }
    let title = format!("{}, seed {seed}", s.name);
    let map = sim::lab::figure_data::field_map(s, seed, &title, ticks);
    let hills: Vec<[f64; 2]> = seedlings.iter().map(|h| [h.x_m, h.y_m]).collect();
    let png = render::png(&FieldFigure::new(&map).with_seedlings(&hills))?;
    super::atomic::write(&out.join("field.png"), png)?;
    let lines = sim::world::truth_line::TrueLines::new(&s.controller.field);
    let mut passes: Vec<u32> = seedlings.iter().map(|h| h.pass).collect();
    passes.dedup();
    for &pass in &passes {
        let data = SeedlingPass {
            title: format!("{title}: seedlings of pass {pass}"),
            rows: sim::world::planting::pass_rows(seedlings, &s.vehicle.planting, &lines, pass),
        };
        let png = render::png(&SeedlingFigure::new(&data))?;
        super::atomic::write(&out.join(format!("seedlings-pass-{pass}.png")), png)?;
    }
    Ok(1 + passes.len())
}
