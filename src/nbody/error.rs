use crate::model::SystemError;

/// An N-body problem that cannot be built as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NBodyError {
    /// A parameter is outside its range (or not finite).
    #[error("{name} = {value} must be {requirement}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The problem lives in 2 or 3 dimensions.
    #[error("N-body problems are built in 2 or 3 dimensions, not {dimension}")]
    UnsupportedDimension {
        /// The dimension asked for.
        dimension: usize,
    },
    /// Building the particle system failed.
    #[error(transparent)]
    System(#[from] SystemError),
}

impl NBodyError {
    /// `Ok` when `ok` holds and `value` is finite, else [`NBodyError::InvalidParameter`].
    pub(crate) fn check(name: &'static str, value: f64, ok: bool, requirement: &'static str) -> Result<(), Self> {
        if value.is_finite() && ok {
            Ok(())
        } else {
            Err(Self::InvalidParameter { name, value, requirement })
        }
    }
}
