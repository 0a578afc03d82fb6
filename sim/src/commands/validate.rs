//! `paddysim validate`: the suite of experiments, a table of measured against band, and in
//! the output directory `validate.json`, `validate.md`, a figure per experiment (or family)
//! and `report.html`.

use anyhow::{bail, Result};
use sim::lab::validate::{self, Tier};
use std::path::Path;

/// What `paddysim validate` was asked.
pub struct ValidateArgs<'a> {
    /// Print the records as JSON.
    pub json: bool,
    /// The output directory.
    pub out: &'a Path,
    /// Only this experiment.
    pub only: Option<&'a str>,
    /// `sanity`, `published` or `all`.
    pub tier: &'a str,
    /// Worker threads.
    pub threads: Option<usize>,
    /// Seeds per experiment (from 1).
    pub seeds: u32,
    /// `PATH=VALUE` fields set on every experiment's scenario (another machine, such as a
    /// calibration's fit).
    pub set: &'a [String],
}

/// Run the suite; a failed experiment is a verdict (exit 1), not an error.
pub fn run(args: &ValidateArgs<'_>) -> Result<()> {
    super::args::count_within(
        "--seeds",
        u64::from(args.seeds),
        super::args::MAX_VALIDATE_SEEDS,
        "seeds per experiment; the whole suite on 1000 seeds already runs for hours",
    )?;
    let tier = match args.tier {
        "sanity" => Some(Tier::Sanity),
        "published" => Some(Tier::Published),
        "all" => None,
        other => bail!("--tier {other:?}: must be sanity, published or all"),
    };
    let all = validate::suite();
    let chosen: Vec<_> = all
        .iter()
        .filter(|e| tier.is_none_or(|t| e.tier == t))
        .filter(|e| args.only.is_none_or(|n| e.name == n))
        .cloned()
        .collect();
    if chosen.is_empty() {
        let names: Vec<&str> = all.iter().map(|e| e.name.as_str()).collect();
        bail!(
            "no experiment {} in tier {} (experiments: {})",
            args.only.unwrap_or("at all"),
            args.tier,
            names.join(", ")
        );
    }
    let machine = super::scenario_input::parse_set(args.set)?;
    let _lock = super::outdir::lock(args.out, super::provenance::Kind::Validate)?;
    let seeds: Vec<u64> = (1..=u64::from(args.seeds)).collect();
    let started = std::time::Instant::now();
    eprintln!("{} experiments × {} seeds ...", chosen.len(), seeds.len());
    let records = validate::run_suite(&chosen, &seeds, args.threads, &machine)
        .map_err(|e| anyhow::anyhow!(e))?;
    eprintln!("{:.1} s", started.elapsed().as_secs_f64());
    let md = validate::markdown_on(&records, &machine);
    let json = serde_json::to_string_pretty(&records)?;
    for (name, text) in [("validate.md", &md), ("validate.json", &json)] {
        let path = args.out.join(name);
        super::atomic::write(&path, format!("{text}\n"))?;
    }
    for (stem, _, data) in validate::figures(&records) {
        super::figures::write_png(
            args.out,
            &stem,
            &reports::figures::compare::CompareFigure::new(&data),
        )?;
    }
    super::pages::write(args.out)?;
    if args.json {
        println!("{json}");
    } else {
        print!("{md}");
    }
    let failed: Vec<&str> = records
        .iter()
        .filter(|r| !r.pass)
        .map(|r| r.name.as_str())
        .collect();
    if failed.is_empty() {
        eprintln!("all {} experiments within their bands", records.len());
        Ok(())
    } else {
        Err(super::Failed(format!(
            "{} of {} experiments outside their bands: {}",
            failed.len(),
            records.len(),
            failed.join(", ")
        ))
        .into())
    }
}
