//! Analysis tools: amplification factors and stability regions of the integrators, energy
//! series and energy regression checks, log-log fits.

pub mod amplification;
pub mod complex;
pub mod energy_regression;
pub mod energy_series;
pub mod loglog_fit;
pub mod spectral_bound;

pub use amplification::{esdirk_stability, StabilityModel};
pub use complex::Complex;
pub use energy_regression::{
    assert_bounded, assert_decay_factor, assert_non_increasing, compare_series, EnergyGolden, EnergyRegressionError,
    EnergyTolerance, GoldenOutcome,
};
pub use energy_series::{EnergyQuantity, EnergySample, EnergySeries};
pub use loglog_fit::{fit_power_law, PowerLaw};
pub use spectral_bound::SpectralBound;
