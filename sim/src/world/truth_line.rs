//! The passes as the truth sees them: where each pass of the field plan lies, written in
//! sim from the field's numbers, not with the controller's `PassPlan` and `GuidanceLine`.
//! The true offset and the metrics' window are measured against these lines, so a bug in
//! the controller's line geometry shows as an error instead of being the same on both
//! sides (`tests::the_truth_agrees_with_the_controllers_plan` holds the two together).
//!
//! Pass 0 starts at the field's first-line origin with its heading; pass `i` lies
//! `i · spacing` to the side of the first turn (right of pass 0 for a right turn), and the
//! odd passes run back: they start at the row's far end, heading turned round by π.
//! Headings are clockwise from field `+y`, so the direction of travel is `(sin h, cos h)`
//! and its right is `(cos h, −sin h)`.
//!
//! The digests hold the true offset to the bit, so each number is computed in the order
//! the first implementation (the controller's) computes it: the pass's start as the first
//! origin, then the sideways shift, then the shift along the row (also when that is 0, as
//! adding +0 turns a −0 into +0), and offsets as `dx · nx + dy · ny`.

use controller::config::{FieldConfig, TurnSide};

/// An angle wrapped to (−π, π], rad: the truth's own, so that the truth's figures (these
/// passes, the wheels' circle) use no controller code.
pub fn wrap_rad(a_rad: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = a_rad - tau * ((a_rad + std::f64::consts::PI) / tau).floor();
    if w <= -std::f64::consts::PI {
        w + tau
    } else {
        w
    }
}

/// One pass: its start and its direction of travel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruePass {
    /// Where the pass starts, field x and y, m.
    pub start_m: [f64; 2],
    /// Direction of travel, rad clockwise from field `+y`.
    pub heading_rad: f64,
}

impl TruePass {
    /// Signed distance of `p_m` (field x and y, m) to the right of the pass, m.
    pub fn offset_m(&self, p_m: [f64; 2]) -> f64 {
        let (sin, cos) = self.heading_rad.sin_cos();
        (p_m[0] - self.start_m[0]) * cos + (p_m[1] - self.start_m[1]) * -sin
    }

    /// Distance of `p_m`'s foot point along the pass from its start, m.
    pub fn along_m(&self, p_m: [f64; 2]) -> f64 {
        let (sin, cos) = self.heading_rad.sin_cos();
        (p_m[0] - self.start_m[0]) * sin + (p_m[1] - self.start_m[1]) * cos
    }
}

/// The field plan's passes, from the field's first line, row length, spacing and turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueLines {
    first_m: [f64; 2],
    first_heading_rad: f64,
    row_length_m: f64,
    spacing_m: f64,
    /// +1 when pass 1 lies right of pass 0, −1 when left.
    side: f64,
}

impl TrueLines {
    /// The passes of `field`.
    pub fn new(field: &FieldConfig) -> Self {
        TrueLines {
            first_m: [field.first_line_x_m, field.first_line_y_m],
            first_heading_rad: wrap_rad(field.first_line_heading_deg.to_radians()),
            row_length_m: field.row_length_m,
            spacing_m: field.pass_spacing_m,
            side: match field.first_turn {
                TurnSide::Right => 1.0,
                TurnSide::Left => -1.0,
            },
        }
    }

    /// Pass `i`.
    pub fn pass(&self, i: u32) -> TruePass {
        let back = i % 2 == 1;
        let (sin, cos) = self.first_heading_rad.sin_cos();
        let right_m = f64::from(i) * self.spacing_m * self.side;
        let along_m = if back { self.row_length_m } else { 0.0 };
        TruePass {
            start_m: [
                self.first_m[0] + cos * right_m + sin * along_m,
                self.first_m[1] + -sin * right_m + cos * along_m,
            ],
            heading_rad: if back {
                wrap_rad(self.first_heading_rad + std::f64::consts::PI)
            } else {
                self.first_heading_rad
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// The truth's passes and the controller's agree to the bit on offsets and distances
    /// along, for several passes, both turn sides and headings in each quadrant: a change to
    /// either side's geometry fails here.
    #[test]
    fn the_truth_agrees_with_the_controllers_plan() {
        for a_rad in [
            -7.0,
            -std::f64::consts::PI,
            0.0,
            std::f64::consts::PI,
            3.5,
            10.0,
        ] {
            let controllers = controller::estimator::wrap_angle_rad(a_rad);
            assert_eq!(wrap_rad(a_rad).to_bits(), controllers.to_bits(), "{a_rad}");
        }
        let s = scenarios::builtin::get("paddy-field").unwrap().unwrap();
        for turn in [TurnSide::Right, TurnSide::Left] {
            for heading_deg in [0.0, 17.5, 93.0, -150.0, 180.0, 271.3] {
                let mut field = s.controller.field.clone();
                field.first_turn = turn;
                field.first_line_heading_deg = heading_deg;
                field.passes = 6;
                let (truth, plan) = (TrueLines::new(&field), field.pass_plan());
                for i in 0..field.passes {
                    let (t, c) = (truth.pass(i), plan.line(i));
                    assert_eq!(t.heading_rad.to_bits(), c.heading_rad.to_bits());
                    assert_eq!([t.start_m[0], t.start_m[1]], [c.origin_m.x, c.origin_m.y]);
                    for p_m in [[0.0, 0.0], [3.25, -7.5], [-41.0, 102.7], [1e4, 0.3]] {
                        let p = Vector2::new(p_m[0], p_m[1]);
                        let case = format!("{turn:?} {heading_deg}° pass {i} at {p_m:?}");
                        assert_eq!(
                            t.offset_m(p_m).to_bits(),
                            c.offset_m(&p).to_bits(),
                            "{case}"
                        );
                        assert_eq!(t.along_m(p_m).to_bits(), c.along_m(&p).to_bits(), "{case}");
                    }
                }
            }
        }
    }

    /// The plan's shape in closed form: a field heading north, passes 2.5 m apart turning
    /// right, a 50 m row. Pass 1 runs south from (2.5, 50); pass 2 north from (5, 0).
    #[test]
    fn passes_alternate_and_step_to_the_turns_side() {
        let s = scenarios::builtin::get("paddy-field").unwrap().unwrap();
        let mut field = s.controller.field.clone();
        (field.first_line_x_m, field.first_line_y_m) = (0.0, 0.0);
        field.first_line_heading_deg = 0.0;
        (field.row_length_m, field.pass_spacing_m) = (50.0, 2.5);
        field.first_turn = TurnSide::Right;
        let lines = TrueLines::new(&field);
        let one = lines.pass(1);
        assert!((one.start_m[0] - 2.5).abs() < 1e-12 && (one.start_m[1] - 50.0).abs() < 1e-12);
        assert!((one.heading_rad - std::f64::consts::PI).abs() < 1e-12);
        // Right of a southbound pass is west.
        assert!((one.offset_m([2.0, 30.0]) - 0.5).abs() < 1e-12);
        assert!((one.along_m([2.0, 30.0]) - 20.0).abs() < 1e-12);
        let two = lines.pass(2);
        assert!((two.start_m[0] - 5.0).abs() < 1e-12 && two.start_m[1].abs() < 1e-12);
        field.first_turn = TurnSide::Left;
        assert!((TrueLines::new(&field).pass(2).start_m[0] + 5.0).abs() < 1e-12);
    }
}
