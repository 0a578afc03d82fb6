//! The simulated receiver prints its `GGA` with its own code (`sim::world::sensors::gga`),
//! not with the controller's `controller::nmea::format_gga`; these tests hold the two to
//! the same bytes, so that a bug in either shows as a disagreement:
//! - known sentences written out in full (field order, widths, hemispheres, checksum);
//! - the rounding and carry edges (59.99995 minutes, the day's last second, a leap second,
//!   negative latitude and longitude, the empty fields of a sentence without a fix);
//! - many seeded random epochs, in and beyond the ranges a receiver prints;
//! - the controller reads the receiver's sentences back to the values printed;
//! - no code of sim calls the controller's formatter.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use controller::nmea::{self, FixQuality, Gga, GgaFormat, Sentence, UtcTime};
use rand::Rng;
use sim::world::rng;
use sim::world::sensors::gga::{
    self, ClockTime, GgaDecimals, GgaEpoch, Solution, MAX_DECIMALS_MINUTES, MAX_DECIMALS_SECONDS,
};

/// An RTK fix at 35°33.1234567' S 139°45' W, the resolution of most cases.
fn epoch() -> GgaEpoch {
    GgaEpoch {
        talker: *b"GN",
        time: ClockTime {
            hour: 23,
            minute: 59,
            second: 59.5,
        },
        quality: FixQuality::RtkFloat,
        satellites: 12,
        solution: Some(Solution {
            lat_deg: -(35.0 + 33.123_456_7 / 60.0),
            lon_deg: -(139.0 + 45.0 / 60.0),
            hdop: 0.8,
            altitude_m: -12.345,
            geoid_separation_m: 0.0,
            age_of_corrections_s: 2.5,
            station_id: Some(42),
        }),
    }
}

const RTK: GgaDecimals = GgaDecimals {
    minutes: 7,
    seconds: 2,
};

/// The same epoch as the controller's formatter takes it.
fn as_controller(e: &GgaEpoch) -> Gga {
    let s = e.solution.as_ref();
    Gga {
        talker: e.talker,
        time_utc: Some(UtcTime {
            hour: e.time.hour,
            minute: e.time.minute,
            second: e.time.second,
        }),
        lat_deg: s.map(|s| s.lat_deg),
        lon_deg: s.map(|s| s.lon_deg),
        quality: e.quality,
        satellites: Some(e.satellites),
        hdop: s.map(|s| s.hdop),
        altitude_m: s.map(|s| s.altitude_m),
        geoid_separation_m: s.map(|s| s.geoid_separation_m),
        age_of_corrections_s: s.map(|s| s.age_of_corrections_s),
        station_id: s.and_then(|s| s.station_id),
    }
}

/// The receiver's sentence of `e`, after checking that the controller's formatter prints
/// the same bytes (its line ending aside).
fn agreed(e: &GgaEpoch, d: GgaDecimals) -> String {
    let ours = String::from_utf8(gga::sentence(e, d)).expect("ASCII");
    let fmt = GgaFormat {
        decimals_minutes: d.minutes,
        decimals_seconds: d.seconds,
    };
    let theirs = nmea::format_gga(&as_controller(e), &fmt);
    assert_eq!(
        format!("{ours}\r\n"),
        theirs,
        "the two printers disagree on {e:?} at {d:?}"
    );
    ours
}

/// One known case: the receiver prints `expect`, and so does the controller.
fn check(e: &GgaEpoch, d: GgaDecimals, expect: &str) {
    assert_eq!(agreed(e, d), expect, "{e:?} at {d:?}");
}

fn with_time(hour: u8, minute: u8, second: f64) -> GgaEpoch {
    GgaEpoch {
        time: ClockTime {
            hour,
            minute,
            second,
        },
        ..epoch()
    }
}

fn with_position(lat_deg: f64, lon_deg: f64) -> GgaEpoch {
    let mut e = epoch();
    e.solution = e.solution.map(|s| Solution {
        lat_deg,
        lon_deg,
        ..s
    });
    e
}

/// The time field of the receiver's sentence.
fn time_of(e: &GgaEpoch, seconds: usize) -> String {
    let line = agreed(
        e,
        GgaDecimals {
            minutes: 7,
            seconds,
        },
    );
    line.split(',').nth(1).unwrap().to_string()
}

/// Latitude and longitude fields (with hemispheres) of the receiver's sentence.
fn position_of(e: &GgaEpoch, minutes: usize) -> String {
    let line = agreed(
        e,
        GgaDecimals {
            minutes,
            seconds: 2,
        },
    );
    line.split(',')
        .skip(2)
        .take(4)
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn known_sentences_in_full() {
    let classic = GgaEpoch {
        talker: *b"GP",
        time: ClockTime {
            hour: 12,
            minute: 35,
            second: 19.0,
        },
        quality: FixQuality::Gps,
        satellites: 8,
        solution: Some(Solution {
            lat_deg: 48.0 + 7.038 / 60.0,
            lon_deg: 11.0 + 31.0 / 60.0,
            hdop: 0.9,
            altitude_m: 545.4,
            geoid_separation_m: 46.9,
            age_of_corrections_s: f64::NAN,
            station_id: None,
        }),
    };
    let (classic_d, rtk) = (
        GgaDecimals {
            minutes: 3,
            seconds: 0,
        },
        RTK,
    );
    let no_fix = GgaEpoch {
        talker: *b"GP",
        time: ClockTime::of_day(3.0 * 3600.0 + 900.0),
        quality: FixQuality::Invalid,
        satellites: 0,
        solution: None,
    };
    let carry = GgaEpoch {
        talker: *b"GP",
        time: ClockTime::of_day(86_399.999),
        quality: FixQuality::RtkFixed,
        satellites: 10,
        solution: Some(Solution {
            lat_deg: 48.0 + 59.999_99 / 60.0,
            lon_deg: -(11.0 + 59.999_9 / 60.0),
            hdop: 1.0,
            altitude_m: 3.0,
            geoid_separation_m: 0.0,
            age_of_corrections_s: 1.0,
            station_id: None,
        }),
    };
    #[rustfmt::skip]
    let cases = [
        (&classic, classic_d, "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.90,545.400,M,46.900,M,,*77"),
        (&no_fix, rtk, "$GPGGA,031500.00,,,,,0,00,,,,,,,*4F"),
        (&epoch(), rtk, "$GNGGA,235959.50,3533.1234567,S,13945.0000000,W,5,12,0.80,-12.345,M,0.000,M,2.5,0042*49"),
        (&carry, GgaDecimals { minutes: 3, seconds: 2 }, "$GPGGA,000000.00,4900.000,N,01200.000,W,4,10,1.00,3.000,M,0.000,M,1.0,*59"),
    ];
    for (e, d, expect) in cases {
        check(e, d, expect);
    }
}

#[test]
fn time_rounds_and_carries_into_minute_hour_and_day() {
    #[rustfmt::skip]
    let cases = [
        ((23, 59, 59.999), 2, "000000.00"),  // the day's last moment: into the next day
        ((12, 34, 59.996), 2, "123500.00"),  // into the minute
        ((12, 59, 59.999), 2, "130000.00"),  // into the hour
        ((12, 34, 56.784), 2, "123456.78"),  // no carry
        ((12, 34, 56.785), 2, "123456.79"),  // halves away from zero (the product is ≥ .5)
        ((23, 59, 59.4), 0, "235959"),       // no decimals
        ((23, 59, 59.5), 0, "000000"),       // no decimals, into the next day
        ((0, 0, 59.999_999_5), 6, "000100.000000"), // the finest resolution
        ((23, 59, 60.5), 2, "235960.50"),    // a leap second stays in its minute
        ((23, 59, 60.999), 2, "235960.99"),  // and never prints 61
        ((99, 99, f64::NAN), 2, "235900.00"), // out-of-range fields kept printable
        ((5, 6, f64::INFINITY), 1, "050600.0"),
        ((5, 6, -0.0), 1, "050600.0"),
    ];
    for ((h, m, s), decimals, expect) in cases {
        assert_eq!(
            time_of(&with_time(h, m, s), decimals),
            expect,
            "{h}:{m}:{s}"
        );
    }
    // The receiver's clock over the day's last second and midnight.
    #[rustfmt::skip]
    let clock = [
        (86_399.0, "235959.00"),
        (86_399.994, "235959.99"),
        (86_399.995, "235959.99"), // the double below 59.995 s: rounds down
        (86_399.996, "000000.00"),
        (86_400.0, "000000.00"),
        (86_400.0 + 3661.25, "010101.25"),
        (-0.5, "235959.50"),
    ];
    for (seconds, expect) in clock {
        let e = GgaEpoch {
            time: ClockTime::of_day(seconds),
            ..epoch()
        };
        assert_eq!(time_of(&e, 2), expect, "{seconds} s");
    }
}

#[test]
fn angles_round_carry_and_take_their_hemisphere() {
    let minutes = |deg: u32, min: f64| f64::from(deg) + min / 60.0;
    #[rustfmt::skip]
    let cases = [
        // 59.99995 minutes: half a unit of the 4th decimal, into the degree.
        ((minutes(35, 59.999_95), minutes(139, 59.999_95)), 4, "3600.0000,N,14000.0000,E"),
        ((minutes(35, 59.999_94), minutes(139, 59.999_94)), 4, "3559.9999,N,13959.9999,E"),
        ((-minutes(35, 59.999_99), -minutes(0, 59.999_99)), 3, "3600.000,S,00100.000,W"),
        ((minutes(89, 59.6), minutes(179, 59.7)), 0, "9000,N,18000,E"),
        ((minutes(0, 0.000_000_04), minutes(0, 0.000_000_06)), 7, "0000.0000000,N,00000.0000001,E"),
        ((-0.0, -1e-12), 7, "0000.0000000,N,00000.0000000,W"), // a negative zero is north
        ((123.0, -200.0), 2, "9000.00,N,18000.00,W"),         // clamped to the poles and ±180
        ((f64::NAN, f64::INFINITY), 7, ",,,"),                // not finite: empty with its letter
        ((minutes(12, 34.567_890_123_4), 0.0), 10, "1234.5678901234,N,00000.0000000000,E"),
    ];
    for ((lat, lon), decimals, expect) in cases {
        assert_eq!(
            position_of(&with_position(lat, lon), decimals),
            expect,
            "{lat} {lon}"
        );
    }
}

#[test]
fn odd_values_are_kept_within_the_fields() {
    let odd = GgaEpoch {
        talker: *b"PU",
        quality: FixQuality::Simulation,
        satellites: 255,
        solution: Some(Solution {
            lat_deg: 1.0,
            lon_deg: 1.0,
            hdop: 1e300,
            altitude_m: -1e300,
            geoid_separation_m: f64::NAN,
            age_of_corrections_s: -5.0,
            station_id: Some(u16::MAX),
        }),
        ..epoch()
    };
    // Decimals beyond the receiver's are its finest.
    let d = GgaDecimals {
        minutes: 1000,
        seconds: 1000,
    };
    let line = agreed(&odd, d);
    assert!(
        line.starts_with("$GPGGA,235959.500000,0100.0000000000,N,"),
        "{line}"
    );
    assert!(
        line.contains(",8,255,99.99,-99999.999,M,,,0.0,65535*"),
        "{line}"
    );
    for hdop in [-0.0, 0.0, -1.0, 99.994, 99.996] {
        let mut e = epoch();
        e.solution = e.solution.map(|s| Solution { hdop, ..s });
        agreed(&e, RTK);
    }
    for talker in [*b"GP", *b"GN", *b"BD", *b"Gp", *b"P1", *b"1A"] {
        agreed(&GgaEpoch { talker, ..epoch() }, RTK);
    }
    assert_eq!(MAX_DECIMALS_MINUTES, GgaFormat::MAX_DECIMALS_MINUTES);
    assert_eq!(MAX_DECIMALS_SECONDS, GgaFormat::MAX_DECIMALS_SECONDS);
}

/// A random epoch: a tenth without a solution; positions, times and numbers mostly where a
/// receiver is, a share at the rounding edges of the chosen decimals and a few beyond the
/// fields' ranges.
fn random_epoch(r: &mut rng::Stream) -> (GgaEpoch, GgaDecimals) {
    let d = GgaDecimals {
        minutes: r.random_range(0..=MAX_DECIMALS_MINUTES + 1),
        seconds: r.random_range(0..=MAX_DECIMALS_SECONDS + 1),
    };
    let half_unit = |decimals: usize| 0.5 * 10f64.powi(-(decimals.min(10) as i32));
    let angle = |r: &mut rng::Stream, max: f64| -> f64 {
        let sign = if r.random_bool(0.5) { -1.0 } else { 1.0 };
        match r.random_range(0..10) {
            // Just below, at and just above a carry into the next degree.
            0..=2 => {
                let deg = f64::from(r.random_range(0..max as u32));
                let tiny = f64::from(r.random_range(-2i32..=2)) * 1e-12;
                sign * (deg + (60.0 - half_unit(d.minutes) + tiny) / 60.0)
            }
            3 => sign * r.random_range(max..max * 1.5),
            _ => sign * r.random_range(0.0..max),
        }
    };
    let lat_deg = angle(r, 90.0);
    let lon_deg = angle(r, 180.0);
    let time = match r.random_range(0..10) {
        0..=2 => ClockTime {
            hour: r.random_range(0..24),
            minute: r.random_range(0..60),
            second: 60.0 - half_unit(d.seconds) + f64::from(r.random_range(-2i32..=2)) * 1e-12,
        },
        3 => ClockTime {
            hour: r.random_range(0..30),
            minute: r.random_range(0..70),
            second: r.random_range(-1.0..62.0),
        },
        _ => ClockTime::of_day(r.random_range(0.0..86_400.0)),
    };
    let quality = FixQuality::ALL[r.random_range(0..FixQuality::ALL.len())];
    let solution = (r.random_range(0..10) > 0).then(|| Solution {
        lat_deg,
        lon_deg,
        hdop: r.random_range(-1.0..120.0),
        altitude_m: r.random_range(-2e5..2e5) * if r.random_bool(0.9) { 1e-2 } else { 1.0 },
        geoid_separation_m: r.random_range(-2e3..2e3) * if r.random_bool(0.9) { 0.1 } else { 1.0 },
        age_of_corrections_s: r.random_range(-10.0..12_000.0),
        station_id: r.random_bool(0.7).then(|| r.random()),
    });
    let talker = [r.random_range(b'A'..=b'Z'), r.random_range(b'A'..=b'Z')];
    let e = GgaEpoch {
        talker,
        time,
        quality,
        satellites: r.random(),
        solution,
    };
    (e, d)
}

#[test]
fn the_printers_agree_on_seeded_random_epochs() {
    let mut r = rng::stream(27, "test.gga_oracle");
    for _ in 0..50_000 {
        let (e, d) = random_epoch(&mut r);
        agreed(&e, d);
    }
}

/// What the controller reads back from the receiver's sentence is what was printed, to
/// half a unit of each field's last digit.
#[test]
fn the_controller_reads_the_receivers_sentences_back() {
    let mut r = rng::stream(28, "test.gga_oracle.parse");
    for _ in 0..20_000 {
        let decimals = GgaDecimals {
            minutes: r.random_range(0..=MAX_DECIMALS_MINUTES),
            seconds: r.random_range(0..=MAX_DECIMALS_SECONDS),
        };
        let seconds_of_day = r.random_range(0.0..86_400.0);
        let solution = r.random_bool(0.9).then(|| Solution {
            lat_deg: r.random_range(-90.0..90.0),
            lon_deg: r.random_range(-180.0..180.0),
            hdop: r.random_range(0.0..99.99),
            altitude_m: r.random_range(-500.0..5000.0),
            geoid_separation_m: r.random_range(-100.0..100.0),
            age_of_corrections_s: r.random_range(0.0..100.0),
            station_id: r.random_bool(0.5).then(|| r.random_range(0..1024)),
        });
        let e = GgaEpoch {
            talker: *b"GP",
            time: ClockTime::of_day(seconds_of_day),
            quality: if solution.is_some() {
                FixQuality::RtkFixed
            } else {
                FixQuality::Invalid
            },
            satellites: if solution.is_some() { 14 } else { 0 },
            solution,
        };
        let line = gga::sentence(&e, decimals);
        let Ok(Sentence::Gga(g)) = nmea::parse(&line) else {
            panic!("{}", String::from_utf8_lossy(&line));
        };
        let text = String::from_utf8_lossy(&line);
        let (q_min, q_s) = (
            0.5 * 10f64.powi(-(decimals.minutes as i32)) / 60.0,
            0.5 * 10f64.powi(-(decimals.seconds as i32)),
        );
        let back_s = g.time_utc.expect("a time").seconds_of_day();
        let dt_s = (back_s - seconds_of_day).rem_euclid(86_400.0);
        assert!(dt_s.min(86_400.0 - dt_s) <= q_s + 1e-9, "{text}: {dt_s}");
        assert_eq!((g.quality, g.satellites), (e.quality, Some(e.satellites)));
        let near = |a: Option<f64>, b: f64, tol: f64| a.is_some_and(|a| (a - b).abs() <= tol);
        match solution {
            Some(s) => {
                assert!(near(g.lat_deg, s.lat_deg, q_min + 1e-12), "{text}");
                assert!(near(g.lon_deg, s.lon_deg, q_min + 1e-12), "{text}");
                assert!(near(g.hdop, s.hdop, 0.005 + 1e-12), "{text}");
                assert!(near(g.altitude_m, s.altitude_m, 5e-4 + 1e-9), "{text}");
                assert!(near(
                    g.geoid_separation_m,
                    s.geoid_separation_m,
                    5e-4 + 1e-9
                ));
                assert!(near(
                    g.age_of_corrections_s,
                    s.age_of_corrections_s,
                    0.05 + 1e-9
                ));
                assert_eq!(g.station_id, s.station_id, "{text}");
            }
            None => {
                assert!(g.lat_deg.is_none() && g.lon_deg.is_none() && g.hdop.is_none());
                assert!(g.altitude_m.is_none() && g.age_of_corrections_s.is_none());
                assert!(g.station_id.is_none() && g.geoid_separation_m.is_none());
            }
        }
    }
}

/// The oracle is worth something only while it stays apart: no code of sim (but this
/// test) calls the controller's formatter.
#[test]
fn sim_never_calls_the_controllers_formatter() {
    fn walk(dir: &std::path::Path, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                if text.contains("format_gga(") {
                    out.push(path.display().to_string());
                }
            }
        }
    }
    let mut found = Vec::new();
    walk(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut found,
    );
    assert!(
        found.is_empty(),
        "the controller's formatter is called in {found:?}"
    );
}
