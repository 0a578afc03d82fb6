//! Where a run starts: the scenario's start pose, spread over seeds where it asks.

use rand_distr::{Distribution, StandardNormal};
use scenarios::Scenario;

use super::crab::CrabField;
use super::rng;

/// The draws are cut here, in standard deviations, so that validation can check that
/// every start a seed may draw lies inside the terrain (`scenarios::validate`).
const CUT_SD: f64 = 3.0;

/// The start of a run of `s` with `seed`: field-frame position (m) and heading (rad), the
/// first line's heading plus `run.start.heading_error_deg`. With `offset_sd_m` or
/// `heading_error_sd_deg` above 0 the offset and heading get a normal draw each (offset
/// first) from the seed's `run.start` stream; at 0 nothing is drawn, so a scenario without
/// a spread starts exactly where it always did.
///
/// With a crab field (`terrain.crab_field`) the heading is turned by the field's `β` at the
/// start point: the world renders the crab in the gyro, not in the chassis (see
/// [`super::crab`]), so a machine that stands lined up with its row and will crab by `β`
/// is one whose course, the true heading here, is the line's plus `β`.
pub fn start_pose(s: &Scenario, line_heading_rad: f64, seed: u64) -> (f64, f64, f64) {
    let st = &s.run.start;
    let (mut offset_m, mut heading_deg) = (st.offset_m, st.heading_error_deg);
    if st.offset_sd_m > 0.0 || st.heading_error_sd_deg > 0.0 {
        let mut stream = rng::stream(seed, "run.start");
        let mut draw = || {
            let z: f64 = StandardNormal.sample(&mut stream);
            z.clamp(-CUT_SD, CUT_SD)
        };
        offset_m += st.offset_sd_m * draw();
        heading_deg += st.heading_error_sd_deg * draw();
    }
    let (x_m, y_m) = s.on_first_pass_m(st.along_m, offset_m);
    let heading_rad = line_heading_rad + heading_deg.to_radians();
    match CrabField::of(&s.terrain.crab_field, seed) {
        Some(crab) => (x_m, y_m, heading_rad + crab.at_rad(x_m, y_m)),
        None => (x_m, y_m, heading_rad),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> Scenario {
        scenarios::builtin::get("paper-row-0.7").unwrap().unwrap()
    }

    #[test]
    fn without_a_spread_the_start_is_the_scenarios() {
        let s = row();
        let (x, y) = s.start_m();
        assert_eq!(start_pose(&s, 0.25, 1), (x, y, 0.25));
        assert_eq!(start_pose(&s, 0.25, 2), (x, y, 0.25));
    }

    #[test]
    fn a_spread_varies_with_the_seed_within_its_cut() {
        let mut s = row();
        s.run.start.offset_sd_m = 0.1;
        s.run.start.heading_error_sd_deg = 2.0;
        let (x0, y0) = s.start_m();
        let poses: Vec<_> = (1..=200).map(|k| start_pose(&s, 0.0, k)).collect();
        assert_eq!(poses[0], start_pose(&s, 0.0, 1), "one seed, one start");
        let headings: Vec<f64> = poses.iter().map(|p| p.2.to_degrees()).collect();
        let offsets: Vec<f64> = poses.iter().map(|p| (p.0 - x0).hypot(p.1 - y0)).collect();
        assert!(headings.iter().all(|h| h.abs() <= 6.0 + 1e-12));
        assert!(offsets.iter().all(|o| *o <= 0.3 + 1e-12));
        let sd = (headings.iter().map(|h| h * h).sum::<f64>() / 200.0).sqrt();
        assert!((1.6..2.4).contains(&sd), "heading SD {sd}");
        assert!(headings.iter().any(|h| *h > 0.5) && headings.iter().any(|h| *h < -0.5));
    }

    /// A crab field turns the start's heading by its `β` at the start point, and nothing
    /// else.
    #[test]
    fn a_crab_field_turns_the_start_by_its_crab_there() {
        let mut s = row();
        let (x0, y0, h0) = start_pose(&s, 0.25, 3);
        s.terrain.crab_field.sigma = 1.5;
        s.terrain.crab_field.seed = 5;
        let (x, y, h) = start_pose(&s, 0.25, 3);
        let beta = CrabField::of(&s.terrain.crab_field, 3)
            .unwrap()
            .at_rad(x0, y0);
        assert_eq!((x, y), (x0, y0));
        assert!(beta.abs() > 1e-4, "β {beta}");
        assert!((h - (h0 + beta)).abs() < 1e-15, "{h} against {h0} + {beta}");
    }
}
