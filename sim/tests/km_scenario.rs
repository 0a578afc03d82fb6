//! A scenario file on a 1 km × 1 km field at 0.25 m (16 M cells, issue 28): it validates and
//! runs like any other, in the memory of a few tiles, with the results of the same row on
//! the built-in's own small field. (`terrain_tiles.rs` holds the tiles to the whole-area
//! height field bit for bit; the fields' nodes here fall on the same coordinates, but the
//! height field's `f32` frame is centred on another area, so the rays' hits differ in their
//! last bits and the runs agree to well under a millimetre, not bit for bit.)
//!
//! The other test here allocates next to nothing, so the process's peak memory is the runs'.
#![allow(clippy::unwrap_used)]

use scenarios::terrain::Rect;
use scenarios::Scenario;

/// The built-in `paper-row-0.7` cut to 3 s, on `area` if given.
fn row(area: Option<Rect>) -> Scenario {
    let mut s = scenarios::builtin::get("paper-row-0.7").unwrap().unwrap();
    s.run.duration_s = 3.0;
    if let Some(a) = area {
        s.terrain.area = a;
    }
    s
}

/// This process's peak resident memory (`VmHWM` in `/proc/self/status`), bytes.
fn peak_rss_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    let kb: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    kb * 1024
}

#[test]
fn a_square_kilometre_at_a_quarter_metre_runs_from_its_file_in_bounded_memory() {
    let small = sim::world::run::run(&row(None), 1, false).unwrap().summary;
    let km = row(Some(Rect {
        x0_m: -5.0,
        y0_m: -5.0,
        x1_m: 995.0,
        y1_m: 995.0,
    }));
    assert_eq!(km.terrain.grid_m, 0.25);
    // Through the file: written out, read back and validated, as `paddysim run FILE` does.
    let text = serde_json::to_string(&km).unwrap();
    let from_file = scenarios::validate::parse(&text).unwrap();
    let before = peak_rss_bytes();
    let big = sim::world::run::run(&from_file, 1, false).unwrap().summary;
    let grown = peak_rss_bytes().saturating_sub(before);
    // A whole grid would be 16 M heights (f32) and strengths (f64): 192 MB.
    assert!(grown < 16 << 20, "peak memory grew by {grown} bytes");
    assert_eq!(big.sim_time_s, 3.0);
    assert_eq!(big.sim_time_s, small.sim_time_s);
    assert!(big.distance_m > 1.0, "it drove {} m", big.distance_m);
    assert!(
        (big.distance_m - small.distance_m).abs() < 1e-3,
        "{} m against {} m",
        big.distance_m,
        small.distance_m
    );
    let (b, s) = (big.metrics.true_offset, small.metrics.true_offset);
    assert_eq!(b.n, s.n);
    let (b_rms, s_rms) = (b.rms_m.unwrap(), s.rms_m.unwrap());
    assert!((b_rms - s_rms).abs() < 1e-3, "{b_rms} m against {s_rms} m");
}

#[test]
fn a_grid_of_more_than_a_million_cells_a_side_is_refused_by_name() {
    let mut s = row(Some(Rect {
        x0_m: 0.0,
        y0_m: 0.0,
        x1_m: 30_000.0,
        y1_m: 100.0,
    }));
    s.terrain.grid_m = 0.02;
    let err = scenarios::validate(&s).unwrap_err().to_string();
    assert!(err.contains("terrain.grid_m"), "{err}");
    s.terrain.grid_m = 0.05;
    scenarios::validate(&s).unwrap();
}
