//! Scenario files a user writes without reading the source: `paddysim scenarios validate`,
//! `paddysim run --set`, and `--config` errors that name the field.
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, run, text};

#[test]
fn validate_checks_without_running_and_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.json");
    std::fs::write(&good, r#"{"name": "mine", "run": {"speed_mps": 0.5}}"#).unwrap();
    let o = run(&["scenarios", "validate", good.to_str().unwrap()]);
    ok(&o);
    assert!(text(&o).contains("valid"), "{}", text(&o));
    for (body, want) in [
        (
            r#"{"terrain": {"ditches": [{"x0_m": 1, "y0_m": 1, "x1_m": 2, "y1_m": 2, "width_m": 1, "depth_m": -0.2}]}}"#,
            "terrain.ditches[0].depth_m = -0.2",
        ),
        (r#"{"run": {"sped_mps": 1}}"#, "unknown field `sped_mps`"),
        (r#"{"run": {"speed_mps": "fast"}}"#, "run.speed_mps"),
    ] {
        let bad = dir.path().join("bad.json");
        std::fs::write(&bad, body).unwrap();
        let o = run(&["scenarios", "validate", bad.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{body}: {}", text(&o));
        assert!(text(&o).contains(want), "{body}: {}", text(&o));
    }
}

#[test]
fn run_set_changes_the_field_and_refuses_a_bad_path_or_value() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = run(&[
        "run",
        "paper-row-0.7",
        "--set",
        "run.duration_s=3",
        "--set",
        "controller.guidance.kp=0.35",
        "--out",
        out.to_str().unwrap(),
        "--no-figures",
        "--json",
    ]);
    ok(&o);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("scenario.json")).unwrap()).unwrap();
    assert_eq!(s["controller"]["guidance"]["kp"], 0.35);
    assert_eq!(s["run"]["duration_s"], 3.0);
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((summary["sim_time_s"].as_f64().unwrap() - 3.0).abs() < 1e-9);
    for (set, want) in [
        ("run.sped_mps=1", "no field \"sped_mps\""),
        ("controller.guidance.kp=-1", "kp = -1"),
        ("run.speed_mps", "expected PATH=VALUE"),
        ("run.speed_mps=\"x\"", "run.speed_mps"),
    ] {
        let o = run(&[
            "run",
            "paper-row-0.7",
            "--set",
            set,
            "--no-figures",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", text(&o));
        assert!(text(&o).contains(want), "{set}: {}", text(&o));
    }
}

#[test]
fn config_type_errors_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cfg.json");
    std::fs::write(
        &path,
        "{\n  \"guidance\": {\n    \"kp\": \"high\"\n  }\n}\n",
    )
    .unwrap();
    let o = run(&["config", "--config", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o);
    assert!(
        err.contains("guidance.kp: invalid type: string \"high\""),
        "{err}"
    );
    assert!(err.contains("line 3"), "the line and column stay: {err}");
}
