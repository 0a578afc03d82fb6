//! `plan.json`: a sweep's resolved plan, with the SHA-256 of its content (`digest`).
//!
//! The digest makes an edited plan known: `run --from-sweep DIR --job N` ran an edited
//! `plan.json` silently, a job that was no longer the one the sweep ran and whose result
//! is in `results.jsonl`. A plan that does not parse says whether it is cut short (a full
//! disk, before writes were atomic) or corrupt, where it read as "holds another sweep". A
//! plan written before the digest existed has none and is read as it is.

use anyhow::{anyhow, bail, Context, Result};
use serde::Serialize;
use serde_json::Value;
use sha2::{Digest, Sha256};
use sim::lab::sweep::SweepPlan;
use std::path::Path;

/// The file's name in a sweep's directory.
pub const FILE: &str = "plan.json";

/// The plan as stored: its fields, then its digest.
#[derive(Serialize)]
struct Stored<'a> {
    #[serde(flatten)]
    plan: &'a SweepPlan,
    digest: String,
}

/// SHA-256 of the plan's compact JSON, in hex. The JSON reads back to the same values
/// (serde_json's `float_roundtrip`), so the digest of a plan read back is the one written.
fn digest(plan: &SweepPlan) -> Result<String> {
    let hash = Sha256::digest(serde_json::to_string(plan)?);
    Ok(hash.iter().map(|b| format!("{b:02x}")).collect())
}

/// The text of `plan.json` for `plan`.
pub fn text(plan: &SweepPlan) -> Result<String> {
    let stored = Stored {
        plan,
        digest: digest(plan)?,
    };
    Ok(format!("{}\n", serde_json::to_string_pretty(&stored)?))
}

/// Write `dir/plan.json`, whole and synced (a resume trusts it).
pub fn write(dir: &Path, plan: &SweepPlan) -> Result<()> {
    super::atomic::write_synced(&dir.join(FILE), text(plan)?)
}

/// The plan in `text`, read from `path`: refused, saying so, when it is cut short, corrupt,
/// edited (its digest no longer its content's) or beyond the limits a plan is made within.
pub fn parse(path: &Path, text: &str) -> Result<SweepPlan> {
    let mut doc: Value = serde_json::from_str(text).map_err(|e| {
        if e.classify() == serde_json::error::Category::Eof {
            anyhow!(
                "{} is cut short ({e}): not a whole sweep plan",
                path.display()
            )
        } else {
            anyhow!("{} is corrupt ({e}): not a sweep plan", path.display())
        }
    })?;
    let stored = doc.as_object_mut().and_then(|o| o.remove("digest"));
    let plan: SweepPlan = serde_json::from_value(doc)
        .map_err(|e| anyhow!("{} is not a sweep plan: {e}", path.display()))?;
    if let Some(stored) = stored {
        if stored.as_str() != Some(digest(&plan)?.as_str()) {
            bail!(
                "{} was edited after the sweep wrote it (its content no longer matches its digest): the sweep's results are of the plan as it was written",
                path.display()
            );
        }
    }
    plan.check()
        .with_context(|| format!("{}", path.display()))?;
    Ok(plan)
}

/// Read and [`parse`] the plan at `path`.
pub fn read(path: &Path) -> Result<SweepPlan> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> SweepPlan {
        let f: sim::lab::sweep::SweepFile = serde_json::from_str(
            r#"{"base": "paper-row-0.7", "axes": [{"path": "controller.guidance.kp", "values": [0.2, 0.5]}], "seeds": 2}"#,
        )
        .unwrap();
        sim::lab::sweep::plan(&f, Path::new(".")).unwrap()
    }

    #[test]
    fn a_plan_reads_back_to_itself() {
        let p = plan();
        let text = text(&p).unwrap();
        assert!(text.contains("\"digest\": \""), "{text}");
        assert_eq!(parse(Path::new("plan.json"), &text).unwrap(), p);
        // A plan of before the digest is read as it is.
        let old = format!("{}\n", serde_json::to_string_pretty(&p).unwrap());
        assert_eq!(parse(Path::new("plan.json"), &old).unwrap(), p);
    }

    /// Caught: `run --from-sweep` ran a plan.json whose gain had been edited.
    #[test]
    fn an_edited_plan_is_refused() {
        let text = text(&plan()).unwrap();
        let edited = text.replacen("0.2\n", "0.9\n", 1);
        assert_ne!(edited, text);
        let e = parse(Path::new("d/plan.json"), &edited)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("d/plan.json was edited after the sweep wrote it"),
            "{e}"
        );
    }

    /// Caught: a plan.json cut short read as "holds another sweep".
    #[test]
    fn a_cut_or_corrupt_plan_says_so() {
        let text = text(&plan()).unwrap();
        let e = parse(Path::new("plan.json"), &text[..500])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("plan.json is cut short ("), "{e}");
        let e = parse(
            Path::new("plan.json"),
            &text.replacen('{', "<<<<<<< HEAD\n{", 1),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("plan.json is corrupt ("), "{e}");
    }
}
