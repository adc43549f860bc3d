//! The linearized tension of a spring's geometric stiffness (a mixed, primal–dual Newton
//! model of nearly inextensible springs; see [`crate::force::Force::set_tension_reference`]).
//!
//! A spring's stiffness block is −∂f_i/∂x_i = k·n̂n̂ᵀ + (τ/ℓ)(I − n̂n̂ᵀ) with τ = k(ℓ − L) its
//! tension. Newton on the primal problem takes τ at the current iterate, where a transverse
//! move δ of the previous Newton step has stretched the spring to second order,
//! ℓ − ℓ̄ ≈ |δ|²/(2ℓ̄): with k large that spurious tension is huge, and the next model is
//! too stiff transversally. The mixed formulation carries the tension as an unknown
//! λ = k(ℓ − L); eliminating its Newton update gives the same system as primal Newton, with
//! the same right-hand side (the primal residual), except that the geometric term uses the
//! tension *linearized* along the last step, λ = k(n̄·d − L) with n̄ the direction at the
//! previous iterate x̄ and d = x_i − x_j the current spring vector (n̄·d = ℓ̄ + n̄·(d − d̄)).
//! Nocedal & Wright, *Numerical Optimization* (2nd ed.), §17.1, eqs. 17.19–17.20, for the
//! penalty method; Tournier et al., *Stable Constrained Dynamics*, ACM TOG 34(4), 2015, for
//! springs as compliant constraints. At a root the iterates stop moving, n̄ → n̂ and λ → τ: the
//! Jacobian error is O(k·|Δx|²), and Newton keeps its quadratic local convergence.
//!
//! The directions are stored flat, D per spring, in a buffer sized once (no allocation per
//! iteration).

use super::math::{dot, sub};
use super::HookeanSpring;

/// The reference directions n̄ of a spring set's geometric stiffness, and whether in use.
#[derive(Clone, Debug, Default)]
pub(crate) struct TensionReference {
    /// n̄ of each spring (D numbers a spring; zero for coincident reference endpoints).
    directions: Vec<f64>,
    active: bool,
}

impl TensionReference {
    /// Takes every spring's direction at `x_ref` (all particles) as the reference.
    pub(crate) fn set<const D: usize>(&mut self, springs: &[HookeanSpring], x_ref: &[[f64; D]]) {
        self.directions.resize(D * springs.len(), 0.0);
        for (e, s) in springs.iter().enumerate() {
            let d = sub(&x_ref[s.i], &x_ref[s.j]);
            let l = dot(&d, &d).sqrt();
            let inv = if l > 0.0 { 1.0 / l } else { 0.0 };
            for (n, dr) in self.directions[D * e..D * (e + 1)].iter_mut().zip(d) {
                *n = dr * inv;
            }
        }
        self.active = true;
    }

    /// Back to the tension at the current point.
    pub(crate) fn clear(&mut self) {
        self.active = false;
    }

    /// The coefficient c of the geometric term k·c·(I − n̂n̂ᵀ) of spring `e` with spring vector
    /// `d` of length ℓ = 1/`inv_l`. Without a reference (or when the reference endpoints
    /// coincided) the current one, c = 1 − L/ℓ. With one, a stretched spring (c > 0) takes
    /// max((n̄·d − L)/ℓ, 0) ∈ [0, c] — its linearized tension, never a compression the spring
    /// does not have — and a compressed one keeps its c < 0: the matrix is never less definite
    /// than the primal one (a mixed model that made compressions of stretched springs led
    /// Newton on the damped 32×32 cloth into indefinite iterates whose directions ascended Φ).
    #[inline]
    pub(crate) fn cross<const D: usize>(&self, e: usize, s: &HookeanSpring, d: &[f64; D], inv_l: f64) -> f64 {
        let current = 1.0 - s.rest_length * inv_l;
        if self.active && current > 0.0 {
            let n: [f64; D] = std::array::from_fn(|r| self.directions[D * e + r]);
            if n.iter().any(|&c| c != 0.0) {
                return ((dot(&n, d) - s.rest_length) * inv_l).max(0.0);
            }
        }
        current
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spring(rest_length: f64) -> HookeanSpring {
        HookeanSpring { i: 0, j: 1, stiffness: 1e6, rest_length, damping: 0.0 }
    }

    #[test]
    fn the_reference_gives_the_linearized_tension_and_the_current_one_at_itself() {
        let s = spring(1.0);
        let mut t = TensionReference::default();
        // Without a reference: the current coefficient 1 − L/ℓ.
        let d = [0.0, 1.1, 0.0];
        assert_eq!(t.cross(0, &s, &d, 1.0 / 1.1), 1.0 - 1.0 / 1.1);
        // Reference along y with length 1.05; the spring then moves transversally by 0.3.
        t.set(&[s], &[[0.0, 1.05, 0.0], [0.0; 3]]);
        let moved = [0.3, 1.05, 0.0];
        let l: f64 = (0.3f64 * 0.3 + 1.05 * 1.05).sqrt();
        // Linearized tension: n̄·d − L = 0.05 (the second-order stretch ℓ − 1.05 ≈ 0.042 left out).
        let c = t.cross(0, &s, &moved, 1.0 / l);
        assert!((c - 0.05 / l).abs() < 1e-15, "{c}");
        assert!(c < 1.0 - 1.0 / l);
        // A reference at the current point is the current coefficient.
        t.set(&[s], &[moved, [0.0; 3]]);
        let exact = 1.0 - 1.0 / l;
        assert!((t.cross(0, &s, &moved, 1.0 / l) - exact).abs() < 1e-15);
        // Cleared: the current coefficient again.
        t.clear();
        assert_eq!(t.cross(0, &s, &moved, 1.0 / l), exact);
    }

    #[test]
    fn a_stretched_spring_is_never_made_compressed_and_a_compressed_one_is_unchanged() {
        let s = spring(1.0);
        let mut t = TensionReference::default();
        // Stretched to 1.01 but turned by 90° from its reference: n̄·d − L = −1, clamped to 0.
        t.set(&[s], &[[1.0, 0.0, 0.0], [0.0; 3]]);
        assert_eq!(t.cross(0, &s, &[0.0, 1.01, 0.0], 1.0 / 1.01), 0.0);
        // Compressed (ℓ = 0.9 < L): the current, negative coefficient, whatever the reference.
        assert_eq!(t.cross(0, &s, &[0.9, 0.0, 0.0], 1.0 / 0.9), 1.0 - 1.0 / 0.9);
        // Coincident reference endpoints carry no direction: the current coefficient.
        t.set(&[s], &[[0.0; 3], [0.0; 3]]);
        assert_eq!(t.cross(0, &s, &[0.0, 1.01, 0.0], 1.0 / 1.01), 1.0 - 1.0 / 1.01);
    }
}
