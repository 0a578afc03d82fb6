//! `paddysim report DIR` draws a run's seedling figures again from its `seedlings.csv`
//! (issue 30): `field.png` with the hills and `seedlings-pass-K.png`, so a report needs
//! only the run's files. They are the run's figures drawn from what its files hold: the
//! same size, and the same bytes every time; not the run's own bytes, which it drew from
//! the hills before `seedlings.csv` rounded them to 0.1 mm (and the track before `log.csv`
//! rounded it to 1 µm), as the page's other figures are.
#![allow(clippy::unwrap_used)] // test helpers may panic: a panic is a failed test

mod common;
use common::{ok, run};

/// A PNG's width and height, from its IHDR chunk (bytes 16–23, big-endian).
fn size(png: &[u8]) -> (u32, u32) {
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    assert_eq!(&png[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&png[16..20]), be(&png[20..24]))
}

#[test]
fn the_report_redraws_a_runs_seedling_figures_from_its_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    let d = dir.to_str().unwrap();
    ok(&run(&[
        "run",
        "paper-row-0.7",
        "--set",
        "run.duration_s=12",
        "--out",
        d,
    ]));
    let names = ["field.png", "seedlings-pass-0.png"];
    let read = |n: &str| std::fs::read(dir.join(n)).unwrap();
    let drawn: Vec<Vec<u8>> = names.iter().map(|n| read(n)).collect();
    for n in names {
        std::fs::remove_file(dir.join(n)).unwrap();
    }
    let o = run(&["report", d]);
    ok(&o);
    let again: Vec<Vec<u8>> = names.iter().map(|n| read(n)).collect();
    for ((n, want), got) in names.iter().zip(&drawn).zip(&again) {
        assert_eq!(size(got), size(want), "{n}");
        // Drawn from the same hills, 0.1 mm apart at most: within 1 % of the run's size.
        let (a, b) = (got.len() as f64, want.len() as f64);
        assert!(
            (a - b).abs() < 0.01 * b,
            "{n}: {a} bytes against the run's {b}"
        );
    }
    ok(&run(&["report", d]));
    for (n, first) in names.iter().zip(&again) {
        assert!(read(n) == *first, "{n}: a second report drew other bytes");
    }
    // A run without seedlings.csv (made before the planting unit) still reports, and
    // draws no seedling figure.
    std::fs::remove_file(dir.join("seedlings.csv")).unwrap();
    std::fs::remove_file(dir.join("seedlings-pass-0.png")).unwrap();
    ok(&run(&["report", d]));
    assert!(!dir.join("seedlings-pass-0.png").exists());
}
