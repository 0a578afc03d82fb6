//! `paddysim sweep` and `merge` through the real binary: shards as separate processes give
//! exactly what one process gives, whatever the thread count, and a stopped sweep resumes.
#![allow(clippy::unwrap_used)]

mod common;
use common::paddysim;

use std::path::Path;

const SWEEP: &str = r#"{
  "base": "paper-row-1.2",
  "set": {"controller.field.row_length_m": 6.0, "run.duration_s": 10.0},
  "axes": [{"path": "controller.guidance.lt_m", "values": [0.6, 1.0]},
           {"path": "controller.guidance.kp", "values": [0.2, 0.5]}],
  "seeds": 2
}"#;

fn sweep(file: &Path, out: &Path, extra: &[&str]) {
    let status = paddysim()
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn shards_merge_into_what_one_process_gives() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.json");
    std::fs::write(&file, SWEEP).unwrap();
    let single = dir.path().join("single");
    sweep(&file, &single, &["--threads", "2"]);
    let results = read(&single.join("results.jsonl"));
    assert_eq!(results.lines().count(), 8, "4 cells × 2 seeds");

    // One thread gives the same bytes.
    let one = dir.path().join("one-thread");
    sweep(&file, &one, &["--threads", "1"]);
    assert_eq!(read(&one.join("results.jsonl")), results);
    assert_eq!(
        read(&one.join("summary.json")),
        read(&single.join("summary.json"))
    );

    // Three shards, three processes, then a merge.
    let shards: Vec<_> = (0..3)
        .map(|k| dir.path().join(format!("shard{k}")))
        .collect();
    for (k, d) in shards.iter().enumerate() {
        sweep(&file, d, &["--shard", &format!("{k}/3")]);
    }
    let merged = dir.path().join("merged");
    let out = paddysim()
        .arg("merge")
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(read(&merged.join("results.jsonl")), results);
    assert_eq!(
        read(&merged.join("summary.json")),
        read(&single.join("summary.json"))
    );
    assert_eq!(
        read(&merged.join("summary.csv")),
        read(&single.join("summary.csv"))
    );

    // The two axes give one heatmap and a page; a shard draws none, the merge does, and
    // the same results give the same picture.
    let png = |d: &std::path::Path| std::fs::read(d.join("heatmap_lt_m_kp.png")).ok();
    let heat = png(&single).expect("the sweep draws its heatmap");
    assert_eq!(reports::render::png_size(&heat), Some((1000, 760)));
    assert!(single.join("heatmap_lt_m_kp.svg").exists());
    assert!(read(&single.join("report.html")).contains("data:image/png;base64,"));
    assert!(png(&shards[0]).is_none() && !shards[0].join("report.html").exists());
    assert_eq!(png(&merged), Some(heat));
}

#[test]
fn a_stopped_sweep_resumes_and_skips_what_is_done() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.json");
    std::fs::write(&file, SWEEP).unwrap();
    let full = dir.path().join("full");
    sweep(&file, &full, &[]);
    let results = read(&full.join("results.jsonl"));

    // As if stopped: three finished lines and a fourth cut short.
    let part = dir.path().join("part");
    std::fs::create_dir_all(&part).unwrap();
    std::fs::copy(full.join("plan.json"), part.join("plan.json")).unwrap();
    let lines: Vec<&str> = results.lines().collect();
    let cut = format!(
        "{}\n{}\n{}\n{}",
        lines[0],
        lines[1],
        lines[2],
        &lines[3][..40]
    );
    std::fs::write(part.join("results.jsonl"), cut).unwrap();
    let out = paddysim()
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&part)
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("3 done, 5 to run"), "{err}");
    assert_eq!(read(&part.join("results.jsonl")), results);

    // Another sweep into the same directory is refused (another seed count is not
    // another sweep: it extends this one, see regressions_lab.rs).
    std::fs::write(&file, SWEEP.replace("[0.2, 0.5]", "[0.2, 0.6]")).unwrap();
    let clash = paddysim()
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&part)
        .output()
        .unwrap();
    assert!(!clash.status.success());
    assert!(String::from_utf8_lossy(&clash.stderr).contains("another sweep"));
}

#[test]
fn bad_sweep_files_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.json");
    for (text, needle) in [
        (
            r#"{"base": "paper-row-1.2", "axes": [{"path": "controller.guidance.lt", "values": [1]}]}"#,
            "\"lt\"",
        ),
        (
            r#"{"base": "paper-row-1.2", "axis": []}"#,
            "unknown field `axis`",
        ),
        (
            r#"{"base": "paper-row-1.2", "axes": [{"path": "run.speed_mps", "values": [-1]}]}"#,
            "run.speed_mps = -1",
        ),
    ] {
        std::fs::write(&file, text).unwrap();
        let out = paddysim()
            .arg("sweep")
            .arg(&file)
            .arg("--out")
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{needle}: {err}");
    }
    let out = paddysim()
        .args(["sweep", "/nonexistent/sweep.json", "--out", "x"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/sweep.json"));
    let out = paddysim()
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--out",
            "x",
            "--shard",
            "3/2",
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--shard"));
}

#[test]
fn run_json_is_byte_identical_for_one_seed_and_scenarios_are_listed() {
    let dir = tempfile::tempdir().unwrap();
    let run_json = |scenario: &str, out: &str| {
        paddysim()
            .args([
                "run",
                scenario,
                "--seed",
                "5",
                "--json",
                "--no-figures",
                "--out",
            ])
            .arg(dir.path().join(out))
            .output()
            .unwrap()
    };
    let a = run_json("paper-row-1.2", "a");
    let b = run_json("paper-row-1.2", "b");
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    let summary: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    assert_eq!(summary["seed"], 5);
    let list = paddysim().arg("scenarios").output().unwrap();
    let text = String::from_utf8_lossy(&list.stdout);
    for name in [
        "paper-row-0.3",
        "paper-row-0.7",
        "paper-row-1.2",
        "go-turn-back",
    ] {
        assert!(text.contains(name), "{text}");
    }
    // show prints a full scenario that runs back from a file.
    let shown = paddysim()
        .args(["scenarios", "show", "paper-row-1.2"])
        .output()
        .unwrap();
    let path = dir.path().join("s.json");
    std::fs::write(&path, &shown.stdout).unwrap();
    let c = run_json(path.to_str().unwrap(), "c");
    assert_eq!(c.stdout, a.stdout);
    // A malformed scenario names the field's path and the value.
    let mut v: serde_json::Value = serde_json::from_slice(&shown.stdout).unwrap();
    v["terrain"]["ditches"] = serde_json::json!([
        {"x0_m": 0.0, "y0_m": 0.0, "x1_m": 1.0, "y1_m": 1.0, "depth_m": 0.1, "width_m": 0.5},
        {"x0_m": 0.0, "y0_m": 0.0, "x1_m": 1.0, "y1_m": 1.0, "depth_m": -0.2, "width_m": 0.5}
    ]);
    std::fs::write(&path, v.to_string()).unwrap();
    let bad = run_json(path.to_str().unwrap(), "bad");
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("terrain.ditches[1].depth_m = -0.2"), "{err}");
    v["terrain"]["ditches"] = serde_json::json!([]);
    v["run"]["sped_mps"] = serde_json::json!(1.0);
    std::fs::write(&path, v.to_string()).unwrap();
    let bad = run_json(path.to_str().unwrap(), "bad");
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("run") && err.contains("unknown field `sped_mps`"),
        "{err}"
    );
}

#[test]
fn the_table_prints_one_record_per_cell_beside_the_paper() {
    let dir = tempfile::tempdir().unwrap();
    let out = paddysim()
        .args(["table", "--seeds", "1", "--json", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(rows.len(), 27);
    let speeds: std::collections::BTreeSet<String> =
        rows.iter().map(|r| r["speed_mps"].to_string()).collect();
    assert_eq!(speeds.len(), 3);
    for r in &rows {
        for key in [
            "speed_mps",
            "lt_m",
            "kp",
            "ki",
            "kd",
            "rms",
            "max_min",
            "paper_rms_m",
            "ratio_rms",
        ] {
            assert!(!r[key].is_null(), "{key} missing in {r}");
        }
        assert!(r["rms"]["mean_m"].as_f64().unwrap() > 0.0);
        let fast = r["speed_mps"].as_f64().unwrap() == 1.2;
        assert_eq!(r["kp"].as_f64().unwrap(), if fast { 0.2 } else { 0.5 });
    }
    for file in [
        "table.md",
        "table.csv",
        "table.json",
        "summary.json",
        "results.jsonl",
    ] {
        assert!(dir.path().join(file).exists(), "{file}");
    }
    let md = std::fs::read_to_string(dir.path().join("table.md")).unwrap();
    assert!(md.contains("RMS grows with speed"));
    for stem in ["table_rms", "table_max_min"] {
        let png = std::fs::read(dir.path().join(format!("{stem}.png"))).unwrap();
        assert_eq!(reports::render::png_size(&png), Some((1200, 460)), "{stem}");
        assert!(dir.path().join(format!("{stem}.svg")).exists());
    }
    let page = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(
        page.contains("<th>paper RMS (cm)</th>"),
        "the table is in the page"
    );
}
