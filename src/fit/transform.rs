//! Reparametrizations that turn bounds into an unconstrained search: the optimizer moves θ,
//! the simulation sees p(θ).

/// How a parameter p is searched through an unconstrained θ, with p₀ its starting value and
/// θ = 0 at p₀ (so that every θ is of order one whatever the units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform {
    /// p = p₀ + s·θ with s = |p₀| (1 when p₀ = 0): no bound.
    Identity,
    /// p = p₀·e^θ: p keeps the sign of p₀ ≠ 0 and never crosses zero (stiffness, damping,
    /// masses, drag: log-stiffness). dp/dθ = p.
    Log,
    /// p = lower + (upper − lower)·σ(θ + θ₀), σ the logistic function, θ₀ such that p(0) = p₀:
    /// p stays strictly inside (lower, upper).
    Bounded {
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
}

impl Transform {
    /// Checks that `p0` can start this transform: nonzero for [`Transform::Log`], strictly
    /// inside the bounds (which must be finite and ordered) for [`Transform::Bounded`].
    pub fn check(self, p0: f64) -> Result<(), &'static str> {
        if !p0.is_finite() {
            return Err("the starting value is not finite");
        }
        match self {
            Self::Identity => Ok(()),
            Self::Log if p0 == 0.0 => Err("a log transform needs a nonzero starting value"),
            Self::Log => Ok(()),
            Self::Bounded { lower, upper } if !(lower.is_finite() && upper.is_finite() && lower < upper) => {
                Err("bounds must be finite with lower < upper")
            }
            Self::Bounded { lower, upper } if !(lower < p0 && p0 < upper) => {
                Err("the starting value must lie strictly inside the bounds")
            }
            Self::Bounded { .. } => Ok(()),
        }
    }

    /// p(θ) and dp/dθ.
    pub fn apply(self, theta: f64, p0: f64) -> (f64, f64) {
        match self {
            Self::Identity => {
                let s = if p0 == 0.0 { 1.0 } else { p0.abs() };
                (p0 + s * theta, s)
            }
            Self::Log => {
                let p = p0 * theta.exp();
                (p, p)
            }
            Self::Bounded { lower, upper } => {
                let w = upper - lower;
                let z = theta + logit((p0 - lower) / w);
                let s = logistic(z);
                (lower + w * s, w * s * (1.0 - s))
            }
        }
    }
}

fn logistic(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

fn logit(q: f64) -> f64 {
    (q / (1.0 - q)).ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_differences_and_theta_zero_is_the_start() {
        for (t, p0) in
            [(Transform::Identity, 3.0), (Transform::Log, 2e4), (Transform::Bounded { lower: 1.0, upper: 5.0 }, 2.0)]
        {
            t.check(p0).unwrap();
            assert!((t.apply(0.0, p0).0 - p0).abs() <= 1e-12 * p0.abs());
            for theta in [-1.3, 0.0, 0.7] {
                let (_, d) = t.apply(theta, p0);
                let e = 1e-6;
                let fd = (t.apply(theta + e, p0).0 - t.apply(theta - e, p0).0) / (2.0 * e);
                // Central differences: truncation e²·p‴/6 ≈ 1e-12·|p|, rounding 1e-16·|p|/e.
                assert!((fd - d).abs() <= 1e-8 * d.abs().max(1.0), "{t:?} at {theta}: {fd} vs {d}");
            }
        }
        assert!(Transform::Log.check(0.0).is_err());
        assert!(Transform::Bounded { lower: 0.0, upper: 1.0 }.check(1.0).is_err());
    }
}
