//! Amplification of each integrator on the linear test problem, for stability regions and
//! exact energy factors.
//!
//! For a scheme and z = hλ, ρ(z) is the spectral radius of the scheme's step map on the real
//! 2-D system x'' + c·x' + ω²x = 0 whose eigenvalues are λ and λ̄ (ω² = |λ|², c = −2 Re λ).
//! For a Runge–Kutta-type scheme with stability function R this is |R(z)| (Hairer & Wanner,
//! *Solving ODEs II*, §IV.2); for a linear multistep scheme it is the largest root of
//! ρ(ξ) − z·σ(ξ) (ibid. §V.1); partitioned second-order schemes (symplectic Euler, Verlet) are
//! given by their 2×2 step matrix in (x, h·v). The scheme is stable at z iff ρ(z) ≤ 1.
//! On the undamped oscillator (z = iθ) the energy per step is multiplied by ρ(iθ)², exactly
//! for the Runge–Kutta types (docs/oracles.md: forward Euler 1 + θ², backward Euler 1/(1 + θ²)) and
//! asymptotically for multistep ones (BDF2: the dominant root).
//!
//! The models are data on the scheme types ([`crate::integrator::SchemeInfo::linear_model`]);
//! this module evaluates them. Not covered: schemes without a model
//! ([`StabilityModel::for_kind`] returns `None`), and multistep schemes of more than two steps.

use crate::integrator::IntegratorKind;
pub use crate::integrator::{StabilityModel, StepMatrixFn};
use num_complex::Complex64 as Complex;

impl StabilityModel {
    /// The model of a registered scheme ([`crate::integrator::SchemeInfo::linear_model`]);
    /// `None` for a scheme this module has no closed form for.
    pub fn for_kind(kind: IntegratorKind) -> Option<Self> {
        kind.info().linear_model
    }

    /// ρ(z): the spectral radius of the step map at z = hλ (∞ at a pole).
    pub fn spectral_radius(&self, z: Complex) -> f64 {
        match *self {
            Self::Rational { numerator, denominator } => {
                let q = horner(z, denominator);
                if q.norm_sqr() == 0.0 {
                    f64::INFINITY
                } else {
                    (horner(z, numerator) / q).norm()
                }
            }
            Self::TwoStep { alpha, beta } => {
                let c: [Complex; 3] = std::array::from_fn(|j| Complex::new(alpha[j], 0.0) - z * beta[j]);
                quadratic_roots(c[2], c[1], c[0]).map_or(f64::INFINITY, |(a, b)| a.norm().max(b.norm()))
            }
            Self::Partitioned(matrix) => {
                let m = matrix(z.norm_sqr(), -2.0 * z.re);
                let (tr, det) = (m[0][0] + m[1][1], m[0][0] * m[1][1] - m[0][1] * m[1][0]);
                let (a, b) = quadratic_roots(Complex::new(1.0, 0.0), Complex::new(-tr, 0.0), Complex::new(det, 0.0))
                    .expect("leading coefficient is 1");
                a.norm().max(b.norm())
            }
        }
    }

    /// True when the step map is normal in the oscillator's energy norm, so that the energy
    /// ratio of consecutive steps is the same at every step (Runge–Kutta types).
    pub fn energy_factor_is_exact_per_step(&self) -> bool {
        matches!(self, Self::Rational { .. })
    }

    /// Energy factor per step on the undamped oscillator at θ = hω: ρ(iθ)².
    pub fn oscillator_energy_factor(&self, theta: f64) -> f64 {
        self.spectral_radius(Complex::new(0.0, theta)).powi(2)
    }

    /// θ* = sup{θ : ρ(iθ') ≤ 1 for all θ' ≤ θ} on the imaginary axis, so that an undamped
    /// linear system with top frequency ω_max is stable for h ≤ θ*/ω_max. `Some(0)` when the
    /// scheme grows for every θ > 0 (forward Euler, explicit midpoint: any θ* < 0.1 is reported
    /// as 0), `None` when no bound was found up to θ = 100 (A-stable schemes).
    pub fn imaginary_axis_limit(&self) -> Option<f64> {
        // Slack for the rounding of ρ at |μ| = 1 (symplectic maps have det exactly 1).
        let stable = |theta: f64| self.spectral_radius(Complex::new(0.0, theta)) <= 1.0 + 1e-9;
        let step = 1e-3;
        let mut theta = 0.0;
        while theta < 100.0 {
            if !stable(theta + step) {
                let (mut lo, mut hi) = (theta, theta + step);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if stable(mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                // A "limit" this small is growth of high order in θ (explicit midpoint:
                // ρ² = 1 + θ⁴/4) hidden by the slack, not a stability interval.
                return Some(if lo < 0.1 { 0.0 } else { lo });
            }
            theta += step;
        }
        None
    }
}

/// Σ cᵢ zⁱ (coefficients lowest degree first) by Horner's rule.
fn horner(z: Complex, coefficients: &[f64]) -> Complex {
    coefficients.iter().rev().fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c)
}

/// Roots of a·ξ² + b·ξ + c (the linear root when a = 0; `None` when a = b = 0).
fn quadratic_roots(a: Complex, b: Complex, c: Complex) -> Option<(Complex, Complex)> {
    if a.norm_sqr() == 0.0 {
        if b.norm_sqr() == 0.0 {
            return None;
        }
        let r = -c / b;
        return Some((r, r));
    }
    let disc = (b * b - a * c * 4.0).sqrt();
    // Pick the sign that avoids cancellation, then use Vieta for the other root.
    let q = if (b.conj() * disc).re >= 0.0 { (b + disc) * -0.5 } else { (b - disc) * -0.5 };
    if q.norm_sqr() == 0.0 {
        return Some((Complex::default(), Complex::default()));
    }
    Some((q / a, c / q))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(name: &str) -> StabilityModel {
        StabilityModel::for_kind(name.parse().expect("registered")).expect("has a model")
    }

    #[test]
    fn oscillator_energy_factors_match_oracles() {
        // docs/oracles.md closed forms; 1e-14 allows a few roundings.
        for theta in [0.1, 0.5, 1.0, 2.0] {
            let t2 = theta * theta;
            let fe = model("forward-euler").oscillator_energy_factor(theta);
            assert!((fe - (1.0 + t2)).abs() < 1e-14);
            let rk4 = model("rk4").oscillator_energy_factor(theta);
            assert!((rk4 - (1.0 - t2.powi(3) / 72.0 + t2.powi(4) / 576.0)).abs() < 1e-14);
            let mid = model("explicit-midpoint").oscillator_energy_factor(theta);
            assert!((mid - (1.0 + t2 * t2 / 4.0)).abs() < 1e-14);
        }
    }

    #[test]
    fn imaginary_axis_limits_match_oracles() {
        // Bisection to 2⁻⁶⁰ of the scan step; the symplectic slack 1e-9 in ρ moves θ* by ~1e-5
        // at a double root (ρ − 1 grows like √(θ − 2)).
        let se = model("symplectic-euler").imaginary_axis_limit().unwrap();
        assert!((se - 2.0).abs() < 1e-4, "{se}");
        let vv = model("velocity-verlet").imaginary_axis_limit().unwrap();
        assert!((vv - 2.0).abs() < 1e-4, "{vv}");
        let rk4 = model("rk4").imaginary_axis_limit().unwrap();
        assert!((rk4 - 2.0 * 2f64.sqrt()).abs() < 1e-6, "{rk4}");
        assert_eq!(model("forward-euler").imaginary_axis_limit(), Some(0.0));
        assert_eq!(model("explicit-midpoint").imaginary_axis_limit(), Some(0.0));
    }

    #[test]
    fn damped_symplectic_euler_matches_oracle_region() {
        // docs/oracles.md: stable iff h²ω² + 2hc < 4 and hc < 2; sample away from the boundary.
        let m = model("symplectic-euler");
        for (q, s) in [(1.0, 0.5), (3.0, 0.4), (3.5, 0.3), (1.0, 1.9), (0.2, 2.1)] {
            let stable = q + 2.0 * s < 4.0 && s < 2.0;
            // z with |z|² = q and −2 Re z = s.
            let re: f64 = -s / 2.0;
            let im = (q - re * re).max(0.0).sqrt();
            let rho = m.spectral_radius(Complex::new(re, im));
            assert_eq!(rho <= 1.0, stable, "q={q} s={s} rho={rho}");
        }
    }

    #[test]
    fn linear_models_agree_with_the_stability_classes() {
        use crate::integrator::Stability;
        // The class on each type and its model: |R| ≤ 1 on the imaginary axis for A-stable
        // schemes, and → 0 as z → −∞ for L-stable ones.
        for &kind in IntegratorKind::ALL {
            let (info, Some(m)) = (kind.info(), StabilityModel::for_kind(kind)) else { continue };
            let a_stable = (1..200).all(|k| m.spectral_radius(Complex::new(0.0, 0.1 * k as f64)) <= 1.0 + 1e-12)
                && m.spectral_radius(Complex::new(-1e3, 0.0)) <= 1.0;
            let r_inf = m.spectral_radius(Complex::new(-1e9, 0.0));
            match info.stability {
                Stability::Conditional => assert!(!a_stable, "{kind}"),
                Stability::AStable => assert!(a_stable && r_inf > 0.5, "{kind}"),
                // BDF2's roots shrink like |z|^(−1/2): 2.2e-5 at z = −1e9.
                Stability::LStable => assert!(a_stable && r_inf < 1e-4, "{kind}: {r_inf}"),
                Stability::AAlpha { .. } => assert!(!a_stable, "{kind}"),
            }
        }
    }

    #[test]
    fn bdf2_dominant_root_matches_oracle_table() {
        // docs/oracles.md table, given to 6 digits.
        for (theta, expected) in [(0.1, 0.999951), (0.5, 0.980895), (1.0, 0.871088), (2.0, 0.581002), (10.0, 0.090450)]
        {
            let f = StabilityModel::TwoStep { alpha: [0.5, -2.0, 1.5], beta: [0.0, 0.0, 1.0] }
                .oscillator_energy_factor(theta);
            assert!((f - expected).abs() < 1e-6, "θ={theta}: {f} vs {expected}");
        }
    }
}
