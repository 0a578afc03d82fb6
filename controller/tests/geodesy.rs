//! Integration tests of `controller::geodesy` through its public API only, against
//! references computed a different way inside this file (textbook formulas written out
//! element by element, and a classic fixed-point inverse).
//!
//! Run `cargo test -p controller --test geodesy -- --nocapture` to see the error figures.

use controller::geodesy::{
    ecef_from_llh, llh_from_ecef, EnuFrame, FieldFrame, GeodesyError, Llh, MIN_CORNER_DISTANCE_M,
};
use nalgebra::Vector3;
use proptest::prelude::*;

const A: f64 = 6_378_137.0;
const INV_F: f64 = 298.257_223_563;

/// Origin used throughout: a paddy field in Korea (lat 35.5° N, lon 126.9° E, h 30 m).
fn korea() -> Llh {
    Llh::from_deg(35.5, 126.9, 30.0)
}

/// WGS-84 geodetic → ECEF, written independently of the crate:
/// `N = a²/√(a²cos²φ + b²sin²φ)`.
fn ref_ecef(p: &Llh) -> [f64; 3] {
    let b = A * (1.0 - 1.0 / INV_F);
    let (s, c) = (p.lat_rad.sin(), p.lat_rad.cos());
    let n = A * A / (A * A * c * c + b * b * s * s).sqrt();
    [
        (n + p.height_m) * c * p.lon_rad.cos(),
        (n + p.height_m) * c * p.lon_rad.sin(),
        (n * b * b / (A * A) + p.height_m) * s,
    ]
}

/// ECEF → geodetic by the classic fixed-point iteration on (φ, h), independent of the
/// crate's Bowring iteration. Good near the surface, away from the poles.
fn ref_llh(x: [f64; 3]) -> Llh {
    let f = 1.0 / INV_F;
    let e2 = f * (2.0 - f);
    let p = x[0].hypot(x[1]);
    let mut lat = x[2].atan2(p * (1.0 - e2));
    let mut h = 0.0;
    for _ in 0..50 {
        let n = A / (1.0 - e2 * lat.sin() * lat.sin()).sqrt();
        h = p / lat.cos() - n;
        lat = x[2].atan2(p * (1.0 - e2 * n / (n + h)));
    }
    Llh {
        lat_rad: lat,
        lon_rad: x[1].atan2(x[0]),
        height_m: h,
    }
}

/// The textbook ECEF→ENU rotation about `o`, element by element.
fn ref_enu(o: &Llh, p: &Llh) -> [f64; 3] {
    let (x0, x) = (ref_ecef(o), ref_ecef(p));
    let (dx, dy, dz) = (x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]);
    let (sp, cp) = (o.lat_rad.sin(), o.lat_rad.cos());
    let (sl, cl) = (o.lon_rad.sin(), o.lon_rad.cos());
    [
        -sl * dx + cl * dy,
        -sp * cl * dx - sp * sl * dy + cp * dz,
        cp * cl * dx + cp * sl * dy + sp * dz,
    ]
}

/// The textbook ENU→geodetic about `o`: transpose rotation, then the fixed-point inverse.
fn ref_llh_from_enu(o: &Llh, enu: [f64; 3]) -> Llh {
    let x0 = ref_ecef(o);
    let (sp, cp) = (o.lat_rad.sin(), o.lat_rad.cos());
    let (sl, cl) = (o.lon_rad.sin(), o.lon_rad.cos());
    let [e, n, u] = enu;
    ref_llh([
        x0[0] - sl * e - sp * cl * n + cp * cl * u,
        x0[1] + cl * e - sp * sl * n + cp * sl * u,
        x0[2] + cp * n + sp * u,
    ])
}

fn diff(a: &Vector3<f64>, b: [f64; 3]) -> f64 {
    (a - Vector3::new(b[0], b[1], b[2])).norm()
}

#[test]
fn geodesy_ecef_known_answers_public() {
    assert_eq!(
        ecef_from_llh(&Llh::from_deg(0.0, 0.0, 0.0)),
        Vector3::new(6_378_137.0, 0.0, 0.0)
    );
    let pole = ecef_from_llh(&Llh::from_deg(90.0, 0.0, 0.0));
    assert!(
        diff(&pole, [0.0, 0.0, 6_356_752.314_245_18]) < 1e-8,
        "{pole}"
    );
    let p = korea();
    let err = diff(&ecef_from_llh(&p), ref_ecef(&p));
    assert!(err < 1e-8, "{err}");
    let back = llh_from_ecef(&ecef_from_llh(&p));
    let r = ref_llh(ref_ecef(&p));
    assert!((back.lat_rad - r.lat_rad).abs() < 1e-14);
    assert!((back.height_m - r.height_m).abs() < 1e-8);
}

/// The requirement: under 1 mm of error against an exact computation over a 1 km
/// field. Checked two ways over a 1 km × 1 km grid (heights −5, 0, +5 m):
/// (a) `enu_from_llh` of grid points laid out in latitude/longitude against the textbook
///     rotation of the ECEF difference;
/// (b) points built with `llh_from_enu` from an ENU grid: mapped back, their textbook ENU,
///     their textbook inverse, and the ECEF distance from the origin against the ENU norm.
#[test]
fn geodesy_enu_1km_field_error_below_1mm() {
    let o = korea();
    let frame = EnuFrame::new(o);
    // ≈ 1 km in latitude and in longitude at 35.5° N.
    let dlat = (1000.0 / 110_950.0_f64).to_radians();
    let dlon = (1000.0 / 90_800.0_f64).to_radians();
    let (mut max_a, mut max_b) = (0.0_f64, 0.0_f64);
    let mut n_points = 0;
    for i in 0..=20 {
        for j in 0..=20 {
            for h in [-5.0, 0.0, 5.0] {
                // (a)
                let p = Llh {
                    lat_rad: o.lat_rad + dlat * f64::from(i) / 20.0,
                    lon_rad: o.lon_rad + dlon * f64::from(j) / 20.0,
                    height_m: o.height_m + h,
                };
                max_a = max_a.max(diff(&frame.enu_from_llh(&p), ref_enu(&o, &p)));
                // (b)
                let target = Vector3::new(50.0 * f64::from(j), 50.0 * f64::from(i), h);
                let q = frame.llh_from_enu(&target);
                let back = frame.enu_from_llh(&q);
                let textbook = ref_enu(&o, &q);
                let x0 = ref_ecef(&o);
                let xq = ref_ecef(&q);
                let chord = Vector3::new(xq[0] - x0[0], xq[1] - x0[1], xq[2] - x0[2]).norm();
                let r = ref_llh_from_enu(&o, [target.x, target.y, target.z]);
                let inverse_err = diff(&ecef_from_llh(&q), ref_ecef(&r));
                let err = (back - target)
                    .norm()
                    .max(diff(&target, textbook))
                    .max((chord - target.norm()).abs())
                    .max(inverse_err);
                max_b = max_b.max(err);
                n_points += 1;
            }
        }
    }
    eprintln!(
        "ENU over a 1 km x 1 km field ({n_points} points): max error vs textbook ENU of \
         lat/lon grid {max_a:.3e} m; max error of llh_from_enu grid {max_b:.3e} m"
    );
    assert!(max_a < 1e-3 && max_b < 1e-3, "{max_a} {max_b}");
    // What it actually is: floating-point rounding of 6.4e6 m ECEF coordinates.
    assert!(max_a < 1e-7 && max_b < 1e-7, "{max_a} {max_b}");
}

#[test]
fn geodesy_enu_axes_point_east_north_up() {
    let o = korea();
    let f = EnuFrame::new(o);
    assert_eq!(f.origin(), o);
    assert!(f.enu_from_llh(&o).norm() < 1e-9);
    let north = f.enu_from_llh(&Llh::from_deg(35.509, 126.9, 30.0));
    assert!(
        north.y > 990.0 && north.x.abs() < 1e-9 && north.z < 0.0,
        "{north}"
    );
    let east = f.enu_from_llh(&Llh::from_deg(35.5, 126.911, 30.0));
    assert!(east.x > 990.0 && east.y > 0.0 && east.z < 0.0, "{east}");
    let up = f.enu_from_llh(&Llh::from_deg(35.5, 126.9, 130.0));
    assert!((up - Vector3::new(0.0, 0.0, 100.0)).norm() < 1e-8, "{up}");
}

/// Corners of a `length_m` × `width_m` rectangle whose SW→SE edge has azimuth `az_deg`,
/// built with the textbook formulas (not the crate) from ENU offsets about `sw`.
fn rectangle(sw: Llh, az_deg: f64, length_m: f64, width_m: f64) -> (Llh, Llh) {
    let az = az_deg.to_radians();
    let se = ref_llh_from_enu(&sw, [length_m * az.sin(), length_m * az.cos(), 0.0]);
    // y = up × x = (−cos az, sin az).
    let nw = ref_llh_from_enu(&sw, [-width_m * az.cos(), width_m * az.sin(), 0.0]);
    (se, nw)
}

#[test]
fn geodesy_field_frame_azimuth_30_deg_corners() {
    let sw = korea();
    let (length_m, width_m) = (1000.0, 1000.0);
    let (se, nw) = rectangle(sw, 30.0, length_m, width_m);
    let ff = FieldFrame::from_corners(sw, se, nw).unwrap();
    assert!((ff.x_axis_azimuth_rad() - 30.0_f64.to_radians()).abs() < 1e-12);
    assert_eq!(ff.enu().origin(), sw);
    assert_eq!(ff.corners(), (sw, se, nw));
    let se_f = ff.field_from_llh(&se);
    let nw_f = ff.field_from_llh(&nw);
    let sw_f = ff.field_from_llh(&sw);
    let err_se = (se_f - Vector3::new(length_m, 0.0, 0.0)).norm();
    let err_nw = (nw_f - Vector3::new(0.0, width_m, 0.0)).norm();
    eprintln!(
        "field frame, 1 km field at azimuth 30°: SE error {err_se:.3e} m, NW error {err_nw:.3e} m"
    );
    assert!(err_se < 1e-3 && err_nw < 1e-3, "SE {se_f}, NW {nw_f}");
    assert!(err_se < 1e-7 && err_nw < 1e-7, "SE {se_f}, NW {nw_f}");
    assert!(sw_f.norm() < 1e-9);
    // The far corner NE = SE + (NW − SW) in the plane, ~8 cm below it on the ellipsoid.
    let az = 30.0_f64.to_radians();
    let ne = ref_llh_from_enu(
        &sw,
        [
            length_m * az.sin() - width_m * az.cos(),
            length_m * az.cos() + width_m * az.sin(),
            0.0,
        ],
    );
    assert!((ff.field_from_llh(&ne) - Vector3::new(length_m, width_m, 0.0)).norm() < 1e-7);
    let ne_on_ellipsoid = Llh {
        height_m: sw.height_m,
        ..ne
    };
    let drop = ff.field_from_llh(&ne_on_ellipsoid).z;
    assert!((-0.2..-0.1).contains(&drop), "{drop}");
}

#[test]
fn geodesy_field_frame_round_trips() {
    let sw = korea();
    let (se, nw) = rectangle(sw, 30.0, 1000.0, 600.0);
    let ff = FieldFrame::from_corners(sw, se, nw).unwrap();
    let mut max_err = 0.0_f64;
    for i in -2..=22 {
        for j in -2..=22 {
            for z in [-5.0, 0.0, 3.0] {
                let f = Vector3::new(50.0 * f64::from(i), 50.0 * f64::from(j), z);
                let llh = ff.llh_from_field(&f);
                max_err = max_err.max((ff.field_from_llh(&llh) - f).norm());
                // field ⇄ ENU is a rotation about up: inverse pair, norm-preserving.
                let enu = ff.enu_from_field(&f);
                assert!((ff.field_from_enu(&enu) - f).norm() < 1e-9);
                assert!((enu.norm() - f.norm()).abs() < 1e-9);
                assert_eq!(enu.z, f.z);
                // ... and consistent with the ENU frame.
                assert!((ff.enu().enu_from_llh(&llh) - enu).norm() < 1e-7);
            }
        }
    }
    eprintln!("field -> llh -> field over a 1.2 km grid: max error {max_err:.3e} m");
    assert!(max_err < 1e-6, "{max_err}");
}

#[test]
fn geodesy_field_frame_non_orthogonal_and_sloped_corners() {
    let sw = korea();
    let az = 100.0_f64.to_radians();
    let f = EnuFrame::new(sw);
    // SE 3 m higher than SW; NW at 80° (not 90°) from SW→SE.
    let se = f.llh_from_enu(&Vector3::new(800.0 * az.sin(), 800.0 * az.cos(), 3.0));
    let nw_dir = az - 80.0_f64.to_radians();
    let nw = f.llh_from_enu(&Vector3::new(
        300.0 * nw_dir.sin(),
        300.0 * nw_dir.cos(),
        -1.0,
    ));
    let ff = FieldFrame::from_corners(sw, se, nw).unwrap();
    assert!((ff.x_axis_azimuth_rad() - az).abs() < 1e-12);
    let se_f = ff.field_from_llh(&se);
    assert!(
        (se_f - Vector3::new(800.0, 0.0, 3.0)).norm() < 1e-7,
        "{se_f}"
    );
    let nw_f = ff.field_from_llh(&nw);
    let c80 = 80.0_f64.to_radians();
    let want = Vector3::new(300.0 * c80.cos(), 300.0 * c80.sin(), -1.0);
    assert!((nw_f - want).norm() < 1e-7, "{nw_f} vs {want}");
}

#[test]
fn geodesy_field_frame_across_the_antimeridian() {
    let sw = Llh::from_deg(-16.5, 179.996, 2.0);
    let (se, nw) = rectangle(sw, 90.0, 900.0, 400.0);
    assert!(
        se.lon_rad < 0.0,
        "test set-up: SE should be west of −180°+ … {se:?}"
    );
    let ff = FieldFrame::from_corners(sw, se, nw).unwrap();
    assert!((ff.field_from_llh(&se) - Vector3::new(900.0, 0.0, 0.0)).norm() < 1e-7);
    assert!((ff.field_from_llh(&nw) - Vector3::new(0.0, 400.0, 0.0)).norm() < 1e-7);
}

#[test]
fn geodesy_field_frame_rejects_degenerate_corners() {
    let sw = korea();
    let (se, nw) = rectangle(sw, 30.0, 0.5, 100.0);
    match FieldFrame::from_corners(sw, se, nw) {
        Err(GeodesyError::DegenerateCorners { what }) => {
            assert!(what.contains("SE") && what.contains("0.500 m"), "{what}");
        }
        other => panic!("{other:?}"),
    }
    // SE straight above SW: no horizontal direction.
    let above = Llh {
        height_m: sw.height_m + 50.0,
        ..sw
    };
    assert!(matches!(
        FieldFrame::from_corners(sw, above, nw),
        Err(GeodesyError::DegenerateCorners { .. })
    ));
    let (se, _) = rectangle(sw, 30.0, 100.0, 100.0);
    match FieldFrame::from_corners(sw, se, sw) {
        Err(GeodesyError::DegenerateCorners { what }) => assert!(what.contains("NW"), "{what}"),
        other => panic!("{other:?}"),
    }
    // NW almost on the SW→SE line (collinear corners), 0.3 m to its left.
    let f = EnuFrame::new(sw);
    let az = 30.0_f64.to_radians();
    let nw_collinear = f.llh_from_enu(&Vector3::new(
        500.0 * az.sin() - 0.3 * az.cos(),
        500.0 * az.cos() + 0.3 * az.sin(),
        0.0,
    ));
    match FieldFrame::from_corners(sw, se, nw_collinear) {
        Err(GeodesyError::DegenerateCorners { what }) => {
            assert!(what.contains("line"), "{what}")
        }
        other => panic!("{other:?}"),
    }
    // Just above the minimum is accepted.
    let (se, nw) = rectangle(sw, 30.0, MIN_CORNER_DISTANCE_M * 1.01, 2.0);
    assert!(FieldFrame::from_corners(sw, se, nw).is_ok());
}

#[test]
fn geodesy_field_frame_rejects_left_handed_corners() {
    let sw = korea();
    // NW given on the right of SW→SE (e.g. SE and NW swapped).
    let (se, nw) = rectangle(sw, 30.0, 1000.0, 400.0);
    match FieldFrame::from_corners(sw, nw, se) {
        Err(e @ GeodesyError::NotRightHanded { nw_y_m }) => {
            assert!((nw_y_m + 1000.0).abs() < 1e-3, "{nw_y_m}");
            assert!(e.to_string().contains("NW"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // Mirrored: NW at −y.
    let (_, mirrored) = rectangle(sw, 30.0 + 180.0, 1.0, 400.0);
    match FieldFrame::from_corners(sw, se, mirrored) {
        Err(GeodesyError::NotRightHanded { nw_y_m }) => {
            assert!((nw_y_m + 400.0).abs() < 1e-3, "{nw_y_m}")
        }
        other => panic!("{other:?}"),
    }
    // NW on the x axis beyond SE, a hair to the right.
    let f = EnuFrame::new(sw);
    let az = 30.0_f64.to_radians();
    let on_axis = f.llh_from_enu(&Vector3::new(
        2000.0 * az.sin() + 0.01 * az.cos(),
        2000.0 * az.cos() - 0.01 * az.sin(),
        0.0,
    ));
    assert!(matches!(
        FieldFrame::from_corners(sw, se, on_axis),
        Err(GeodesyError::NotRightHanded { .. })
    ));
}

#[test]
fn geodesy_field_frame_rejects_bad_numbers_naming_them() {
    let sw = korea();
    let (se, nw) = rectangle(sw, 30.0, 1000.0, 400.0);
    let names = [
        ["sw.lat_rad", "sw.lon_rad", "sw.height_m"],
        ["se.lat_rad", "se.lon_rad", "se.height_m"],
        ["nw.lat_rad", "nw.lon_rad", "nw.height_m"],
    ];
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for (corner, corner_names) in names.iter().enumerate() {
            for (component, &expected) in corner_names.iter().enumerate() {
                let mut c = [sw, se, nw];
                match component {
                    0 => c[corner].lat_rad = bad,
                    1 => c[corner].lon_rad = bad,
                    _ => c[corner].height_m = bad,
                }
                match FieldFrame::from_corners(c[0], c[1], c[2]) {
                    Err(e @ GeodesyError::NonFinite { field, value }) => {
                        assert_eq!(field, expected);
                        assert!(value.is_nan() == bad.is_nan() && !value.is_finite());
                        let msg = e.to_string();
                        assert!(
                            msg.contains(field) && msg.contains(&format!("{bad}")),
                            "{msg}"
                        );
                    }
                    other => panic!("{corner} {component} {bad}: {other:?}"),
                }
            }
        }
    }
    let too_far_north = Llh::from_deg(91.0, 126.9, 0.0);
    match FieldFrame::from_corners(sw, too_far_north, nw) {
        Err(e @ GeodesyError::LatitudeOutOfRange { field, value_deg }) => {
            assert_eq!(field, "se.lat_rad");
            assert!((value_deg - 91.0).abs() < 1e-9);
            assert!(e.to_string().contains("91"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        FieldFrame::from_corners(sw, se, Llh::from_deg(-90.5, 0.0, 0.0)),
        Err(GeodesyError::LatitudeOutOfRange {
            field: "nw.lat_rad",
            ..
        })
    ));
}

proptest! {
    // Integration tests have no lib.rs next to them for proptest's regression files.
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn geodesy_prop_field_corners_map_to_axes(
        lat in -70.0..70.0_f64,
        lon in -180.0..180.0_f64,
        h in -100.0..3000.0_f64,
        az in -180.0..180.0_f64,
        length_m in 5.0..1500.0_f64,
        width_m in 5.0..1500.0_f64,
    ) {
        let sw = Llh::from_deg(lat, lon, h);
        let (se, nw) = rectangle(sw, az, length_m, width_m);
        let ff = FieldFrame::from_corners(sw, se, nw).unwrap();
        let d_az = (ff.x_axis_azimuth_rad() - az.to_radians()).sin().abs();
        prop_assert!(d_az < 1e-9, "{} vs {az}", ff.x_axis_azimuth_rad().to_degrees());
        let se_f = ff.field_from_llh(&se);
        let nw_f = ff.field_from_llh(&nw);
        prop_assert!((se_f - Vector3::new(length_m, 0.0, 0.0)).norm() < 1e-6, "{se_f}");
        prop_assert!((nw_f - Vector3::new(0.0, width_m, 0.0)).norm() < 1e-6, "{nw_f}");
        let f = Vector3::new(0.37 * length_m, 0.81 * width_m, 1.5);
        prop_assert!((ff.field_from_llh(&ff.llh_from_field(&f)) - f).norm() < 1e-6);
    }

    #[test]
    fn geodesy_prop_enu_round_trip_preserves_distance(
        lat in -89.0..89.0_f64,
        lon in -180.0..180.0_f64,
        e in -2000.0..2000.0_f64,
        n in -2000.0..2000.0_f64,
        u in -50.0..50.0_f64,
    ) {
        let o = Llh::from_deg(lat, lon, 10.0);
        let frame = EnuFrame::new(o);
        let enu = Vector3::new(e, n, u);
        let p = frame.llh_from_enu(&enu);
        prop_assert!((frame.enu_from_llh(&p) - enu).norm() < 1e-6);
        let chord = (ecef_from_llh(&p) - ecef_from_llh(&o)).norm();
        prop_assert!((chord - enu.norm()).abs() < 1e-6);
    }
}
