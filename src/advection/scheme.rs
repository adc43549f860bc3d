use super::{AdvectionError, VelocityField};
use crate::small_dense;

/// The schemes for ṗ = V(p, t), each applied to every particle independently.
///
/// Amplification on ṗ = λp (z = hλ), which on the rigid vortex (λ = ±iω) is the per-step
/// factor of the radius, |R(iωh)|: forward Euler 1 + z (radius ×√(1 + θ²), θ = ωh); explicit
/// midpoint 1 + z + z²/2 (×√(1 + θ⁴/4)); RK4 Σ_{k≤4} z^k/k! (×√(1 − θ⁶/72 + θ⁸/576));
/// backward Euler 1/(1 − z) (×1/√(1 + θ²), A- and L-stable).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AdvectionScheme {
    /// p₁ = p₀ + h·V(p₀, t₀). Order 1, one evaluation.
    ForwardEuler,
    /// p₁ = p₀ + h·V(p₀ + ½h·V(p₀, t₀), t₀ + ½h). Order 2, two evaluations.
    ExplicitMidpoint,
    /// Classical Runge–Kutta. Order 4, four evaluations.
    #[default]
    Rk4,
    /// p₁ = p₀ + h·V(p₁, t₀ + h), solved per particle by Newton on the D×D block
    /// I − h·∂V/∂p. Order 1; needs the field's Jacobian.
    BackwardEuler,
}

impl AdvectionScheme {
    /// Every scheme.
    pub const ALL: &'static [AdvectionScheme] =
        &[Self::ForwardEuler, Self::ExplicitMidpoint, Self::Rk4, Self::BackwardEuler];

    /// The kebab-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::ForwardEuler => "forward-euler",
            Self::ExplicitMidpoint => "explicit-midpoint",
            Self::Rk4 => "rk4",
            Self::BackwardEuler => "backward-euler",
        }
    }

    /// Parses a kebab-case name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|s| s.name() == name)
    }

    /// Global order of accuracy.
    pub fn order(self) -> usize {
        match self {
            Self::ForwardEuler | Self::BackwardEuler => 1,
            Self::ExplicitMidpoint => 2,
            Self::Rk4 => 4,
        }
    }

    /// Field evaluations per particle and step (backward Euler: one per Newton iteration).
    pub fn stages(self) -> usize {
        match self {
            Self::ForwardEuler | Self::BackwardEuler => 1,
            Self::ExplicitMidpoint => 2,
            Self::Rk4 => 4,
        }
    }

    /// True for the scheme that solves per-particle Newton systems.
    pub fn is_implicit(self) -> bool {
        self == Self::BackwardEuler
    }
}

impl std::fmt::Display for AdvectionScheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// True when every component is finite, without branches (x·0 is 0 for finite x, else NaN).
#[inline(always)]
fn finite<const D: usize>(v: &[f64; D]) -> bool {
    v.iter().fold(0.0, |s, c| s + c * 0.0) == 0.0
}

#[inline(always)]
fn axpy<const D: usize>(p: &[f64; D], s: f64, v: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|i| p[i] + s * v[i])
}

#[cold]
#[inline(never)]
fn bad_velocity<const D: usize>(particle: usize, t: f64, p: &[f64; D]) -> AdvectionError {
    AdvectionError::NonFiniteVelocity { particle, t, position: p.to_vec() }
}

#[cold]
#[inline(never)]
fn bad_result(particle: usize, t: f64) -> AdvectionError {
    AdvectionError::NonFiniteResult { particle, t }
}

/// V at a stage, or the error naming the particle.
#[inline(always)]
fn stage<const D: usize, F: VelocityField<D> + ?Sized>(
    field: &F,
    particle: usize,
    p: &[f64; D],
    t: f64,
) -> Result<[f64; D], AdvectionError> {
    let v = field.velocity(p, t);
    if finite(&v) {
        Ok(v)
    } else {
        Err(bad_velocity(particle, t, p))
    }
}

/// One explicit step of one particle, without branches. Returns the new position and a probe
/// that is non-finite when a stage velocity was (x·0 is NaN exactly for non-finite x): the
/// caller checks `position·0 + probe` per block. RK4 and forward Euler add every stage into
/// the result, so their probe is 0; the midpoint rule's first stage enters only through the
/// second stage's position, where a field could map NaN back to a finite velocity.
#[inline(always)]
pub(crate) fn explicit_step<const D: usize, F: VelocityField<D> + ?Sized>(
    scheme: AdvectionScheme,
    field: &F,
    p: &[f64; D],
    t: f64,
    h: f64,
) -> ([f64; D], f64) {
    match scheme {
        AdvectionScheme::ExplicitMidpoint => {
            let k1 = field.velocity(p, t);
            let k2 = field.velocity(&axpy(p, 0.5 * h, &k1), t + 0.5 * h);
            (axpy(p, h, &k2), k1.iter().fold(0.0, |s, c| s + c * 0.0))
        }
        AdvectionScheme::Rk4 => {
            let k1 = field.velocity(p, t);
            let k2 = field.velocity(&axpy(p, 0.5 * h, &k1), t + 0.5 * h);
            let k3 = field.velocity(&axpy(p, 0.5 * h, &k2), t + 0.5 * h);
            let k4 = field.velocity(&axpy(p, h, &k3), t + h);
            let sum: [f64; D] = std::array::from_fn(|i| k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            (axpy(p, h / 6.0, &sum), 0.0)
        }
        // Forward Euler (backward Euler never comes here).
        _ => (axpy(p, h, &field.velocity(p, t)), 0.0),
    }
}

/// Re-runs an explicit step with every stage checked, to name what went wrong for a particle
/// whose result was not finite.
#[cold]
#[inline(never)]
pub(crate) fn diagnose<const D: usize, F: VelocityField<D> + ?Sized>(
    scheme: AdvectionScheme,
    field: &F,
    particle: usize,
    p: &[f64; D],
    t: f64,
    h: f64,
) -> AdvectionError {
    let stages: &[(f64, f64)] = match scheme {
        AdvectionScheme::ExplicitMidpoint => &[(0.0, 0.0), (0.5, 0.5)],
        AdvectionScheme::Rk4 => &[(0.0, 0.0), (0.5, 0.5), (0.5, 0.5), (1.0, 1.0)],
        _ => &[(0.0, 0.0)],
    };
    // (c_i, a_{i,i−1}) of the scheme's stages: stage i is evaluated at p + a·h·k_{i−1}, t + c·h.
    let mut k = [0.0; D];
    for &(c, a) in stages {
        let q = axpy(p, a * h, &k);
        match stage(field, particle, &q, t + c * h) {
            Ok(v) => k = v,
            Err(e) => return e,
        }
    }
    bad_result(particle, t + h)
}

/// Accumulates x·0 into `probe` (stays 0 while every x is finite, else NaN).
#[inline(always)]
pub(crate) fn probe_add<const D: usize>(probe: &mut [f64; D], x: &[f64; D]) {
    for c in 0..D {
        probe[c] += x[c] * 0.0;
    }
}

/// True when a probe stayed 0.
#[inline(always)]
pub(crate) fn probe_ok<const D: usize>(probe: &[f64; D]) -> bool {
    finite(probe)
}

/// Backward Euler for one particle: Newton on G(q) = q − p − h·V(q, t + h) from q₀ = p, with
/// the block I − h·∂V/∂p solved directly. Converged when the residual |G(q)|∞ or the last
/// update's max-norm is at most `tolerance·max(1, |q|∞)` (the residual test saves the final
/// solve: for a linear field one solve and two evaluations). Returns the position, the number
/// of solves (Newton iterations) and of field evaluations.
#[inline(always)]
pub(crate) fn backward_euler<const D: usize, F: VelocityField<D> + ?Sized>(
    field: &F,
    particle: usize,
    p: &[f64; D],
    t: f64,
    h: f64,
    tolerance: f64,
    max_iterations: usize,
) -> Result<([f64; D], usize, usize), AdvectionError> {
    let t1 = t + h;
    let mut q = *p;
    let max_norm = |x: &[f64; D]| x.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    let mut update = f64::INFINITY;
    let mut solves = 0;
    loop {
        let v = stage(field, particle, &q, t1)?;
        let residual: [f64; D] = std::array::from_fn(|i| q[i] - p[i] - h * v[i]);
        let tol = tolerance * max_norm(&q).max(1.0);
        if max_norm(&residual) <= tol {
            return Ok((q, solves, solves + 1));
        }
        if solves == max_iterations {
            return Err(AdvectionError::NewtonNotConverged { particle, iterations: solves, update, tolerance: tol });
        }
        let Some(jac) = field.jacobian(&q, t1) else {
            return Err(AdvectionError::NoJacobian { particle });
        };
        if !jac.iter().all(finite) {
            return Err(AdvectionError::NonFiniteJacobian { particle, t: t1, position: q.to_vec() });
        }
        let block: [[f64; D]; D] =
            std::array::from_fn(|r| std::array::from_fn(|c| f64::from(u8::from(r == c)) - h * jac[r][c]));
        solves += 1;
        let Ok(delta) = small_dense::solve(block, residual) else {
            return Err(AdvectionError::SingularBlock { particle, iteration: solves, t: t1 });
        };
        for i in 0..D {
            q[i] -= delta[i];
        }
        update = max_norm(&delta);
        if update <= tolerance * max_norm(&q).max(1.0) {
            return if finite(&q) { Ok((q, solves, solves + 1)) } else { Err(bad_result(particle, t1)) };
        }
    }
}
