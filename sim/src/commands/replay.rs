//! `paddysim replay`: the controller alone over a recorded log.

use anyhow::{Context, Result};
use controller::Controller;
use sim::replay::ReplayEvent;
use std::io::Write;
use std::path::Path;

/// Run `paddysim replay`: the statuses as CSV to `out`, or to stdout, each row written as
/// its tick is made (a long log never sits in memory as statuses).
pub fn run(log: &Path, config: Option<&Path>, out: Option<&Path>) -> Result<()> {
    let cfg = super::config::read_config(config)?;
    let text = std::fs::read_to_string(log)
        .with_context(|| format!("cannot read log {}", log.display()))?;
    let records =
        sim::replay::parse_log(&text).with_context(|| format!("log {}", log.display()))?;
    let mut ctl = Controller::new(cfg)?;
    let (mut sink, name): (Box<dyn Write>, String) = match out {
        Some(path) => (
            Box::new(std::io::BufWriter::new(
                std::fs::File::create(path)
                    .with_context(|| format!("cannot write {}", path.display()))?,
            )),
            path.display().to_string(),
        ),
        None => (
            Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
            "stdout".into(),
        ),
    };
    writeln!(sink, "{}", sim::replay::STATUS_CSV_HEADER)
        .with_context(|| format!("cannot write {name}"))?;
    let counts = sim::replay::replay(&mut ctl, &records, 0.2, |event| match event {
        ReplayEvent::Tick(status) => sink.write_all(sim::replay::status_csv_row(status).as_bytes()),
        ReplayEvent::Refused { t_s, error } => {
            eprintln!("refused at {t_s:.3} s: {error}");
            Ok(())
        }
    })
    .and_then(|counts| sink.flush().map(|()| counts))
    .with_context(|| format!("cannot write {name}"))?;
    if let Some(path) = out {
        eprintln!(
            "{} ticks from {} records ({} refused) written to {}",
            counts.ticks,
            records.len(),
            counts.refused,
            path.display()
        );
    }
    Ok(())
}
