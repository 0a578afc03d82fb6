//! The paper's Table 1: offset RMS and max−min offset against L_T at three speeds.

use serde::{Deserialize, Serialize};

/// The CSV as copied from `shared/paper/table1.csv`.
pub const TABLE1_CSV: &str = include_str!("../data/table1.csv");

/// One cell of Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperCell {
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
    /// Target point distance, m.
    pub lt_m: f64,
    /// Offset RMS, m.
    pub offset_rms_m: f64,
    /// Max−min offset, m.
    pub offset_max_min_m: f64,
}

/// A line of the embedded CSV that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("table1.csv line {line}: {what}")]
pub struct PaperError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub what: String,
}

/// Parse a Table 1 CSV (comment lines start with `#`; a header line names the columns).
pub fn parse(text: &str) -> Result<Vec<PaperCell>, PaperError> {
    let mut out = Vec::new();
    let mut header_seen = false;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if !header_seen {
            header_seen = true;
            if line != "speed_mps,kp,ki,kd,lt_m,offset_rms_m,offset_max_min_m" {
                return Err(PaperError {
                    line: i + 1,
                    what: format!("unexpected header {line:?}"),
                });
            }
            continue;
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| PaperError {
                line: i + 1,
                what: format!("{line:?}: {e}"),
            })?;
        let [speed_mps, kp, ki, kd, lt_m, offset_rms_m, offset_max_min_m] = v[..] else {
            return Err(PaperError {
                line: i + 1,
                what: format!("expected 7 fields, found {}", v.len()),
            });
        };
        out.push(PaperCell {
            speed_mps,
            kp,
            ki,
            kd,
            lt_m,
            offset_rms_m,
            offset_max_min_m,
        });
    }
    Ok(out)
}

/// The embedded Table 1.
pub fn table1() -> Vec<PaperCell> {
    // The embedded file is checked by the tests; an error here would be a build defect.
    parse(TABLE1_CSV).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_table_has_27_cells_and_the_quoted_extremes() {
        let t = parse(TABLE1_CSV).unwrap();
        assert_eq!(t.len(), 27);
        let min = t
            .iter()
            .min_by(|a, b| a.offset_rms_m.total_cmp(&b.offset_rms_m))
            .unwrap();
        assert_eq!(
            (min.speed_mps, min.lt_m, min.offset_rms_m),
            (0.3, 1.1, 0.0308)
        );
        let max = t
            .iter()
            .max_by(|a, b| a.offset_rms_m.total_cmp(&b.offset_rms_m))
            .unwrap();
        assert_eq!(
            (max.speed_mps, max.lt_m, max.offset_rms_m),
            (1.2, 1.2, 0.1301)
        );
        assert!(t
            .iter()
            .filter(|c| c.speed_mps == 1.2)
            .all(|c| c.kp == 0.2 && c.kd == 0.2));
    }

    #[test]
    fn bad_lines_are_named() {
        let e =
            parse("speed_mps,kp,ki,kd,lt_m,offset_rms_m,offset_max_min_m\n0.3,0.5,x,0.5,1,1,1\n")
                .unwrap_err();
        assert_eq!(e.line, 2);
        assert!(parse("a,b\n").is_err());
    }
}
