//! `paddysim validate` through the binary: the sanity tier passes and writes its files, the
//! exit code follows the records, and a wrong name lists the experiments.
#![allow(clippy::unwrap_used)]

mod common;
use common::{run, text};

#[test]
fn the_sanity_tier_passes_and_writes_its_table_and_records() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let o = run(&[
        "validate",
        "--tier",
        "sanity",
        "--seeds",
        "2",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let records: Vec<serde_json::Value> = serde_json::from_slice(&o.stdout).unwrap();
    assert!(records.len() >= 4);
    for r in &records {
        assert_eq!(r["tier"], "sanity");
        assert_eq!(r["pass"], true, "{r}");
        assert_eq!(r["measured"]["n"], 2, "{r}");
        for key in ["name", "quantity", "unit", "band", "source", "note"] {
            assert!(!r[key].is_null(), "{key} in {r}");
        }
    }
    let md = std::fs::read_to_string(out.join("validate.md")).unwrap();
    assert!(md.contains("| circle-20deg-firm | sanity |"), "{md}");
    assert!(out.join("validate.json").exists());
    let png = std::fs::read(out.join("validate_circle_20deg_firm.png")).unwrap();
    assert!(
        reports::render::png_size(&png).is_some(),
        "a figure per experiment"
    );
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        page.contains("Measured against band") && page.contains("<img"),
        "the page"
    );
    // The page is drawn again from the files alone.
    std::fs::remove_file(out.join("report.html")).unwrap();
    common::ok(&run(&["report", out.to_str().unwrap()]));
    assert!(out.join("report.html").exists());
}

#[test]
fn the_exit_code_follows_the_records_and_a_wrong_name_lists_the_experiments() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let o = run(&[
        "validate",
        "--only",
        "resistance-towed-0.7",
        "--seeds",
        "1",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let records: Vec<serde_json::Value> = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(records.len(), 1);
    let pass = records[0]["pass"].as_bool().unwrap();
    assert_eq!(
        o.status.code(),
        Some(if pass { 0 } else { 1 }),
        "{}",
        text(&o)
    );
    let band = records[0]["band"].as_array().unwrap();
    let mean = records[0]["measured"]["mean_m"].as_f64().unwrap();
    let inside = mean >= band[0].as_f64().unwrap() && mean <= band[1].as_f64().unwrap();
    assert_eq!(pass, inside);
    let o = run(&["validate", "--only", "nope", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("brake-turn-40deg"), "{}", text(&o));
    let o = run(&["validate", "--tier", "hard", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

/// `--set` reaches every experiment's scenario: the sinkage over the soft layer moves with
/// the hardpan's depth field, the table names the fields, and a field no scenario has is
/// an error naming it.
#[test]
fn set_runs_the_suite_on_another_machine() {
    let dir = tempfile::tempdir().unwrap();
    let sinkage = |set: &[&str]| -> (f64, String) {
        let out = dir.path().join(format!("v{}", set.len()));
        let mut args = vec![
            "validate",
            "--only",
            "sinkage-hardpan",
            "--seeds",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        for s in set {
            args.extend(["--set", s]);
        }
        let o = run(&args);
        assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
        let records: Vec<serde_json::Value> =
            serde_json::from_str(&std::fs::read_to_string(out.join("validate.json")).unwrap())
                .unwrap();
        let md = std::fs::read_to_string(out.join("validate.md")).unwrap();
        (records[0]["measured"]["mean_m"].as_f64().unwrap(), md)
    };
    let (built_in, md) = sinkage(&[]);
    assert!(md.starts_with("| experiment"), "{md}");
    let (flat_pan, md) = sinkage(&["terrain.hardpan_depth_field.sigma=0"]);
    assert_ne!(built_in, flat_pan);
    assert!(md.contains("`terrain.hardpan_depth_field.sigma=0`"), "{md}");
    let out = dir.path().join("bad");
    let o = run(&[
        "validate",
        "--only",
        "sinkage-hardpan",
        "--set",
        "terrain.no_such=1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("terrain.no_such"), "{}", text(&o));
}
