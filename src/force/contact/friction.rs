//! Smoothed Coulomb friction at a contact: bounded by μ·F_n, viscous at small slip speeds.

/// Friction at every contact: f = −μ·F_n·u/s with u = (I − nnᵀ)v the slip velocity (obstacles
/// are at rest), s = √(|u|² + v_ε²) and F_n = ψ′(p) the normal force of the penalty.
///
/// |f| < μ·F_n always (Coulomb's bound) and f → −(μF_n/v_ε)·u as |u| → 0: below the slip
/// speed v_ε friction is a stiff viscous drag, so a resting cloth creeps at ~v_ε·tanθ/μ on a
/// slope θ instead of sticking exactly (the smoothing of IPC's friction, Li et al. 2020 §5,
/// with √ instead of their polynomial mollifier). Dissipation function R = μF_n(s − v_ε),
/// f = −∂R/∂v, so an implicit step still minimises an incremental potential;
/// D = ∂f/∂v = −(μF_n/s)(P − uuᵀ/s²) with P = I − nnᵀ (symmetric, negative semi-definite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactFriction {
    /// Friction coefficient μ ≥ 0.
    pub coefficient: f64,
    /// Slip speed v_ε > 0 in m/s below which friction is viscous.
    pub slip_speed: f64,
}

impl ContactFriction {
    /// Friction with coefficient `mu` smoothed below `slip_speed` (m/s).
    pub fn new(mu: f64, slip_speed: f64) -> Self {
        Self { coefficient: mu, slip_speed }
    }
}

/// One contact's friction: the force, R, D and the exact ∂f/∂x.
pub(super) struct FrictionTerms<const D: usize> {
    pub force: [f64; D],
    pub dissipation: f64,
    pub damping: [[f64; D]; D],
    /// ∂f/∂x through F_n(x) and n(x): not symmetric.
    pub stiffness: [[f64; D]; D],
}

/// Friction at a contact with normal force `fn_` (N), normal stiffness `kn` = ψ″ (N/m), unit
/// normal `n`, curvature κ of ∇²φ = κ(I − nnᵀ) and particle velocity `v`.
///
/// ∂f/∂x = μψ″(u/s)nᵀ + (μF_nκ/s)(I − uuᵀ/s²)[(n·v)P + n uᵀ], from ∂F_n/∂x = −ψ″n and
/// ∂u/∂x = −κ[(n·v)P + n uᵀ].
#[inline]
pub(super) fn friction_terms<const D: usize>(
    fr: &ContactFriction,
    fn_: f64,
    kn: f64,
    n: &[f64; D],
    curvature: f64,
    v: &[f64; D],
) -> FrictionTerms<D> {
    let vn: f64 = (0..D).map(|r| n[r] * v[r]).sum();
    let u: [f64; D] = std::array::from_fn(|r| v[r] - vn * n[r]);
    let s = ((0..D).map(|r| u[r] * u[r]).sum::<f64>() + fr.slip_speed * fr.slip_speed).sqrt();
    let mu = fr.coefficient;
    let a = mu * fn_ / s;
    let force = std::array::from_fn(|r| -a * u[r]);
    let p = |r: usize, c: usize| if r == c { 1.0 } else { 0.0 } - n[r] * n[c];
    let damping = std::array::from_fn(|r| std::array::from_fn(|c| -a * (p(r, c) - u[r] * u[c] / (s * s))));
    // B = (n·v)P + n uᵀ; K = μψ″(u/s)nᵀ + (aκ)(I − uuᵀ/s²)·B.
    let b: [[f64; D]; D] = std::array::from_fn(|r| std::array::from_fn(|c| vn * p(r, c) + n[r] * u[c]));
    let stiffness = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            let projected: f64 =
                (0..D).map(|q| (if r == q { 1.0 } else { 0.0 } - u[r] * u[q] / (s * s)) * b[q][c]).sum();
            mu * kn * u[r] / s * n[c] + a * curvature * projected
        })
    });
    FrictionTerms { force, dissipation: mu * fn_ * (s - fr.slip_speed), damping, stiffness }
}
