//! Potentiometer: quantisation, clamping, inverse, noise.

use vehicle_model::PotentiometerParams;

#[test]
fn quantisation_and_inverse() {
    let p = PotentiometerParams::default();
    p.validate().unwrap();
    let lsb = p.rad_per_count();
    assert!((lsb - p.range_rad / 1024.0).abs() < 1e-15);
    assert_eq!(p.max_counts(), 1023);
    let zero = p.zero_counts;
    for k in -300_i32..=300 {
        let c = (zero + f64::from(k)) as u16;
        // Every angle inside a bin of width one LSB reads the same count.
        for frac in [-0.49, -0.25, 0.0, 0.25, 0.49] {
            assert_eq!(p.reading_counts((f64::from(k) + frac) * lsb, 0.0), c);
        }
        assert!((p.angle_from_counts(c) - f64::from(k) * lsb).abs() < 1e-12);
    }
    // The inverse is within half a count anywhere inside the range.
    let mut a = -1.2;
    while a < 1.2 {
        let c = p.reading_counts(a, 0.0);
        assert!(
            (p.angle_from_counts(c) - a).abs() <= 0.5 * lsb + 1e-12,
            "{a}"
        );
        a += 1e-4;
    }
}

#[test]
fn clamped_to_the_adc_range() {
    let p = PotentiometerParams::default();
    assert_eq!(p.reading_counts(10.0, 0.0), p.max_counts());
    assert_eq!(p.reading_counts(-10.0, 0.0), 0);
    assert_eq!(p.reading_counts(0.0, 1e9), p.max_counts());
    let p12 = PotentiometerParams {
        adc_bits: 12,
        zero_counts: 2048.0,
        ..PotentiometerParams::default()
    };
    assert_eq!(p12.max_counts(), 4095);
    assert_eq!(p12.reading_counts(1e3, 0.0), 4095);
    assert!((p12.rad_per_count() - p12.range_rad / 4096.0).abs() < 1e-15);
}

#[test]
fn noise_scales_with_its_std() {
    let p = PotentiometerParams::default();
    let z = p.zero_counts as u16;
    let sigma = p.noise_std_counts;
    // ξ σ counts, rounded.
    for xi in [-4.0_f64, -2.0, -1.0, 0.0, 0.9, 2.0, 6.0] {
        let expect = (p.zero_counts + xi * sigma).round() as u16;
        assert_eq!(p.reading_counts(0.0, xi), expect);
    }
    assert_eq!(p.reading_counts(0.0, 2.0), z + 1);
    let quiet = PotentiometerParams {
        noise_std_counts: 0.0,
        ..p
    };
    assert_eq!(quiet.reading_counts(0.0, 100.0), z);
}

#[test]
fn serde_overrides() {
    let p: PotentiometerParams = serde_json::from_str(r#"{"adc_bits": 12}"#).unwrap();
    assert_eq!(p.adc_bits, 12);
    assert_eq!(p.range_rad, PotentiometerParams::default().range_rad);
    assert!(serde_json::from_str::<PotentiometerParams>(r#"{"bits": 12}"#).is_err());
    let bad = PotentiometerParams {
        adc_bits: 20,
        ..PotentiometerParams::default()
    };
    assert!(bad.validate().is_err());
}
