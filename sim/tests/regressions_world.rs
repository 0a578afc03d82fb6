//! Regressions of the world side of issue 14 ("Hardening: what hostile and careless use
//! broke"), through the real binary: each test is named after what it caught, starts from a
//! built-in (`paddysim scenarios show NAME`) with one edit, and would hang, run on silently
//! or crash on the code before its fix.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{ok, paddysim, run, text};

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// `paddysim ARGS`, killed and failed if it takes longer than `limit_s`: a hang shows as a
/// failed test, not as a test run that never ends. Output goes through files, so a child
/// that writes much cannot block on a full pipe.
fn run_within(args: &[&str], limit_s: u64) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let (out_path, err_path) = (dir.path().join("stdout"), dir.path().join("stderr"));
    let mut child = paddysim()
        .args(args)
        .stdout(Stdio::from(std::fs::File::create(&out_path).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&err_path).unwrap()))
        .spawn()
        .unwrap();
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(limit_s) {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("paddysim {args:?} did not end within {limit_s} s: it hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: std::fs::read(&out_path).unwrap(),
        stderr: std::fs::read(&err_path).unwrap(),
    }
}

/// Set the field at `path` (`a.b[1].c`) of a JSON document.
fn set(doc: &mut Value, path: &str, value: Value) {
    let mut at = doc;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => (
                k,
                Some(rest.trim_end_matches(']').parse::<usize>().unwrap()),
            ),
            None => (*part, None),
        };
        let last = i + 1 == parts.len();
        if last && index.is_none() {
            at[key] = value;
            return;
        }
        at = &mut at[key];
        if let Some(n) = index {
            if last {
                at[n] = value;
                return;
            }
            at = &mut at[n];
        }
    }
}

/// The built-in `name` as `paddysim scenarios show` prints it, with `edits`, written to
/// `dir/s.json`.
fn scenario(dir: &Path, name: &str, edits: &[(&str, Value)]) -> PathBuf {
    let shown = run(&["scenarios", "show", name]);
    ok(&shown);
    let mut doc: Value = serde_json::from_slice(&shown.stdout).unwrap();
    for (path, value) in edits {
        set(&mut doc, path, value.clone());
    }
    let path = dir.join("s.json");
    std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    path
}

/// `paddysim run` of `name` with `edits` (no figures), within `limit_s`.
fn run_edited(name: &str, edits: &[(&str, Value)], limit_s: u64) -> (Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), name, edits);
    let out = dir.path().join("out");
    let o = run_within(
        &[
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-figures",
        ],
        limit_s,
    );
    (o, dir)
}

/// The run was refused as an input error (exit 2), before any simulated second, with a
/// message holding every one of `needles`.
fn assert_refused(o: &Output, needles: &[&str]) {
    let t = text(o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    for n in needles {
        assert!(t.contains(n), "{n:?} missing from: {t}");
    }
    assert!(!t.contains("simulated in"), "it ran before refusing: {t}");
}

/// One refusal case: the built-in `name` with `edits` and a 5-s duration, run within 60 s,
/// is refused as an input error before any simulated second, naming every one of `needles`.
fn check_refused(name: &str, edits: &[(&str, Value)], needles: &[&str]) {
    let mut edits = edits.to_vec();
    edits.push(("run.duration_s", 5.0.into()));
    let (o, _dir) = run_edited(name, &edits, 60);
    assert_refused(&o, needles);
}

const ROW: &str = "paper-row-0.7";

#[test]
fn gps_rate_of_a_gigahertz_is_refused_at_once_not_computed_for_hours() {
    let needles = ["sensors.gps.rate_hz = 1000000000", "run.physics_hz = 200"];
    check_refused(ROW, &[("sensors.gps.rate_hz", 1e9.into())], &needles);
}

#[test]
fn a_negative_vtg_velocity_noise_is_refused_by_its_path() {
    let edits = [
        ("sensors.gps.vtg", true.into()),
        ("sensors.gps.velocity_sigma_mps", (-0.5).into()),
    ];
    check_refused(ROW, &edits, &["sensors.gps.velocity_sigma_mps = -0.5"]);
}

#[test]
fn attitude_rate_above_the_physics_rate_is_refused() {
    let needles = ["sensors.attitude.rate_hz = 1000", "run.physics_hz = 200"];
    check_refused(
        ROW,
        &[("sensors.attitude.rate_hz", 1000.0.into())],
        &needles,
    );
}

#[test]
fn cg_100_m_high_is_refused_not_flung_at_582_mps() {
    let needles = ["vehicle.cg_height_m = 100"];
    check_refused(ROW, &[("vehicle.cg_height_m", 100.0.into())], &needles);
}

#[test]
fn hardpan_1e12_stiff_at_20_hz_is_refused_not_79_m_underground() {
    let stiff = (
        "terrain.ground.paddy.hardpan_stiffness_n_per_m",
        1e12.into(),
    );
    let [physics, pot] = at_20_hz();
    let edits = [stiff, physics, pot];
    let needles = ["terrain.ground.hardpan_stiffness_n_per_m = 1000000000000"];
    check_refused(ROW, &edits, &needles);
}

/// Physics and potentiometer at 20 Hz.
fn at_20_hz() -> [(&'static str, Value); 2] {
    [
        ("run.physics_hz", 20.0.into()),
        ("run.pot_rate_hz", 20.0.into()),
    ]
}

#[test]
fn default_hardpan_at_20_hz_is_refused_naming_the_rate_that_works() {
    check_refused(ROW, &at_20_hz(), &["run.physics_hz = 20", "Hz"]);
}

#[test]
fn microgram_machine_is_refused_not_sunk_46_m() {
    let needles = ["vehicle.mass_kg = 0.000001"];
    check_refused(ROW, &[("vehicle.mass_kg", 1e-6.into())], &needles);
}

#[test]
fn overturned_machine_stops_the_run_with_exit_1_and_a_named_reason() {
    // A 50 % cross slope is a valid terrain, and the machine does not survive it: it
    // starts level (the start pose is not tilted to the ground), its uphill wheels buried,
    // and is thrown over within a second. The run must stop there, say why, and not report
    // a finished run.
    let (o, dir) = run_edited(
        "paper-row-0.7",
        &[
            ("terrain.base_grade_x", 0.5.into()),
            ("run.duration_s", 20.0.into()),
        ],
        120,
    );
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("diverged") && t.contains("roll"), "{t}");
    let out = dir.path().join("out");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["finished"], Value::Bool(false), "{summary}");
    let d = &summary["events"]["diverged"];
    assert_eq!(d["check"], "roll", "{summary}");
    assert!(d["t_s"].as_f64().unwrap() < 20.0, "{summary}");
    assert!(d["reason"].as_str().unwrap().contains("60"), "{summary}");
    // The log stops before the limit was crossed, and holds only finite numbers.
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let ticks = sim::world::log::parse_ticks_csv(&log).unwrap();
    assert!(!ticks.is_empty());
    assert!(ticks
        .iter()
        .all(|r| r.true_roll_rad.abs() <= 60f64.to_radians()));
}

#[test]
fn control_rate_of_7_hz_is_refused_not_rounded_to_6_90() {
    let needles = [
        "run.control_hz = 7",
        "run.physics_hz = 200",
        "6.897",
        "7.143",
        "8",
    ];
    check_refused(ROW, &[("run.control_hz", 7.0.into())], &needles);
}

#[test]
fn potentiometer_rate_of_30_hz_is_refused_not_rounded() {
    let needles = ["run.pot_rate_hz = 30", "run.physics_hz = 200"];
    check_refused(ROW, &[("run.pot_rate_hz", 30.0.into())], &needles);
}

#[test]
fn control_phase_between_physics_steps_is_refused_not_rounded() {
    let needles = ["run.control_phase_s = 0.0525", "0.05", "0.055"];
    check_refused(ROW, &[("run.control_phase_s", 0.0525.into())], &needles);
}

#[test]
fn ditch_outside_the_terrain_is_refused_naming_the_extent() {
    let ditch = serde_json::json!([{
        "x0_m": 100.0, "y0_m": 10.0, "x1_m": 110.0, "y1_m": 10.0,
        "depth_m": 0.1, "width_m": 0.5
    }]);
    let needles = ["terrain.ditches[0].x0_m = 100", "terrain.area", "[-5, 15]"];
    check_refused(ROW, &[("terrain.ditches", ditch)], &needles);
}

#[test]
fn row_running_past_the_terrain_is_refused() {
    let needles = [
        "controller.field.row_length_m = 300",
        "terrain.area",
        "[-5, 45]",
    ];
    check_refused(
        ROW,
        &[("controller.field.row_length_m", 300.0.into())],
        &needles,
    );
}

#[test]
fn passes_beyond_the_terrain_are_refused() {
    let needles = [
        "controller.field.passes = 20",
        "pass 8",
        "8 passes",
        "terrain.area",
    ];
    check_refused(
        "paddy-field",
        &[("controller.field.passes", 20.into())],
        &needles,
    );
}

#[test]
fn run_lasts_its_duration_not_one_physics_step_more() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(
        dir.path(),
        "paper-row-0.7",
        &[("run.duration_s", 5.0.into())],
    );
    let out = dir.path().join("out");
    let o = run_within(
        &[
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-figures",
            "--json",
        ],
        60,
    );
    ok(&o);
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["sim_time_s"].as_f64(), Some(5.0), "{summary}");
    assert_eq!(summary["counts"]["physics_steps"].as_u64(), Some(1000));
    // A normal run has no divergence field at all (its summary keeps its bytes).
    assert!(summary["events"].get("diverged").is_none(), "{summary}");
}

#[test]
fn run_refuses_an_output_path_that_is_a_file_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("taken");
    std::fs::write(&file, "not a directory").unwrap();
    let o = run_within(
        &[
            "run",
            "paddy-field",
            "--out",
            file.to_str().unwrap(),
            "--no-figures",
        ],
        60,
    );
    assert_refused(&o, &[file.to_str().unwrap(), "not a directory"]);
    let below = file.join("sub");
    let o = run_within(
        &[
            "run",
            "paddy-field",
            "--out",
            below.to_str().unwrap(),
            "--no-figures",
        ],
        60,
    );
    assert_refused(&o, &[below.to_str().unwrap()]);
}

#[test]
fn run_refuses_a_missing_schedule_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nowhere.json");
    let o = run_within(
        &[
            "run",
            "paddy-field",
            "--out",
            dir.path().join("out").to_str().unwrap(),
            "--schedule",
            missing.to_str().unwrap(),
        ],
        60,
    );
    assert_refused(&o, &[missing.to_str().unwrap()]);
    assert!(!dir.path().join("out").exists());
}

#[test]
fn replay_across_a_gap_of_a_million_seconds_is_refused_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("gap.log");
    std::fs::write(
        &log,
        "# two records a million seconds apart\n0.000 POT 512\n1000000.000 POT 512\n",
    )
    .unwrap();
    let o = run_within(&["replay", log.to_str().unwrap()], 60);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("line 3") && t.contains("1000000"), "{t}");
}

/// A short run's output directory, then `edit` applied to the `row`-th data row of its
/// log (0-based) in `column`.
fn run_dir_with_log_value(column: &str, row: usize, value: &str) -> tempfile::TempDir {
    let (o, dir) = run_edited(ROW, &[("run.duration_s", 5.0.into())], 60);
    ok(&o);
    let out = dir.path().join("out");
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines: Vec<String> = log.lines().map(str::to_owned).collect();
    let at = lines[0].split(',').position(|c| c == column).unwrap();
    let mut cells: Vec<String> = lines[row + 1].split(',').map(str::to_owned).collect();
    cells[at] = value.to_owned();
    lines[row + 1] = cells.join(",");
    std::fs::write(out.join("log.csv"), lines.join("\n") + "\n").unwrap();
    dir
}

/// One refused report: the log of a short run with `value` in `column` of data row `row`
/// makes `paddysim report` exit 2 within 60 s, naming every one of `needles`.
fn check_report_refused(column: &str, row: usize, value: &str, needles: &[&str]) {
    let dir = run_dir_with_log_value(column, row, value);
    let out = dir.path().join("out");
    let o = run_within(&["report", out.to_str().unwrap()], 60);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    for n in needles {
        assert!(t.contains(n), "{n:?} missing from: {t}");
    }
}

#[test]
fn report_of_a_log_value_of_1e306_is_refused_not_hung() {
    let needles = ["true_offset_m", "line 6", "1e306"];
    check_report_refused("true_offset_m", 4, "1e306", &needles);
}

#[test]
fn report_of_a_position_1e8_m_off_is_refused_not_a_panic() {
    check_report_refused("true_x_m", 4, "1e8", &["true_x_m", "line 6"]);
}

#[test]
fn report_of_a_nan_in_the_log_is_refused_not_drawn() {
    check_report_refused("est_offset_m", 7, "NaN", &["est_offset_m", "line 9", "NaN"]);
}
