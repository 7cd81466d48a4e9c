//! Typed errors of the stability tool.

/// Why a stability evaluation could not be carried out.
///
/// A condition of eq. (10) that does not hold is *not* an error: it is reported in the
/// [`StabilityReport`](crate::StabilityReport).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StabilityError {
    /// An input is outside its allowed range.
    #[error("invalid input: {field} = {value}, allowed: {allowed}")]
    InvalidInput {
        /// Name of the field.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The plant model could not provide (finite, non-negative) coefficients at an operating point.
    #[error("no valid coefficients at pL = {load_pressure_pa} Pa, xv = {spool_m} m: {reason}")]
    Coefficients {
        /// Load pressure of the point (Pa).
        load_pressure_pa: f64,
        /// Signed spool displacement of the point (m).
        spool_m: f64,
        /// What was wrong.
        reason: String,
    },
}

/// `Ok(v)` when `v` is finite and `> 0`, otherwise an [`StabilityError::InvalidInput`].
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, StabilityError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(StabilityError::InvalidInput {
            field,
            value,
            allowed: "finite, > 0",
        })
    }
}

/// `Ok(v)` when `v` is finite and `>= 0`, otherwise an [`StabilityError::InvalidInput`].
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, StabilityError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(StabilityError::InvalidInput {
            field,
            value,
            allowed: "finite, >= 0",
        })
    }
}
