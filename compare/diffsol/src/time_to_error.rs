//! Time to reach an error level, read off a tolerance sweep.
//!
//! The measured (time, error) points of a sweep are reduced to their Pareto front (sorted by
//! time, each point more accurate than every cheaper one). The time to reach error e* is then
//! log-log interpolated between the cheapest front point with error ≤ e* and the front point
//! just cheaper than it:
//!
//! log t(e*) = log t₀ + (log e* − log e₀)·(log t₁ − log t₀)/(log e₁ − log e₀).
//!
//! When the cheapest run of the sweep already meets e*, its time is an upper bound (the true
//! time is no larger); when no run meets it, there is no figure.

/// A time read off a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeToError {
    /// Interpolated between two measured runs on either side of the error level.
    Interpolated(f64),
    /// The cheapest run of the sweep already met the level: an upper bound.
    AtMost(f64),
}

impl TimeToError {
    /// The time in s.
    pub fn seconds(self) -> f64 {
        match self {
            Self::Interpolated(t) | Self::AtMost(t) => t,
        }
    }

    /// `0.0123 s` or `≤ 0.0123 s`.
    pub fn label(self) -> String {
        match self {
            Self::Interpolated(t) => format!("{t:.4} s"),
            Self::AtMost(t) => format!("≤ {t:.4} s"),
        }
    }
}

/// The Pareto front of `(time, error)` points: sorted by time, strictly decreasing error.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<(f64, f64)> = points.iter().copied().filter(|(t, e)| t.is_finite() && e.is_finite()).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|q| p.1 < q.1) {
            front.push(p);
        }
    }
    front
}

/// The time to reach max error `target` from the sweep's `(time, error)` points (see the
/// module doc), or `None` when no point meets it.
pub fn time_to_error(points: &[(f64, f64)], target: f64) -> Option<TimeToError> {
    let front = pareto_front(points);
    let i = front.iter().position(|&(_, e)| e <= target)?;
    if i == 0 {
        return Some(TimeToError::AtMost(front[0].0));
    }
    let ((t0, e0), (t1, e1)) = (front[i - 1], front[i]);
    if e1 <= 0.0 || t0 <= 0.0 {
        return Some(TimeToError::Interpolated(t1));
    }
    let s = (target.ln() - e0.ln()) / (e1.ln() - e0.ln());
    Some(TimeToError::Interpolated((t0.ln() + s * (t1.ln() - t0.ln())).exp()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_drops_dominated_points() {
        let front = pareto_front(&[(1.0, 1e-2), (0.5, 1e-1), (2.0, 1e-2), (3.0, 1e-4), (0.7, 1e-1)]);
        assert_eq!(front, vec![(0.5, 1e-1), (1.0, 1e-2), (3.0, 1e-4)]);
    }

    #[test]
    fn interpolates_a_power_law_exactly() {
        // t = e^(-1/2): log-log interpolation is exact on a power law (to rounding).
        let points: Vec<(f64, f64)> = [1e-2, 1e-4, 1e-6].iter().map(|&e: &f64| (e.powf(-0.5), e)).collect();
        let t = time_to_error(&points, 1e-3).unwrap();
        assert!(matches!(t, TimeToError::Interpolated(_)));
        assert!((t.seconds() - 1e-3f64.powf(-0.5)).abs() < 1e-9 * t.seconds());
    }

    #[test]
    fn cheapest_run_meeting_the_level_is_an_upper_bound() {
        assert_eq!(time_to_error(&[(0.1, 1e-6), (0.2, 1e-8)], 1e-3), Some(TimeToError::AtMost(0.1)));
        assert_eq!(time_to_error(&[(0.1, 1e-2), (0.2, 1e-3)], 1e-5), None);
    }
}
