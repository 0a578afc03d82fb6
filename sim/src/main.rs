//! The `paddysim` command: thin glue over the `sim` library.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use controller::config::ControllerConfig;
use controller::Controller;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Deterministic simulator and tuning lab for the guidance of a riding rice transplanter.
#[derive(Parser)]
#[command(name = "paddysim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the controller over a recorded log (NMEA, attitude and potentiometer records).
    Replay {
        /// The log file (format: see the README).
        log: PathBuf,
        /// Controller configuration as JSON (default: the paper's defaults).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write one CSV row per controller tick here (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the default controller configuration as JSON, or check and print one read
    /// from a file.
    Config {
        /// A configuration to read back and validate.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

fn read_config(path: Option<&Path>) -> Result<ControllerConfig> {
    let Some(path) = path else {
        return Ok(ControllerConfig::default());
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read configuration {}", path.display()))?;
    let cfg: ControllerConfig = serde_json::from_str(&text)
        .with_context(|| format!("configuration {} is not valid", path.display()))?;
    cfg.validate()
        .with_context(|| format!("configuration {}", path.display()))?;
    Ok(cfg)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Replay { log, config, out } => {
            let cfg = read_config(config.as_deref())?;
            let text = std::fs::read_to_string(&log)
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
                    std::fs::write(&path, csv)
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
        Command::Config { config } => {
            let cfg = read_config(config.as_deref())?;
            println!("{}", serde_json::to_string_pretty(&cfg)?);
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
