//! The whole field of the paper's Fig. 6(a): every pass and U-turn, and the ditch in the track.
#![allow(clippy::unwrap_used)]

use controller::uturn::Mode;
use sim::world::run::{run, TickRecord};
use sim::world::terrain::Terrain;

/// Pass of the ditch (0-based, as in the log), the slope's pass, the undisturbed passes.
const DITCH_PASS: u32 = 2;
const SLOPE_PASS: u32 = 0;
const CLEAN_PASSES: [u32; 3] = [1, 3, 4];

fn row_ticks(ticks: &[TickRecord], pass: u32) -> impl Iterator<Item = &TickRecord> {
    ticks
        .iter()
        .filter(move |t| t.pass == pass && t.mode == Some(Mode::RowFollowing))
}

fn max_abs_offset_m<'a>(ticks: impl Iterator<Item = &'a TickRecord>) -> f64 {
    ticks.map(|t| t.true_offset_m.abs()).fold(0.0, f64::max)
}

#[test]
fn the_paddy_field_is_finished_and_the_ditch_shows_in_the_track() {
    let s = scenarios::builtin::get("paddy-field").unwrap().unwrap();
    let f = &s.controller.field;
    let out = run(&s, 1, true).unwrap();
    let summary = &out.summary;
    let ticks = out.ticks.unwrap();

    // Every pass, in order, each with its row, then the end of the field.
    assert!(summary.finished, "{summary:?}");
    let last = ticks.last().unwrap();
    assert_eq!((last.pass, last.mode), (f.passes - 1, Some(Mode::Finished)));
    for pass in 0..f.passes {
        assert!(
            row_ticks(&ticks, pass).count() > 100,
            "pass {pass} has (almost) no row following"
        );
    }
    assert!(ticks.windows(2).all(|w| w[1].pass >= w[0].pass));
    assert_eq!(summary.counts.steps_lost, 0, "{:?}", summary.counts);

    // The ditch: the front wheel drops into the groove (deeper than anywhere else) and the
    // machine slides off the line, beyond anything on the undisturbed passes.
    let [ditch] = s.terrain.ditches.as_slice() else {
        panic!("one ditch");
    };
    // How far the front wheel sinks below the hardpan the field would have without the
    // ditch: the hardpan's depth varies over the field (its random field, 3 cm SD), so the
    // sinkage itself is deepest wherever the pan is; below the ditch-free pan only the
    // groove lets the wheel drop.
    let mut plain_spec = s.terrain.clone();
    plain_spec.ditches.clear();
    let plain = Terrain::new(&plain_spec);
    let ahead_m = s.vehicle.wheelbase_m - s.vehicle.antenna_ahead_of_rear_axle_m;
    let sink_front = |pass: u32| {
        row_ticks(&ticks, pass)
            .map(|t| {
                let (sin, cos) = t.true_heading_rad.sin_cos();
                let (x, y) = (t.true_x_m + ahead_m * sin, t.true_y_m + ahead_m * cos);
                t.sinkage_m[0] - (plain.soil_height_m(x, y) - plain.hardpan_height_m(x, y))
            })
            .fold(f64::MIN, f64::max)
    };
    let clean_sink = CLEAN_PASSES.map(sink_front).into_iter().fold(0.0, f64::max);
    let ditch_sink = sink_front(DITCH_PASS);
    let clean = CLEAN_PASSES.map(|p| max_abs_offset_m(row_ticks(&ticks, p)));
    let clean_max = clean.into_iter().fold(0.0, f64::max);
    let ditch_x0 = ditch.x0_m.min(ditch.x1_m);
    let before = max_abs_offset_m(row_ticks(&ticks, DITCH_PASS).filter(|t| t.true_x_m < ditch_x0));
    let from_ditch =
        max_abs_offset_m(row_ticks(&ticks, DITCH_PASS).filter(|t| t.true_x_m >= ditch_x0));
    eprintln!(
        "paddy-field seed 1: {:.1} s, {:.1} m; true offset RMS {:.2} cm, XTE RMS {:.2} cm; \
         largest |offset| on the undisturbed passes {:?} cm, on the ditch pass {:.1} cm before \
         the ditch and {:.1} cm from it on; front wheel {:.1} cm below the ditch-free hardpan in the \
         ditch, at most {:.1} cm elsewhere",
        summary.sim_time_s,
        summary.distance_m,
        summary.metrics.true_offset.rms_m.unwrap() * 100.0,
        summary.metrics.xte_gps.rms_m.unwrap() * 100.0,
        clean.map(|m| (m * 1000.0).round() / 10.0),
        before * 100.0,
        from_ditch * 100.0,
        ditch_sink * 100.0,
        clean_sink * 100.0
    );
    assert!(
        ditch_sink > clean_sink + 0.03,
        "front wheel {ditch_sink} m deep on the ditch pass, {clean_sink} m elsewhere"
    );
    assert!(clean_max < 0.10, "undisturbed passes: {clean:?} m");
    assert!(before < 0.10, "before the ditch: {before} m");
    assert!(
        from_ditch > 2.0 * clean_max && from_ditch > 0.08,
        "from the ditch on {from_ditch} m, undisturbed passes {clean_max} m"
    );

    // The cross slope: the machine leans by about its angle, and the paper's metric (the
    // antenna's GPS position, 2.5 m up) sees the lean while the tilt-corrected track does not.
    let [slope] = s.terrain.slopes.as_slice() else {
        panic!("one slope");
    };
    let r = &slope.region;
    let on_slope: Vec<&TickRecord> = row_ticks(&ticks, SLOPE_PASS)
        .filter(|t| t.true_x_m > r.x0_m + 1.0 && t.true_x_m < r.x1_m - 1.0)
        .collect();
    assert!(on_slope.len() > 50);
    let n = on_slope.len() as f64;
    let mean_roll_deg = on_slope
        .iter()
        .map(|t| t.true_roll_rad.to_degrees())
        .sum::<f64>()
        / n;
    // Pass 0 runs east along y = first_line_y_m: its right is −y.
    let mean_xte_m = on_slope
        .iter()
        .map(|t| f.first_line_y_m - t.gps_y_m.unwrap())
        .sum::<f64>()
        / n;
    let mean_offset_m = on_slope.iter().map(|t| t.true_offset_m).sum::<f64>() / n;
    eprintln!(
        "slope: mean roll {mean_roll_deg:.2}° (atan {:.2}°), mean GPS XTE {:.1} cm, \
         mean true offset {:.1} cm",
        slope.grade_y.atan().to_degrees(),
        mean_xte_m * 100.0,
        mean_offset_m * 100.0
    );
    let expected_roll_deg = slope.grade_y.abs().atan().to_degrees();
    assert!(
        (mean_roll_deg.abs() - expected_roll_deg).abs() < 0.6,
        "roll {mean_roll_deg}° on a {expected_roll_deg}° slope"
    );
    assert!(
        mean_xte_m.abs() > 0.04,
        "GPS XTE on the slope {mean_xte_m} m"
    );
    assert!(
        mean_offset_m.abs() < 0.5 * mean_xte_m.abs(),
        "true offset {mean_offset_m} m vs GPS XTE {mean_xte_m} m"
    );
}
