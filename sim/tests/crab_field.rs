//! `terrain.crab_field` (issue 25): the machine's crab that its gyro does not see. Its
//! validation names the field; on a row the paper's filter, which moves its point along the
//! gyro's heading, sits off the truth by the closed form of a fixed-gain filter; the
//! improved filter, which estimates the crab, does not.
#![allow(clippy::unwrap_used)]

use controller::config::Preset;
use scenarios::terrain::RandomField;
use scenarios::{builtin, Scenario};
use sim::world::crab::CrabField;
use sim::world::run::run;

const SPEED_MPS: f64 = 0.7;

/// A 20-m row at 0.7 m/s without noise or soil fields, with a crab field whose correlation
/// length (1 km) makes it a constant over the row.
fn row(preset: Preset) -> Scenario {
    let mut s = builtin::get("paper-row-0.7").unwrap().unwrap();
    s.controller.preset = preset;
    s.controller.field.row_length_m = 20.0;
    s.run.duration_s = 30.0;
    s.run.speed_mps = SPEED_MPS;
    s.sensors.gps.noise_enabled = false;
    s.sensors.attitude.noise_enabled = false;
    s.terrain.hardpan_depth_field.sigma = 0.0;
    s.terrain.soil_strength_field.sigma = 0.0;
    s.terrain.crab_field = RandomField {
        sigma: 1.5,
        correlation_m: 1000.0,
        waves: 16,
        seed: 3,
        per_run: false,
    };
    s
}

/// The mean of (estimated − true) offset of the estimate's point over the row's second
/// half, m. The paper's preset estimates the antenna's ground point (no lever arm), the
/// truth is logged at the rear axle: the antenna is `a·sin ψ_rel` to its side.
fn mean_estimate_error_m(s: &Scenario) -> f64 {
    scenarios::validate(s).unwrap();
    let ticks = run(s, 1, true).unwrap().ticks.unwrap();
    let a = s.vehicle.antenna_ahead_of_rear_axle_m;
    let line_heading = s.controller.field.first_line_heading_deg.to_radians();
    let errors: Vec<f64> = ticks
        .iter()
        .filter(|t| t.true_y_m > s.start_m().1 + 10.0)
        .filter_map(|t| {
            let est = t.est_offset_m?;
            let reach = if s.controller.preset == Preset::Paper {
                a * (t.true_heading_rad - line_heading).sin()
            } else {
                0.0
            };
            Some(est - (t.true_offset_m + reach))
        })
        .collect();
    assert!(
        errors.len() > 20,
        "{} ticks on the row's second half",
        errors.len()
    );
    errors.iter().sum::<f64>() / errors.len() as f64
}

/// The paper's filter with a crab `β` it does not model: between fixes its point moves
/// along the gyro's heading, `v·β` a second to the left of the truth; each fix takes back
/// the share `K` of the filter's steady gain (the lateral position is a random walk of
/// `q²` a second seen through fixes of variance `R`), so after a fix the estimate sits
/// `(1 − K)/K · vβ` off, and the 5 Hz ticks, 0.005–0.805 s after the fix's arrival, add
/// `0.405 · vβ` on average.
#[test]
fn the_paper_filter_sits_off_by_the_fixed_gain_closed_form_and_the_improved_does_not() {
    let paper = row(Preset::Paper);
    let beta = CrabField::of(&paper.terrain.crab_field, 1)
        .unwrap()
        .at_rad(paper.start_m().0, paper.start_m().1);
    assert!(
        beta.abs() > 0.5_f64.to_radians(),
        "β {}°",
        beta.to_degrees()
    );
    let q2 = paper.controller.estimator.q_pos_m_per_sqrt_s.powi(2);
    let r = paper.controller.gps.fixed_sigma_m.powi(2);
    let p_prior = 0.5 * (q2 + (q2 * q2 + 4.0 * q2 * r).sqrt());
    let k = p_prior / (p_prior + r);
    let expect = -SPEED_MPS * beta * ((1.0 - k) / k + 0.405);
    let got = mean_estimate_error_m(&paper);
    eprintln!(
        "β {:.3}°, K {k:.3}: estimate − truth {:.2} cm, closed form {:.2} cm",
        beta.to_degrees(),
        100.0 * got,
        100.0 * expect
    );
    assert!(
        (got - expect).abs() < 0.2 * expect.abs(),
        "{got} against {expect}"
    );
    let improved = mean_estimate_error_m(&row(Preset::Improved));
    eprintln!("improved: {:.2} cm", 100.0 * improved);
    assert!(
        improved.abs() < 0.3 * expect.abs(),
        "{improved} against {expect}"
    );
}

/// Without the field (its default) the run is the one it always was; with it, it differs.
#[test]
fn the_field_is_off_by_default_and_changes_the_run_when_on() {
    let base = builtin::get("paper-row-0.7").unwrap().unwrap();
    assert_eq!(base.terrain.crab_field.sigma, 0.0);
    let mut s = base.clone();
    s.controller.field.row_length_m = 6.0;
    s.run.duration_s = 8.0;
    let off = run(&s, 1, false).unwrap().summary;
    s.terrain.crab_field.sigma = 1.0;
    let on = run(&s, 1, false).unwrap().summary;
    assert_ne!(off.metrics, on.metrics);
}

/// An edit of a scenario, and the field its refusal must name.
type Case = (fn(&mut Scenario), &'static str);

#[test]
fn validation_names_the_field_and_its_value() {
    let cases: [Case; 3] = [
        (
            |s| s.terrain.crab_field.sigma = 6.0,
            "terrain.crab_field.sigma",
        ),
        (
            |s| s.terrain.crab_field.sigma = -0.1,
            "terrain.crab_field.sigma",
        ),
        (
            |s| s.terrain.crab_field.correlation_m = 0.1,
            "terrain.crab_field.correlation_m",
        ),
    ];
    for (edit, field) in cases {
        let mut s = builtin::get("paper-row-0.7").unwrap().unwrap();
        edit(&mut s);
        let err = scenarios::validate(&s).unwrap_err().to_string();
        assert!(err.contains(field), "{field}: {err}");
    }
}
