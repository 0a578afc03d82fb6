//! `paddysim check` through the real binary: the committed baseline passes on this code,
//! a deliberately worse controller setting fails with exit code 1 and a before/after
//! table, `--strict` catches a changed digest, and a bad baseline is an error (exit 2).
#![allow(clippy::unwrap_used)]

mod common;
use common::{paddysim, text};

use std::path::PathBuf;
use std::process::Output;

fn check(args: &[&str]) -> Output {
    paddysim().arg("check").args(args).output().unwrap()
}

fn committed_baseline() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../gate/baseline.json")
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn the_committed_baseline_passes_and_a_worse_gain_fails() {
    let baseline = committed_baseline();
    let ok = check(&["--baseline", &baseline, "--strict"]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "main must pass its own gate, digests included: {}",
        text(&ok)
    );
    assert!(text(&ok).contains("PASS"));

    // A proportional gain a tenth of the paper's: the rows wander.
    let bad = check(&[
        "--baseline",
        &baseline,
        "--set",
        "controller.guidance.kp=0.05",
    ]);
    assert_eq!(bad.status.code(), Some(1), "{}", text(&bad));
    let out = String::from_utf8_lossy(&bad.stdout);
    assert!(out.contains("FAIL: tracking is worse"), "{out}");
    let worse_row = out
        .lines()
        .find(|l| l.starts_with("paper-row-0.7") && l.contains("true_rms_m"))
        .unwrap();
    assert!(worse_row.ends_with("WORSE"), "{worse_row}");
    assert!(out.contains("behave differently"), "{out}");
}

#[test]
fn update_then_strict_and_a_changed_digest() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.json");
    let p = path.to_str().unwrap();
    let up = check(&["--baseline", p, "--update", "--threads", "1"]);
    assert!(up.status.success(), "{}", text(&up));
    // The same suite on one thread or two gives the same digests.
    let ok = check(&["--baseline", p, "--strict", "--threads", "2"]);
    assert_eq!(ok.status.code(), Some(0), "{}", text(&ok));

    // An update keeps the tolerances its baseline set, and gives a metric the gate has
    // gained since (here: one the file lacks) its default, so the result can be checked.
    let read = || -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
    };
    let mut doc = read();
    doc["tolerances"]["xte_rms_m"]["abs"] = serde_json::json!(0.003);
    doc["tolerances"]
        .as_object_mut()
        .unwrap()
        .remove("seedling_rms_m");
    std::fs::write(&path, doc.to_string()).unwrap();
    let up = check(&["--baseline", p, "--update"]);
    assert!(up.status.success(), "{}", text(&up));
    let mut doc = read();
    assert_eq!(doc["tolerances"]["xte_rms_m"]["abs"], 0.003);
    assert_eq!(
        doc["tolerances"]["seedling_rms_m"],
        serde_json::json!({"abs": 0.002, "rel": 0.05})
    );
    let ok = check(&["--baseline", p]);
    assert_eq!(ok.status.code(), Some(0), "{}", text(&ok));

    doc["scenarios"][0]["digests"]["1"] = serde_json::json!("0000000000000000");
    std::fs::write(&path, doc.to_string()).unwrap();
    let lax = check(&["--baseline", p]);
    assert_eq!(lax.status.code(), Some(0), "{}", text(&lax));
    assert!(text(&lax).contains("0000000000000000 ->"), "{}", text(&lax));
    let strict = check(&["--baseline", p, "--strict"]);
    assert_eq!(strict.status.code(), Some(1), "{}", text(&strict));

    // A malformed baseline is an error that names the field.
    doc["tolerances"]["xte_rms_m"] = serde_json::json!({"abs": 0.002, "relative": 0.05});
    std::fs::write(&path, doc.to_string()).unwrap();
    let bad = check(&["--baseline", p]);
    assert_eq!(bad.status.code(), Some(2), "{}", text(&bad));
    assert!(
        text(&bad).contains("tolerances.xte_rms_m") && text(&bad).contains("relative"),
        "{}",
        text(&bad)
    );
}

#[test]
fn bench_prints_a_record_ci_can_compare() {
    let out = paddysim()
        .args(["bench", "--repeats", "1", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(r["cores"].as_u64().unwrap() >= 1);
    let rows = r["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for row in rows {
        // Far below the 1,000x target on any machine would mean a broken measurement.
        assert!(row["realtime_factor"].as_f64().unwrap() > 50.0, "{row}");
    }
    assert_eq!(r["sweep_one_thread"]["runs"], 27);
    assert_eq!(r["sweep_one_thread"]["threads"], 1);
    assert!(r["sweep_speedup"].as_f64().unwrap() > 0.0);
}
