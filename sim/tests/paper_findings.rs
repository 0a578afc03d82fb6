//! The paper's findings about its controller (Zhang et al. 2013), run through the simulator
//! as statistical tests (issue 13), on the paper's machine (issue 25): the paper's
//! controller (`controller.preset = paper`) on the machine `paddysim calibrate` fitted to
//! Table 1 (`paper-machine-0.7`; on `go-turn-back` the same controller and crab). Each test
//! pairs its runs by seed (common random numbers: the same seed gives the same soil,
//! roughness, crab and sensor noise to both arms), uses fixed seeds, and says in its doc the
//! effect measured when it was written and the power of its design against it. A one-sided
//! paired t-test at α = 0.01 decides.
//!
//! Sizes are chosen for a debug build (`cargo test`), about a minute on 2 cores in all. The
//! findings that do not hold are `#[ignore]`d with the figures that say why: run them with
//! `cargo test -p sim --test paper_findings -- --ignored`.
#![allow(clippy::unwrap_used)]

use controller::uturn::Mode;
use serde_json::Value;
use sim::world::events::{EventTracker, RowStat};
use sim::world::run::{run, Summary, TickRecord};
use sim::world::truth_line::TrueLines;

/// The scenario `base` with the fields `set` (path, value).
fn scenario(base: &str, set: &[(&str, Value)]) -> scenarios::Scenario {
    let set: Vec<(String, Value)> = set
        .iter()
        .map(|(p, v)| (p.to_string(), v.clone()))
        .collect();
    sim::lab::gate::scenario_with(base, &set).unwrap()
}

/// The paper's machine, `paper-machine-0.7`, with the fields `set`.
fn paper_machine(set: &[(&str, Value)]) -> scenarios::Scenario {
    scenario("paper-machine-0.7", set)
}

/// Table 1's trial at `speed_mps` and L_T = 1.0 m, as `paddysim table` runs it: the cell's
/// gains and duration and the fields the table sets on every cell (the PID alone), read
/// from the built-in table sweep, so that the tests run what the table runs.
fn table1_trial(speed_mps: f64) -> Vec<(String, Value)> {
    let file = sim::lab::table::sweep_file(1).unwrap();
    let case = file
        .cases
        .iter()
        .find(|c| c.get("run.speed_mps").and_then(Value::as_f64) == Some(speed_mps))
        .unwrap_or_else(|| panic!("Table 1 has no case at {speed_mps} m/s"));
    file.set
        .iter()
        .chain(case)
        .map(|(p, v)| (p.clone(), v.clone()))
        .chain([("controller.guidance.lt_m".to_string(), Value::from(1.0))])
        .collect()
}

/// Table 1's trial at `speed_mps` on the paper's machine, with `ki`.
fn table1_at(speed_mps: f64, ki: f64) -> scenarios::Scenario {
    let mut set = table1_trial(speed_mps);
    set.push(("controller.guidance.ki".into(), Value::from(ki)));
    sim::lab::gate::scenario_with("paper-machine-0.7", &set).unwrap()
}

/// `go-turn-back` with the paper's machine's controller, ticks and crab (read from
/// `paper-machine-0.7`; the turn's field is firm, so the hardpan does not enter).
fn go_turn_back_on_the_paper_machine() -> scenarios::Scenario {
    let m = scenarios::builtin::get("paper-machine-0.7")
        .unwrap()
        .unwrap();
    let crab = &m.terrain.crab_field;
    scenario(
        "go-turn-back",
        &[
            (
                "controller.preset",
                serde_json::to_value(m.controller.preset).unwrap(),
            ),
            (
                "controller.estimator.q_pos_m_per_sqrt_s",
                Value::from(m.controller.estimator.q_pos_m_per_sqrt_s),
            ),
            (
                "run.control_phase_s",
                serde_json::to_value(m.run.control_phase_s).unwrap(),
            ),
            ("terrain.crab_field.sigma", Value::from(crab.sigma)),
            (
                "terrain.crab_field.correlation_m",
                Value::from(crab.correlation_m),
            ),
            ("terrain.crab_field.waves", Value::from(crab.waves)),
            ("terrain.crab_field.seed", Value::from(crab.seed)),
            ("terrain.crab_field.per_run", Value::from(crab.per_run)),
        ],
    )
}

/// One-sided 1 % critical values of Student's t for 1–15 degrees of freedom.
const T_CRIT_01: [f64; 15] = [
    31.821, 6.965, 4.541, 3.747, 3.365, 3.143, 2.998, 2.896, 2.821, 2.764, 2.7181, 2.681, 2.650,
    2.624, 2.602,
];

/// The one-sided 1 % critical value of t with `df` degrees of freedom: the table up to 15,
/// then the Cornish–Fisher expansion about z = 2.326 (within 0.005 of the exact value).
fn t_crit_01(df: usize) -> f64 {
    if df <= T_CRIT_01.len() {
        return T_CRIT_01[df - 1];
    }
    let (z, n) = (2.326_348_f64, df as f64);
    z + (z.powi(3) + z) / (4.0 * n)
        + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * n * n)
}

/// Mean, standard deviation and t statistic of paired differences.
fn paired(d: &[f64]) -> (f64, f64, f64) {
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (mean, sd, mean / (sd / n.sqrt()))
}

/// Assert that the paired differences `d` are greater than 0 at α = 0.01 (one-sided t).
fn assert_positive(what: &str, d: &[f64]) {
    assert!(d.len() >= 2, "{what}: {} pairs", d.len());
    let (mean, sd, t) = paired(d);
    let crit = t_crit_01(d.len() - 1);
    assert!(
        t > crit,
        "{what}: mean paired difference {mean:.4} (sd {sd:.4}, n {}), t = {t:.2} <= {crit:.3}: {d:?}",
        d.len()
    );
}

/// `f` of each seed, the seeds split over two threads, in the seeds' order.
fn on_two_threads<T: Send>(seeds: &[u64], f: impl Fn(u64) -> T + Sync) -> Vec<T> {
    let f = &f;
    std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .chunks(seeds.len().div_ceil(2))
            .map(|chunk| scope.spawn(move || chunk.iter().map(|&seed| f(seed)).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    })
}

/// Runs of `s` over `seeds`, two threads at a time, with their ticks.
fn runs(
    s: &scenarios::Scenario,
    seeds: &[u64],
) -> Vec<(sim::world::run::Summary, Vec<TickRecord>)> {
    on_two_threads(seeds, |seed| {
        let out = run(s, seed, true).unwrap();
        (out.summary, out.ticks.unwrap())
    })
}

/// The summaries of runs of `s` over `seeds`, without their ticks.
fn summaries(s: &scenarios::Scenario, seeds: &[u64]) -> Vec<Summary> {
    on_two_threads(seeds, |seed| run(s, seed, false).unwrap().summary)
}

/// Root mean square.
fn rms(x: impl Iterator<Item = f64>) -> f64 {
    let (n, ss) = x.fold((0usize, 0.0), |(n, ss), v| (n + 1, ss + v * v));
    (ss / n.max(1) as f64).sqrt()
}

/// The first row's statistics with the band `band_m`, the run's ticks replayed through an
/// event tracker given the field's passes. (The simulation's own tracker takes the
/// controller's `offset_limit_m` for its band, which Table 1's trials set out of reach.)
fn first_row(s: &scenarios::Scenario, ticks: &[TickRecord], band_m: f64) -> RowStat {
    let f = &s.controller.field;
    let mut events = EventTracker::new(band_m).with_passes(TrueLines::new(f), f.row_length_m);
    for t in ticks {
        if let Some(mode) = t.mode {
            events.tick(
                t.t_s,
                mode,
                t.pass,
                t.true_offset_m,
                [t.true_x_m, t.true_y_m],
            );
        }
    }
    let rows = events.finish().rows;
    assert_eq!(rows.len(), 1, "one row: {rows:?}");
    rows[0]
}

/// The paper's band: ±5 cm, where its stationary steering angle begins.
const BAND_M: f64 = 0.05;

/// Half of max − min of the true offset over the second half of the row (by distance
/// along it): the zigzag's amplitude once the start is behind
/// (`RowStat::second_half_half_amplitude_m`).
fn second_half_amplitude_m(s: &scenarios::Scenario, ticks: &[TickRecord]) -> f64 {
    first_row(s, ticks, BAND_M)
        .second_half_half_amplitude_m
        .expect("no tick in the second half of the row")
}

/// Seeds of the integral's test.
const KI_SEEDS: std::ops::RangeInclusive<u64> = 1..=64;

/// Fig. 5(c)/(d): at 1.2 m/s with Kp = Kd = 0.2 and L_T = 1.0 m, "the transplanter ran off
/// its track for several meters continuously" and "K_i parameter turned out to be helpful
/// to improve long time offtrack when K_i was set to 0.2". Table 1's trial at 1.2 m/s on
/// the paper's machine, paired over 64 seeds: with Ki = 0.2 (the controller's reading of
/// the integral, see `GuidanceConfig::ki`) the longest stretch beyond ±5 cm after settling
/// is shorter, and the XTE RMS lower, than with Ki = 0 (paired t each).
///
/// Measured (2026-12-25, these 64 seeds): the longest stretch shorter by 2.49 m (sd of the
/// paired difference 3.58 m, t = 5.6); XTE RMS lower by 1.10 cm over 160 seeds (7.59 →
/// 6.48 cm, sd 1.17 cm, t = 11.9). Almost every run leaves the band for 3 m or more at
/// some point with either gain (61 and 60 of 64), so the count of runs "off the track"
/// (issue 13's sign test) no longer tells the arms apart; the stretch's length does.
#[test]
fn integral_action_helps_at_1_2_mps() {
    let seeds: Vec<u64> = KI_SEEDS.collect();
    let (off, on) = (table1_at(1.2, 0.0), table1_at(1.2, 0.2));
    let (a, b) = (runs(&off, &seeds), runs(&on, &seeds));
    let longest = |s: &scenarios::Scenario, t: &[TickRecord]| {
        first_row(s, t, BAND_M).longest_outside_after_settle_m
    };
    let d_longest: Vec<f64> = a
        .iter()
        .zip(&b)
        .map(|((_, ta), (_, tb))| longest(&off, ta) - longest(&on, tb))
        .collect();
    assert_positive(
        "longest stretch beyond ±5 cm, Ki 0 − Ki 0.2 (m)",
        &d_longest,
    );
    let xte = |s: &Summary| s.metrics.xte_gps.rms_m.unwrap();
    let d_xte: Vec<f64> = a
        .iter()
        .zip(&b)
        .map(|((a, _), (b, _))| xte(a) - xte(b))
        .collect();
    assert_positive("XTE RMS, Ki 0 − Ki 0.2 (m)", &d_xte);
}

/// The paper's machine started 30 cm off its line at 0.7 m/s with a stationary angle of
/// `deg` (on beyond ±5 cm, as the paper's controller runs it).
fn stationary_at(deg: f64) -> scenarios::Scenario {
    paper_machine(&[
        ("run.start.offset_m", Value::from(0.3)),
        ("controller.guidance.stationary_angle_deg", Value::from(deg)),
    ])
}

/// Seeds of the stationary-angle tests.
const STATIONARY_SEEDS: std::ops::RangeInclusive<u64> = 1..=16;

/// The stationary steering angle (the paper's text): "the machine moved smoothly along
/// the reference line when the stationary steering angle was set from 6° to 8°". At
/// 0.7 m/s from 30 cm off the line, the zigzag's half-amplitude over the second half of
/// the row is below 5 cm (the band) at 6, 7 and 8° (one-sided t over 16 seeds).
///
/// Ignored: on the paper's machine it holds in the mean, not at α = 0.01. Measured
/// (2026-12-25, these 16 seeds, mean ± sd): 6° 4.36 ± 1.43, 7° 4.36 ± 1.49, 8° 4.91 ±
/// 1.73 cm; under 5 cm in 11, 12 and 5 of 16 runs. The paper's filter lags its own
/// steering (it has no lever arm) and the unseen crab moves its estimate, so the relay
/// hunts around the band's edge. (With the improved controller on issue 12's paddy it
/// held: 2.1 ± 0.8, 2.0 ± 0.7, 2.6 ± 1.6 cm.) The filter's position noise, 0.015 m/√s, was
/// chosen where this finding and the next balance (CALIBRATION.md).
#[test]
#[ignore = "on the paper's machine 6–8° settle below 5 cm in the mean only (4.36, 4.36, 4.91 cm, 16 seeds), not at α = 0.01"]
fn six_to_eight_degrees_settle_within_the_band() {
    let seeds: Vec<u64> = STATIONARY_SEEDS.collect();
    for deg in [6.0, 7.0, 8.0] {
        let s = stationary_at(deg);
        let within: Vec<f64> = runs(&s, &seeds)
            .iter()
            .map(|(_, ticks)| BAND_M - second_half_amplitude_m(&s, ticks))
            .collect();
        assert_positive(
            &format!("{deg}°: 5 cm − zigzag half-amplitude (m)"),
            &within,
        );
    }
}

/// ... while larger angles "move in a zigzag direction with an amplitude greater than
/// 20 cm for long distances": the half-amplitude exceeds 20 cm at 12° and 16° (one-sided t
/// over 16 seeds).
///
/// Ignored: at 12° the zigzag is on the bound. Measured (2026-12-25, the paper's machine,
/// these 16 seeds, mean ± sd): 10° 9.99 ± 3.83, 12° 19.73 ± 2.30 (beyond 20 cm in 6 of
/// 16), 14° 25.03 ± 3.12, 16° 35.87 ± 6.03 cm (all 16 beyond). (With the improved
/// controller on issue 12's paddy, 12° gave 14.8 ± 1.7 cm.) Run with `cargo test -p sim
/// --test paper_findings -- --ignored`.
#[test]
#[ignore = "12° zigzags by 19.7 ± 2.3 cm on the paper's machine (16 seeds), on the paper's 20 cm, not beyond it"]
fn twelve_degrees_and_more_zigzag_beyond_20_cm() {
    let seeds: Vec<u64> = STATIONARY_SEEDS.collect();
    for deg in [12.0, 16.0] {
        let s = stationary_at(deg);
        let beyond: Vec<f64> = runs(&s, &seeds)
            .iter()
            .map(|(_, ticks)| second_half_amplitude_m(&s, ticks) - 0.20)
            .collect();
        assert_positive(
            &format!("{deg}°: zigzag half-amplitude − 20 cm (m)"),
            &beyond,
        );
    }
}

/// The estimate's error from the true reference point, RMS over the ticks in `mode`.
fn estimate_error_m(ticks: &[TickRecord], mode: Mode) -> f64 {
    rms(ticks
        .iter()
        .filter(|t| t.mode == Some(mode))
        .map(|t| (t.est_x_m.unwrap() - t.true_x_m).hypot(t.est_y_m.unwrap() - t.true_y_m)))
}

/// Fig. 4: "Sparse positioning data were supplemented successfully in the row-following
/// mode, while those points deviated from the GPS measured in the U-turning mode." On
/// `go-turn-back` with the paper's controller and crab, paired by seed over 16 seeds, the
/// estimate's RMS error in the U-turn exceeds its RMS error on the rows.
///
/// Measured (2026-12-25, these 16 seeds): 7.46 cm in the turn against 2.96 cm on the rows;
/// see the next test. (With the improved controller and no crab: 3.23 against 2.51 cm.)
#[test]
fn the_estimate_lags_in_the_turn_not_on_the_row() {
    let s = go_turn_back_on_the_paper_machine();
    let seeds: Vec<u64> = (1..=16).collect();
    let d: Vec<f64> = runs(&s, &seeds)
        .iter()
        .map(|(_, t)| estimate_error_m(t, Mode::UTurn) - estimate_error_m(t, Mode::RowFollowing))
        .collect();
    assert_positive("estimate error, turn − row (m)", &d);
}

/// Fig. 4 as issue 25 states its target: the estimate "lagged behind GPS measurement from
/// the start of U-turn and kept deviation in this stage", plainly: on `go-turn-back` with
/// the paper's controller and crab, paired by seed over 16 seeds, the estimate's RMS error
/// in the U-turn exceeds twice its RMS error on the rows (one-sided t on turn − 2 × row).
///
/// Measured (2026-12-25, these 16 seeds): 7.46 cm in the turn against 2.96 cm on the rows,
/// a ratio of 2.52 (1.54–3.58 over the seeds); turn − 2 × row +1.54 ± 1.55 cm (mean ± sd,
/// t = 4.0). The paper's filter has no lever arm and moves its point along the gyro's
/// heading, so in the turn, where the heading changes fastest, it falls behind the fixes.
/// (The improved controller on the machine without crab: 3.23 against 2.51 cm, 1.31×.)
#[test]
fn the_estimate_lags_twice_as_much_in_the_turn() {
    let s = go_turn_back_on_the_paper_machine();
    let seeds: Vec<u64> = (1..=16).collect();
    let ticks = runs(&s, &seeds);
    let (turn, row): (Vec<f64>, Vec<f64>) = ticks
        .iter()
        .map(|(_, t)| {
            (
                estimate_error_m(t, Mode::UTurn),
                estimate_error_m(t, Mode::RowFollowing),
            )
        })
        .unzip();
    let d: Vec<f64> = turn.iter().zip(&row).map(|(t, r)| t - 2.0 * r).collect();
    assert_positive("estimate error, turn − 2 × row (m)", &d);
}

/// Seeds of the speed test: fixed, the same for both arms of a pair.
const SPEED_SEEDS: std::ops::RangeInclusive<u64> = 1..=16;

/// Table 1 and the abstract: "The offset RMS error tended to increase as the ground speed
/// increased." Table 1's trials at L_T = 1.0 m on the paper's machine, paired by seed: the
/// XTE RMS at 0.7 m/s exceeds that at 0.3 m/s, both with the paper's gains for them
/// (Kp = Kd = 0.5, Ki = 0).
///
/// Measured (2026-12-25, seeds 1–16, `paddysim table --seeds 16`): 3.90 → 4.92 cm, a rise of
/// 1.02 cm (95 % CI ± 0.38); the rise is in every L_T row of the table (9 of 9). It comes
/// from the crab the paper's filter does not see, whose lag is in metres per fix
/// (CALIBRATION.md). Before issue 25 (the improved controller, no crab) it was −0.30 cm
/// (± 0.43, 64 seeds).
#[test]
fn the_offset_grows_with_speed() {
    let seeds: Vec<u64> = SPEED_SEEDS.collect();
    let xte = |speed_mps: f64| -> Vec<f64> {
        summaries(&table1_at(speed_mps, 0.0), &seeds)
            .iter()
            .map(|s| s.metrics.xte_gps.rms_m.unwrap())
            .collect()
    };
    let (slow, fast) = (xte(0.3), xte(0.7));
    let d: Vec<f64> = fast.iter().zip(&slow).map(|(f, s)| f - s).collect();
    assert_positive("XTE RMS, 0.7 − 0.3 m/s (m)", &d);
}
