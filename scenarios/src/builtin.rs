//! The built-in scenario library, compiled into the binary. Each scenario is a JSON file
//! under `scenarios/builtin/` (data, not code) that gives only what differs from the
//! defaults; `paddysim scenarios show NAME` prints it in full.

use crate::scenario::Scenario;
use crate::validate::{parse, ScenarioError};

/// The built-in scenarios: name and JSON text.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "paper-row-0.3",
        include_str!("../builtin/paper-row-0.3.json"),
    ),
    (
        "paper-row-0.7",
        include_str!("../builtin/paper-row-0.7.json"),
    ),
    (
        "paper-row-1.2",
        include_str!("../builtin/paper-row-1.2.json"),
    ),
    (
        "paper-machine-0.7",
        include_str!("../builtin/paper-machine-0.7.json"),
    ),
    ("go-turn-back", include_str!("../builtin/go-turn-back.json")),
    ("paddy-field", include_str!("../builtin/paddy-field.json")),
    (
        "ditch-crossing",
        include_str!("../builtin/ditch-crossing.json"),
    ),
];

/// The sweep behind `paddysim table`: the paper's Table 1, 3 speeds with their gains × 9
/// target point distances on the paper's machine (`paper-machine-0.7`), the PID alone (the
/// stationary angle's limit out of reach: the paper tuned the PID on these trials and tried
/// the stationary angle only afterwards) (a `sim::sweep::SweepFile`).
pub const TABLE1_SWEEP: &str = include_str!("../builtin/table1-sweep.json");

/// The default search of `paddysim tune`: L_T, Kp, Ki, Kd and the stationary steering
/// angle at the paper's three speeds (a `sim::tune::TuneFile`).
pub const TUNE: &str = include_str!("../builtin/tune.json");

/// The default fit of `paddysim calibrate`: the machine's timing (receiver latency,
/// steering dead time, shaft torque), the antenna's place and the hardpan depth field,
/// fitted to the paper's Table 1 (a `sim::lab::calibrate::CalibrateFile`).
pub const CALIBRATE: &str = include_str!("../builtin/calibrate.json");

/// Names of the built-in scenarios, in library order.
pub fn names() -> impl Iterator<Item = &'static str> {
    BUILTIN.iter().map(|(name, _)| *name)
}

/// A built-in scenario by name; `None` if there is no such scenario.
pub fn get(name: &str) -> Option<Result<Scenario, ScenarioError>> {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| parse(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_validates_and_is_named_after_its_file() {
        for (name, _) in BUILTIN {
            let s = get(name).unwrap().unwrap();
            assert_eq!(&s.name, name);
            assert!(!s.description.is_empty());
        }
        assert!(get("no-such-scenario").is_none());
    }

    #[test]
    fn paper_rows_use_the_papers_gains() {
        let slow = get("paper-row-0.3").unwrap().unwrap();
        assert_eq!(
            (slow.controller.guidance.kp, slow.controller.guidance.kd),
            (0.5, 0.5)
        );
        assert_eq!(slow.run.speed_mps, 0.3);
        let fast = get("paper-row-1.2").unwrap().unwrap();
        assert_eq!(
            (fast.controller.guidance.kp, fast.controller.guidance.kd),
            (0.2, 0.2)
        );
        assert_eq!(fast.controller.guidance.ki, 0.0);
    }

    /// A description is what a user reads first: when it quotes the hardpan depth field, it
    /// must quote the one the scenario has (they once said 3 cm and 8 m after a refit to 4 cm
    /// and 5 m).
    #[test]
    fn descriptions_quote_the_depth_field_the_scenario_has() {
        for (name, _) in BUILTIN {
            let s = get(name).unwrap().unwrap();
            let f = &s.terrain.hardpan_depth_field;
            if f.sigma <= 0.0 {
                continue;
            }
            let sd = format!("{} cm (SD", f.sigma * 100.0);
            let corr = format!("{} m correlation", f.correlation_m);
            assert!(
                s.description.contains(&sd) && s.description.contains(&corr),
                "{name}: the description should quote `{sd}` and `{corr}`: {}",
                s.description
            );
        }
    }
    /// Row ends of a scenario's passes, `(x, y, heading)`, from its field plan.
    fn row_ends(s: &Scenario) -> Vec<(f64, f64, f64)> {
        let f = &s.controller.field;
        let h = f.first_line_heading_deg.to_radians();
        let (dir, right) = ((h.sin(), h.cos()), (h.cos(), -h.sin()));
        let side = f.first_turn.sign();
        (0..f.passes)
            .map(|i| {
                let shift = f64::from(i) * f.pass_spacing_m * side;
                let (sx, sy) = (
                    f.first_line_x_m + right.0 * shift,
                    f.first_line_y_m + right.1 * shift,
                );
                if i % 2 == 0 {
                    (sx + dir.0 * f.row_length_m, sy + dir.1 * f.row_length_m, h)
                } else {
                    (sx, sy, h + std::f64::consts::PI)
                }
            })
            .collect()
    }

    #[test]
    fn every_builtin_field_plan_and_its_turns_lie_inside_the_terrain_with_margin() {
        // 2 m around the reference point holds the machine (3 m long, 2 m wide).
        let margin = 2.0;
        for (name, _) in BUILTIN {
            let s = get(name).unwrap().unwrap();
            let (f, u, a) = (&s.controller.field, &s.controller.uturn, &s.terrain.area);
            let inside = |x: f64, y: f64, what: &str| {
                assert!(
                    x - margin >= a.x0_m
                        && x + margin <= a.x1_m
                        && y - margin >= a.y0_m
                        && y + margin <= a.y1_m,
                    "{name}: {what} at ({x:.2}, {y:.2}) is within {margin} m of terrain.area's edge"
                );
            };
            inside(f.first_line_x_m, f.first_line_y_m, "the start");
            let ends = row_ends(&s);
            let side = f.first_turn.sign();
            for (i, &(x, y, h)) in ends.iter().enumerate() {
                inside(x, y, &format!("the end of pass {i}"));
                if i + 1 == ends.len() {
                    break;
                }
                let sign = if i % 2 == 0 { side } else { -side };
                let path = controller::uturn::plan_uturn(
                    Default::default(),
                    h,
                    sign,
                    f.pass_spacing_m,
                    u.turn_radius_m,
                    u.lead_out_m,
                );
                for seg in &path.segments {
                    for k in 0..=20 {
                        let p = seg.point_at_m(seg.length_m * f64::from(k) / 20.0);
                        inside(x + p.x, y + p.y, &format!("the turn after pass {i}"));
                    }
                }
            }
        }
    }

    #[test]
    fn the_paddy_field_has_its_passes_ditch_and_slope() {
        let s = get("paddy-field").unwrap().unwrap();
        let (f, g) = (&s.controller.field, &s.controller.guidance);
        assert_eq!((g.kp, g.ki, g.kd, g.lt_m), (0.5, 0.0, 0.5, 1.0));
        let row = get("paper-row-0.7").unwrap().unwrap();
        // The same paddy as the paper rows, to rounding (`{:.9?}` prints every float inside
        // with 9 decimals: a JSON value and the default it was computed from may differ in
        // the last bit).
        assert_eq!(
            format!("{:.9?}", s.terrain.ground),
            format!("{:.9?}", row.terrain.ground),
            "the paper rows' paddy"
        );
        assert_eq!(s.run.speed_mps, 0.6);
        assert!((4..=6).contains(&f.passes));
        assert!((f.pass_spacing_m - 1.8).abs() < 1e-12);
        // Eastwards from the north-west: heading 90°, the next passes to the south.
        assert_eq!(f.first_line_heading_deg, 90.0);
        assert_eq!(f.first_turn, controller::config::TurnSide::Right);
        // One hidden ditch, 5–10 cm deep, along pass 2 (within a metre of its line).
        let [d] = s.terrain.ditches.as_slice() else {
            panic!("one ditch");
        };
        assert!((0.05..=0.10).contains(&d.depth_m));
        let y2 = f.first_line_y_m - 2.0 * f.pass_spacing_m;
        assert!((d.y0_m - y2).abs() < 1.0 && (d.y1_m - y2).abs() < 1.0);
        let x_range = f.first_line_x_m..=f.first_line_x_m + f.row_length_m;
        assert!(x_range.contains(&d.x0_m) && x_range.contains(&d.x1_m));
        // One cross slope of 2–4 % (rising across the eastward passes), on pass 0.
        let [sl] = s.terrain.slopes.as_slice() else {
            panic!("one slope");
        };
        assert!((0.02..=0.04).contains(&sl.grade_y.abs()) && sl.grade_x == 0.0);
        assert!(sl
            .region
            .contains(f.first_line_x_m + 15.0, f.first_line_y_m));
        assert!(!sl.region.contains(f.first_line_x_m + 15.0, y2));
    }
}
