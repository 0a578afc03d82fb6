//! `paddysim scenarios`: the built-in library, listed or printed in full; a scenario file
//! checked without running it.

use anyhow::{Context, Result};

/// List the built-ins with their descriptions.
pub fn list() -> Result<()> {
    for name in scenarios::builtin::names() {
        let s = super::run::load_scenario(name)?;
        println!("{name:16} {}", s.description);
    }
    Ok(())
}

/// Print one built-in in full, as JSON to copy and edit.
pub fn show(name: &str) -> Result<()> {
    let s = scenarios::builtin::get(name)
        .with_context(|| {
            let names: Vec<&str> = scenarios::builtin::names().collect();
            format!(
                "no built-in scenario {name:?} (built-ins: {})",
                names.join(", ")
            )
        })?
        .with_context(|| format!("built-in scenario {name}"))?;
    println!("{}", serde_json::to_string_pretty(&s)?);
    Ok(())
}

/// Check a scenario file (or a built-in) without running it: the file read with its
/// field paths, then every range and cross-check of `scenarios::validate`.
pub fn validate(name_or_path: &str) -> Result<()> {
    let s = super::run::load_scenario(name_or_path)?;
    println!("{name_or_path}: valid ({}: {})", s.name, s.description);
    Ok(())
}
