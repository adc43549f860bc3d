//! Analysis tools: amplification factors and stability regions of the integrators, energy
//! series and energy regression checks, log-log fits.

pub mod amplification;
pub mod energy_regression;
pub mod energy_series;
pub mod loglog_fit;
pub mod spectral_bound;

pub use amplification::StabilityModel;
pub use energy_regression::{
    assert_bounded, assert_decay_factor, assert_non_increasing, compare_series, EnergyGolden, EnergyRegressionError,
    EnergyTolerance, GoldenOutcome,
};
pub use energy_series::{EnergyQuantity, EnergySample, EnergySeries};
pub use loglog_fit::{fit_power_law, PowerLaw};
/// Complex numbers of the hλ-plane: `num_complex::Complex64`.
pub use num_complex::Complex64 as Complex;
pub use spectral_bound::SpectralBound;
