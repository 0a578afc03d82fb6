//! `paddysim replay` of raw receiver captures, end to end through the binary: synthetic
//! captures of a drive along a known AB line with a known weave, written in each format a
//! logger writes (plain NMEA with CR, LF and CRLF mixed and lines glued by a lone CR, a
//! seconds prefix, an ISO-8601 prefix, the receiver's UTC time across midnight), with
//! mixed talkers, proprietary and unknown sentences, long RTK GGA lines and a few bad lines.
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, run, text};

use controller::geodesy::{EnuFrame, Llh};
use nalgebra::Vector3;
use serde_json::Value;
use std::path::Path;

/// Point A of the line, and its azimuth (degrees clockwise from north) and length.
const A: [f64; 2] = [35.681_2, 139.767_1];
const AZIMUTH_DEG: f64 = 30.0;
const LENGTH_M: f64 = 40.0;
const SPEED_MPS: f64 = 0.7;
/// GGA rate, Hz.
const RATE_HZ: f64 = 5.0;
/// The weave: offset `0.04 sin(2π t / 12 s)`, positive right of A→B.
fn offset_m(t: f64) -> f64 {
    0.04 * (2.0 * std::f64::consts::PI * t / 12.0).sin()
}

fn sentence(body: &str) -> String {
    format!(
        "${body}*{:02X}",
        controller::nmea::checksum(body.as_bytes())
    )
}

/// `ddmm.mmmmmmmmmm`, 10 decimals of minutes, as RTK receivers print at their finest.
fn angle(v: f64, deg_digits: usize) -> String {
    let a = v.abs();
    let d = a.floor();
    let m = (a - d) * 60.0;
    format!("{:0w$}{:013.10}", d as u32, m, w = deg_digits)
}

/// A drive: (time since start, GGA sentence, the true XTE of its fix, along-track metres).
/// The talker changes from sentence to sentence; every GGA carries 10 decimals, a
/// 4-decimal height and a proprietary tail of two extra fields, so each is longer than 120
/// bytes.
fn drive(start_sod: f64) -> (Vec<(f64, String)>, Vec<f64>, B) {
    let a = Llh::from_deg(A[0], A[1], 40.0);
    let enu = EnuFrame::new(a);
    let az = AZIMUTH_DEG.to_radians();
    let (dir, right) = (
        Vector3::new(az.sin(), az.cos(), 0.0),
        Vector3::new(az.cos(), -az.sin(), 0.0),
    );
    let b = enu.llh_from_enu(&(dir * LENGTH_M));
    let talkers = ["GP", "GN", "GL", "GA", "GB"];
    let mut out = Vec::new();
    let mut xte = Vec::new();
    let n = ((LENGTH_M / SPEED_MPS) * RATE_HZ) as usize;
    for i in 0..n {
        let t = i as f64 / RATE_HZ;
        let e = offset_m(t);
        let p = enu.llh_from_enu(&(dir * (SPEED_MPS * t) + right * e));
        let cs = ((start_sod + t) * 100.0).round() as u64 % 8_640_000;
        let (h, m, s) = (cs / 360_000, cs / 6000 % 60, (cs % 6000) as f64 / 100.0);
        let body = format!(
            "{}GGA,{:02}{:02}{:05.2},{},N,{},E,4,24,0.60,{:.4},M,0.0000,M,1.2,0031,0.012,0.018,PROPRIETARY-TAIL",
            talkers[i % talkers.len()],
            h,
            m,
            s,
            angle(p.lat_deg(), 2),
            angle(p.lon_deg(), 3),
            40.0,
        );
        let gga = sentence(&body);
        assert!(gga.len() > 120, "{} bytes: {gga}", gga.len());
        out.push((t, gga));
        xte.push(e);
    }
    (out, xte, B(b.lat_deg(), b.lon_deg()))
}

/// Point B.
struct B(f64, f64);

/// The sentences the capture adds between fixes, skipped (proprietary or unread).
fn extras(i: usize) -> Vec<String> {
    match i % 4 {
        0 => vec![sentence(
            "GPGSV,3,1,12,01,40,083,46,02,17,308,41,12,07,344,39,14,22,228,45",
        )],
        1 => vec![sentence(
            "PUBX,00,081350.00,4717.113210,N,00833.915187,E,546.589,G3",
        )],
        2 => vec![sentence("GNZDA,201530.00,04,07,2002,00,00")],
        _ => vec![sentence("GNVTG,30.0,T,,M,1.361,N,2.520,K,D")],
    }
}

fn expected_rms(xte: &[f64]) -> f64 {
    (xte.iter().map(|e| e * e).sum::<f64>() / xte.len() as f64).sqrt()
}

fn ab_arg(b: &B) -> String {
    format!("{},{},{},{}", A[0], A[1], b.0, b.1)
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Replay `capture` with the AB line into a fresh directory and return its summary.
fn replay(capture: &[u8], b: &B, more: &[&str]) -> (tempfile::TempDir, Value) {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("capture.nmea");
    std::fs::write(&log, capture).unwrap();
    let out = dir.path().join("replay");
    let ab = ab_arg(b);
    let mut args = vec![
        "replay",
        log.to_str().unwrap(),
        "--ab-line",
        ab.as_str(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    let o = run(&args);
    ok(&o);
    let s = summary(&out);
    (dir, s)
}

fn check_xte(s: &Value, xte: &[f64]) {
    let rms = s["metrics"]["xte_gps"]["rms_m"].as_f64().unwrap();
    let want = expected_rms(xte);
    assert!((rms - want).abs() < 2e-4, "XTE RMS {rms} m, drawn {want} m");
    let max_min = s["metrics"]["xte_gps"]["max_min_m"].as_f64().unwrap();
    let lo = xte.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xte.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!((max_min - (hi - lo)).abs() < 4e-4, "max-min {max_min}");
}

/// Plain NMEA with every kind of line ending, sentences glued by a lone CR, one sentence
/// with a bad checksum and a line of garbage: the glued lines are read, the bad ones
/// refused and named, the rest skipped by kind, and the XTE is the weave drawn.
#[test]
fn a_plain_capture_with_glued_lines_replays_into_a_run_directory() {
    let (ggas, xte, b) = drive(8.0 * 3600.0);
    let mut text = Vec::new();
    let endings: [&[u8]; 3] = [b"\r\n", b"\r", b"\n"];
    let mut extra = 0;
    for (i, (_, gga)) in ggas.iter().enumerate() {
        text.extend_from_slice(gga.as_bytes());
        text.extend_from_slice(endings[i % 3]);
        for e in extras(i) {
            text.extend_from_slice(e.as_bytes());
            text.extend_from_slice(endings[(i + 1) % 3]);
            extra += 1;
        }
    }
    // At the time of the drive's last fix (UTC going backwards is refused before the
    // checksum is looked at).
    let bad = sentence("GPGGA,080056.80,3540.8720,N,13946.0260,E,4,12,0.6,40.0,M,0.0,M,,");
    let bad = bad.replace("*", "*0"); // three checksum characters: refused by the controller
    text.extend_from_slice(format!("{bad}\r\nthis is no sentence\r\n").as_bytes());
    let (dir, s) = replay(&text, &b, &[]);
    let c = &s["counts"];
    let vtg = extra / 4;
    assert_eq!(c["read"].as_u64().unwrap() as usize, ggas.len() + vtg);
    assert_eq!(c["fixes"].as_u64().unwrap() as usize, ggas.len());
    assert_eq!(c["skipped"].as_u64().unwrap() as usize, extra - vtg);
    assert_eq!(c["refused"], 2, "{c}");
    let kinds = &c["capture"]["skipped_by_kind"];
    assert!(kinds["GPGSV"].as_u64().unwrap() > 0 && kinds["PUBX"].as_u64().unwrap() > 0);
    assert!(kinds["GNZDA"].as_u64().unwrap() > 0, "{kinds}");
    let refusals = c["capture"]["first_refusals"].to_string();
    assert!(
        refusals.contains("checksum") && refusals.contains("no '$'"),
        "{refusals}"
    );
    assert_eq!(s["time_source"], "utc_field");
    assert_eq!(s["line"]["from"], "ab_line");
    assert!((s["line"]["length_m"].as_f64().unwrap() - LENGTH_M).abs() < 1e-3);
    check_xte(&s, &xte);
    let out = dir.path().join("replay");
    for f in [
        "log.csv",
        "summary.json",
        "config.json",
        "track.png",
        "offset.png",
        "report.html",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let ticks = log.lines().count() - 1;
    let duration_s = ggas.last().unwrap().0;
    assert!(
        (ticks as f64 - duration_s * 5.0).abs() <= 2.0,
        "{ticks} ticks"
    );
    // The controller's own offset follows the weave once it has converged.
    let est = s["metrics"]["est_offset"]["rms_m"].as_f64().unwrap();
    assert!(est < 0.1, "controller offset RMS {est}");
}

/// A seconds prefix and an ISO-8601 prefix (across midnight, in another time zone) give
/// the same sentences read and the same XTE as the plain capture; so does the receiver's
/// own UTC time across midnight.
#[test]
fn time_stamp_prefixes_and_the_day_rollover() {
    let (ggas, xte, b) = drive(86_400.0 - 20.0);
    let plain: String = ggas.iter().map(|(_, g)| format!("{g}\r\n")).collect();
    let seconds: String = ggas
        .iter()
        .map(|(t, g)| format!("{:.3} {g}\n", 1000.0 + t + 0.03))
        .collect();
    let iso: String = ggas
        .iter()
        .map(|(t, g)| {
            // 23:59:40 UTC is 08:59:40 at +09:00 the next day.
            let total_ms = (8 * 3600 + 59 * 60 + 40) * 1000 + (t * 1000.0).round() as i64 + 5;
            let (h, rest) = (total_ms / 3_600_000, total_ms % 3_600_000);
            let (m, rest) = (rest / 60_000, rest % 60_000);
            format!(
                "[2026-01-01T{h:02}:{m:02}:{:02}.{:03}+09:00] {g}\r",
                rest / 1000,
                rest % 1000
            )
        })
        .collect();
    for (name, capture, source) in [
        ("plain", plain, "utc_field"),
        ("seconds", seconds, "seconds_prefix"),
        ("iso", iso, "iso8601_prefix"),
    ] {
        let (_dir, s) = replay(capture.as_bytes(), &b, &["--no-figures"]);
        assert_eq!(s["time_source"], source, "{name}");
        assert_eq!(
            s["counts"]["read"].as_u64().unwrap() as usize,
            ggas.len(),
            "{name}"
        );
        assert_eq!(s["counts"]["refused"], 0, "{name}: {}", s["counts"]);
        let duration = s["duration_s"].as_f64().unwrap();
        let want = ggas.last().unwrap().0;
        assert!(
            (duration - want).abs() < 0.01,
            "{name}: {duration} s over midnight"
        );
        check_xte(&s, &xte);
    }
}

/// An attitude CSV in degrees goes to the controller; the line from the first fix and a
/// heading gives the same XTE as the AB line; a capture far from the configured field is
/// refused with the distance, not replayed at millions of metres.
#[test]
fn attitude_heading_line_and_a_far_frame() {
    let (ggas, xte, b) = drive(3600.0);
    let capture: String = ggas.iter().map(|(_, g)| format!("{g}\n")).collect();
    let dir = tempfile::tempdir().unwrap();
    let att = dir.path().join("att.csv");
    let mut csv = String::from("t_s,heading_deg,yaw_rate_dps,roll_deg,pitch_deg\n");
    let t0 = 3600.0 + 0.05;
    for k in 0..(ggas.last().unwrap().0 * 20.0) as usize {
        csv.push_str(&format!("{:.3},0.0,0.0,0.5,-0.2\n", t0 + k as f64 * 0.05));
    }
    std::fs::write(&att, csv).unwrap();
    let (_d, s) = replay(
        capture.as_bytes(),
        &b,
        &["--attitude", att.to_str().unwrap(), "--no-figures"],
    );
    assert!(s["counts"]["attitude_samples"].as_u64().unwrap() > 500);
    assert_eq!(s["counts"]["attitude_refused"], 0);
    check_xte(&s, &xte);

    let log = dir.path().join("c.nmea");
    std::fs::write(&log, &capture).unwrap();
    let out = dir.path().join("heading");
    let heading = AZIMUTH_DEG.to_string();
    ok(&run(&[
        "replay",
        log.to_str().unwrap(),
        "--heading",
        &heading,
        "--out",
        out.to_str().unwrap(),
        "--no-figures",
    ]));
    let s = summary(&out);
    assert_eq!(s["line"]["from"], "first_fix_heading");
    check_xte(&s, &xte);

    let far = run(&["replay", log.to_str().unwrap(), "--no-figures"]);
    assert_eq!(far.status.code(), Some(2), "{}", text(&far));
    let err = text(&far);
    assert!(
        err.contains("the configuration's field plan starts")
            && err.contains("km from the capture's first fix")
            && err.contains("--ab-line"),
        "{err}"
    );
    let bad = run(&["replay", log.to_str().unwrap(), "--ab-line", "35,139,35"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(text(&bad).contains("LAT,LON,LAT,LON"), "{}", text(&bad));
}

/// `--compare DIR` overlays a simulated run of a line on the capture's.
#[test]
fn compare_overlays_a_simulated_run() {
    let (ggas, _, b) = drive(0.0);
    let capture: String = ggas.iter().map(|(_, g)| format!("{g}\r\n")).collect();
    let dir = tempfile::tempdir().unwrap();
    let sim_dir = dir.path().join("sim");
    ok(&run(&[
        "run",
        "paper-row-0.7",
        "--out",
        sim_dir.to_str().unwrap(),
        "--no-figures",
    ]));
    let (d, s) = replay(
        capture.as_bytes(),
        &b,
        &["--compare", sim_dir.to_str().unwrap()],
    );
    assert!(s["metrics"]["xte_gps"]["n"].as_u64().unwrap() > 100);
    let png = std::fs::read(d.path().join("replay/compare.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    let page = std::fs::read_to_string(d.path().join("replay/report.html")).unwrap();
    assert!(
        page.contains("against paper-row-0.7, seed 1"),
        "no overlay on the page"
    );
    assert!(s["metrics"]["xte_gps"]["rms_m"].as_f64().unwrap() > 0.0);

    // `paddysim report` knows a replay's directory: it writes the page again from the
    // summary and the figures on disk.
    let out = d.path().join("replay");
    std::fs::remove_file(out.join("report.html")).unwrap();
    ok(&run(&["report", out.to_str().unwrap()]));
    let again = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(again.contains("XTE of the fixes: RMS"), "no metrics");
    assert_eq!(
        again.matches("data:image/png;base64,").count(),
        3,
        "three figures"
    );
    assert!(again.contains("the run given to --compare"));
    assert!(again.contains("Produced by paddysim"));
}

/// The bundled capture's path.
fn bundled_capture() -> String {
    format!(
        "{}/../examples/logs/rtk-capture.nmea",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// Replay the bundled capture against its AB line into `out`, without figures.
fn replay_bundled(out: &Path) {
    ok(&run(&[
        "replay",
        &bundled_capture(),
        "--ab-line",
        "35.8901234,128.6105678,35.890262901,128.611210432",
        "--out",
        out.to_str().unwrap(),
        "--no-figures",
    ]));
}

/// The bundled capture (`scripts/make_example_capture.py`) replays as the README says:
/// every GGA, RMC and VTG read, GSA, GSV and PUBX skipped, the bad checksum and the
/// garbage line refused, across midnight, and the XTE of the weave and noise drawn
/// (3 cm sine and 1.5 cm white: 2.6 cm RMS).
#[test]
fn the_bundled_capture() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    replay_bundled(&out);
    let s = summary(&out);
    let c = &s["counts"];
    assert_eq!(
        (
            c["read"].as_u64(),
            c["skipped"].as_u64(),
            c["refused"].as_u64()
        ),
        (Some(1029), Some(258), Some(2)),
        "{c}"
    );
    assert_eq!(c["fixes"], 857);
    // Lines as editors count them: 1,003 line feeds, and the last line, ended by a lone
    // CR (the capture glues some sentences with one).
    assert_eq!(c["lines"], 1004);
    let at: Vec<(u64, u64)> = c["capture"]["first_refusals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r["line"].as_u64().unwrap(), r["sentence"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        at,
        [(474, 1), (240, 1)],
        "the garbage, then the bad checksum"
    );
    let rms = s["metrics"]["xte_gps"]["rms_m"].as_f64().unwrap();
    assert!((0.023..0.029).contains(&rms), "XTE RMS {rms}");
    assert!(
        (s["duration_s"].as_f64().unwrap() - 85.6).abs() < 0.01,
        "across midnight"
    );
    // Without figures `paddysim report` draws them from log.csv and config.json.
    assert!(!out.join("report.html").exists());
    ok(&run(&["report", out.to_str().unwrap()]));
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(
        page.matches("data:image/png;base64,").count(),
        2,
        "two figures"
    );
}

/// Replay `capture` with `args` into `DIR/replay`: the run's output and the directory.
fn replay_raw(capture: &[u8], args: &[&str]) -> (tempfile::TempDir, std::process::Output) {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("capture.nmea");
    std::fs::write(&log, capture).unwrap();
    let out = dir.path().join("replay");
    let mut all = vec![
        "replay",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-figures",
    ];
    all.extend_from_slice(args);
    let o = run(&all);
    (dir, o)
}

/// A capture whose every sentence the controller refuses (bad checksums) is an error, as
/// an empty one is: exit 2, how many were refused and the first ones, nothing written.
#[test]
fn a_capture_whose_every_sentence_is_refused_exits_2() {
    let (ggas, _, b) = drive(3600.0);
    let capture: String = ggas
        .iter()
        .map(|(_, g)| format!("{}*ZZ\r\n", g.split('*').next().unwrap()))
        .collect();
    let ab = ab_arg(&b);
    let (dir, o) = replay_raw(capture.as_bytes(), &["--ab-line", &ab]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = text(&o);
    let refused = format!("{} refused", ggas.len());
    assert!(
        err.contains("nothing to replay") && err.contains(&refused),
        "{err}"
    );
    assert!(
        err.contains("line 1, sentence 1: controller") && err.contains("line 2, sentence 1"),
        "{err}"
    );
    assert!(!dir.path().join("replay").exists(), "nothing is written");
}

/// One GGA with a valid checksum an hour ahead of the others is an outlier: that
/// sentence is refused, named, and the rest replayed as without it.
#[test]
fn an_outlier_in_time_is_refused_and_the_rest_replayed() {
    let (ggas, xte, b) = drive(8.0 * 3600.0);
    let mut capture = String::new();
    for (i, (_, g)) in ggas.iter().enumerate() {
        capture.push_str(&format!("{g}\r\n"));
        if i == 100 {
            capture.push_str(&format!(
                "{}\r\n",
                sentence("GPGGA,090000.00,3540.8720,N,13946.0260,E,4,12,0.6,40.0,M,0.0,M,,")
            ));
        }
    }
    let (_d, s) = replay(capture.as_bytes(), &b, &["--no-figures"]);
    let c = &s["counts"];
    assert_eq!(c["refused"], 1, "{c}");
    assert_eq!(c["fixes"].as_u64().unwrap() as usize, ggas.len());
    let r = &c["capture"]["first_refusals"][0];
    assert_eq!(
        (r["line"].as_u64(), r["sentence"].as_u64()),
        (Some(102), Some(1))
    );
    assert!(r["reason"].as_str().unwrap().contains("outlier"), "{r}");
    check_xte(&s, &xte);
}

/// Sentences glued into one line of more than 256 bytes are split, then each measured:
/// all are read. A UTF-8 byte-order mark before the first is dropped.
#[test]
fn glued_sentences_over_256_bytes_and_a_byte_order_mark() {
    let (ggas, xte, b) = drive(3600.0);
    let mut capture = b"\xEF\xBB\xBF".to_vec();
    for three in ggas.chunks(3) {
        let line: String = three.iter().map(|(_, g)| g.as_str()).collect();
        assert!(three.len() < 3 || line.len() > 256, "{} bytes", line.len());
        capture.extend_from_slice(line.as_bytes());
        capture.extend_from_slice(b"\n");
    }
    let (_d, s) = replay(&capture, &b, &["--no-figures"]);
    let c = &s["counts"];
    assert_eq!(c["refused"], 0, "{c}");
    assert_eq!(c["fixes"].as_u64().unwrap() as usize, ggas.len());
    assert_eq!(
        c["lines"].as_u64().unwrap() as usize,
        ggas.len().div_ceil(3)
    );
    check_xte(&s, &xte);
}

/// A UTC time going backwards (two GGAs swapped) is refused as out of order and named;
/// lines are numbered as editors count them (a lone CR ends a sentence, not a line), with
/// the sentence's index on its line.
#[test]
fn utc_going_backwards_is_refused_and_refusals_name_the_editors_line() {
    let (ggas, _, b) = drive(3600.0);
    let mut g: Vec<&str> = ggas.iter().map(|(_, g)| g.as_str()).collect();
    g.swap(10, 11);
    // Pairs of sentences glued by a lone CR, the pairs on lines ending in CRLF.
    let capture: String = g
        .chunks(2)
        .map(|pair| format!("{}\r\n", pair.join("\r")))
        .collect();
    assert_eq!(capture.matches('\n').count(), g.len().div_ceil(2));
    let (_d, s) = replay(capture.as_bytes(), &b, &["--no-figures"]);
    let c = &s["counts"];
    assert_eq!(c["refused"], 1, "{c}");
    let r = &c["capture"]["first_refusals"][0];
    // The eleventh sentence (index 10, now the later time) is followed by the earlier:
    // the twelfth is refused, the second sentence of line 6.
    assert_eq!(
        (r["line"].as_u64(), r["sentence"].as_u64()),
        (Some(6), Some(2)),
        "{r}"
    );
    assert!(
        r["reason"]
            .as_str()
            .unwrap()
            .contains("out of order: UTC time"),
        "{r}"
    );
    assert_eq!(c["lines"].as_u64().unwrap() as usize, g.len().div_ceil(2));
}

/// `replay` without a line, where the configuration's field plan is 80 m from the
/// bundled capture's fixes, is refused with the option to give, before anything is
/// written: the earlier good output stays as it was.
#[test]
fn a_line_far_from_every_fix_is_refused_before_anything_is_written() {
    let log = bundled_capture();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out_s = out.to_str().unwrap();
    replay_bundled(&out);
    let good = std::fs::read(out.join("summary.json")).unwrap();
    let o = run(&["replay", &log, "--out", out_s, "--no-figures"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = text(&o);
    assert!(
        err.contains("far from the configuration's field plan")
            && err.contains("--ab-line LAT,LON,LAT,LON"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), good);
    // A heading across the drive leaves the fixes off its line too.
    let o = run(&["replay", &log, "--heading", "100", "--out", out_s]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("far from the line given with --heading"),
        "{}",
        text(&o)
    );
    // A heading away from the drive leaves no fix ahead of the first to end the line at.
    let o = run(&["replay", &log, "--heading", "255", "--out", out_s]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("no fix lies more than 1 m ahead of the first along --heading = 255.0"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), good);
}

/// `--ab-line` takes a negative first latitude as its value; a given line far from the
/// fixes is said to be the given one, with its distance; `--heading 1e308` is refused as
/// no angle.
#[test]
fn ab_line_and_heading_messages() {
    let (ggas, _, _) = drive(3600.0);
    let capture: String = ggas.iter().map(|(_, g)| format!("{g}\n")).collect();
    let (_d, o) = replay_raw(
        capture.as_bytes(),
        &["--ab-line", "-33.9,18.4,-33.9001,18.4001"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = text(&o);
    assert!(
        err.contains("the line given with --ab-line starts 14")
            && err.contains("km from the capture's first fix")
            && !err.contains("give the line"),
        "{err}"
    );
    let (_d, o) = replay_raw(capture.as_bytes(), &["--heading", "1e308"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--heading = 1e308: must be a finite angle in degrees"),
        "{}",
        text(&o)
    );
}

/// A long drive along `A` at [`AZIMUTH_DEG`] at 5 Hz, each GGA followed by `pad` GSV
/// sentences (which a receiver prints by the dozen): the capture and its AB line.
fn long_capture(fixes: usize, pad: usize) -> (Vec<u8>, String) {
    let enu = EnuFrame::new(Llh::from_deg(A[0], A[1], 40.0));
    let az = AZIMUTH_DEG.to_radians();
    let dir = Vector3::new(az.sin(), az.cos(), 0.0);
    let gsv = sentence("GPGSV,3,1,12,01,40,083,46,02,17,308,41,12,07,344,39,14,22,228,45");
    let mut text = Vec::new();
    for i in 0..fixes {
        let t = i as f64 / RATE_HZ;
        let p = enu.llh_from_enu(&(dir * (SPEED_MPS * t)));
        let cs = ((3600.0 + t) * 100.0).round() as u64;
        let body = format!(
            "GNGGA,{:02}{:02}{:05.2},{},N,{},E,4,24,0.60,40.0000,M,0.0000,M,1.2,0031",
            cs / 360_000,
            cs / 6000 % 60,
            (cs % 6000) as f64 / 100.0,
            angle(p.lat_deg(), 2),
            angle(p.lon_deg(), 3),
        );
        text.extend_from_slice(sentence(&body).as_bytes());
        text.extend_from_slice(b"\r\n");
        for _ in 0..pad {
            text.extend_from_slice(gsv.as_bytes());
            text.extend_from_slice(b"\r\n");
        }
    }
    let b = enu.llh_from_enu(&(dir * (SPEED_MPS * fixes as f64 / RATE_HZ + 1.0)));
    (
        text,
        format!("{},{},{},{}", A[0], A[1], b.lat_deg(), b.lon_deg()),
    )
}

/// The peak resident memory of `paddysim ARGS`, kB: the high-water mark that Linux keeps
/// in `/proc/PID/status`, read until the process ends.
fn peak_rss_kb(args: &[&str]) -> (std::process::ExitStatus, u64) {
    let mut child = common::paddysim()
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let status_path = format!("/proc/{}/status", child.id());
    let mut peak_kb = 0;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return (status, peak_kb);
        }
        let hwm_kb = std::fs::read_to_string(&status_path)
            .ok()
            .and_then(|s| {
                let line = s.lines().find(|l| l.starts_with("VmHWM:"))?.to_string();
                line.split_whitespace().nth(1)?.parse::<u64>().ok()
            })
            .unwrap_or(0);
        peak_kb = peak_kb.max(hwm_kb);
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

/// A capture is streamed: replaying one of 37 MiB takes no more memory than one of 5 MB
/// with the same drive (every GGA followed by 6 or 60 GSV sentences), and far less than
/// the file (the whole capture was once read into memory, and its sentences kept: 797 MB
/// for 200 MB).
#[cfg(target_os = "linux")]
#[test]
fn a_large_capture_is_replayed_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let mut peaks_kb = Vec::new();
    for pad in [6, 60] {
        let (capture, ab) = long_capture(9_000, pad);
        let log = dir.path().join(format!("pad{pad}.nmea"));
        std::fs::write(&log, &capture).unwrap();
        let out = dir.path().join(format!("out{pad}"));
        let (status, peak_kb) = peak_rss_kb(&[
            "replay",
            log.to_str().unwrap(),
            "--ab-line",
            &ab,
            "--out",
            out.to_str().unwrap(),
            "--no-figures",
        ]);
        assert!(status.success(), "pad {pad}");
        let s = summary(&out);
        assert_eq!(s["counts"]["fixes"], 9_000, "{}", s["counts"]);
        assert_eq!(s["counts"]["skipped"].as_u64(), Some(9_000 * pad as u64));
        peaks_kb.push((capture.len() as u64 / 1024, peak_kb));
    }
    let ((small_kb, small_peak_kb), (large_kb, large_peak_kb)) = (peaks_kb[0], peaks_kb[1]);
    assert!(large_kb > 36 * 1024, "{large_kb} kB");
    assert!(
        large_peak_kb < small_peak_kb + 4 * 1024 && large_peak_kb < large_kb / 2,
        "peak {small_peak_kb} kB for a {small_kb} kB capture, {large_peak_kb} kB for {large_kb} kB"
    );
}
