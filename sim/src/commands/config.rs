//! `paddysim config`: the controller's configuration, default or read back and checked.

use anyhow::{Context, Result};
use controller::config::ControllerConfig;
use std::path::Path;

/// The configuration in `path`, validated, or the default without one.
pub fn read_config(path: Option<&Path>) -> Result<ControllerConfig> {
    let Some(path) = path else {
        return Ok(ControllerConfig::default());
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read configuration {}", path.display()))?;
    // A type error names the field (`guidance.kp: invalid type: string "x", expected
    // f64`), not only its line and column; text after the value is refused.
    let cfg: ControllerConfig = scenarios::json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("configuration {} is not valid: {e}", path.display()))?;
    cfg.validate()
        .with_context(|| format!("configuration {}", path.display()))?;
    Ok(cfg)
}

/// Run `paddysim config`: print the configuration as JSON.
pub fn run(path: Option<&Path>) -> Result<()> {
    let cfg = read_config(path)?;
    println!("{}", serde_json::to_string_pretty(&cfg)?);
    Ok(())
}
