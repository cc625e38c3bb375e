//! Typed errors for everything a user can get wrong.

/// An error in user-supplied input. Infeasibility is *not* an error: see
/// [`crate::planner::PlanOutcome`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BattingError {
    /// A field has a value outside its domain (negative mass, `e` outside `[0, 1]`, NaN, ...).
    #[error("invalid `{field}`: {reason}")]
    InvalidField {
        /// Dotted path of the offending field, e.g. `object.mass`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A scenario or case could not be parsed (malformed, missing or unknown field).
    #[error("{0}")]
    Parse(String),
    /// A scenario name that is neither built in nor a file.
    #[error("unknown scenario `{name}` (built-ins: {known})")]
    UnknownScenario {
        /// The name asked for.
        name: String,
        /// The built-in names, comma separated.
        known: String,
    },
}

impl BattingError {
    /// Shorthand for [`BattingError::InvalidField`].
    pub fn field(field: impl Into<String>, reason: impl Into<String>) -> Self {
        BattingError::InvalidField {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Check that `value` is finite, naming `field` otherwise.
pub fn finite(field: &str, value: f64) -> Result<f64, BattingError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(BattingError::field(
            field,
            format!("must be finite, got {value}"),
        ))
    }
}

/// Check that `value` is finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<f64, BattingError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(BattingError::field(
            field,
            format!("must be positive, got {value}"),
        ))
    }
}

/// Check that `value` is finite and not negative.
pub fn non_negative(field: &str, value: f64) -> Result<f64, BattingError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(BattingError::field(
            field,
            format!("must not be negative, got {value}"),
        ))
    }
}

/// Check that both components of a pair are finite.
pub fn finite2(field: &str, value: [f64; 2]) -> Result<[f64; 2], BattingError> {
    if value.iter().all(|v| v.is_finite()) {
        Ok(value)
    } else {
        Err(BattingError::field(
            field,
            format!("must be finite, got {value:?}"),
        ))
    }
}

/// Check that a range `[lo, hi]` is finite and ordered.
pub fn range(field: &str, value: [f64; 2]) -> Result<[f64; 2], BattingError> {
    finite2(field, value)?;
    if value[0] < value[1] {
        Ok(value)
    } else {
        Err(BattingError::field(
            field,
            format!("must be an increasing range [lo, hi], got {value:?}"),
        ))
    }
}
