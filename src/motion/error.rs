/// A prescribed motion that cannot be built as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MotionError {
    /// Keyframe interpolation needs at least two keys.
    #[error("keyframes need at least 2 keys, got {count}")]
    TooFewKeys {
        /// Number of keys given.
        count: usize,
    },
    /// The times and positions lists differ in length.
    #[error("{times} key times but {positions} key positions")]
    LengthMismatch {
        /// Number of times.
        times: usize,
        /// Number of positions.
        positions: usize,
    },
    /// Key times must be strictly increasing.
    #[error("key {index} has time {time}, not after key {} at time {previous}", index - 1)]
    NotIncreasing {
        /// Index of the offending key.
        index: usize,
        /// Time of the key before it.
        previous: f64,
        /// Its time.
        time: f64,
    },
    /// A parameter or key value is NaN or infinite.
    #[error("{what} {index}: {quantity} = {value} is not finite")]
    NonFinite {
        /// "key" or "parameter".
        what: &'static str,
        /// Index of the key (0 for a parameter).
        index: usize,
        /// Which quantity ("time", "position", "rate", …).
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A trajectory's velocity is not the derivative of its position ([`super::check_derivative`]).
    #[error(
        "at t = {t}, component {component}: velocity {velocity} but finite-difference derivative {finite_difference}"
    )]
    DerivativeMismatch {
        /// Where the mismatch was found.
        t: f64,
        /// Coordinate index.
        component: usize,
        /// The trajectory's velocity.
        velocity: f64,
        /// The central difference of its position.
        finite_difference: f64,
    },
}

impl MotionError {
    pub(crate) fn check_finite(
        what: &'static str,
        index: usize,
        quantity: &'static str,
        value: f64,
    ) -> Result<(), Self> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(Self::NonFinite { what, index, quantity, value })
        }
    }
}
