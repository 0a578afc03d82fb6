//! The simulated receiver's `VTG` printer: course and speed over ground, for a controller
//! that asks the receiver for them (AgOpenGPS reads `VTG` beside `GGA`).
//!
//! Like the `GGA` printer ([`super::gga`]), it is written from NMEA 0183, not from the
//! controller's code, so that the controller's parser is tested against an independent
//! printer.
//!
//! # The sentence
//! `$ttVTG,ccc.cc,T,,M,k.kkk,N,s.sss,K,m*XX`: the course over ground from true north in
//! degrees (`[0, 360)`, two decimals), the magnetic course empty (the receiver has no
//! magnetic model), the speed in knots and in km/h (three decimals), and the FAA mode:
//! `D` (differential, which RTK is), `A` (autonomous) for a plain GPS fix, `N` (not
//! valid) without a solution, when the course and speeds are empty.

use super::gga::{fixed, framed, is_talker};
use controller::nmea::FixQuality;

/// Metres per second in a knot (1852 m per hour).
const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;
/// km/h in a metre per second.
const KMH_PER_MPS: f64 = 3.6;
/// The largest speed the fields print, knots and km/h alike (a receiver's field width).
const MAX_SPEED: f64 = 9_999.999;

/// What one `VTG` says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VtgEpoch {
    /// Talker id (`GP`), as the receiver's `GGA`.
    pub talker: [u8; 2],
    /// The quality of the epoch's solution, which sets the mode letter.
    pub quality: FixQuality,
    /// Course over ground, radians clockwise from true north (any turn: it is wrapped).
    pub course_rad: f64,
    /// Speed over ground, m/s.
    pub speed_mps: f64,
}

/// The sentence of `epoch`, from `$` to the checksum, without the line ending.
pub fn sentence(epoch: &VtgEpoch) -> Vec<u8> {
    let talker = if is_talker(epoch.talker) {
        epoch.talker
    } else {
        *b"GP"
    };
    let (mode, fields) = match epoch.quality {
        FixQuality::Invalid => ('N', [String::new(), String::new(), String::new()]),
        q => {
            let mode = if q == FixQuality::Gps { 'A' } else { 'D' };
            let course_deg = course_field_deg(epoch.course_rad);
            let speed = epoch.speed_mps.abs();
            (
                mode,
                [
                    fixed(course_deg, 2, 0.0, 359.99),
                    fixed(speed / MPS_PER_KNOT, 3, 0.0, MAX_SPEED),
                    fixed(speed * KMH_PER_MPS, 3, 0.0, MAX_SPEED),
                ],
            )
        }
    };
    let [course, knots, kmh] = fields;
    let unit = |field: &str, letter: &str| if field.is_empty() { "" } else { letter }.to_owned();
    let body = format!(
        "{}{}VTG,{course},{},,M,{knots},{},{kmh},{},{mode}",
        char::from(talker[0]),
        char::from(talker[1]),
        unit(&course, "T"),
        unit(&knots, "N"),
        unit(&kmh, "K"),
    );
    framed(body.as_bytes())
}

/// The course in degrees within `[0, 360)` after rounding to the printed two decimals
/// (a course of 359.996° prints as 0.00, never as 360.00); non-finite stays non-finite.
fn course_field_deg(course_rad: f64) -> f64 {
    let deg = course_rad.to_degrees().rem_euclid(360.0);
    if (deg * 100.0).round() >= 36_000.0 {
        0.0
    } else {
        deg
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::nmea::{parse, Sentence, Vtg};

    fn epoch(course_deg: f64, speed_mps: f64) -> VtgEpoch {
        VtgEpoch {
            talker: *b"GP",
            quality: FixQuality::RtkFixed,
            course_rad: course_deg.to_radians(),
            speed_mps,
        }
    }

    fn parsed(line: &[u8]) -> Vtg {
        match parse(line).unwrap() {
            Sentence::Vtg(v) => v,
            other => panic!("not VTG: {other:?}"),
        }
    }

    #[test]
    fn a_known_sentence_byte_for_byte() {
        // 1 m/s is 1.943844 knots and 3.6 km/h; the checksum worked out by hand from
        // the XOR of "GPVTG,45.00,T,,M,1.944,N,3.600,K,D".
        let line = sentence(&epoch(45.0, 1.0));
        let body = b"GPVTG,45.00,T,,M,1.944,N,3.600,K,D";
        let xor = body.iter().fold(0u8, |a, b| a ^ b);
        let expect = format!("${}*{xor:02X}", std::str::from_utf8(body).unwrap());
        assert_eq!(std::str::from_utf8(&line).unwrap(), expect);
    }

    #[test]
    fn the_controller_reads_back_course_speed_and_mode() {
        for (course_deg, v) in [(0.0, 0.3), (90.0, 0.7), (359.0, 1.2), (-90.0, 0.55)] {
            let g = parsed(&sentence(&epoch(course_deg, v)));
            let want = f64::rem_euclid(course_deg, 360.0);
            assert!((g.course_true_deg.unwrap() - want).abs() <= 0.005);
            assert!((g.speed_mps().unwrap() - v).abs() < 1e-3 / 3.6 + 1e-12);
            assert!((g.speed_knots.unwrap() * MPS_PER_KNOT - v).abs() < 0.0006);
            assert_eq!(g.mode, Some('D'));
            assert_eq!(g.course_magnetic_deg, None);
        }
    }

    #[test]
    fn a_course_that_rounds_to_360_prints_as_0() {
        let line = sentence(&epoch(359.996, 0.5));
        assert!(
            line.starts_with(b"$GPVTG,0.00,T,"),
            "{}",
            String::from_utf8_lossy(&line)
        );
        assert_eq!(parsed(&line).course_true_deg, Some(0.0));
    }

    #[test]
    fn no_solution_sends_empty_fields_and_mode_n() {
        let e = VtgEpoch {
            quality: FixQuality::Invalid,
            ..epoch(10.0, 0.5)
        };
        let line = sentence(&e);
        assert!(line.starts_with(b"$GPVTG,,,,M,,,,,N*"));
        let g = parsed(&line);
        assert_eq!(
            (g.course_true_deg, g.speed_mps(), g.mode),
            (None, None, Some('N'))
        );
    }

    #[test]
    fn a_plain_gps_fix_is_autonomous_and_a_non_finite_value_is_an_empty_field() {
        let e = VtgEpoch {
            quality: FixQuality::Gps,
            speed_mps: f64::NAN,
            ..epoch(10.0, 0.5)
        };
        let g = parsed(&sentence(&e));
        assert_eq!(g.mode, Some('A'));
        assert_eq!(g.speed_mps(), None);
        assert!(g.course_true_deg.is_some());
    }
}
