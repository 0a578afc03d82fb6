//! `paddysim report DIR`: one self-contained HTML page (`DIR/report.html`) from the output
//! directory of `run`, `replay`, `sweep`, `table`, `tune` or `validate`. The figures are
//! drawn again from the data files ([`super::pages::write`]), so the page is complete even
//! when the command ran with `--no-figures`.

use anyhow::Result;
use std::path::Path;

/// Run `paddysim report DIR`.
pub fn run(dir: &Path) -> Result<()> {
    let path = super::pages::write(dir)?;
    eprintln!("report written to {}", path.display());
    Ok(())
}
