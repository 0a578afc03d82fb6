//! Parameter validation errors.

/// A parameter value that the models cannot work with (negative mass, `n ≥ 3`, ...).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// The named parameter has an impossible value.
    #[error("parameter `{name}` = {value} is invalid: {reason}")]
    Invalid {
        /// Field name, e.g. `"mass_kg"`.
        name: &'static str,
        /// The offending value (as `f64`).
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
}

/// `Ok(())` when `ok`, else a [`ParamError::Invalid`] naming the field.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError::Invalid {
            name,
            value,
            reason,
        })
    }
}

/// Finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), ParamError> {
    check(
        name,
        value,
        value.is_finite() && value > 0.0,
        "must be finite and > 0",
    )
}

/// Finite and non-negative.
pub(crate) fn check_non_negative(name: &'static str, value: f64) -> Result<(), ParamError> {
    check(
        name,
        value,
        value.is_finite() && value >= 0.0,
        "must be finite and >= 0",
    )
}

/// Finite.
pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<(), ParamError> {
    check(name, value, value.is_finite(), "must be finite")
}

/// Replace a non-finite value: NaN by 0, ±∞ by the bound on that side, then clamp to `[lo, hi]`.
pub(crate) fn sanitize(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() {
        0.0_f64.clamp(lo, hi)
    } else {
        x.clamp(lo, hi)
    }
}
