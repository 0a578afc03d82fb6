//! A sweep's kept logs and `paddysim run --from-sweep DIR --job N`: one job's run
//! directory, written again, byte for byte what the sweep kept and what `paddysim run` of
//! that cell and seed writes (all but provenance.json and the page's footer showing it).
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, run, text};
use std::path::Path;

/// Every file of a run directory, by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

fn assert_same(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "{} vs {}", a.display(), b.display());
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        match name.as_str() {
            // Who made the directory and when: its own command line and date.
            "provenance.json" => continue,
            // The page, up to its footer (which shows provenance.json).
            "report.html" => {
                let body = |b: &[u8]| {
                    let t = String::from_utf8(b.to_vec()).unwrap();
                    t[..t.find("<footer>").expect("a footer")].to_string()
                };
                assert!(body(x) == body(y), "report.html differs before its footer");
            }
            _ => assert!(
                x == y,
                "{name} differs between {} and {}",
                a.display(),
                b.display()
            ),
        }
    }
}

#[test]
fn a_kept_job_is_regenerated_bit_identically() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("sweep.json");
    std::fs::write(
        &sweep,
        r#"{"base": "paper-row-0.7", "set": {"run.duration_s": 8.0},
            "axes": [{"path": "controller.guidance.kp", "values": [0.3, 0.5]}],
            "seeds": 2, "keep_logs": {"jobs": [1]}}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    ok(&run(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
        "--keep-worst",
        "1",
    ]));
    let kept: Vec<String> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(kept.contains(&"job-1".to_string()), "{kept:?}");
    assert_eq!(kept.len(), 2, "job 1 and the worst other: {kept:?}");
    let job1 = out.join("runs/job-1");
    for f in [
        "log.csv",
        "summary.json",
        "scenario.json",
        "track.png",
        "report.html",
    ] {
        assert!(job1.join(f).is_file(), "{f}");
    }
    // The summary in the run directory is the sweep's result for that job.
    let results = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    let line: serde_json::Value = serde_json::from_str(results.lines().nth(1).unwrap()).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(job1.join("summary.json")).unwrap()).unwrap();
    assert_eq!(line["summary"], summary);

    // Regenerated from the sweep's directory...
    let again = dir.path().join("again");
    ok(&run(&[
        "run",
        "--from-sweep",
        out.to_str().unwrap(),
        "--job",
        "1",
        "--out",
        again.to_str().unwrap(),
    ]));
    assert_same(&job1, &again);
    // ... and by hand: job 1 is cell 0 (kp 0.3) with seed 2.
    let by_hand = dir.path().join("by-hand");
    ok(&run(&[
        "run",
        "paper-row-0.7",
        "--set",
        "run.duration_s=8",
        "--set",
        "controller.guidance.kp=0.3",
        "--seed",
        "2",
        "--out",
        by_hand.to_str().unwrap(),
    ]));
    assert_same(&job1, &by_hand);
    // Without --out it goes beside the sweep's other kept runs.
    ok(&run(&[
        "run",
        "--from-sweep",
        out.to_str().unwrap(),
        "--job",
        "2",
        "--no-figures",
    ]));
    assert!(out.join("runs/job-2/log.csv").is_file());

    let bad = run(&["run", "--from-sweep", out.to_str().unwrap(), "--job", "4"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(text(&bad).contains("jobs 0 to 3"), "{}", text(&bad));
    let mixed = run(&[
        "run",
        "--from-sweep",
        out.to_str().unwrap(),
        "--job",
        "1",
        "--seed",
        "3",
    ]);
    assert_eq!(mixed.status.code(), Some(2));
    assert!(
        text(&mixed).contains("--seed cannot be given"),
        "{}",
        text(&mixed)
    );
}

#[test]
fn a_kept_job_outside_the_sweep_is_refused_before_it_runs() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("sweep.json");
    std::fs::write(
        &sweep,
        r#"{"base": "paper-row-0.7", "set": {"run.duration_s": 2.0}, "seeds": 2,
            "keep_logs": {"jobs": [0, 7]}}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("keep_logs.jobs[1]: 7: the sweep has jobs 0 to 1"),
        "{}",
        text(&o)
    );
    assert!(!out.join("results.jsonl").exists(), "nothing ran");
}
