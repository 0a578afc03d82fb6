//! `paddysim config`: the controller's configuration, default or read back and checked.

use super::scenario_input::read_config;
use anyhow::Result;
use std::path::Path;

/// Run `paddysim config`: print the configuration as JSON.
pub fn run(path: Option<&Path>) -> Result<()> {
    let cfg = read_config(path)?;
    println!("{}", serde_json::to_string_pretty(&cfg)?);
    Ok(())
}
