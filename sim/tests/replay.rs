//! `paddysim replay` end to end, on a log this test writes, through the real binary.
#![allow(clippy::unwrap_used)]

mod common;
use common::paddysim;

use controller::config::ControllerConfig;
use sim::replay::synthetic::{drive, log_text, DriveSpec};

#[test]
fn replay_writes_one_row_per_tick_and_tracks_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("drive.log");
    let csv = dir.path().join("out.csv");
    let spec = DriveSpec::default();
    let (records, truth) = drive(&ControllerConfig::default(), &spec);
    std::fs::write(&log, log_text(&records)).unwrap();
    let out = paddysim()
        .args([
            "replay",
            log.to_str().unwrap(),
            "--out",
            csv.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), sim::replay::STATUS_CSV_HEADER);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 5 Hz over the 40 s drive.
    assert!(
        (rows.len() as f64 - spec.duration_s * 5.0).abs() <= 2.0,
        "{} rows",
        rows.len()
    );
    // Each estimate against the truth interpolated at the tick: within a few centimetres.
    let mut worst: f64 = 0.0;
    for row in &rows {
        let t: f64 = row[0].parse().unwrap();
        if t < 5.0 || t > spec.duration_s - 1.0 {
            continue;
        }
        let (x, y): (f64, f64) = (row[1].parse().unwrap(), row[2].parse().unwrap());
        let i = truth.iter().position(|p| p.0 > t).unwrap();
        let (a, b) = (truth[i - 1], truth[i]);
        let w = (t - a.0) / (b.0 - a.0);
        let (tx, ty) = (a.1 + w * (b.1 - a.1), a.2 + w * (b.2 - a.2));
        worst = worst.max(((x - tx).powi(2) + (y - ty).powi(2)).sqrt());
        assert_eq!(row[11], "row", "mode at {t}");
    }
    assert!(worst < 0.06, "worst position error {worst} m");
}

#[test]
fn replay_names_the_bad_line() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("bad.log");
    std::fs::write(&log, "0.000 ATT 0.1 0.0 0.0\n").unwrap();
    let out = paddysim()
        .args(["replay", log.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 1") && err.contains("pitch_rad"), "{err}");
    let missing = paddysim()
        .args(["replay", "/nonexistent.log"])
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent.log"));
}

#[test]
fn config_round_trips_and_bad_values_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = paddysim().arg("config").output().unwrap();
    assert!(out.status.success());
    let path = dir.path().join("cfg.json");
    std::fs::write(&path, &out.stdout).unwrap();
    let back = paddysim()
        .args(["config", "--config", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(back.stdout, out.stdout);
    std::fs::write(&path, r#"{"guidance": {"kp": -1.0}}"#).unwrap();
    let bad = paddysim()
        .args(["config", "--config", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("guidance.kp = -1"), "{err}");
}

#[test]
fn refused_sentences_are_reported_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("drive.log");
    let (records, _) = drive(
        &ControllerConfig::default(),
        &DriveSpec {
            duration_s: 5.0,
            ..DriveSpec::default()
        },
    );
    let mut text = log_text(&records);
    text.push_str("5.500 NMEA $GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*00\n");
    std::fs::write(&log, text).unwrap();
    let out = paddysim()
        .args(["replay", log.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("refused at 5.500 s") && err.contains("checksum"),
        "{err}"
    );
}
