//! The one error for a configuration value that a driver or mapping cannot work with.

/// A configuration value that cannot be used, with the field it came from.
///
/// Raised when a driver or mapping is built, never later: a built value is valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid {field}: {reason}")]
pub struct ConfigError {
    /// The field, named as in the config struct (e.g. `vref_volts`).
    pub field: &'static str,
    /// What is wrong with it, including the offending value.
    pub reason: String,
}

impl ConfigError {
    /// An error for `field` with `reason`.
    pub fn new(field: &'static str, reason: impl Into<String>) -> Self {
        Self {
            field,
            reason: reason.into(),
        }
    }

    /// Checks that `value` is finite and strictly positive.
    pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, Self> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(Self::new(
                field,
                format!("must be finite and positive, got {value}"),
            ))
        }
    }
}
