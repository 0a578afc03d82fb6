//! Tests of `controller::nmea`: real-world sentences, malformed input, and properties.
//!
//! Everything lives in `mod nmea` so that `cargo test -p controller nmea` selects it.

mod nmea {
    use controller::nmea::{
        checksum, format_gga, parse, FixQuality, Gga, GgaFormat, NmeaError, Rmc, Sentence, UtcTime,
        Vtg, MAX_SENTENCE_LEN,
    };
    use proptest::prelude::*;

    // -----------------------------------------------------------------------------------------
    // Helpers

    /// Published example sentences, with their published checksums.
    const SPARKFUN_GGA: &str =
        "$GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,*76";
    const CLASSIC_GGA: &str = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47";
    const CLASSIC_VTG: &str = "$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48";
    const CLASSIC_RMC: &str =
        "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A";
    /// RTK fixed, 8 decimals of minutes, age and station id; checksum computed by hand
    /// (Python `functools.reduce(xor)`), 89 characters: longer than NMEA's 82.
    const RTK_FIXED_GGA: &str = "$GNGGA,021532.00,3540.12345678,N,13945.87654321,E,4,24,0.55,\
                                 42.123,M,39.456,M,1.0,0123*5A";
    /// RTK float, 7 decimals, southern/western hemispheres; checksum computed by hand.
    const RTK_FLOAT_GGA: &str = "$GNGGA,021533.00,3540.1234568,S,13945.8765432,W,5,18,0.70,\
                                 42.130,M,39.456,M,2.0,0123*5A";

    /// Wrap `body` into a sentence with a correct checksum (`checksum` itself is checked
    /// against the published examples in `checksum_matches_published_examples`).
    fn sentence(body: &str) -> String {
        format!("${body}*{:02X}", checksum(body.as_bytes()))
    }

    fn body_of(s: &str) -> &str {
        let start = 1;
        let end = s.find('*').expect("sentence has a '*'");
        &s[start..end]
    }

    fn gga(line: &str) -> Gga {
        match parse(line.as_bytes()) {
            Ok(Sentence::Gga(g)) => g,
            other => panic!("{line}: expected GGA, got {other:?}"),
        }
    }

    fn vtg(line: &str) -> Vtg {
        match parse(line.as_bytes()) {
            Ok(Sentence::Vtg(v)) => v,
            other => panic!("{line}: expected VTG, got {other:?}"),
        }
    }

    fn rmc(line: &str) -> Rmc {
        match parse(line.as_bytes()) {
            Ok(Sentence::Rmc(r)) => r,
            other => panic!("{line}: expected RMC, got {other:?}"),
        }
    }

    fn assert_close(actual: Option<f64>, expected: f64, tol: f64) {
        let a = actual.unwrap_or_else(|| panic!("expected Some({expected}), got None"));
        assert!(
            (a - expected).abs() <= tol,
            "got {a}, expected {expected} ± {tol}"
        );
    }

    fn bad_field(line: &str) -> (&'static str, &'static str, String) {
        match parse(line.as_bytes()) {
            Err(NmeaError::BadField {
                sentence,
                field,
                value,
            }) => (sentence, field, value),
            other => panic!("{line}: expected BadField, got {other:?}"),
        }
    }

    /// A GGA body with the latitude/longitude/time/quality fields replaced.
    fn gga_body(time: &str, lat: &str, ns: &str, lon: &str, ew: &str, q: &str) -> String {
        format!("GPGGA,{time},{lat},{ns},{lon},{ew},{q},08,0.9,545.4,M,46.9,M,,")
    }

    const EPS: f64 = 1e-9;

    // -----------------------------------------------------------------------------------------
    // Checksums

    #[test]
    fn checksum_matches_published_examples() {
        assert_eq!(checksum(body_of(SPARKFUN_GGA).as_bytes()), 0x76);
        assert_eq!(checksum(body_of(CLASSIC_GGA).as_bytes()), 0x47);
        assert_eq!(checksum(body_of(CLASSIC_VTG).as_bytes()), 0x48);
        assert_eq!(checksum(body_of(CLASSIC_RMC).as_bytes()), 0x6A);
        assert_eq!(checksum(body_of(RTK_FIXED_GGA).as_bytes()), 0x5A);
        assert_eq!(checksum(body_of(RTK_FLOAT_GGA).as_bytes()), 0x5A);
        assert_eq!(checksum(b""), 0);
        assert_eq!(checksum(b"A"), 0x41);
        assert_eq!(checksum(b"AA"), 0);
    }

    // -----------------------------------------------------------------------------------------
    // Real-world sentences

    #[test]
    fn nmea_parses_sparkfun_gga() {
        let g = gga(SPARKFUN_GGA);
        assert_eq!(&g.talker, b"GP");
        let t = g.time_utc.unwrap();
        assert_eq!((t.hour, t.minute), (9, 27));
        assert!((t.second - 50.0).abs() < EPS);
        assert!((t.seconds_of_day() - (9.0 * 3600.0 + 27.0 * 60.0 + 50.0)).abs() < EPS);
        assert_close(g.lat_deg, 53.0 + 21.6802 / 60.0, EPS);
        assert_close(g.lon_deg, -(6.0 + 30.3372 / 60.0), EPS);
        assert_eq!(g.quality, FixQuality::Gps);
        assert_eq!(g.satellites, Some(8));
        assert_close(g.hdop, 1.03, EPS);
        assert_close(g.altitude_m, 61.7, EPS);
        assert_close(g.geoid_separation_m, 55.2, EPS);
        assert_eq!(g.age_of_corrections_s, None);
        assert_eq!(g.station_id, None);
    }

    #[test]
    fn nmea_parses_classic_gga() {
        let g = gga(CLASSIC_GGA);
        assert_eq!(&g.talker, b"GP");
        assert_eq!(
            g.time_utc,
            Some(UtcTime {
                hour: 12,
                minute: 35,
                second: 19.0
            })
        );
        assert_close(g.lat_deg, 48.0 + 7.038 / 60.0, EPS);
        assert_close(g.lon_deg, 11.0 + 31.0 / 60.0, EPS);
        assert_eq!(g.quality, FixQuality::Gps);
        assert_eq!(g.satellites, Some(8));
        assert_close(g.hdop, 0.9, EPS);
        assert_close(g.altitude_m, 545.4, EPS);
        assert_close(g.geoid_separation_m, 46.9, EPS);
        assert_eq!(g.age_of_corrections_s, None);
        assert_eq!(g.station_id, None);
    }

    #[test]
    fn nmea_parses_rtk_fixed_gngga_with_8_decimals() {
        assert!(RTK_FIXED_GGA.len() > 82);
        let g = gga(RTK_FIXED_GGA);
        assert_eq!(&g.talker, b"GN");
        let t = g.time_utc.unwrap();
        assert_eq!((t.hour, t.minute), (2, 15));
        assert!((t.second - 32.0).abs() < EPS);
        assert_close(g.lat_deg, 35.0 + 40.123_456_78 / 60.0, 1e-12);
        assert_close(g.lon_deg, 139.0 + 45.876_543_21 / 60.0, 1e-12);
        assert_eq!(g.quality, FixQuality::RtkFixed);
        assert_eq!(g.satellites, Some(24));
        assert_close(g.hdop, 0.55, EPS);
        assert_close(g.altitude_m, 42.123, EPS);
        assert_close(g.geoid_separation_m, 39.456, EPS);
        assert_close(g.age_of_corrections_s, 1.0, EPS);
        assert_eq!(g.station_id, Some(123));
    }

    #[test]
    fn nmea_parses_rtk_float_southwest() {
        let g = gga(RTK_FLOAT_GGA);
        assert_eq!(g.quality, FixQuality::RtkFloat);
        assert_close(g.lat_deg, -(35.0 + 40.123_456_8 / 60.0), 1e-12);
        assert_close(g.lon_deg, -(139.0 + 45.876_543_2 / 60.0), 1e-12);
        assert_eq!(g.satellites, Some(18));
        assert_close(g.age_of_corrections_s, 2.0, EPS);
        assert_eq!(g.station_id, Some(123));
    }

    #[test]
    fn nmea_parses_classic_vtg() {
        let v = vtg(CLASSIC_VTG);
        assert_close(v.course_true_deg, 54.7, EPS);
        assert_close(v.course_magnetic_deg, 34.4, EPS);
        assert_close(v.speed_knots, 5.5, EPS);
        assert_close(v.speed_kmh, 10.2, EPS);
        assert_eq!(v.mode, None);
        // Prefers km/h.
        assert_close(v.speed_mps(), 10.2 / 3.6, EPS);
    }

    #[test]
    fn nmea_vtg_speed_falls_back_to_knots_and_reads_mode() {
        let v = vtg(&sentence("GNVTG,,T,,M,2.0,N,,K,D"));
        assert_eq!(v.course_true_deg, None);
        assert_eq!(v.course_magnetic_deg, None);
        assert_close(v.speed_knots, 2.0, EPS);
        assert_eq!(v.speed_kmh, None);
        assert_eq!(v.mode, Some('D'));
        assert_close(v.speed_mps(), 2.0 * 1852.0 / 3600.0, EPS);
        let v = vtg(&sentence("GPVTG,,T,,M,,N,,K,N"));
        assert_eq!(v.speed_mps(), None);
        assert_eq!(v.mode, Some('N'));
    }

    #[test]
    fn nmea_parses_classic_rmc() {
        let r = rmc(CLASSIC_RMC);
        assert_eq!(
            r.time_utc,
            Some(UtcTime {
                hour: 12,
                minute: 35,
                second: 19.0
            })
        );
        assert!(r.valid);
        assert_close(r.lat_deg, 48.0 + 7.038 / 60.0, EPS);
        assert_close(r.lon_deg, 11.0 + 31.0 / 60.0, EPS);
        assert_close(r.speed_knots, 22.4, EPS);
        assert_close(r.course_true_deg, 84.4, EPS);
        assert_eq!(r.date, Some((23, 3, 94)));
        assert_eq!(r.mode, None);
        assert_close(r.speed_mps(), 22.4 * 1852.0 / 3600.0, EPS);
    }

    #[test]
    fn nmea_parses_void_rmc_with_mode() {
        let r = rmc(&sentence("GNRMC,001122.50,V,,,,,,,010125,,,N"));
        assert!(!r.valid);
        assert_eq!(r.lat_deg, None);
        assert_eq!(r.lon_deg, None);
        assert_eq!(r.speed_knots, None);
        assert_eq!(r.speed_mps(), None);
        assert_eq!(r.date, Some((1, 1, 25)));
        assert_eq!(r.mode, Some('N'));
        let t = r.time_utc.unwrap();
        assert!((t.seconds_of_day() - (11.0 * 60.0 + 22.5)).abs() < EPS);
    }

    #[test]
    fn nmea_rmc_bad_fields() {
        let (s, f, v) = bad_field(&sentence(
            "GPRMC,123519,X,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W",
        ));
        assert_eq!((s, f, v.as_str()), ("RMC", "status", "X"));
        let (_, f, v) = bad_field(&sentence(
            "GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,321394,003.1,W",
        ));
        assert_eq!((f, v.as_str()), ("date", "321394"));
        let (_, f, _) = bad_field(&sentence(
            "GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,Q",
        ));
        assert_eq!(f, "magnetic variation direction");
    }

    #[test]
    fn nmea_accepts_any_talker() {
        for talker in ["GP", "GN", "GL", "GA", "GB", "BD", "QZ"] {
            let line = sentence(&format!(
                "{talker}GGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"
            ));
            assert_eq!(
                gga(&line).talker,
                <[u8; 2]>::try_from(talker.as_bytes()).unwrap()
            );
        }
    }

    #[test]
    fn nmea_accepts_line_endings() {
        let plain = parse(CLASSIC_GGA.as_bytes()).unwrap();
        for ending in ["\r\n", "\n", "\r"] {
            let line = format!("{CLASSIC_GGA}{ending}");
            assert_eq!(parse(line.as_bytes()).unwrap(), plain, "{ending:?}");
        }
        let doubled = format!("{CLASSIC_GGA}\r\n\r\n");
        assert!(parse(doubled.as_bytes()).is_err());
    }

    #[test]
    fn nmea_accepts_lowercase_checksum_hex() {
        let lower = CLASSIC_RMC.replace("*6A", "*6a");
        assert_eq!(
            parse(lower.as_bytes()).unwrap(),
            parse(CLASSIC_RMC.as_bytes()).unwrap()
        );
    }

    #[test]
    fn nmea_no_fix_gga_has_empty_fields() {
        let g = gga(&sentence("GPGGA,,,,,,0,,,,,,,,"));
        assert_eq!(
            g,
            Gga {
                talker: *b"GP",
                time_utc: None,
                lat_deg: None,
                lon_deg: None,
                quality: FixQuality::Invalid,
                satellites: None,
                hdop: None,
                altitude_m: None,
                geoid_separation_m: None,
                age_of_corrections_s: None,
                station_id: None,
            }
        );
        // u-blox style "no fix yet".
        let g = gga(&sentence("GPGGA,002153.000,,,,,0,00,99.99,,,,,,"));
        assert_eq!(g.quality, FixQuality::Invalid);
        assert_eq!(g.lat_deg, None);
        assert_eq!(g.satellites, Some(0));
        assert_close(g.hdop, 99.99, EPS);
    }

    #[test]
    fn nmea_no_decimal_minutes_and_extreme_angles() {
        let g = gga(&sentence(&gga_body(
            "123519", "4807", "N", "01131", "E", "1",
        )));
        assert_close(g.lat_deg, 48.0 + 7.0 / 60.0, EPS);
        assert_close(g.lon_deg, 11.0 + 31.0 / 60.0, EPS);
        let g = gga(&sentence(&gga_body(
            "123519", "9000.000", "S", "18000.0", "W", "1",
        )));
        assert_close(g.lat_deg, -90.0, 0.0);
        assert_close(g.lon_deg, -180.0, 0.0);
        let g = gga(&sentence(&gga_body(
            "123519",
            "4859.9999",
            "N",
            "01159.9999",
            "E",
            "1",
        )));
        assert_close(g.lat_deg, 48.0 + 59.9999 / 60.0, EPS);
    }

    #[test]
    fn nmea_fix_quality_digits() {
        for (d, q) in FixQuality::ALL.iter().enumerate() {
            let d = u8::try_from(d).unwrap();
            assert_eq!(q.as_digit(), d);
            assert_eq!(FixQuality::from_digit(d), Some(*q));
            let line = sentence(&gga_body(
                "123519",
                "4807.038",
                "N",
                "01131.000",
                "E",
                &d.to_string(),
            ));
            assert_eq!(gga(&line).quality, *q);
        }
        assert_eq!(FixQuality::from_digit(9), None);
        assert_eq!(FixQuality::from_digit(255), None);
    }

    // -----------------------------------------------------------------------------------------
    // Malformed input

    #[test]
    fn nmea_rejects_bad_checksum() {
        let wrong = CLASSIC_GGA.replace("*47", "*46");
        assert_eq!(
            parse(wrong.as_bytes()),
            Err(NmeaError::BadChecksum {
                expected: 0x46,
                computed: 0x47
            })
        );
        // One body digit changed (545.4 → 545.5 flips the low bit).
        let corrupted = CLASSIC_GGA.replace("545.4", "545.5");
        assert_eq!(
            parse(corrupted.as_bytes()),
            Err(NmeaError::BadChecksum {
                expected: 0x47,
                computed: 0x46
            })
        );
    }

    #[test]
    fn nmea_rejects_missing_or_malformed_checksum() {
        let no_star = &CLASSIC_GGA[..CLASSIC_GGA.len() - 3];
        assert_eq!(parse(no_star.as_bytes()), Err(NmeaError::MissingChecksum));
        let no_star_crlf = format!("{no_star}\r\n");
        assert_eq!(
            parse(no_star_crlf.as_bytes()),
            Err(NmeaError::MissingChecksum)
        );
        for tail in ["", "4", "4G", "477", " 47", "47 ", "*47"] {
            let line = format!("{no_star}*{tail}");
            assert_eq!(
                parse(line.as_bytes()),
                Err(NmeaError::MalformedChecksum {
                    text: tail.to_owned()
                }),
                "{line}"
            );
        }
    }

    #[test]
    fn nmea_rejects_empty_and_missing_dollar() {
        assert_eq!(parse(b""), Err(NmeaError::Empty));
        assert_eq!(parse(b"\r\n"), Err(NmeaError::Empty));
        assert_eq!(parse(b"\n"), Err(NmeaError::Empty));
        assert_eq!(
            parse(&CLASSIC_GGA.as_bytes()[1..]),
            Err(NmeaError::MissingDollar)
        );
        let bang = CLASSIC_GGA.replacen('$', "!", 1);
        assert_eq!(parse(bang.as_bytes()), Err(NmeaError::MissingDollar));
    }

    #[test]
    fn nmea_every_prefix_is_err_and_never_panics() {
        for full in [
            SPARKFUN_GGA,
            CLASSIC_GGA,
            CLASSIC_VTG,
            CLASSIC_RMC,
            RTK_FIXED_GGA,
            RTK_FLOAT_GGA,
        ] {
            let bytes = full.as_bytes();
            for n in 0..bytes.len() {
                assert!(parse(&bytes[..n]).is_err(), "prefix {:?}", &full[..n]);
            }
            assert!(parse(bytes).is_ok(), "{full}");
            // Every suffix and every single-byte deletion: no panic (result irrelevant).
            let crlf = format!("{full}\r\n");
            let bytes = crlf.as_bytes();
            for n in 0..=bytes.len() {
                let _ = parse(&bytes[..n]);
                let _ = parse(&bytes[n..]);
                let mut deleted = bytes.to_vec();
                if n < deleted.len() {
                    deleted.remove(n);
                    let _ = parse(&deleted);
                }
            }
        }
    }

    #[test]
    fn nmea_truncated_fields_with_valid_checksum() {
        // A truncated line someone re-checksummed: too few fields, not a panic.
        let body = body_of(CLASSIC_GGA);
        let fields: Vec<&str> = body.split(',').collect();
        for n in 1..fields.len() {
            let line = sentence(&fields[..n].join(","));
            match parse(line.as_bytes()) {
                Err(NmeaError::TooFewFields {
                    sentence: "GGA",
                    found,
                    needed: 14,
                }) => assert_eq!(found, n - 1),
                other => panic!("{line}: {other:?}"),
            }
        }
        assert_eq!(
            parse(sentence("GPVTG,054.7,T").as_bytes()),
            Err(NmeaError::TooFewFields {
                sentence: "VTG",
                found: 2,
                needed: 8
            })
        );
        assert_eq!(
            parse(sentence("GPRMC,123519,A").as_bytes()),
            Err(NmeaError::TooFewFields {
                sentence: "RMC",
                found: 2,
                needed: 11
            })
        );
    }

    #[test]
    fn nmea_rejects_nul_and_non_ascii() {
        let mut with_nul = CLASSIC_GGA.as_bytes().to_vec();
        with_nul.insert(10, 0);
        assert_eq!(parse(&with_nul), Err(NmeaError::NotAscii { position: 10 }));
        let utf8 = CLASSIC_GGA.replace("545.4", "545é");
        let pos = utf8.find('é').unwrap();
        assert_eq!(
            parse(utf8.as_bytes()),
            Err(NmeaError::NotAscii { position: pos })
        );
        let mut invalid_utf8 = CLASSIC_GGA.as_bytes().to_vec();
        invalid_utf8[3] = 0xff;
        assert_eq!(
            parse(&invalid_utf8),
            Err(NmeaError::NotAscii { position: 3 })
        );
        let tab = CLASSIC_GGA.replace(',', "\t");
        assert_eq!(
            parse(tab.as_bytes()),
            Err(NmeaError::NotAscii { position: 6 })
        );
    }

    #[test]
    fn nmea_rejects_quality_9_and_bad_quality() {
        for q in ["9", "", "10", "A", "-1", "01"] {
            let line = sentence(&gga_body("123519", "4807.038", "N", "01131.000", "E", q));
            assert_eq!(bad_field(&line), ("GGA", "quality", q.to_owned()), "{line}");
        }
    }

    #[test]
    fn nmea_rejects_minutes_60_5() {
        let line = sentence(&gga_body("123519", "4860.5", "N", "01131.000", "E", "1"));
        assert_eq!(bad_field(&line), ("GGA", "latitude", "4860.5".to_owned()));
        let line = sentence(&gga_body("123519", "4807.038", "N", "01160.5", "E", "1"));
        assert_eq!(bad_field(&line), ("GGA", "longitude", "01160.5".to_owned()));
        let line = sentence(&gga_body("123519", "4860.000", "N", "01131.000", "E", "1"));
        assert_eq!(bad_field(&line).1, "latitude");
    }

    #[test]
    fn nmea_rejects_out_of_range_and_malformed_angles() {
        for lat in [
            "9000.001",
            "9100.000",
            "480.038",
            "04807.038",
            "48a7.038",
            "4807.03.8",
            "4807.-1",
            "-4807.038",
            "+4807.03",
            "4807,038",
        ] {
            let line = sentence(&gga_body("123519", lat, "N", "01131.000", "E", "1"));
            if lat.contains(',') {
                // Splits into an extra field: the hemisphere becomes "038".
                assert_eq!(bad_field(&line).1, "latitude hemisphere");
            } else {
                assert_eq!(bad_field(&line), ("GGA", "latitude", lat.to_owned()));
            }
        }
        for lon in ["18000.001", "18100", "1131.000", "001131.000"] {
            let line = sentence(&gga_body("123519", "4807.038", "N", lon, "E", "1"));
            assert_eq!(bad_field(&line), ("GGA", "longitude", lon.to_owned()));
        }
    }

    #[test]
    fn nmea_requires_hemisphere() {
        let line = sentence(&gga_body("123519", "4807.038", "", "01131.000", "E", "1"));
        assert_eq!(
            bad_field(&line),
            ("GGA", "latitude hemisphere", String::new())
        );
        let line = sentence(&gga_body("123519", "4807.038", "E", "01131.000", "E", "1"));
        assert_eq!(
            bad_field(&line),
            ("GGA", "latitude hemisphere", "E".to_owned())
        );
        let line = sentence(&gga_body("123519", "4807.038", "N", "01131.000", "N", "1"));
        assert_eq!(
            bad_field(&line),
            ("GGA", "longitude hemisphere", "N".to_owned())
        );
        let line = sentence(&gga_body("123519", "4807.038", "N", "01131.000", "", "1"));
        assert_eq!(bad_field(&line).1, "longitude hemisphere");
    }

    #[test]
    fn nmea_time_validation() {
        for ok in ["000000", "235959", "235960.5", "120000.", "123519.123456"] {
            let line = sentence(&gga_body(ok, "4807.038", "N", "01131.000", "E", "1"));
            assert!(gga(&line).time_utc.is_some(), "{ok}");
        }
        let leap = gga(&sentence(&gga_body("235960.5", "", "", "", "", "0")));
        assert!((leap.time_utc.unwrap().second - 60.5).abs() < EPS);
        for bad in [
            "240000",
            "236000",
            "235961",
            "12351",
            "1235190",
            "12a519",
            "123519.1.2",
            "123519.x",
            "-12351",
            "1235 9",
        ] {
            let line = sentence(&gga_body(bad, "4807.038", "N", "01131.000", "E", "1"));
            assert_eq!(bad_field(&line), ("GGA", "time", bad.to_owned()), "{bad}");
        }
    }

    #[test]
    fn nmea_rejects_non_finite_and_odd_numbers() {
        for alt in [
            "inf", "NaN", "1e5", "-inf", "infinity", "1.2.3", "0x10", ".", "-",
        ] {
            let line = sentence(&format!(
                "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,{alt},M,46.9,M,,"
            ));
            assert_eq!(bad_field(&line), ("GGA", "altitude", alt.to_owned()));
        }
        let line = sentence("GPGGA,123519,4807.038,N,01131.000,E,1,08,-0.9,545.4,M,46.9,M,,");
        assert_eq!(bad_field(&line).1, "hdop");
        let line = sentence("GPGGA,123519,4807.038,N,01131.000,E,1,256,0.9,545.4,M,46.9,M,,");
        assert_eq!(bad_field(&line), ("GGA", "satellites", "256".to_owned()));
        let line = sentence("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,F,46.9,M,,");
        assert_eq!(bad_field(&line), ("GGA", "altitude units", "F".to_owned()));
        let line = sentence("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,-1,");
        assert_eq!(bad_field(&line).1, "age of corrections");
        let line = sentence("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,65536");
        assert_eq!(bad_field(&line).1, "station id");
        let line = sentence("GPVTG,360.1,T,034.4,M,005.5,N,010.2,K");
        assert_eq!(bad_field(&line), ("VTG", "course true", "360.1".to_owned()));
        let line = sentence("GPVTG,054.7,T,034.4,M,005.5,N,010.2,M");
        assert_eq!(bad_field(&line).1, "speed km/h units");
        let line = sentence("GPVTG,054.7,T,034.4,M,005.5,N,010.2,K,a");
        assert_eq!(bad_field(&line), ("VTG", "mode", "a".to_owned()));
        // Negative altitudes and geoid separations are fine.
        let g = gga(&sentence(
            "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,-12.5,M,-30.0,M,,",
        ));
        assert_close(g.altitude_m, -12.5, EPS);
        assert_close(g.geoid_separation_m, -30.0, EPS);
    }

    #[test]
    fn nmea_rejects_unsupported_sentences() {
        for body in [
            "GPGSV,3,1,11,03,03,111,00",
            "PUBX,00,1",
            "PGRME,15.0,M,45.0,M,25.0,M",
            "GPGG,1",
            "gpgga,123519",
            "GPGGAX,1",
            "",
            ",",
        ] {
            let kind = body.split(',').next().unwrap().to_owned();
            assert_eq!(
                parse(sentence(body).as_bytes()),
                Err(NmeaError::UnsupportedSentence { kind }),
                "{body}"
            );
        }
    }

    #[test]
    fn nmea_length_limit() {
        const { assert!(MAX_SENTENCE_LEN >= 82) };
        // Pad the (ignored) trailing fields of a valid GGA up to exactly the limit.
        let base = body_of(CLASSIC_GGA).to_owned();
        let pad = MAX_SENTENCE_LEN - (base.len() + 4) - 1;
        let at_limit = sentence(&format!("{base},{}", "0".repeat(pad)));
        assert_eq!(at_limit.len(), MAX_SENTENCE_LEN);
        assert!(parse(at_limit.as_bytes()).is_ok());
        assert!(parse(format!("{at_limit}\r\n").as_bytes()).is_ok());
        let over = sentence(&format!("{base},{}", "0".repeat(pad + 1)));
        assert_eq!(
            parse(over.as_bytes()),
            Err(NmeaError::TooLong {
                len: MAX_SENTENCE_LEN + 1
            })
        );
        assert!(matches!(
            parse(&[b'$'; 10_000]),
            Err(NmeaError::TooLong { len: 10_000 })
        ));
    }

    #[test]
    fn nmea_error_messages_name_field_and_value() {
        let line = sentence(&gga_body("123519", "4860.5", "N", "01131.000", "E", "1"));
        let msg = parse(line.as_bytes()).unwrap_err().to_string();
        assert!(
            msg.contains("GGA") && msg.contains("latitude") && msg.contains("4860.5"),
            "{msg}"
        );
        let msg = parse(CLASSIC_GGA.replace("*47", "*46").as_bytes())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("46") && msg.contains("47"), "{msg}");
    }

    // -----------------------------------------------------------------------------------------
    // Formatting

    fn sample_gga() -> Gga {
        gga(RTK_FIXED_GGA)
    }

    #[test]
    fn nmea_format_known_output() {
        let g = gga(CLASSIC_GGA);
        let fmt = GgaFormat {
            decimals_minutes: 3,
            decimals_seconds: 0,
        };
        let out = format_gga(&g, &fmt);
        let expected_body = "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.90,545.400,M,46.900,M,,";
        assert_eq!(out, format!("{}\r\n", sentence(expected_body)));
        assert_eq!(gga(&out), g);

        let out = format_gga(&sample_gga(), &GgaFormat::RTK);
        let expected_body = "GNGGA,021532.00,3540.1234568,N,13945.8765432,E,4,24,0.55,\
                             42.123,M,39.456,M,1.0,0123";
        assert_eq!(out, format!("{}\r\n", sentence(expected_body)));
        assert_eq!(GgaFormat::default(), GgaFormat::RTK);
    }

    #[test]
    fn nmea_format_carries_minutes_into_degrees() {
        let fmt = GgaFormat {
            decimals_minutes: 3,
            decimals_seconds: 2,
        };
        let g = Gga {
            lat_deg: Some(48.0 + 59.99999 / 60.0),
            lon_deg: Some(-(11.0 + 59.9999 / 60.0)),
            ..sample_gga()
        };
        let out = format_gga(&g, &fmt);
        assert!(out.contains(",4900.000,N,01200.000,W,"), "{out}");
        assert!(!out.contains("60.000"), "{out}");
        let back = gga(&out);
        assert_close(back.lat_deg, 49.0, EPS);
        assert_close(back.lon_deg, -12.0, EPS);
        // No decimals at all.
        let fmt0 = GgaFormat {
            decimals_minutes: 0,
            decimals_seconds: 0,
        };
        let g = Gga {
            lat_deg: Some(89.0 + 59.6 / 60.0),
            lon_deg: Some(179.0 + 59.7 / 60.0),
            ..sample_gga()
        };
        let out = format_gga(&g, &fmt0);
        assert!(out.contains(",9000,N,18000,E,"), "{out}");
        assert!(gga(&out).lat_deg.is_some());
    }

    #[test]
    fn nmea_format_carries_seconds() {
        let fmt = GgaFormat {
            decimals_minutes: 7,
            decimals_seconds: 2,
        };
        let cases = [
            ((23, 59, 59.999), "000000.00"),
            ((12, 34, 59.996), "123500.00"),
            ((12, 59, 59.999), "130000.00"),
            ((12, 34, 56.784), "123456.78"),
            ((23, 59, 60.5), "235960.50"),
            ((23, 59, 60.999), "235960.99"),
        ];
        for ((hour, minute, second), text) in cases {
            let g = Gga {
                time_utc: Some(UtcTime {
                    hour,
                    minute,
                    second,
                }),
                ..sample_gga()
            };
            let out = format_gga(&g, &fmt);
            assert!(out.starts_with(&format!("$GNGGA,{text},")), "{out}");
            assert!(parse(out.as_bytes()).is_ok(), "{out}");
        }
    }

    #[test]
    fn nmea_format_makes_odd_values_parseable() {
        let g = Gga {
            talker: *b"g?",
            time_utc: Some(UtcTime {
                hour: 99,
                minute: 99,
                second: f64::NAN,
            }),
            lat_deg: Some(123.0),
            lon_deg: Some(f64::INFINITY),
            quality: FixQuality::Simulation,
            satellites: Some(255),
            hdop: Some(1e300),
            altitude_m: Some(-1e300),
            geoid_separation_m: Some(f64::NAN),
            age_of_corrections_s: Some(-5.0),
            station_id: Some(u16::MAX),
        };
        let fmt = GgaFormat {
            decimals_minutes: 1000,
            decimals_seconds: 1000,
        };
        let out = format_gga(&g, &fmt);
        assert!(out.len() <= MAX_SENTENCE_LEN + 2, "{} {out}", out.len());
        let back = gga(&out);
        assert_eq!(&back.talker, b"GP");
        assert_close(back.lat_deg, 90.0, 0.0);
        assert_eq!(back.lon_deg, None);
        assert_eq!(back.satellites, Some(255));
        assert_eq!(back.geoid_separation_m, None);
        assert_close(back.age_of_corrections_s, 0.0, 0.0);
        assert_eq!(back.station_id, Some(u16::MAX));
        assert_eq!(back.quality, FixQuality::Simulation);
        // A talker starting with 'P' would read as a proprietary sentence.
        let proprietary = Gga {
            talker: *b"PU",
            ..sample_gga()
        };
        assert_eq!(
            &gga(&format_gga(&proprietary, &GgaFormat::RTK)).talker,
            b"GP"
        );
    }

    #[cfg(feature = "serde")]
    #[test]
    fn nmea_serde_round_trip() {
        let s = parse(RTK_FIXED_GGA.as_bytes()).unwrap();
        let json = serde_json::to_string(&s).unwrap();
        let back: Sentence = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
    }

    // -----------------------------------------------------------------------------------------
    // Properties

    fn arb_opt<T: std::fmt::Debug + Clone + 'static>(
        s: impl Strategy<Value = T> + 'static,
    ) -> impl Strategy<Value = Option<T>> {
        prop_oneof![1 => Just(None), 4 => s.prop_map(Some)]
    }

    prop_compose! {
        fn arb_gga()(
            talker in prop::array::uniform2(b'A'..=b'Z'),
            time_utc in arb_opt((0u8..24, 0u8..60, 0.0f64..60.0)
                .prop_map(|(hour, minute, second)| UtcTime { hour, minute, second })),
            lat_deg in arb_opt(-90.0f64..=90.0),
            lon_deg in arb_opt(-180.0f64..=180.0),
            quality in prop::sample::select(FixQuality::ALL.to_vec()),
            satellites in arb_opt(any::<u8>()),
            hdop in arb_opt(0.0f64..99.0),
            altitude_m in arb_opt(-1_000.0f64..9_000.0),
            geoid_separation_m in arb_opt(-200.0f64..200.0),
            age_of_corrections_s in arb_opt(0.0f64..999.0),
            station_id in arb_opt(any::<u16>()),
        ) -> Gga {
            Gga {
                talker, time_utc, lat_deg, lon_deg, quality, satellites, hdop, altitude_m,
                geoid_separation_m, age_of_corrections_s, station_id,
            }
        }
    }

    fn close_opt(a: Option<f64>, b: Option<f64>, tol: f64) -> bool {
        match (a, b) {
            (None, None) => true,
            (Some(a), Some(b)) => (a - b).abs() <= tol,
            _ => false,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2_000))]

        #[test]
        fn nmea_prop_arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
            let _ = parse(&bytes);
        }

        #[test]
        fn nmea_prop_printable_dollar_lines_never_panic(body in "[ -~]{0,130}") {
            let _ = parse(format!("${body}").as_bytes());
            let _ = parse(format!("{}\r\n", sentence(&body)).as_bytes());
        }

        /// Garbage fields with a correct checksum reach the field parsers.
        #[test]
        fn nmea_prop_checksummed_garbage_fields_never_panic(
            address in prop::sample::select(vec!["GPGGA", "GNGGA", "GPVTG", "GNRMC", "GPRMC"]),
            fields in prop::collection::vec("[0-9.NSEWMKTAV+\\-]{0,12}", 0..16),
        ) {
            let line = sentence(&format!("{address},{}", fields.join(",")));
            let _ = parse(line.as_bytes());
        }

        /// Valid sentences with single bytes replaced: never a panic, and a changed body
        /// with the old checksum never parses to the original.
        #[test]
        fn nmea_prop_mutated_valid_sentences(
            which in 0usize..6,
            pos in any::<prop::sample::Index>(),
            byte in any::<u8>(),
        ) {
            let full = [SPARKFUN_GGA, CLASSIC_GGA, CLASSIC_VTG, CLASSIC_RMC, RTK_FIXED_GGA,
                        RTK_FLOAT_GGA][which];
            let mut bytes = full.as_bytes().to_vec();
            let i = pos.index(bytes.len());
            let original = bytes[i];
            bytes[i] = byte;
            let result = parse(&bytes);
            if byte != original && i > 0 && i < full.len() - 3 && byte != b'*' {
                // Body changed, checksum untouched: always a checksum mismatch or earlier error.
                prop_assert!(result.is_err(), "{:?}", String::from_utf8_lossy(&bytes));
            }
        }

        #[test]
        fn nmea_prop_format_parse_round_trip(
            g in arb_gga(),
            decimals_minutes in 0usize..=GgaFormat::MAX_DECIMALS_MINUTES,
            decimals_seconds in 0usize..=GgaFormat::MAX_DECIMALS_SECONDS,
        ) {
            let fmt = GgaFormat { decimals_minutes, decimals_seconds };
            let out = format_gga(&g, &fmt);
            prop_assert!(out.starts_with('$') && out.ends_with("\r\n"));
            prop_assert!(out.len() <= MAX_SENTENCE_LEN + 2);
            let back = match parse(out.as_bytes()) {
                Ok(Sentence::Gga(b)) => b,
                other => return Err(TestCaseError::fail(format!("{out}: {other:?}"))),
            };
            // Half a unit of the last printed minute digit, in degrees, plus float slack.
            let tol_deg = 0.5 * 10f64.powi(-(decimals_minutes as i32)) / 60.0 + 1e-12;
            prop_assert!(close_opt(back.lat_deg, g.lat_deg, tol_deg), "{out} {:?}", g.lat_deg);
            prop_assert!(close_opt(back.lon_deg, g.lon_deg, tol_deg), "{out} {:?}", g.lon_deg);
            let talker = if g.talker[0] == b'P' { *b"GP" } else { g.talker };
            prop_assert_eq!(back.talker, talker);
            prop_assert_eq!(back.quality, g.quality);
            prop_assert_eq!(back.satellites, g.satellites);
            prop_assert_eq!(back.station_id, g.station_id);
            prop_assert!(close_opt(back.hdop, g.hdop, 0.005 + 1e-9), "{out}");
            prop_assert!(close_opt(back.altitude_m, g.altitude_m, 0.0005 + 1e-9), "{out}");
            prop_assert!(
                close_opt(back.geoid_separation_m, g.geoid_separation_m, 0.0005 + 1e-9),
                "{out}"
            );
            prop_assert!(
                close_opt(back.age_of_corrections_s, g.age_of_corrections_s, 0.05 + 1e-9),
                "{out}"
            );
            match (back.time_utc, g.time_utc) {
                (None, None) => {}
                (Some(b), Some(t)) => {
                    let tol = 0.5 * 10f64.powi(-(decimals_seconds as i32)) + 1e-9;
                    let d = (b.seconds_of_day() - t.seconds_of_day()).rem_euclid(86_400.0);
                    prop_assert!(d.min(86_400.0 - d) <= tol, "{out} {t:?}");
                    prop_assert!(b.hour < 24 && b.minute < 60 && b.second < 60.0, "{out}");
                }
                _ => prop_assert!(false, "time lost: {out}"),
            }
        }
    }
}
