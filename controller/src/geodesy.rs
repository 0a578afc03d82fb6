//! WGS-84 geodesy and the paper's field coordinate system (FCS).
//!
//! Zhang et al. (2013): "A field coordinate system (FCS) was set up by rotating the
//! Latitude-Longitude coordinate system so that the line running from SW corner to SE corner
//! in a paddy field became the x-axis and the line from SW corner to NW corner became the
//! y-axis." This module makes that precise:
//!
//! 1. [`Llh`] ⇄ ECEF (Earth-centred, Earth-fixed) on the WGS-84 ellipsoid
//!    ([`ecef_from_llh`], [`llh_from_ecef`]).
//! 2. ECEF ⇄ a local East-North-Up tangent frame ([`EnuFrame`]) about the SW corner.
//! 3. ENU ⇄ the field frame ([`FieldFrame`]): a rotation about the local vertical so that
//!    `x` runs along SW→SE.
//!
//! # Why through ECEF
//! The tempting shortcut, "equirectangular" `east = N·cosφ₀·Δλ`, `north = M·Δφ`, ignores
//! that meridians converge (`cosφ` changes across the field) and that the Earth curves away
//! under a flat field. Over a 1 km × 1 km field at 35.5° N that is ≈12 cm of horizontal
//! error at the far corner — the size of the guidance errors the paper reports — whereas the
//! exact ECEF route costs a few more multiplications and is exact up to floating-point
//! rounding (a few 1e-9 m). The tests measure both.
//!
//! # Conventions
//! Angles are radians unless a name says `_deg`; lengths are metres. Longitude is not
//! wrapped on input (any finite value works); [`llh_from_ecef`] returns it in (−π, π].
//! The plain conversion functions never panic: a non-finite input yields a non-finite
//! output. The fallible constructors ([`FieldFrame::from_corners`], [`EnuFrame::try_new`],
//! [`Llh::validate`]) reject such inputs with a typed [`GeodesyError`].

use nalgebra::{Matrix3, Vector3};

/// WGS-84 semi-major axis (equatorial radius), metres.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening `f = (a − b) / a`.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS-84 semi-minor axis (polar radius) `b = a·(1 − f)`, metres.
pub const WGS84_B_M: f64 = WGS84_A_M * (1.0 - WGS84_F);
/// WGS-84 first eccentricity squared `e² = f·(2 − f)`.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// WGS-84 second eccentricity squared `e'² = e² / (1 − e²)`.
pub const WGS84_EP2: f64 = WGS84_E2 / (1.0 - WGS84_E2);

/// The smallest horizontal SW→SE distance (and SW→NW distance, and NW distance from the
/// SW→SE line) accepted by [`FieldFrame::from_corners`], metres. Below it the direction of
/// the x axis would be dominated by GNSS noise.
pub const MIN_CORNER_DISTANCE_M: f64 = 1.0;

/// Geodetic position on WGS-84.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Llh {
    /// Geodetic latitude, radians, positive north, in [−π/2, π/2].
    pub lat_rad: f64,
    /// Longitude, radians, positive east.
    pub lon_rad: f64,
    /// Height above the WGS-84 ellipsoid (not above the geoid / mean sea level), metres.
    pub height_m: f64,
}

impl Llh {
    /// Builds a position from degrees (as NMEA and survey data give them) and metres.
    pub fn from_deg(lat_deg: f64, lon_deg: f64, height_m: f64) -> Self {
        Self {
            lat_rad: lat_deg.to_radians(),
            lon_rad: lon_deg.to_radians(),
            height_m,
        }
    }

    /// Latitude in degrees.
    pub fn lat_deg(&self) -> f64 {
        self.lat_rad.to_degrees()
    }

    /// Longitude in degrees.
    pub fn lon_deg(&self) -> f64 {
        self.lon_rad.to_degrees()
    }

    /// Checks that every component is finite and the latitude lies in [−90°, 90°].
    ///
    /// Errors name the component as `"lat_rad"`, `"lon_rad"` or `"height_m"`.
    pub fn validate(&self) -> Result<(), GeodesyError> {
        validate_named(self, ["lat_rad", "lon_rad", "height_m"])
    }
}

/// What can go wrong when building a frame from user-supplied positions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeodesyError {
    /// A coordinate is NaN or infinite.
    #[error("{field} is not finite ({value})")]
    NonFinite {
        /// Which coordinate, e.g. `"se.lat_rad"`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A latitude lies outside [−90°, 90°].
    #[error("{field} = {value_deg}° is outside [-90°, 90°]")]
    LatitudeOutOfRange {
        /// Which coordinate, e.g. `"sw.lat_rad"`.
        field: &'static str,
        /// The offending latitude, degrees.
        value_deg: f64,
    },
    /// Two corners are (horizontally) too close together to define a direction.
    #[error("degenerate field corners: {what}")]
    DegenerateCorners {
        /// Human-readable description, naming the corners and the distance.
        what: String,
    },
    /// The NW corner lies on the wrong side of the SW→SE line (field `y` of NW ≤ 0): the
    /// corners were given in the wrong order or mirrored.
    #[error("NW corner is not to the left of SW→SE (its field y is {nw_y_m} m, must be > 0)")]
    NotRightHanded {
        /// The field `y` coordinate the NW corner would have, metres.
        nw_y_m: f64,
    },
}

fn validate_named(p: &Llh, names: [&'static str; 3]) -> Result<(), GeodesyError> {
    let [lat_name, lon_name, h_name] = names;
    for (field, value) in [
        (lat_name, p.lat_rad),
        (lon_name, p.lon_rad),
        (h_name, p.height_m),
    ] {
        if !value.is_finite() {
            return Err(GeodesyError::NonFinite { field, value });
        }
    }
    // A tiny tolerance so that `from_deg(90.0, ..)` (which rounds to slightly above π/2)
    // is accepted.
    if p.lat_rad.abs() > std::f64::consts::FRAC_PI_2 * (1.0 + 4.0 * f64::EPSILON) {
        return Err(GeodesyError::LatitudeOutOfRange {
            field: lat_name,
            value_deg: p.lat_deg(),
        });
    }
    Ok(())
}

/// Earth-centred, Earth-fixed coordinates of a geodetic position, metres.
///
/// The exact closed form: with the prime-vertical radius `N = a / √(1 − e²·sin²φ)`,
/// `x = (N + h)·cosφ·cosλ`, `y = (N + h)·cosφ·sinλ`, `z = (N·(1 − e²) + h)·sinφ`.
/// Never panics; non-finite input gives non-finite output.
pub fn ecef_from_llh(p: &Llh) -> Vector3<f64> {
    let (sin_lat, cos_lat) = p.lat_rad.sin_cos();
    let (sin_lon, cos_lon) = p.lon_rad.sin_cos();
    let n = WGS84_A_M / (1.0 - WGS84_E2 * sin_lat * sin_lat).sqrt();
    let r = (n + p.height_m) * cos_lat;
    Vector3::new(
        r * cos_lon,
        r * sin_lon,
        (n * (1.0 - WGS84_E2) + p.height_m) * sin_lat,
    )
}

/// Geodetic position of an ECEF point (inverse of [`ecef_from_llh`]).
///
/// Bowring's parametric-latitude iteration (Bowring 1976, iterated to convergence, which
/// takes two or three rounds), then the height from the well-conditioned form
/// `h = p·cosφ + z·sinφ − a·√(1 − e²·sin²φ)` (with `p = √(x² + y²)`), which has no
/// `1/cosφ` and so holds at the poles too and is insensitive to a latitude error to first
/// order. From −10 km to 1000 km of height (tested) the result reproduces the input to
/// floating-point rounding, ≈1e-9 m. Points on the polar axis get longitude 0;
/// the Earth's centre gives latitude +90° and `h = −b`. Never panics; a non-finite input
/// gives an all-NaN result. The longitude is in (−π, π].
pub fn llh_from_ecef(ecef: &Vector3<f64>) -> Llh {
    let (x, y, z) = (ecef.x, ecef.y, ecef.z);
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return Llh {
            lat_rad: f64::NAN,
            lon_rad: f64::NAN,
            height_m: f64::NAN,
        };
    }
    let lon_rad = y.atan2(x);
    let p = x.hypot(y);
    if p == 0.0 {
        // On the polar axis (or the centre): the latitude is ±90° exactly.
        let lat_rad = if z < 0.0 {
            -std::f64::consts::FRAC_PI_2
        } else {
            std::f64::consts::FRAC_PI_2
        };
        return Llh {
            lat_rad,
            lon_rad: 0.0,
            height_m: z.abs() - WGS84_B_M,
        };
    }
    let one_minus_f = 1.0 - WGS84_F;
    // Parametric (reduced) latitude β, first guess from the point's own direction.
    let (mut sin_beta, mut cos_beta) = normalise(z, one_minus_f * p);
    let mut lat_rad = 0.0;
    for _ in 0..8 {
        let num = z + WGS84_EP2 * WGS84_B_M * sin_beta * sin_beta * sin_beta;
        // Deep inside the Earth (within ~43 km of the axis near the equatorial plane) the
        // denominator can go negative; clamping keeps the latitude in [−π/2, π/2].
        let den = (p - WGS84_E2 * WGS84_A_M * cos_beta * cos_beta * cos_beta).max(0.0);
        let new_lat = num.atan2(den);
        let converged = (new_lat - lat_rad).abs() <= 1e-15;
        lat_rad = new_lat;
        if converged || !new_lat.is_finite() {
            break;
        }
        let (s, c) = new_lat.sin_cos();
        (sin_beta, cos_beta) = normalise(one_minus_f * s, c);
    }
    let (sin_lat, cos_lat) = lat_rad.sin_cos();
    let height_m =
        p * cos_lat + z * sin_lat - WGS84_A_M * (1.0 - WGS84_E2 * sin_lat * sin_lat).sqrt();
    Llh {
        lat_rad,
        lon_rad,
        height_m,
    }
}

/// `(s, c) / |(s, c)|`, as (sine, cosine) of the angle `atan2(s, c)`; `(0, 1)` for `(0, 0)`.
fn normalise(s: f64, c: f64) -> (f64, f64) {
    let r = s.hypot(c);
    if r > 0.0 {
        (s / r, c / r)
    } else {
        (0.0, 1.0)
    }
}

/// A local East-North-Up tangent frame about an origin.
///
/// ENU coordinates are the ECEF difference to the origin rotated into the origin's
/// east/north/up axes — exact for any point, not a flat-Earth (equirectangular)
/// approximation, which would be off by centimetres over a kilometre. "Up" is the
/// ellipsoid normal at the origin, so a point 1 km away on the ellipsoid is ≈8 cm *below*
/// the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnuFrame {
    origin: Llh,
    origin_ecef: Vector3<f64>,
    /// Rows are the east, north and up unit vectors in ECEF: `enu = R·(ecef − origin)`.
    ecef_to_enu: Matrix3<f64>,
}

impl EnuFrame {
    /// A frame about `origin`. Never panics; a non-finite origin gives a frame whose
    /// outputs are non-finite (use [`EnuFrame::try_new`] to reject it).
    pub fn new(origin: Llh) -> Self {
        let (sin_lat, cos_lat) = origin.lat_rad.sin_cos();
        let (sin_lon, cos_lon) = origin.lon_rad.sin_cos();
        #[rustfmt::skip]
        let ecef_to_enu = Matrix3::new(
            -sin_lon,            cos_lon,            0.0,
            -sin_lat * cos_lon, -sin_lat * sin_lon,  cos_lat,
             cos_lat * cos_lon,  cos_lat * sin_lon,  sin_lat,
        );
        Self {
            origin,
            origin_ecef: ecef_from_llh(&origin),
            ecef_to_enu,
        }
    }

    /// Like [`EnuFrame::new`], but first checks the origin with [`Llh::validate`].
    pub fn try_new(origin: Llh) -> Result<Self, GeodesyError> {
        origin.validate()?;
        Ok(Self::new(origin))
    }

    /// The origin the frame was built about.
    pub fn origin(&self) -> Llh {
        self.origin
    }

    /// The rotation from ECEF axes to ENU axes (rows: east, north, up unit vectors).
    pub fn rotation_ecef_to_enu(&self) -> Matrix3<f64> {
        self.ecef_to_enu
    }

    /// ENU coordinates `[east_m, north_m, up_m]` of an ECEF point.
    pub fn enu_from_ecef(&self, ecef: &Vector3<f64>) -> Vector3<f64> {
        self.ecef_to_enu * (ecef - self.origin_ecef)
    }

    /// ECEF coordinates of an ENU point.
    pub fn ecef_from_enu(&self, enu_m: &Vector3<f64>) -> Vector3<f64> {
        self.origin_ecef + self.ecef_to_enu.transpose() * enu_m
    }

    /// ENU coordinates `[east_m, north_m, up_m]` of a geodetic position.
    pub fn enu_from_llh(&self, p: &Llh) -> Vector3<f64> {
        self.enu_from_ecef(&ecef_from_llh(p))
    }

    /// Geodetic position of an ENU point.
    pub fn llh_from_enu(&self, enu_m: &Vector3<f64>) -> Llh {
        llh_from_ecef(&self.ecef_from_enu(enu_m))
    }
}

/// The field frame (the paper's FCS): origin at the SW corner, `x` along SW→SE in the
/// horizontal plane, `y` perpendicular to it towards NW, `z` up; metres.
///
/// Built on an [`EnuFrame`] about the SW corner: `x̂` is the horizontal (east, north) part
/// of the ENU vector SW→SE, normalised; `ŷ = up × x̂` (90° counter-clockwise from `x̂` seen
/// from above); `ẑ` is the ENU up. The NW corner is used only to check that it lies at
/// positive `y`. A field whose corners are not exactly orthogonal (they never are, being surveyed)
/// still gets an orthogonal frame with the x axis exact: SE maps to `(L, 0, Δh)` and NW to
/// `(small, W, Δh)`. A height difference between the corners does not tilt the frame: `z`
/// stays the local vertical, as the vehicle's heading and offsets are horizontal quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldFrame {
    enu: EnuFrame,
    /// Unit x axis in ENU, horizontal: `(east, north)` = `(sin az, cos az)`.
    x_east: f64,
    x_north: f64,
    x_axis_azimuth_rad: f64,
    se: Llh,
    nw: Llh,
}

impl FieldFrame {
    /// Builds the frame from the surveyed SW, SE and NW corners.
    ///
    /// # Errors
    /// - [`GeodesyError::NonFinite`] / [`GeodesyError::LatitudeOutOfRange`] for a bad
    ///   coordinate, naming it (e.g. `"nw.height_m"`).
    /// - [`GeodesyError::DegenerateCorners`] if SE or NW is horizontally closer than
    ///   [`MIN_CORNER_DISTANCE_M`] to SW, or NW is closer than that to the SW→SE line
    ///   (collinear corners).
    /// - [`GeodesyError::NotRightHanded`] if NW does not lie at positive field `y`
    ///   (checked before the distance to the line).
    pub fn from_corners(sw: Llh, se: Llh, nw: Llh) -> Result<Self, GeodesyError> {
        validate_named(&sw, ["sw.lat_rad", "sw.lon_rad", "sw.height_m"])?;
        validate_named(&se, ["se.lat_rad", "se.lon_rad", "se.height_m"])?;
        validate_named(&nw, ["nw.lat_rad", "nw.lon_rad", "nw.height_m"])?;
        let enu = EnuFrame::new(sw);
        let se_enu = enu.enu_from_llh(&se);
        let length_m = se_enu.x.hypot(se_enu.y);
        // The NaN checks cannot trigger for validated (finite) corners; they are belt and
        // braces so that no comparison silently accepts a NaN.
        if length_m.is_nan() || length_m < MIN_CORNER_DISTANCE_M {
            return Err(GeodesyError::DegenerateCorners {
                what: format!(
                    "SE is {length_m:.3} m horizontally from SW (minimum {MIN_CORNER_DISTANCE_M} m)"
                ),
            });
        }
        let nw_enu = enu.enu_from_llh(&nw);
        let width_m = nw_enu.x.hypot(nw_enu.y);
        if width_m.is_nan() || width_m < MIN_CORNER_DISTANCE_M {
            return Err(GeodesyError::DegenerateCorners {
                what: format!(
                    "NW is {width_m:.3} m horizontally from SW (minimum {MIN_CORNER_DISTANCE_M} m)"
                ),
            });
        }
        let frame = Self {
            enu,
            x_east: se_enu.x / length_m,
            x_north: se_enu.y / length_m,
            x_axis_azimuth_rad: se_enu.x.atan2(se_enu.y),
            se,
            nw,
        };
        let nw_y_m = frame.field_from_enu(&nw_enu).y;
        if nw_y_m.is_nan() || nw_y_m <= 0.0 {
            return Err(GeodesyError::NotRightHanded { nw_y_m });
        }
        if nw_y_m < MIN_CORNER_DISTANCE_M {
            return Err(GeodesyError::DegenerateCorners {
                what: format!(
                    "NW is only {nw_y_m:.3} m from the SW→SE line (minimum {MIN_CORNER_DISTANCE_M} m)"
                ),
            });
        }
        Ok(frame)
    }

    /// Field coordinates `[x_m, y_m, z_m]` of a geodetic position.
    pub fn field_from_llh(&self, p: &Llh) -> Vector3<f64> {
        self.field_from_enu(&self.enu.enu_from_llh(p))
    }

    /// Geodetic position of a field point.
    pub fn llh_from_field(&self, field_m: &Vector3<f64>) -> Llh {
        self.enu.llh_from_enu(&self.enu_from_field(field_m))
    }

    /// Field coordinates of an ENU point (ENU about the SW corner): a rotation about up.
    pub fn field_from_enu(&self, enu_m: &Vector3<f64>) -> Vector3<f64> {
        let (ex, nx) = (self.x_east, self.x_north);
        // x̂ = (ex, nx, 0), ŷ = up × x̂ = (−nx, ex, 0).
        Vector3::new(
            ex * enu_m.x + nx * enu_m.y,
            -nx * enu_m.x + ex * enu_m.y,
            enu_m.z,
        )
    }

    /// ENU coordinates (about the SW corner) of a field point.
    pub fn enu_from_field(&self, field_m: &Vector3<f64>) -> Vector3<f64> {
        let (ex, nx) = (self.x_east, self.x_north);
        Vector3::new(
            ex * field_m.x - nx * field_m.y,
            nx * field_m.x + ex * field_m.y,
            field_m.z,
        )
    }

    /// Azimuth of the x axis (SW→SE), radians clockwise from north, in (−π, π]
    /// (π/2 for a field whose south edge runs due east).
    pub fn x_axis_azimuth_rad(&self) -> f64 {
        self.x_axis_azimuth_rad
    }

    /// The ENU frame about the SW corner that the field frame is built on.
    pub fn enu(&self) -> &EnuFrame {
        &self.enu
    }

    /// The corners the frame was built from, `(sw, se, nw)`.
    pub fn corners(&self) -> (Llh, Llh, Llh) {
        (self.enu.origin(), self.se, self.nw)
    }

    /// Converts a heading measured clockwise from north (a compass / GNSS course) to the
    /// crate's field heading, clockwise from the field `+y` axis, wrapped to (−π, π].
    pub fn field_heading_from_azimuth(&self, azimuth_rad: f64) -> f64 {
        // Field +y has azimuth (x azimuth − 90°).
        wrap_pi(azimuth_rad - (self.x_axis_azimuth_rad - std::f64::consts::FRAC_PI_2))
    }

    /// Inverse of [`FieldFrame::field_heading_from_azimuth`]: azimuth in (−π, π].
    pub fn azimuth_from_field_heading(&self, heading_rad: f64) -> f64 {
        wrap_pi(heading_rad + self.x_axis_azimuth_rad - std::f64::consts::FRAC_PI_2)
    }
}

/// Wraps an angle to (−π, π]; non-finite input stays non-finite.
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// Mean Earth radius used only to turn angle errors into metres.
    const R_M: f64 = 6_371_000.0;

    /// Reference values computed with mpmath at 50 digits from exact decimal degrees:
    /// `(lat_rad, lon_rad, h_m, [x, y, z]_m)`, closed form on WGS-84. The radians are the
    /// exact conversions of 0°, 90°, −90°, (35.5°, 126.9°), (−33.8688°, 151.2093°),
    /// (60°, −45°), (89.9°, 10°), (−0.5°, −179.9°), (45°, 90°).
    #[rustfmt::skip]
    #[allow(clippy::excessive_precision, clippy::approx_constant)] // printed reference digits
    const REFERENCE: [(f64, f64, f64, [f64; 3]); 9] = [
        (0.0, 0.0, 0.0, [6378137.0, 0.0, 0.0]),
        (1.5707963267948966192, 0.0, 0.0, [0.0, 0.0, 6356752.3142451794976]),
        (-1.5707963267948966192, 0.0, 0.0, [0.0, 0.0, -6356752.3142451794976]),
        (0.61959188445798699981, 2.2148228207808042331, 30.0,
            [-3121245.8918322831126, 4157109.2208118040475, 3683185.3996315483542]),
        (-0.59112207369945549575, 2.639100144635861793, 58.0,
            [-4646093.4772883024828, 2553229.5358170715189, -3534404.7109103692317]),
        (1.0471975511965977462, -0.78539816339744830962, 4000.0,
            [2262108.5471389120615, -2262108.5471389120615, 5503941.2355537769331]),
        (1.5690509975429022897, 0.17453292519943295769, -100.0,
            [10999.532124756400814, 1939.5142887640626261, 6356642.5672616227277]),
        (-0.0087266462599716478846, -3.1398473243377989089, 1234.5,
            [-6379120.5028166031589, -11133.676920604677026, -55297.223187819164566]),
        (0.78539816339744830962, 1.5707963267948966192, 0.0,
            [0.0, 4517590.8788489310274, 4487348.4088659198169]),
    ];

    /// The closed form written out independently of the module (N from a² and b²).
    fn textbook_ecef(lat_deg: f64, lon_deg: f64, h: f64) -> [f64; 3] {
        let a = 6_378_137.0_f64;
        let b = a - a / 298.257_223_563;
        let phi = lat_deg * PI / 180.0;
        let lam = lon_deg * PI / 180.0;
        let n = a * a / (a * a * phi.cos().powi(2) + b * b * phi.sin().powi(2)).sqrt();
        [
            (n + h) * phi.cos() * lam.cos(),
            (n + h) * phi.cos() * lam.sin(),
            (n * (b * b) / (a * a) + h) * phi.sin(),
        ]
    }

    fn dist(a: &Vector3<f64>, b: &[f64; 3]) -> f64 {
        (a - Vector3::new(b[0], b[1], b[2])).norm()
    }

    #[test]
    fn geodesy_constants_match_published_values() {
        assert!((WGS84_B_M - 6_356_752.314_245_179).abs() < 1e-8);
        assert!((WGS84_E2 - 6.694_379_990_141_316e-3).abs() < 1e-17);
    }

    #[test]
    fn geodesy_ecef_known_answers() {
        let p = ecef_from_llh(&Llh::from_deg(0.0, 0.0, 0.0));
        assert_eq!(p, Vector3::new(6_378_137.0, 0.0, 0.0));
        let p = ecef_from_llh(&Llh::from_deg(0.0, 90.0, 0.0));
        assert!(dist(&p, &[0.0, 6_378_137.0, 0.0]) < 1e-9);
        let p = ecef_from_llh(&Llh::from_deg(90.0, 0.0, 0.0));
        assert!(dist(&p, &[0.0, 0.0, 6_356_752.314_245_179]) < 1e-8, "{p}");
        let p = ecef_from_llh(&Llh::from_deg(-90.0, 0.0, 100.0));
        assert!(dist(&p, &[0.0, 0.0, -6_356_852.314_245_179]) < 1e-8, "{p}");
    }

    #[test]
    fn geodesy_ecef_matches_high_precision_reference() {
        let mut max_err: f64 = 0.0;
        for (lat_rad, lon_rad, height_m, xyz) in REFERENCE {
            let p = Llh {
                lat_rad,
                lon_rad,
                height_m,
            };
            let err = dist(&ecef_from_llh(&p), &xyz);
            max_err = max_err.max(err);
            assert!(err < 3e-9, "{p:?}: {err} m");
        }
        eprintln!("ecef_from_llh vs 50-digit reference: max error {max_err:.3e} m");
    }

    #[test]
    fn geodesy_ecef_matches_independent_closed_form() {
        for (lat, lon, h) in [
            (35.5, 126.9, 30.0),
            (52.2, 0.12, 15.0),
            (-12.0, -77.0, 150.0),
        ] {
            let err = dist(
                &ecef_from_llh(&Llh::from_deg(lat, lon, h)),
                &textbook_ecef(lat, lon, h),
            );
            assert!(err < 1e-8, "({lat}, {lon}, {h}): {err} m");
        }
    }

    #[test]
    fn geodesy_llh_from_ecef_matches_high_precision_reference() {
        let mut max_err: f64 = 0.0;
        for (lat_rad, lon_rad, height_m, xyz) in REFERENCE {
            let p = llh_from_ecef(&Vector3::new(xyz[0], xyz[1], xyz[2]));
            let lat_err_m = (p.lat_rad - lat_rad).abs() * R_M;
            // Longitude is meaningless at the poles; weight it by the parallel's radius.
            let lon_err_m = wrap_pi(p.lon_rad - lon_rad).abs() * R_M * lat_rad.cos();
            let h_err_m = (p.height_m - height_m).abs();
            let err = lat_err_m.max(lon_err_m).max(h_err_m);
            max_err = max_err.max(err);
            assert!(
                err < 2e-9,
                "({lat_rad}, {lon_rad}, {height_m}): got {p:?}, {err} m"
            );
        }
        eprintln!("llh_from_ecef vs 50-digit reference: max error {max_err:.3e} m");
    }

    #[test]
    fn geodesy_llh_from_ecef_degenerate_points_do_not_panic() {
        let p = llh_from_ecef(&Vector3::new(0.0, 0.0, 6_356_752.314_245_179));
        assert_eq!(p.lat_rad, FRAC_PI_2);
        assert!(p.height_m.abs() < 1e-9);
        let p = llh_from_ecef(&Vector3::new(0.0, 0.0, -6_356_800.0));
        assert_eq!(p.lat_rad, -FRAC_PI_2);
        assert!((p.height_m - 47.685_754_821).abs() < 1e-6);
        let p = llh_from_ecef(&Vector3::zeros());
        assert!((p.height_m + WGS84_B_M).abs() < 1e-9);
        // Deep inside near the equatorial plane: still a latitude in range.
        for xyz in [[1000.0, 0.0, 1.0], [0.0, 30_000.0, -5.0], [1.0, 1.0, 1.0]] {
            let p = llh_from_ecef(&Vector3::new(xyz[0], xyz[1], xyz[2]));
            assert!(p.lat_rad.abs() <= FRAC_PI_2, "{p:?}");
            assert!(p.height_m.is_finite());
        }
        for xyz in [
            [f64::NAN, 0.0, 1.0],
            [0.0, 0.0, f64::INFINITY],
            [1e7, f64::NAN, 0.0],
        ] {
            let p = llh_from_ecef(&Vector3::new(xyz[0], xyz[1], xyz[2]));
            assert!(p.lat_rad.is_nan() && p.lon_rad.is_nan() && p.height_m.is_nan());
        }
        let x = ecef_from_llh(&Llh::from_deg(f64::NAN, 0.0, 0.0));
        assert!(x.iter().any(|c| c.is_nan()));
    }

    #[test]
    fn geodesy_llh_deg_accessors() {
        let p = Llh::from_deg(35.5, -126.9, 12.0);
        assert!((p.lat_deg() - 35.5).abs() < 1e-12);
        assert!((p.lon_deg() + 126.9).abs() < 1e-12);
        assert_eq!(p.height_m, 12.0);
    }

    #[test]
    fn geodesy_llh_validate() {
        assert!(Llh::from_deg(90.0, 720.0, -50.0).validate().is_ok());
        match Llh::from_deg(90.5, 0.0, 0.0).validate() {
            Err(GeodesyError::LatitudeOutOfRange { field, value_deg }) => {
                assert_eq!(field, "lat_rad");
                assert!((value_deg - 90.5).abs() < 1e-9);
            }
            other => panic!("{other:?}"),
        }
        match Llh::from_deg(1.0, f64::NAN, 0.0).validate() {
            Err(GeodesyError::NonFinite { field, value }) => {
                assert_eq!(field, "lon_rad");
                assert!(value.is_nan());
            }
            other => panic!("{other:?}"),
        }
        assert!(EnuFrame::try_new(Llh::from_deg(0.0, 0.0, f64::INFINITY)).is_err());
        assert!(EnuFrame::try_new(Llh::from_deg(0.0, 0.0, 0.0)).is_ok());
    }

    #[cfg(feature = "serde")]
    #[test]
    fn geodesy_llh_serde_round_trip() {
        let p = Llh::from_deg(35.5, 126.9, 30.0);
        let s = serde_json::to_string(&p).unwrap();
        assert!(s.contains("lat_rad"));
        let q: Llh = serde_json::from_str(&s).unwrap();
        assert_eq!(p, q);
    }

    #[test]
    fn geodesy_enu_rotation_is_orthonormal_and_right_handed() {
        let f = EnuFrame::new(Llh::from_deg(35.5, 126.9, 30.0));
        let r = f.rotation_ecef_to_enu();
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-15);
        assert!((r.determinant() - 1.0).abs() < 1e-15);
    }

    /// Points on the origin's meridian / parallel have ENU coordinates given by plane
    /// geometry of the meridian ellipse / parallel circle — a route independent of the
    /// 3-D rotation matrix.
    #[test]
    fn geodesy_enu_meridian_and_parallel_closed_forms() {
        let (lat0, lon0) = (35.5_f64, 126.9_f64);
        let f = EnuFrame::new(Llh::from_deg(lat0, lon0, 0.0));
        let e2 = WGS84_E2;
        let meridian = |phi: f64| {
            let n = WGS84_A_M / (1.0 - e2 * phi.sin().powi(2)).sqrt();
            (n * phi.cos(), n * (1.0 - e2) * phi.sin())
        };
        let phi0 = lat0.to_radians();
        let (p0, z0) = meridian(phi0);
        for dlat_deg in [0.001, 0.009, -0.009, 0.05] {
            let phi1 = (lat0 + dlat_deg).to_radians();
            let (p1, z1) = meridian(phi1);
            let north = -phi0.sin() * (p1 - p0) + phi0.cos() * (z1 - z0);
            let up = phi0.cos() * (p1 - p0) + phi0.sin() * (z1 - z0);
            let enu = f.enu_from_llh(&Llh::from_deg(lat0 + dlat_deg, lon0, 0.0));
            assert!(enu.x.abs() < 1e-9, "{enu}");
            assert!((enu.y - north).abs() < 1e-8, "{enu} vs {north}");
            assert!((enu.z - up).abs() < 1e-8, "{enu} vs {up}");
            assert!(enu.y.signum() == dlat_deg.signum() && enu.z < 0.0);
        }
        let radius = p0;
        for dlon_deg in [0.001, 0.011, -0.011, 0.05] {
            let dl = f64::to_radians(dlon_deg);
            let east = radius * dl.sin();
            let north = radius * phi0.sin() * (1.0 - dl.cos());
            let up = radius * phi0.cos() * (dl.cos() - 1.0);
            let enu = f.enu_from_llh(&Llh::from_deg(lat0, lon0 + dlon_deg, 0.0));
            assert!((enu.x - east).abs() < 1e-8, "{enu} vs {east}");
            assert!((enu.y - north).abs() < 1e-8, "{enu} vs {north}");
            assert!((enu.z - up).abs() < 1e-8, "{enu} vs {up}");
        }
    }

    /// The shortcut the module avoids, measured, so that the doc comment's claim is checked.
    #[test]
    fn geodesy_equirectangular_shortcut_is_off_by_centimetres_over_1_km() {
        let origin = Llh::from_deg(35.5, 126.9, 0.0);
        let f = EnuFrame::new(origin);
        let phi0 = origin.lat_rad;
        let n = WGS84_A_M / (1.0 - WGS84_E2 * phi0.sin().powi(2)).sqrt();
        let m = n * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * phi0.sin().powi(2));
        let mut max_err: f64 = 0.0;
        for i in 0..=10 {
            for j in 0..=10 {
                let target = Vector3::new(100.0 * f64::from(i), 100.0 * f64::from(j), 0.0);
                let p = f.llh_from_enu(&target);
                let east = n * phi0.cos() * (p.lon_rad - origin.lon_rad);
                let north = m * (p.lat_rad - phi0);
                let err = (east - target.x).hypot(north - target.y);
                max_err = max_err.max(err);
            }
        }
        eprintln!(
            "equirectangular shortcut over a 1 km field: max horizontal error {max_err:.4} m"
        );
        assert!(max_err > 0.01, "{max_err}");
    }

    #[test]
    fn geodesy_field_heading_azimuth_conversion() {
        let sw = Llh::from_deg(35.5, 126.9, 0.0);
        let enu = EnuFrame::new(sw);
        let se = enu.llh_from_enu(&Vector3::new(100.0, 0.0, 0.0));
        let nw = enu.llh_from_enu(&Vector3::new(0.0, 100.0, 0.0));
        let ff = FieldFrame::from_corners(sw, se, nw).unwrap();
        assert!((ff.x_axis_azimuth_rad() - FRAC_PI_2).abs() < 1e-9);
        // Field +y is north here, so field heading equals azimuth.
        assert!((ff.field_heading_from_azimuth(0.3) - 0.3).abs() < 1e-9);
        assert!((ff.azimuth_from_field_heading(-2.0) + 2.0).abs() < 1e-9);
        // At the ±π seam only the angle modulo 2π is defined.
        assert!(wrap_pi(ff.field_heading_from_azimuth(PI) - PI).abs() < 1e-9);
        assert_eq!(wrap_pi(-PI), PI);
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!(wrap_pi(f64::NAN).is_nan());
    }

    proptest! {
        #[test]
        fn geodesy_prop_llh_ecef_llh_round_trip(
            lat in -89.0..89.0_f64, lon in -180.0..180.0_f64, h in -100.0..5000.0_f64,
        ) {
            let p = Llh::from_deg(lat, lon, h);
            let q = llh_from_ecef(&ecef_from_llh(&p));
            // 1e-9 m of ground-track error ≈ 1.6e-16 rad; allow a few ulps.
            prop_assert!((q.lat_rad - p.lat_rad).abs() * R_M < 1e-8, "{p:?} -> {q:?}");
            let dlon = wrap_pi(q.lon_rad - p.lon_rad).abs();
            prop_assert!(dlon * R_M * p.lat_rad.cos() < 1e-8, "{p:?} -> {q:?}");
            prop_assert!((q.height_m - p.height_m).abs() < 1e-8, "{p:?} -> {q:?}");
        }

        #[test]
        fn geodesy_prop_ecef_llh_ecef_round_trip(
            lat in -90.0..=90.0_f64, lon in -180.0..180.0_f64, h in -10_000.0..1_000_000.0_f64,
        ) {
            let x = ecef_from_llh(&Llh::from_deg(lat, lon, h));
            let y = ecef_from_llh(&llh_from_ecef(&x));
            prop_assert!((x - y).norm() < 1e-8, "{x} -> {y}");
        }
    }
}
