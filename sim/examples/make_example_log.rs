//! Writes the bundled example log `examples/logs/straight-row.log`:
//! `cargo run -p sim --example make_example_log -- examples/logs/straight-row.log`.

use controller::config::ControllerConfig;
use sim::replay::synthetic::{drive, log_text, DriveSpec};

fn main() -> std::io::Result<()> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "examples/logs/straight-row.log".into());
    let (records, _) = drive(&ControllerConfig::default(), &DriveSpec::default());
    std::fs::write(&path, log_text(&records))?;
    eprintln!("{} records written to {path}", records.len());
    Ok(())
}
