//! `paddysim replay`: the controller alone over a recorded log.

use anyhow::{Context, Result};
use controller::Controller;
use std::path::Path;

/// Run `paddysim replay`: the statuses as CSV to `out`, or to stdout.
pub fn run(log: &Path, config: Option<&Path>, out: Option<&Path>) -> Result<()> {
    let cfg = super::config::read_config(config)?;
    let text = std::fs::read_to_string(log)
        .with_context(|| format!("cannot read log {}", log.display()))?;
    let records =
        sim::replay::parse_log(&text).with_context(|| format!("log {}", log.display()))?;
    let mut ctl = Controller::new(cfg)?;
    let output = sim::replay::replay(&mut ctl, &records, 0.2);
    for (t_s, err) in &output.refused {
        eprintln!("refused at {t_s:.3} s: {err}");
    }
    let csv = sim::replay::statuses_csv(&output.statuses);
    match out {
        Some(path) => {
            std::fs::write(path, csv)
                .with_context(|| format!("cannot write {}", path.display()))?;
            eprintln!(
                "{} ticks from {} records ({} refused) written to {}",
                output.statuses.len(),
                records.len(),
                output.refused.len(),
                path.display()
            );
        }
        None => print!("{csv}"),
    }
    Ok(())
}
