//! `paddysim calibrate` through the real binary, on a tiny budget (3 short cells, 2
//! parameters, 1 generation of 2 candidates on 2 seeds): it resumes to the same
//! `calibration.json`, refuses a directory made with other inputs, and names bad input.
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, run as paddysim, text};

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

const TRIALS: &str = "scenario,controller.guidance.lt_m,xte_rms_m,xte_max_min_m\n\
paper-row-0.7,0.8,0.05,0.2\n\
paper-row-0.7,1.0,0.04,0.18\n\
paper-row-0.7,1.2,0.06,\n";

const CALIBRATE: &str = r#"{
  "observations": "trials.csv",
  "base": "paper-row-0.7",
  "set": [["controller.field.row_length_m", 8.0], ["run.duration_s", 16.0]],
  "params": [
    {"path": "sensors.gps.latency_s", "prior": [0.05, 0.5], "scale": "log", "source": "test"},
    {"path": "actuator.linkage.dead_time_s", "prior": [0.0, 0.15], "source": "test"}
  ],
  "seeds": 2,
  "first_seed": 1001,
  "search": {"generations": 1, "population": 2, "sigma0": 0.3, "seed": 1},
  "rescore": {"top": 1, "seeds": 2, "first_seed": 2001},
  "holdout": {"seeds": 1, "first_seed": 1},
  "profile": 0
}"#;

/// The calibrate file with `edit` applied, and the trials beside it, in `dir`.
fn inputs(dir: &Path, trials: &str, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let mut doc: Value = serde_json::from_str(CALIBRATE).unwrap();
    edit(&mut doc);
    std::fs::write(dir.join("trials.csv"), trials).unwrap();
    let path = dir.join("calibrate.json");
    std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    path
}

fn calibrate(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "calibrate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    paddysim(&args)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A stopped calibration (its search unwritten, its cache's last line cut in the middle
/// of a write) resumes to the same `calibration.json`, and so does one on another thread
/// count from scratch.
#[test]
fn a_resumed_calibration_gives_the_same_result_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let file = inputs(dir.path(), TRIALS, |_| {});
    let out = dir.path().join("out");
    let o = calibrate(&file, &out, &["--threads", "2"]);
    ok(&o);
    assert!(
        text(&o).contains("budget: 2 parameters, 3 cells × 2 seeds"),
        "{}",
        text(&o)
    );
    let first = read(&out.join("calibration.json"));
    let c: Value = serde_json::from_str(&first).unwrap();
    assert_eq!(c["params"].as_array().unwrap().len(), 2);
    for f in [
        "calibration.md",
        "fitted-set.json",
        "fitted-scenario.json",
        "search.json",
        "calibrate.log",
        "fitted-validate.md",
        "fitted-validate.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // validate's published tier ran on the fitted machine (the file's set with the fit).
    let md = read(&out.join("calibration.md"));
    assert!(
        md.contains("published tier on the fitted machine")
            && md.contains("experiments within their bands"),
        "{md}"
    );
    assert!(read(&out.join("fitted-validate.md")).contains("`controller.field.row_length_m=8.0`"));
    // Stop it: no search.json, the last run's line cut short.
    std::fs::remove_file(out.join("search.json")).unwrap();
    let cache = out.join("evaluations.jsonl");
    let lines = read(&cache);
    let keep = lines.len() - 40;
    std::fs::write(&cache, &lines[..keep]).unwrap();
    let o = calibrate(&file, &out, &["--threads", "1"]);
    ok(&o);
    assert!(
        text(&o).contains("dropping a last line cut short"),
        "{}",
        text(&o)
    );
    assert_eq!(read(&out.join("calibration.json")), first);
    assert_eq!(
        read(&cache).lines().count(),
        lines.lines().count(),
        "the cut run made again, once"
    );
    let other = dir.path().join("other");
    ok(&calibrate(&file, &other, &["--threads", "1"]));
    assert_eq!(read(&other.join("calibration.json")), first);
}

/// A directory made with other inputs is refused, naming what changed; bad input names
/// the field, or the CSV's row, column and value.
#[test]
fn changed_and_bad_inputs_are_refused_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let file = inputs(dir.path(), TRIALS, |d| d["holdout"]["seeds"] = 1.into());
    // A refused input is found before any run: make the directory with a cheap first
    // look (the stored inputs are written before the search starts).
    let o = calibrate(&file, &out, &["--generations", "1"]);
    ok(&o);
    let changed = inputs(dir.path(), TRIALS, |d| {
        d["params"][1]["prior"][1] = 0.2.into()
    });
    let o = calibrate(&changed, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("params[1].prior[1]: 0.15 → 0.2"),
        "{}",
        text(&o)
    );

    let check = |edit: &dyn Fn(&mut Value), trials: &str, needle: &str| {
        let d = tempfile::tempdir().unwrap();
        let f = inputs(d.path(), trials, edit);
        let o = calibrate(&f, &d.path().join("out"), &[]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(needle), "{needle} not in {}", text(&o));
    };
    check(
        &|d| d["params"][0]["path"] = "sensors.gps.no_such_s".into(),
        TRIALS,
        "params[0].path = sensors.gps.no_such_s",
    );
    check(
        &|d| d["params"][1]["prior"] = serde_json::json!([0.1, 0.0]),
        TRIALS,
        "params[1].prior = [0.1, 0]",
    );
    check(&|_| {}, "scenario,controller.guidance.lt_m,xte_rms_m\npaper-row-0.7,1.0,0.05\npaper-row-0.7,1.0,-2\n", "row 3, column xte_rms_m: \"-2\"");
    check(
        &|_| {},
        "scenario,controller.guidance.no_such,xte_rms_m\npaper-row-0.7,1.0,0.05\n",
        "controller.guidance.no_such",
    );
}

/// `--print-default` prints the built-in file, which parses as a calibrate file.
#[test]
fn the_built_in_calibrate_file_is_printed() {
    let o = paddysim(&["calibrate", "--print-default"]);
    ok(&o);
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["observations"], "builtin:table1");
    assert_eq!(doc["params"].as_array().unwrap().len(), 3);
    assert_eq!(doc["findings"].as_array().unwrap().len(), 3);
}

/// Shards are independent restarts: each searches in its own `restart-K/`, the first done
/// says it waits, and the one that finds every restart done makes the fit from all of
/// their candidates.
#[test]
fn shards_are_restarts_merged_by_the_last() {
    let dir = tempfile::tempdir().unwrap();
    let file = inputs(dir.path(), TRIALS, |_| {});
    let out = dir.path().join("out");
    let o = calibrate(&file, &out, &["--shard", "1/2"]);
    ok(&o);
    assert!(
        text(&o).contains("restart 0 not searched yet"),
        "{}",
        text(&o)
    );
    assert!(out.join("restart-1/search.json").is_file());
    assert!(!out.join("calibration.json").exists());
    ok(&calibrate(&file, &out, &["--shard", "0/2"]));
    let c: Value = serde_json::from_str(&read(&out.join("calibration.json"))).unwrap();
    // The start and 2 candidates per restart.
    assert_eq!(c["evaluated"], 6);
    let r0: Value = serde_json::from_str(&read(&out.join("restart-0/search.json"))).unwrap();
    let r1: Value = serde_json::from_str(&read(&out.join("restart-1/search.json"))).unwrap();
    assert_ne!(
        r0["start"], r1["start"],
        "restart 1 starts in the Latin hypercube"
    );
}

/// `calibrate --help` says what `--out` gets and the built-in's budget.
#[test]
fn calibrate_help_says_what_out_gets_and_the_budget() {
    let o = paddysim(&["calibrate", "--help"]);
    ok(&o);
    let help = String::from_utf8(o.stdout).unwrap();
    for needle in [
        "calibration.json",
        "fitted-set.json",
        "fitted-scenario.json",
        "table.md",
        "39,312 runs",
        "--shard",
    ] {
        assert!(help.contains(needle), "{needle} missing from\n{help}");
    }
}

/// Caught: `paddysim report` knew no calibrate directory (calibrate claimed it as a
/// tune's, and its page was drawn only from the table in memory). On the built-in
/// observations the holdout's table is kept as `table.json`, and `report` redraws the
/// page from the files; the directory is a calibration's, refused to a tune as such.
#[test]
fn report_redraws_a_calibration_page_on_the_built_in_observations() {
    let dir = tempfile::tempdir().unwrap();
    let file = inputs(dir.path(), TRIALS, |doc| {
        doc["observations"] = "builtin:table1".into();
        doc["set"] = serde_json::json!([
            ["controller.field.row_length_m", 4.0],
            ["run.duration_s", 6.0]
        ]);
    });
    let out = dir.path().join("out");
    ok(&calibrate(&file, &out, &[]));
    let page = out.join("report.html");
    let drawn = read(&page);
    assert!(drawn.contains("the calibration"), "{drawn}");
    std::fs::remove_file(&page).unwrap();
    let o = paddysim(&["report", out.to_str().unwrap()]);
    ok(&o);
    assert_eq!(read(&page).len(), drawn.len());
    let tune = paddysim(&["tune", "--out", out.to_str().unwrap(), "--generations", "1"]);
    assert!(!tune.status.success());
    assert!(text(&tune).contains("a calibration"), "{}", text(&tune));
}
