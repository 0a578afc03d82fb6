//! `paddysim tune` through the real binary, on a small budget: it writes a schedule the
//! controller loads, the verification, and it is deterministic, resumable and shardable.
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, run as paddysim};

use controller::schedule::GainSchedule;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

const TUNE: &str = r#"{
  "targets": [
    {"label": "0.7", "base": "paper-row-0.7",
     "set": {"controller.field.row_length_m": 8.0, "run.duration_s": 16.0}},
    {"label": "1.2", "base": "paper-row-1.2",
     "set": {"controller.field.row_length_m": 10.0, "run.duration_s": 12.0}}
  ],
  "params": [
    {"path": "controller.guidance.lt_m", "lo": 0.4, "hi": 1.6},
    {"path": "controller.guidance.kp", "lo": 0.0, "hi": 2.0}
  ],
  "seeds": 2,
  "first_seed": 1,
  "objective": {"metric": "true", "k_std": 1.0, "w_max_min": 0.1, "off_track_m": 0.25, "off_track_penalty_m": 0.5},
  "search": {"generations": 2, "population": 4, "sigma0": 0.3, "seed": 1},
  "holdout": {"seeds": 2, "first_seed": 101}
}"#;

fn lines(p: &Path) -> usize {
    std::fs::read_to_string(p).unwrap().lines().count()
}

/// `TUNE` with `edit` applied, written to `dir/name`.
fn tune_file(dir: &Path, name: &str, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let mut doc: Value = serde_json::from_str(TUNE).unwrap();
    edit(&mut doc);
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    path
}

/// `paddysim tune FILE --out OUT EXTRA…`.
fn tune(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "tune",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-figures",
    ];
    args.extend_from_slice(extra);
    paddysim(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An error (exit 2) whose message holds every one of `wanted`.
fn refused(o: &Output, wanted: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for w in wanted {
        assert!(err.contains(w), "{w:?} not in: {err}");
    }
    err
}

/// Every file under `dir`, as paths relative to it.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                found.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    found.sort();
    found
}

/// Caught: a target labelled `..` wrote its cache and search into the parent of `--out`.
#[test]
fn a_label_that_climbs_out_of_the_output_directory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a").join("out");
    let file = tune_file(dir.path(), "tune.json", |d| {
        d["targets"][1]["label"] = "..".into();
    });
    refused(&tune(&file, &out, &[]), &["targets[1].label", "\"..\""]);
    // Nothing was written anywhere: not in the parent, not even the output directory.
    assert_eq!(files_under(dir.path()), [PathBuf::from("tune.json")]);
}

/// Caught: a soil `x/../../../escaped` wrote its schedule three levels above `--out` (the
/// label `schedule-x` made the directory the path climbs from).
#[test]
fn a_soil_that_climbs_out_of_the_output_directory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a").join("b");
    let file = tune_file(dir.path(), "tune.json", |d| {
        let t = &mut d["targets"].as_array_mut().unwrap();
        t.truncate(1);
        t[0]["label"] = "schedule-x".into();
        t[0]["soil"] = "x/../../../escaped".into();
    });
    refused(
        &tune(&file, &out, &[]),
        &["targets[0].soil", "\"x/../../../escaped\"", "plain name"],
    );
    assert_eq!(files_under(dir.path()), [PathBuf::from("tune.json")]);
}

#[test]
fn tune_writes_a_schedule_the_controller_loads_and_resumes_from_its_cache() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tune.json");
    std::fs::write(&file, TUNE).unwrap();
    let out = dir.path().join("out");
    let o = paddysim(&[
        "tune",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    ok(&o);
    let schedule =
        GainSchedule::from_json(&std::fs::read_to_string(out.join("schedule.json")).unwrap())
            .unwrap();
    let speeds: Vec<f64> = schedule.points.iter().map(|p| p.speed_mps).collect();
    assert_eq!(speeds, [0.7, 1.2]);
    // The schedule holds what each search chose: its best, or its start when the best was
    // not better beyond the seeds' noise.
    let search: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("1.2/search.json")).unwrap())
            .unwrap();
    let chosen = &search["chosen"]["values"];
    assert!(chosen == &search["best"]["values"] || chosen == &search["start"]["values"]);
    assert_eq!(schedule.points[1].kp, chosen[1][1].as_f64().unwrap());
    assert_eq!(schedule.points[1].lt_m, chosen[0][1].as_f64().unwrap());
    // Start (the paper's gains), 2 generations of 4, 2 seeds each: at most 18 runs.
    let runs = search["runs"].as_u64().unwrap();
    assert!((2..=18).contains(&runs), "{runs}");
    assert!(
        search["best"]["objective"]["value_m"].as_f64().unwrap()
            <= search["start"]["objective"]["value_m"].as_f64().unwrap()
    );
    let md = std::fs::read_to_string(out.join("verification.md")).unwrap();
    assert!(md.contains("| 0.7 | default | 0.7 | schedule |"), "{md}");
    assert!(out.join("verification.png").exists());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("data:image/png;base64,") && html.contains("schedule.json"));

    // Everything again from the cache: no new run, the same files.
    let cached = lines(&out.join("0.7/evaluations.jsonl"));
    std::fs::remove_file(out.join("0.7/search.json")).unwrap();
    let before = std::fs::read_to_string(out.join("schedule.json")).unwrap();
    ok(&paddysim(&[
        "tune",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
    ]));
    assert_eq!(lines(&out.join("0.7/evaluations.jsonl")), cached);
    assert_eq!(
        std::fs::read_to_string(out.join("schedule.json")).unwrap(),
        before
    );

    // A directory holds one tune.
    let other = TUNE.replace(
        "\"seeds\": 2,\n  \"first_seed\": 1",
        "\"seeds\": 3,\n  \"first_seed\": 1",
    );
    std::fs::write(&file, other).unwrap();
    let o = paddysim(&[
        "tune",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("holds another tune (stored → given: seeds: 2 → 3)"),
        "{err}"
    );
}

#[test]
fn shards_share_a_directory_and_the_last_makes_the_schedule() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tune.json");
    std::fs::write(&file, TUNE).unwrap();
    let out = dir.path().join("out");
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    let first = paddysim(&["tune", f, "--out", o, "--shard", "0/2"]);
    ok(&first);
    assert!(out.join("0.7/search.json").exists() && !out.join("1.2/search.json").exists());
    assert!(String::from_utf8_lossy(&first.stderr).contains("not searched yet"));
    assert!(!out.join("schedule.json").exists());
    ok(&paddysim(&["tune", f, "--out", o, "--shard", "1/2"]));
    assert!(out.join("schedule.json").exists());
    // One process gives the same schedule.
    let single = dir.path().join("single");
    ok(&paddysim(&["tune", f, "--out", single.to_str().unwrap()]));
    assert_eq!(
        std::fs::read_to_string(single.join("schedule.json")).unwrap(),
        std::fs::read_to_string(out.join("schedule.json")).unwrap()
    );
    // Shards run at once on one directory (each locks only its own targets), and one of
    // them makes the same schedule.
    let together = dir.path().join("together");
    let t = together.to_str().unwrap();
    let (bf, bt) = (f.to_string(), t.to_string());
    let other = std::thread::spawn(move || {
        common::paddysim()
            .args(["tune", &bf, "--out", &bt, "--shard", "0/2", "--no-figures"])
            .output()
            .unwrap()
    });
    let foreground = paddysim(&["tune", f, "--out", t, "--shard", "1/2", "--no-figures"]);
    ok(&foreground);
    ok(&other.join().unwrap());
    assert_eq!(
        std::fs::read_to_string(single.join("schedule.json")).unwrap(),
        std::fs::read_to_string(together.join("schedule.json")).unwrap()
    );
}

#[test]
fn a_bad_tune_file_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tune.json");
    std::fs::write(
        &file,
        TUNE.replace("\"lo\": 0.0, \"hi\": 2.0", "\"lo\": 2.0, \"hi\": 0.0"),
    )
    .unwrap();
    let o = paddysim(&[
        "tune",
        file.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("params[1]"), "{err}");
    std::fs::write(&file, TUNE.replace("\"k_std\"", "\"kstd\"")).unwrap();
    let o = paddysim(&[
        "tune",
        file.to_str().unwrap(),
        "--out",
        dir.path().join("o2").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("objective") && err.contains("kstd"), "{err}");
}

#[test]
fn run_drives_with_a_schedule_and_refuses_a_bad_one() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.json");
    // The paper's fixed gains for 0.7 m/s, as a schedule: the same run, bit for bit.
    std::fs::write(
        &good,
        r#"{"points": [{"speed_mps": 0.7, "lt_m": 1.0, "kp": 0.5, "ki": 0.0, "kd": 0.5, "stationary_angle_deg": 7.0}]}"#,
    )
    .unwrap();
    let json = |extra: &[&str], out: &str| {
        let mut args = vec!["run", "paper-row-0.7", "--json", "--no-figures", "--out"];
        let out = dir.path().join(out);
        let out = out.to_str().unwrap().to_string();
        args.push(&out);
        args.extend_from_slice(extra);
        paddysim(&args)
    };
    let fixed = json(&[], "fixed");
    let scheduled = json(&["--schedule", good.to_str().unwrap()], "scheduled");
    ok(&fixed);
    ok(&scheduled);
    assert_eq!(fixed.stdout, scheduled.stdout);
    // A different gain through the schedule changes the run.
    let other = dir.path().join("other.json");
    std::fs::write(
        &other,
        std::fs::read_to_string(&good)
            .unwrap()
            .replace("\"kp\": 0.5", "\"kp\": 1.5"),
    )
    .unwrap();
    let changed = json(&["--schedule", other.to_str().unwrap()], "changed");
    ok(&changed);
    assert_ne!(changed.stdout, fixed.stdout);
    // Out of order: refused, naming the point.
    let bad = dir.path().join("bad.json");
    std::fs::write(
        &bad,
        r#"{"points": [
            {"speed_mps": 1.2, "lt_m": 1.0, "kp": 0.5, "ki": 0.0, "kd": 0.5, "stationary_angle_deg": 7.0},
            {"speed_mps": 0.3, "lt_m": 1.0, "kp": 0.5, "ki": 0.0, "kd": 0.5, "stationary_angle_deg": 7.0}]}"#,
    )
    .unwrap();
    let o = json(&["--schedule", bad.to_str().unwrap()], "bad");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("guidance.schedule.points[1].speed_mps"),
        "{err}"
    );
}

/// `paddysim tune FILE --out OUT` with files limited to `blocks` × 512 bytes (`ulimit -f`,
/// SIGXFSZ ignored so that a write past it fails with EFBIG): a disk that fills up.
fn tune_on_a_small_disk(file: &Path, out: &Path, blocks: u32) -> Output {
    std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f {blocks}; exec \"$0\" \"$@\""
        ))
        .arg(env!("CARGO_BIN_EXE_paddysim"))
        .args([
            "tune",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--no-figures", "--threads", "2"])
        .output()
        .unwrap()
}

fn sorted_lines(p: &Path) -> Vec<String> {
    let mut l: Vec<String> = std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    l.sort();
    l
}

/// Caught: the cache appended with `let _ = writeln!(…)`: on a full disk the tune went on
/// (exit 0) without its runs on disk, and a later write that succeeded left a cut line in
/// the middle of `evaluations.jsonl`.
#[test]
fn a_full_disk_stops_the_tune_and_its_cut_line_is_repaired_on_resume() {
    let dir = tempfile::tempdir().unwrap();
    // 4 seeds: about 27 kB of runs per target, past the 12 kB the disk takes.
    let file = tune_file(dir.path(), "tune.json", |d| d["seeds"] = 4.into());
    let out = dir.path().join("out");
    let cache = out.join("0.7/evaluations.jsonl");
    let o = tune_on_a_small_disk(&file, &out, 24);
    refused(&o, &["cannot append to", "evaluations.jsonl"]);
    let bytes = std::fs::read(&cache).unwrap();
    assert_eq!(bytes.len(), 24 * 512);
    assert!(!bytes.ends_with(b"\n"), "the last line is cut");
    assert!(!out.join("0.7/search.json").exists());

    // With room again, the cut line is dropped and its run made again: the same runs and
    // the same schedule as a tune that never stopped.
    let o = tune(&file, &out, &[]);
    ok(&o);
    assert!(stderr(&o).contains("dropping a last line cut short"));
    let clean = dir.path().join("clean");
    ok(&tune(&file, &clean, &[]));
    for f in ["0.7/evaluations.jsonl", "1.2/evaluations.jsonl"] {
        assert_eq!(
            sorted_lines(&out.join(f)),
            sorted_lines(&clean.join(f)),
            "{f}"
        );
    }
    for f in ["schedule.json", "verification.md"] {
        assert_eq!(
            std::fs::read_to_string(out.join(f)).unwrap(),
            std::fs::read_to_string(clean.join(f)).unwrap(),
            "{f}"
        );
    }
}

/// Caught: a bad line inside the cache was reported by its number among the non-blank
/// lines, not the file's (a blank line before it shifted it).
#[test]
fn a_bad_line_inside_the_cache_is_refused_naming_its_line_number() {
    let dir = tempfile::tempdir().unwrap();
    let file = tune_file(dir.path(), "tune.json", |d| {
        d["targets"].as_array_mut().unwrap().truncate(1);
    });
    let out = dir.path().join("out");
    ok(&tune(&file, &out, &[]));
    let cache = out.join("0.7/evaluations.jsonl");
    let text = std::fs::read_to_string(&cache).unwrap();
    let mut l: Vec<&str> = text.lines().collect();
    // Line 2 blank, line 3 damaged.
    l.insert(1, "");
    l[2] = "{\"values\": oops";
    std::fs::write(&cache, l.join("\n") + "\n").unwrap();
    std::fs::remove_file(out.join("0.7/search.json")).unwrap();
    refused(&tune(&file, &out, &[]), &["0.7/evaluations.jsonl line 3:"]);
}

/// Caught: after its base scenario file was edited, a tune served the runs cached with the
/// old scenario (exit 0, the old schedule) without a word.
#[test]
fn an_edited_base_scenario_is_refused_not_served_from_the_cache() {
    let dir = tempfile::tempdir().unwrap();
    let show = paddysim(&["scenarios", "show", "paper-row-0.7"]);
    ok(&show);
    let row = dir.path().join("row.json");
    std::fs::write(&row, &show.stdout).unwrap();
    let file = tune_file(dir.path(), "tune.json", |d| {
        let t = d["targets"].as_array_mut().unwrap();
        t.truncate(1);
        t[0]["base"] = "row.json".into();
    });
    let out = dir.path().join("out");
    ok(&tune(&file, &out, &[]));
    let doc: Value = serde_json::from_slice(&show.stdout).unwrap();
    let mut edited = doc.clone();
    edited["controller"]["guidance"]["kd"] = 0.8.into();
    std::fs::write(&row, serde_json::to_string_pretty(&edited).unwrap()).unwrap();
    refused(
        &tune(&file, &out, &[]),
        &[
            "0.7/scenario.json",
            "controller.guidance.kd: 0.5 → 0.8",
            "another --out",
            "delete",
        ],
    );
    // What is stored is the scenario after `set`.
    let stored = || -> Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("0.7/scenario.json")).unwrap())
            .unwrap()
    };
    assert_eq!(stored()["run"]["duration_s"], 16.0);
    assert_eq!(stored()["controller"]["guidance"]["kd"], 0.5);
    // The first file again, laid out differently: the same scenario, the cache is used.
    std::fs::write(&row, serde_json::to_string(&doc).unwrap()).unwrap();
    ok(&tune(&file, &out, &[]));
    // Starting that target over is the user's call: delete its directory.
    std::fs::write(&row, serde_json::to_string_pretty(&edited).unwrap()).unwrap();
    std::fs::remove_dir_all(out.join("0.7")).unwrap();
    ok(&tune(&file, &out, &[]));
    assert_eq!(stored()["controller"]["guidance"]["kd"], 0.8);
}

/// Caught: a second tune on the same `--out` ran beside the first, both appending to the
/// same caches and writing the same schedule.
#[test]
fn a_second_tune_on_a_directory_in_use_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    // Long enough to be still running while the others are tried (it is stopped then).
    let file = tune_file(dir.path(), "tune.json", |d| {
        d["search"]["generations"] = 20.into();
    });
    let out = dir.path().join("out");
    let mut first = common::paddysim()
        .args([
            "tune",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--no-figures", "--threads", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Its first runs are appended once it holds its locks.
    let started = std::time::Instant::now();
    while !out.join("0.7/evaluations.jsonl").exists() {
        assert!(
            started.elapsed().as_secs() < 120,
            "the first tune never started"
        );
        assert!(first.try_wait().unwrap().is_none(), "the first tune ended");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let second = tune(&file, &out, &[]);
    let lock = out.join(".paddysim.lock");
    refused(
        &second,
        &["in use by another paddysim", lock.to_str().unwrap()],
    );
    // A shard would append to a target the first is searching: refused too, on that
    // target's lock.
    let lock = out.join("0.7").join(".paddysim.lock");
    refused(
        &tune(&file, &out, &["--shard", "0/2"]),
        &["in use by another paddysim", lock.to_str().unwrap()],
    );
    assert!(
        first.try_wait().unwrap().is_none(),
        "the first tune must still be running for this test to mean anything"
    );
    first.kill().unwrap();
    first.wait().unwrap();
    // Its lock went with it (kill -9 leaves no stale lock): the tune resumes.
    ok(&tune(&file, &out, &["--threads", "2"]));
}

/// Caught: `--threads 0` ran (the pool took it for 1), and `--seeds 0` / `--generations 0`
/// were refused as the file's fields (`seeds = 0`), not as the flags given.
#[test]
fn a_zero_thread_seed_or_generation_count_is_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let file = tune_file(dir.path(), "tune.json", |_| {});
    let out = dir.path().join("out");
    for flag in ["--threads", "--seeds", "--generations"] {
        refused(
            &tune(&file, &out, &[flag, "0"]),
            &[&format!("{flag} 0: must be at least 1")],
        );
    }
    // Refused before anything was written.
    assert!(!out.exists());
}

/// Caught: `first_seed = u64::MAX` (or the holdout's) wrapped to seeds 0, 1 in a release
/// build and panicked (exit 101) in a debug one.
#[test]
fn a_first_seed_that_would_wrap_past_u64_max_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let file = tune_file(dir.path(), "a.json", |d| d["first_seed"] = u64::MAX.into());
    refused(
        &tune(&file, &out, &[]),
        &["first_seed = 18446744073709551615", "largest seed"],
    );
    let file = tune_file(dir.path(), "b.json", |d| {
        d["holdout"]["first_seed"] = (u64::MAX - 1).into();
        d["holdout"]["seeds"] = 3.into();
    });
    refused(
        &tune(&file, &out, &[]),
        &["holdout.first_seed = 18446744073709551614", "largest seed"],
    );
    assert!(!out.exists());
}

/// The built-in tune file as JSON.
fn built_in() -> Value {
    serde_json::from_str(scenarios::builtin::TUNE).unwrap()
}

/// Caught: `tune --help` said "overrides the file" where the README gives the built-in's
/// 30 generations and 6 seeds per candidate.
#[test]
fn tune_help_states_the_built_in_budget() {
    let o = paddysim(&["tune", "--help"]);
    ok(&o);
    let help = String::from_utf8_lossy(&o.stdout)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    let about = |flag: &str| {
        let at = help
            .find(&format!("{flag} <"))
            .unwrap_or_else(|| panic!("{flag}: {help}"));
        let rest = &help[at + 2..];
        rest[..rest.find(" -").unwrap_or(rest.len())].to_string()
    };
    let b = built_in();
    let (generations, seeds) = (&b["search"]["generations"], &b["seeds"]);
    assert!(
        about("--generations").contains(&format!("the built-in's: {generations}")),
        "{help}"
    );
    assert!(
        about("--seeds").contains(&format!("the built-in's: {seeds}")),
        "{help}"
    );
    assert!(
        help.contains(&format!(
            "{generations} generations of {} candidates on {seeds} seeds each, verified on {} held-out seeds",
            b["search"]["population"], b["holdout"]["seeds"]
        )),
        "{help}"
    );
    assert!(help.contains("--print-default"), "{help}");
}

/// Caught: the default tune file could not be printed to copy (only read in the source).
#[test]
fn print_default_prints_the_built_in_tune_file_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let o = common::paddysim()
        .args(["tune", "--print-default"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    ok(&o);
    let printed = String::from_utf8(o.stdout).unwrap();
    assert_eq!(printed.trim_end(), scenarios::builtin::TUNE.trim_end());
    let file: sim::lab::tune::TuneFile = serde_json::from_str(&printed).unwrap();
    file.validate().unwrap();
    // It ran nothing: no output directory.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // Alone: with anything else it is a usage error, not a silent print.
    let o = paddysim(&["tune", "--print-default", "--seeds", "3"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
