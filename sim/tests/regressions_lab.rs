//! Regressions of the lab through the real binary (issue 14, "what hostile and careless use
//! broke"): each test is named after what it caught, and failed before its fix.
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, paddysim, run, text};

use std::path::Path;

/// A sweep of four short jobs (two cells × two seeds).
const SMALL: &str = r#"{
  "base": "paper-row-1.2",
  "set": {"controller.field.row_length_m": 6.0, "run.duration_s": 8.0},
  "axes": [{"path": "controller.guidance.kp", "values": [0.2, 0.5]}],
  "seeds": 2
}"#;

fn small_sweep(dir: &Path) -> std::path::PathBuf {
    let file = dir.join("sweep.json");
    std::fs::write(&file, SMALL).unwrap();
    file
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    paddysim()
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--no-figures")
        .args(extra)
        .output()
        .unwrap()
}

fn append(path: &Path, line: &str) {
    let mut text = std::fs::read_to_string(path).unwrap();
    text.push_str(line);
    text.push('\n');
    std::fs::write(path, text).unwrap();
}

/// A results line of the sweep, edited.
fn edited_line(results: &Path, edit: impl Fn(&mut serde_json::Value)) -> String {
    let first = std::fs::read_to_string(results).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(first.lines().next().unwrap()).unwrap();
    edit(&mut v);
    serde_json::to_string(&v).unwrap()
}

#[test]
fn results_lines_of_foreign_jobs_duplicates_and_wrong_cells_are_refused_with_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(dir.path());
    let out = dir.path().join("out");
    ok(&sweep(&file, &out, &[]));
    let results = out.join("results.jsonl");
    let clean = std::fs::read_to_string(&results).unwrap();
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: [(&str, Edit, &str); 3] = [
        (
            "a foreign job",
            Box::new(|v| v["job"] = 5000.into()),
            "line 5: job 5000 is not in the plan",
        ),
        (
            "a cell not its job's",
            Box::new(|v| v["cell"] = 1.into()),
            "line 5: job 0 is cell 0 seed 1 in the plan",
        ),
        (
            "a duplicate",
            Box::new(|_| {}),
            "line 5: job 0 is already on line 1",
        ),
    ];
    for (what, edit, expected) in cases {
        std::fs::write(&results, &clean).unwrap();
        append(&results, &edited_line(&results, edit));
        let o = sweep(&file, &out, &[]);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", text(&o));
        assert!(text(&o).contains(expected), "{what}: {}", text(&o));
    }
}

#[test]
fn a_second_sweep_on_the_same_out_is_refused_while_the_first_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("long.json");
    // About twenty seconds of work on one thread: long enough to be caught running.
    std::fs::write(
        &file,
        r#"{"base": "paper-row-0.3", "set": {"run.duration_s": 60.0}, "seeds": 40}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let mut first = paddysim()
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "1", "--no-figures"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the first holds the lock (its results file exists).
    let started = std::time::Instant::now();
    while !out.join("results.jsonl").exists() && started.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let second = sweep(&file, &out, &["--threads", "1"]);
    first.kill().unwrap();
    first.wait().unwrap();
    assert_eq!(second.status.code(), Some(2), "{}", text(&second));
    assert!(
        text(&second).contains("in use by another paddysim process"),
        "{}",
        text(&second)
    );
}

#[test]
fn merge_refuses_another_sweeps_lines_and_a_partial_merge_exits_1_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(dir.path());
    let shards: Vec<_> = (0..2).map(|k| dir.path().join(format!("s{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        ok(&sweep(&file, d, &["--shard", &format!("{k}/2")]));
    }
    // A shard missing: partial, exit 1, and the page says so.
    let partial = dir.path().join("partial");
    let o = paddysim()
        .arg("merge")
        .arg(&shards[0])
        .arg("--out")
        .arg(&partial)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("2 of 4 jobs have no result"),
        "{}",
        text(&o)
    );
    let page = std::fs::read_to_string(partial.join("report.html")).unwrap();
    assert!(
        page.contains("partial: 2 of 4 runs"),
        "the page says partial"
    );
    let o = paddysim()
        .arg("merge")
        .arg(&shards[0])
        .arg("--out")
        .arg(dir.path().join("partial-ok"))
        .args(["--allow-partial", "--no-figures"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));

    // A line of job 5000 in a shard: refused with its file and line, no underflow.
    let results = shards[1].join("results.shard-1-of-2.jsonl");
    append(&results, &edited_line(&results, |v| v["job"] = 5000.into()));
    let o = paddysim()
        .arg("merge")
        .args(&shards)
        .arg("--out")
        .arg(dir.path().join("merged"))
        .arg("--no-figures")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("results.shard-1-of-2.jsonl line 3: job 5000 is not in the plan"),
        "{}",
        text(&o)
    );
    assert!(!text(&o).contains("18446744073709551"), "{}", text(&o));
    // A job of shard 0 in shard 1's file.
    let clean: String = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .take(2)
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&results, clean).unwrap();
    let s0 = shards[0].join("results.shard-0-of-2.jsonl");
    append(&results, &edited_line(&s0, |_| {}));
    let o = paddysim()
        .arg("merge")
        .args(&shards)
        .arg("--out")
        .arg(dir.path().join("merged2"))
        .arg("--no-figures")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("belongs to shard 0/2"), "{}", text(&o));
}

#[test]
fn the_table_twice_with_more_seeds_extends_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("table");
    let o = run(&[
        "table",
        "--seeds",
        "1",
        "--no-figures",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&o);
    let one = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    let o = run(&[
        "table",
        "--seeds",
        "2",
        "--no-figures",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&o);
    assert!(text(&o).contains("27 results kept"), "{}", text(&o));
    assert!(text(&o).contains("54 jobs (27 cells × 2 seeds): 27 done, 27 to run"));
    let two = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    assert_eq!(two.lines().count(), 54);
    // Seed 1 of every cell is the same run, renumbered.
    let seed1 = |text: &str| -> Vec<String> {
        text.lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|v| v["seed"] == 1)
            .map(|v| v["summary"].to_string())
            .collect()
    };
    assert_eq!(seed1(&one), seed1(&two));
    // A different sweep in the same directory is still refused.
    let file = small_sweep(dir.path());
    let o = sweep(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("holds another sweep"), "{}", text(&o));
}

#[test]
fn a_sweep_outside_a_terminal_prints_progress_lines() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(dir.path());
    let o = paddysim()
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(dir.path().join("out"))
        .args(["--no-figures", "--threads", "1"])
        .env("PADDYSIM_PROGRESS_S", "0")
        .output()
        .unwrap();
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    for k in 1..=4 {
        assert!(err.contains(&format!(": {k}/4 runs, ")), "{err}");
    }
}

#[test]
fn nonsense_counts_are_refused_or_capped() {
    let o = run(&["bench", "--repeats", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("--repeats 0: must be at least 1"),
        "{}",
        text(&o)
    );
    let o = run(&["table", "--seeds", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("--seeds 0"), "{}", text(&o));
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(dir.path());
    let o = sweep(&file, &dir.path().join("z"), &["--threads", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("--threads 0"), "{}", text(&o));
    let o = sweep(&file, &dir.path().join("big"), &["--threads", "2000"]);
    ok(&o);
    assert!(text(&o).contains("warning: --threads 2000"), "{}", text(&o));
}

#[test]
fn one_seed_prints_n_equals_1_and_writes_null() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("one.json");
    std::fs::write(&file, SMALL.replace("\"seeds\": 2", "\"seeds\": 1")).unwrap();
    let out = dir.path().join("out");
    let o = sweep(&file, &out, &[]);
    ok(&o);
    assert!(text(&o).contains("(n = 1)"), "{}", text(&o));
    assert!(!text(&o).contains("± 0.00"), "{}", text(&o));
    let cells: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(cells[0]["xte_rms"]["ci95_m"].is_null(), "{}", cells[0]);
    assert!(cells[0]["xte_rms"]["std_m"].is_null());
    assert!(cells[0]["xte_rms"]["mean_m"].as_f64().unwrap() > 0.0);
}

#[test]
fn names_are_listed_and_the_built_in_sweep_prints() {
    let o = run(&["scenarios", "show", "paper-row-0.8"]);
    assert_eq!(o.status.code(), Some(2));
    for name in ["paper-row-0.7", "go-turn-back", "paddy-field"] {
        assert!(text(&o).contains(name), "{}", text(&o));
    }
    let o = run(&["table", "--print-sweep"]);
    ok(&o);
    let sweep: sim::lab::sweep::SweepFile = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(sweep.base, "paper-machine-0.7");
    let o = run(&["report", "--help"]);
    assert!(text(&o).contains("a tune"), "{}", text(&o));
}

#[test]
fn a_reader_that_closes_the_pipe_early_ends_the_output_quietly_not_with_a_panic() {
    // `paddysim schema | head -1`: the schema is far longer than a pipe's buffer, so the
    // write after the reader is gone fails.
    let mut child = paddysim()
        .arg("schema")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn paddysim");
    let mut first = [0u8; 16];
    {
        use std::io::Read;
        let mut out = child.stdout.take().expect("stdout");
        out.read_exact(&mut first).expect("the first bytes");
    } // the read end closes here
    let output = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(output.status.code(), Some(141), "{stderr}");
}
