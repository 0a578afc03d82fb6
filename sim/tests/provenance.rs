//! Every command that writes results writes `provenance.json` beside them, the report's
//! footer shows it, and the results themselves stay byte-identical for a seed (issue 15).
#![allow(clippy::unwrap_used)]

mod common;
use common::{paddysim, text};
use serde_json::Value;
use std::path::Path;

const TUNE: &str = r#"{
  "targets": [{"label": "0.7", "base": "paper-row-0.7",
     "set": {"controller.field.row_length_m": 6.0, "run.duration_s": 8.0}}],
  "params": [{"path": "controller.guidance.kp", "lo": 0.0, "hi": 2.0}],
  "seeds": 1,
  "first_seed": 1,
  "objective": {"metric": "true", "k_std": 1.0, "w_max_min": 0.1, "off_track_m": 0.25, "off_track_penalty_m": 0.5},
  "search": {"generations": 1, "population": 2, "sigma0": 0.3, "seed": 1},
  "holdout": {"seeds": 1, "first_seed": 101}
}"#;

fn ok(args: &[&str], dir: &Path) {
    let out = paddysim().args(args).arg(dir).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", text(&out));
}

/// The provenance in `dir`, checked field by field; the command line names `command`.
fn provenance(dir: &Path, command: &str) -> Value {
    let path = dir.join("provenance.json");
    let p: Value = serde_json::from_str(
        &std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .unwrap();
    assert_eq!(p["tool"], "paddysim");
    assert_eq!(p["version"], env!("CARGO_PKG_VERSION"));
    let commit = p["git_commit"].as_str().unwrap();
    assert!(
        commit == "unknown" || commit.trim_end_matches("-dirty").len() == 40,
        "{commit}"
    );
    let line: Vec<&str> = p["command_line"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert_eq!(line.get(1), Some(&command), "{line:?}");
    let date = p["date_utc"].as_str().unwrap();
    assert!(
        date.len() == 20 && date.ends_with('Z') && date.starts_with("20"),
        "{date}"
    );
    assert!(p["host_cores"].as_u64().unwrap() >= 1);
    p
}

#[test]
fn run_writes_provenance_beside_results_that_stay_byte_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for dir in [&a, &b] {
        ok(&["run", "paper-row-0.7", "--seed", "3", "--out"], dir);
    }
    let p = provenance(&a, "run");
    for file in ["summary.json", "log.csv"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
        let bytes = std::fs::read_to_string(a.join(file)).unwrap();
        assert!(!bytes.contains("git_commit") && !bytes.contains("host_cores"));
    }
    let html = std::fs::read_to_string(a.join("report.html")).unwrap();
    let footer = &html[html.find("<footer>").expect("a footer")..];
    assert!(
        footer.contains(p["git_commit"].as_str().unwrap()),
        "{footer}"
    );
    assert!(footer.contains(p["date_utc"].as_str().unwrap()));
}

#[test]
fn sweep_merge_table_tune_check_and_validate_write_provenance() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let sweep_file = t.join("sweep.json");
    std::fs::write(&sweep_file, common::SMALL_SWEEP).unwrap();
    let s = sweep_file.to_str().unwrap();
    ok(&["sweep", s, "--no-figures", "--out"], &t.join("sweep"));
    provenance(&t.join("sweep"), "sweep");
    ok(
        &["sweep", s, "--shard", "0/1", "--no-figures", "--out"],
        &t.join("shard"),
    );
    let out = paddysim()
        .args(["merge", "--no-figures", "--out"])
        .arg(t.join("merged"))
        .arg(t.join("shard"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    provenance(&t.join("merged"), "merge");
    // The merged results equal one process's byte for byte, provenance apart.
    for file in ["results.jsonl", "summary.json"] {
        assert_eq!(
            std::fs::read(t.join("sweep").join(file)).unwrap(),
            std::fs::read(t.join("merged").join(file)).unwrap(),
            "{file}"
        );
    }

    ok(
        &["table", "--seeds", "1", "--no-figures", "--out"],
        &t.join("table"),
    );
    provenance(&t.join("table"), "table");

    let tune_file = t.join("tune.json");
    std::fs::write(&tune_file, TUNE).unwrap();
    ok(
        &["tune", tune_file.to_str().unwrap(), "--no-figures", "--out"],
        &t.join("tune"),
    );
    provenance(&t.join("tune"), "tune");
    provenance(&t.join("tune").join("0.7"), "tune");

    let baseline = t.join("gate").join("baseline.json");
    ok(&["check", "--update", "--baseline"], &baseline);
    provenance(&t.join("gate"), "check");

    ok(
        &["validate", "--tier", "sanity", "--seeds", "1", "--out"],
        &t.join("validate"),
    );
    provenance(&t.join("validate"), "validate");
}
