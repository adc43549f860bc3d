//! Energy regression checks for users' own tests: compare a recorded [`EnergySeries`] with a
//! golden JSON file, or assert a decay rate or a bound.
//!
//! ```no_run
//! use stiff::analysis::{EnergyGolden, EnergySeries, EnergyTolerance};
//! # fn run() -> EnergySeries { EnergySeries::default() }
//! let series = run();
//! // Fails with the first sample that differs by more than 1e-9 J + 1e-9·|expected|.
//! EnergyGolden::check("tests/golden/my_scene.json", "my scene, rk4, h = 1e-3", &series,
//!     EnergyTolerance { absolute: 1e-9, relative: 1e-9 }).unwrap();
//! ```
//!
//! Set `STIFF_UPDATE_GOLDEN=1` to (re)write golden files instead of comparing; a missing golden
//! file is an error otherwise, so a test cannot pass by having nothing to compare with.

use std::path::{Path, PathBuf};

use super::energy_series::{EnergyQuantity, EnergySample, EnergySeries};

/// Accepted difference |actual − expected| ≤ absolute + relative·|expected|, per value.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyTolerance {
    /// Absolute part, in joules.
    pub absolute: f64,
    /// Relative part.
    pub relative: f64,
}

impl EnergyTolerance {
    /// True when `actual` is within tolerance of `expected`.
    pub fn accepts(&self, actual: f64, expected: f64) -> bool {
        (actual - expected).abs() <= self.absolute + self.relative * expected.abs()
    }
}

/// Why an energy check failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnergyRegressionError {
    /// The golden file could not be read or written.
    #[error("golden file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The golden file is not valid JSON of the expected shape.
    #[error("golden file {path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parse error.
        #[source]
        source: serde_json::Error,
    },
    /// No golden file exists (set STIFF_UPDATE_GOLDEN=1 to create it).
    #[error("golden file {path} does not exist (run with STIFF_UPDATE_GOLDEN=1 to create it)")]
    MissingGolden {
        /// The file.
        path: PathBuf,
    },
    /// The series have different lengths.
    #[error("series has {found} samples, golden has {expected}")]
    LengthMismatch {
        /// Golden length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// A sample is at another time.
    #[error("sample {index} is at t = {found}, golden at t = {expected}")]
    TimeMismatch {
        /// Sample index.
        index: usize,
        /// Golden time.
        expected: f64,
        /// Actual time.
        found: f64,
    },
    /// A value differs by more than the tolerance.
    #[error("sample {index} (t = {t}): {quantity} = {found:.12e} J, golden {expected:.12e} J (difference {diff:.3e} J > {allowed:.3e} J)")]
    Mismatch {
        /// Sample index.
        index: usize,
        /// Time of the sample.
        t: f64,
        /// Which value ("kinetic", "potential", "dissipated", "external_work").
        quantity: &'static str,
        /// Golden value.
        expected: f64,
        /// Actual value.
        found: f64,
        /// |found − expected|.
        diff: f64,
        /// The tolerance at this value.
        allowed: f64,
    },
    /// The measured per-step factor is off.
    #[error("{quantity:?} decays by {measured:.12} per sample, expected {expected:.12} ± {tolerance:.1e}")]
    DecayRate {
        /// The quantity checked.
        quantity: EnergyQuantity,
        /// Measured factor.
        measured: f64,
        /// Expected factor.
        expected: f64,
        /// Accepted absolute difference.
        tolerance: f64,
    },
    /// A value left its bounds.
    #[error("sample {index} (t = {t}): {quantity:?} = {value:.6e} J is outside [{lower:.6e}, {upper:.6e}] J")]
    OutOfBounds {
        /// Sample index.
        index: usize,
        /// Time.
        t: f64,
        /// The quantity checked.
        quantity: EnergyQuantity,
        /// Its value.
        value: f64,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The series is too short for the check.
    #[error("the series has {len} samples; the check needs at least {needed}")]
    TooShort {
        /// Samples present.
        len: usize,
        /// Samples needed.
        needed: usize,
    },
}

type Field = fn(&EnergySample) -> f64;

/// Compares `actual` with `expected` sample by sample (times to 1e-12 s, every energy within
/// `tol`). Returns the first difference.
pub fn compare_series(
    actual: &EnergySeries,
    expected: &EnergySeries,
    tol: EnergyTolerance,
) -> Result<(), EnergyRegressionError> {
    if actual.len() != expected.len() {
        return Err(EnergyRegressionError::LengthMismatch { expected: expected.len(), found: actual.len() });
    }
    for (index, (a, e)) in actual.samples.iter().zip(&expected.samples).enumerate() {
        // Times are sums of step sizes: equal up to a few roundings of t_end.
        if (a.t - e.t).abs() > 1e-12 * e.t.abs().max(1.0) {
            return Err(EnergyRegressionError::TimeMismatch { index, expected: e.t, found: a.t });
        }
        let fields: [(&'static str, Field); 4] = [
            ("kinetic", |s| s.kinetic),
            ("potential", |s| s.potential),
            ("dissipated", |s| s.dissipated),
            ("external_work", |s| s.external_work),
        ];
        for (quantity, get) in fields {
            let (found, want) = (get(a), get(e));
            if !tol.accepts(found, want) || !found.is_finite() {
                return Err(EnergyRegressionError::Mismatch {
                    index,
                    t: a.t,
                    quantity,
                    expected: want,
                    found,
                    diff: (found - want).abs(),
                    allowed: tol.absolute + tol.relative * want.abs(),
                });
            }
        }
    }
    Ok(())
}

/// A golden energy file: a description of the run and its series.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyGolden {
    /// What run produced the series (scene, integrator, step), for the reader of the file.
    pub description: String,
    /// The recorded series.
    pub series: EnergySeries,
}

/// What [`EnergyGolden::check`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoldenOutcome {
    /// The series matched the golden file.
    Matched,
    /// STIFF_UPDATE_GOLDEN was set and the file was written.
    Updated,
}

impl EnergyGolden {
    /// Reads a golden file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, EnergyRegressionError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| {
            if source.kind() == std::io::ErrorKind::NotFound {
                EnergyRegressionError::MissingGolden { path: path.into() }
            } else {
                EnergyRegressionError::Io { path: path.into(), source }
            }
        })?;
        serde_json::from_str(&text).map_err(|source| EnergyRegressionError::Json { path: path.into(), source })
    }

    /// Writes a golden file (pretty JSON; floats round-trip exactly).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), EnergyRegressionError> {
        let path = path.as_ref();
        let io = |source| EnergyRegressionError::Io { path: path.into(), source };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let text = serde_json::to_string_pretty(self).expect("plain data serializes");
        std::fs::write(path, text + "\n").map_err(io)
    }

    /// Compares `series` with the golden file at `path`, or writes it when the environment
    /// variable `STIFF_UPDATE_GOLDEN` is `1`.
    pub fn check(
        path: impl AsRef<Path>,
        description: &str,
        series: &EnergySeries,
        tol: EnergyTolerance,
    ) -> Result<GoldenOutcome, EnergyRegressionError> {
        if std::env::var("STIFF_UPDATE_GOLDEN").is_ok_and(|v| v == "1") {
            Self { description: description.into(), series: series.clone() }.save(path)?;
            return Ok(GoldenOutcome::Updated);
        }
        let golden = Self::load(path)?;
        compare_series(series, &golden.series, tol)?;
        Ok(GoldenOutcome::Matched)
    }
}

/// Checks that `q` changes by the factor `expected` between the last two samples, within
/// `tolerance` (absolute). Returns the measured factor.
pub fn assert_decay_factor(
    series: &EnergySeries,
    q: EnergyQuantity,
    expected: f64,
    tolerance: f64,
) -> Result<f64, EnergyRegressionError> {
    let measured = series.last_ratio(q).ok_or(EnergyRegressionError::TooShort { len: series.len(), needed: 2 })?;
    if (measured - expected).abs() <= tolerance {
        Ok(measured)
    } else {
        Err(EnergyRegressionError::DecayRate { quantity: q, measured, expected, tolerance })
    }
}

/// Checks that every sample of `q` lies in `[lower, upper]`.
pub fn assert_bounded(
    series: &EnergySeries,
    q: EnergyQuantity,
    lower: f64,
    upper: f64,
) -> Result<(), EnergyRegressionError> {
    for (index, s) in series.samples.iter().enumerate() {
        let value = q.of(s);
        if !(value >= lower && value <= upper) {
            return Err(EnergyRegressionError::OutOfBounds { index, t: s.t, quantity: q, value, lower, upper });
        }
    }
    Ok(())
}

/// Checks that `q` never rises above its first value by more than `slack` joules (an energy
/// that may only fall: dissipative schemes, damped scenes).
pub fn assert_non_increasing(
    series: &EnergySeries,
    q: EnergyQuantity,
    slack: f64,
) -> Result<(), EnergyRegressionError> {
    let first = series.samples.first().ok_or(EnergyRegressionError::TooShort { len: 0, needed: 1 })?;
    assert_bounded(series, q, f64::NEG_INFINITY, q.of(first) + slack)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(values: &[f64]) -> EnergySeries {
        EnergySeries {
            samples: values
                .iter()
                .enumerate()
                .map(|(i, &k)| EnergySample { t: i as f64, kinetic: k, ..Default::default() })
                .collect(),
        }
    }

    #[test]
    fn compare_reports_first_mismatch() {
        let tol = EnergyTolerance { absolute: 1e-3, relative: 0.0 };
        assert!(compare_series(&series(&[1.0, 2.0]), &series(&[1.0, 2.0005]), tol).is_ok());
        let err = compare_series(&series(&[1.0, 2.0, 3.0]), &series(&[1.0, 2.1, 3.5]), tol).unwrap_err();
        assert!(matches!(err, EnergyRegressionError::Mismatch { index: 1, quantity: "kinetic", .. }), "{err}");
        let err = compare_series(&series(&[1.0]), &series(&[1.0, 2.0]), tol).unwrap_err();
        assert!(matches!(err, EnergyRegressionError::LengthMismatch { expected: 2, found: 1 }));
    }

    #[test]
    fn decay_and_bounds() {
        let s = series(&[1.0, 0.5, 0.25]);
        assert!((assert_decay_factor(&s, EnergyQuantity::Kinetic, 0.5, 1e-12).unwrap() - 0.5).abs() < 1e-15);
        assert!(assert_decay_factor(&s, EnergyQuantity::Kinetic, 0.6, 1e-3).is_err());
        assert!(assert_non_increasing(&s, EnergyQuantity::Kinetic, 0.0).is_ok());
        let err = assert_non_increasing(&series(&[1.0, 1.5]), EnergyQuantity::Kinetic, 0.1).unwrap_err();
        assert!(matches!(err, EnergyRegressionError::OutOfBounds { index: 1, .. }));
    }

    #[test]
    fn golden_round_trip_and_missing_file() {
        let dir = std::env::temp_dir().join(format!("stiff-golden-{}", std::process::id()));
        let path = dir.join("g.json");
        let s = series(&[0.1 + 0.2, 1.0 / 3.0]);
        EnergyGolden { description: "test".into(), series: s.clone() }.save(&path).unwrap();
        let back = EnergyGolden::load(&path).unwrap();
        // Floats round-trip through serde_json exactly.
        assert_eq!(back.series, s);
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(matches!(EnergyGolden::load(&path), Err(EnergyRegressionError::MissingGolden { .. })));
    }
}
