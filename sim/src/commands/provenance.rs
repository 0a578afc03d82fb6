//! `provenance.json`: what produced an output directory (the tool's version, the git
//! commit it was built from, the command line, the date, the host's core count).
//!
//! It lives beside the results, never in them: `summary.json`, `results.jsonl` and the
//! logs stay byte-identical for a seed whoever runs them, when and where; only this file
//! differs. `paddysim report` shows it in the page's footer.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file's name in an output directory.
pub const FILE: &str = "provenance.json";

/// What produced an output directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// Always "paddysim".
    pub tool: String,
    /// The crate's version.
    pub version: String,
    /// `git rev-parse HEAD` at build time (`-dirty` with uncommitted changes), "unknown"
    /// when built outside a checkout.
    pub git_commit: String,
    /// The command line, program name first.
    pub command_line: Vec<String>,
    /// When the command started, UTC, RFC 3339 to the second.
    pub date_utc: String,
    /// Cores the host offers this process (`std::thread::available_parallelism`).
    pub host_cores: usize,
}

impl Provenance {
    /// This process's provenance, now.
    pub fn now() -> Provenance {
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        Provenance {
            tool: "paddysim".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            git_commit: env!("PADDYSIM_GIT_COMMIT").into(),
            command_line: std::env::args().collect(),
            date_utc: rfc3339_utc(secs),
            host_cores: std::thread::available_parallelism().map_or(1, usize::from),
        }
    }

    /// The footer line of a report page.
    pub fn footer(&self) -> String {
        format!(
            "{} {} (commit {}), {} on {} cores: {}",
            self.tool,
            self.version,
            self.git_commit,
            self.date_utc,
            self.host_cores,
            self.command_line.join(" ")
        )
    }
}

/// Write this process's `provenance.json` into `dir` (which exists).
pub fn write(dir: &Path) -> Result<()> {
    let path = dir.join(FILE);
    std::fs::write(
        &path,
        format!("{}\n", serde_json::to_string_pretty(&Provenance::now())?),
    )
    .with_context(|| format!("cannot write {}", path.display()))
}

/// The provenance in `dir`, if one was written there (an older directory has none).
pub fn read(dir: &Path) -> Result<Option<Provenance>> {
    let path = dir.join(FILE);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .with_context(|| format!("{} is not a provenance record", path.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
    }
}

/// Seconds since 1970 as `YYYY-MM-DDTHH:MM:SSZ` (the civil calendar from days, after
/// Howard Hinnant's `civil_from_days`), so no date crate is needed.
fn rfc3339_utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_in_the_civil_calendar() {
        assert_eq!(rfc3339_utc(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (a leap day of a century leap year) 12:34:56.
        assert_eq!(rfc3339_utc(951_827_696), "2000-02-29T12:34:56Z");
        assert_eq!(rfc3339_utc(1_798_761_599), "2026-12-31T23:59:59Z");
    }

    #[test]
    fn written_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(read(dir.path()).unwrap(), None);
        write(dir.path()).unwrap();
        let p = read(dir.path()).unwrap().unwrap();
        assert_eq!(p.tool, "paddysim");
        assert!(!p.git_commit.is_empty() && p.host_cores >= 1);
        assert!(p.footer().contains(&p.git_commit));
    }
}
