//! `paddysim report DIR`: one self-contained HTML page (`DIR/report.html`) from the output
//! directory of `run`, `replay`, `sweep`, `table`, `tune` or `validate`. The figures are
//! drawn again from the data files ([`super::pages::write`]), so the page is complete even
//! when the command ran with `--no-figures`. A run's seedlings are drawn again from its
//! `seedlings.csv` too ([`seedling_figures`]): `field.png` with the hills on it and
//! `seedlings-pass-K.png` per pass: the run's figures from what its files hold (the run drew
//! them from the hills before `seedlings.csv` rounded them to 0.1 mm, so the bytes are not
//! always the run's).

use super::pages::{self, Kind};
use anyhow::{bail, Context, Result};
use sim::world::planting::{Seedling, SEEDLINGS_HEADER};
use sim::world::run::Summary;
use std::path::Path;

/// Run `paddysim report DIR`: the page, then a run's seedling figures. The page first: a page that cannot be written (a full disk) leaves the directory as it
/// was.
pub fn run(dir: &Path) -> Result<()> {
    let path = pages::write(dir)?;
    if pages::kind(dir)? == Kind::Run {
        let drawn = seedling_figures(dir)?;
        if drawn > 0 {
            eprintln!("{drawn} seedling figures drawn again from seedlings.csv");
        }
    }
    eprintln!("report written to {}", path.display());
    Ok(())
}

/// A run directory's seedling figures, drawn again from its `seedlings.csv`, `scenario.json`,
/// `summary.json` (the seed) and `log.csv` (the track under the hills); none without
/// `seedlings.csv` (a run from before the planting unit) or without a hill. Returns how
/// many figures were written.
///
/// The run's own drawing (`figures::seedling_figures`) made from the files:
/// `sim/tests/report_seedlings.rs` holds the two to the same figure sizes.
fn seedling_figures(dir: &Path) -> Result<usize> {
    let csv_path = dir.join("seedlings.csv");
    if !csv_path.is_file() {
        return Ok(0);
    }
    let text = std::fs::read_to_string(&csv_path)
        .with_context(|| format!("cannot read {}", csv_path.display()))?;
    let seedlings = parse_seedlings(&text).with_context(|| format!("{}", csv_path.display()))?;
    if seedlings.is_empty() {
        return Ok(0);
    }
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))
    };
    let s = scenarios::parse(&read("scenario.json")?)
        .with_context(|| format!("{}", dir.join("scenario.json").display()))?;
    let summary: Summary = serde_json::from_str(&read("summary.json")?)
        .with_context(|| format!("{} is not valid", dir.join("summary.json").display()))?;
    let ticks = sim::world::log::parse_ticks_csv(&read("log.csv")?)
        .with_context(|| format!("{}", dir.join("log.csv").display()))?;
    super::figures::seedling_figures(dir, &s, summary.seed, &ticks, &seedlings)
}

/// `seedlings.csv` read back (`sim::world::planting::seedlings_csv`'s lines): a line that
/// does not read is an error naming its line number and column.
fn parse_seedlings(text: &str) -> Result<Vec<Seedling>> {
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h == SEEDLINGS_HEADER => {}
        other => bail!(
            "line 1: header {:?}, expected {SEEDLINGS_HEADER:?}",
            other.unwrap_or("")
        ),
    }
    let mut out = Vec::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        let n = i + 2;
        if f.len() != 7 {
            bail!(
                "line {n}: {} fields, expected 7 ({SEEDLINGS_HEADER})",
                f.len()
            );
        }
        let int = |k: usize, name: &str| {
            f[k].parse::<u32>()
                .with_context(|| format!("line {n}: {name} = {:?} is not a count", f[k]))
        };
        let num = |k: usize, name: &str| {
            f[k].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .with_context(|| format!("line {n}: {name} = {:?} is not a finite number", f[k]))
        };
        out.push(Seedling {
            pass: int(0, "pass")?,
            row: int(1, "row")?,
            hill: int(2, "hill")?,
            x_m: num(3, "x_m")?,
            y_m: num(4, "y_m")?,
            t_s: num(5, "t_s")?,
            slip: num(6, "slip")?,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seedlings_read_back_as_written_and_bad_lines_are_named() {
        let hills = [Seedling {
            pass: 1,
            row: 5,
            hill: 12,
            x_m: 20.1234,
            y_m: 48.4,
            t_s: 17.25,
            slip: 0.071539,
        }];
        let text = sim::world::planting::seedlings_csv(&hills);
        assert_eq!(parse_seedlings(&text).unwrap(), hills);
        let e = parse_seedlings(&format!("{text}1,2,3,4.0,NaN,6,0.1\n")).unwrap_err();
        assert!(format!("{e:#}").contains("line 3: y_m = \"NaN\""), "{e:#}");
        let e = parse_seedlings("pass,row\n").unwrap_err();
        assert!(format!("{e:#}").contains("line 1: header"), "{e:#}");
        let e = parse_seedlings(&format!("{SEEDLINGS_HEADER}\n-1,0,0,0,0,0,0\n")).unwrap_err();
        assert!(format!("{e:#}").contains("line 2: pass = \"-1\""), "{e:#}");
    }
}
