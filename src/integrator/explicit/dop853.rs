use super::dop853_tableau::{A, B, BHH, C, ER};
use super::fsal::Fsal;
use crate::integrator::adaptive::ErrorNorm;
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::{Scheme, SchemeInfo, SchemeType, StepError, StepStats};
use crate::model::Model;
use crate::ode::OdeSystem;
use crate::state::State;

/// Dormand–Prince 8(5,3), Hairer's DOP853: twelve stages, order 8, with two embedded
/// estimates — e₅ = h·Σ erᵢkᵢ (fifth order) and e₃ = h·(Σ bᵢkᵢ − bhh₁k₁ − bhh₂k₉ − bhh₃k₁₂)
/// (third order) — combined as in `dop853.f` into
/// err = ‖e₅‖²/√(‖e₅‖² + 0.01·‖e₃‖²) (in the weighted RMS norm), which behaves like
/// O(h⁸): the controller's order is k = 8 (Hairer, Nørsett & Wanner, *Solving ODEs I*,
/// §II.10; coefficients in `dop853_tableau.rs`). F at the new point is evaluated lazily
/// as the next step's first stage (12 evaluations per accepted step, 11 per retry). Explicit: stable for
/// h·λ ≥ −6.0 on the real axis.
///
/// As a fixed step (see [`crate::integrator::fixed_step`]) it takes the eighth-order step and
/// ignores the estimates.
///
/// ```
/// use stiff::integrator::explicit::Dop853;
/// use stiff::prelude::*;
/// // x'' = −x: one fixed step of h = 0.5 from x = 1 is accurate to order 8.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let stats = sys.step(&mut Dop853::default(), 0.5).unwrap();
/// assert_eq!(stats.force_evaluations, 12);
/// assert!((sys.positions()[0][0] - 0.5f64.cos()).abs() < 1e-10);
/// ```
#[derive(Clone, Debug, Default)]
pub struct Dop853 {
    /// k₁ … k₁₂.
    k: [Vec<f64>; 12],
    stage: Vec<f64>,
    y0: Vec<f64>,
    /// The two estimates of the last attempt (without the factor h).
    e3: Vec<f64>,
    e5: Vec<f64>,
    h: f64,
    fsal: Fsal,
}

impl Dop853 {
    /// Attempts a step of `sys` from (t, y), writing the eighth-order result into `y`; the
    /// estimates are kept for [`Dop853::error_norm_with`] and, when asked for, e₅ is written
    /// into `error`. Returns the number of evaluations of F (11, or 12 when the first stage
    /// could not be reused).
    pub fn attempt_ode<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        error: Option<&mut [f64]>,
    ) -> usize {
        let n = y.len();
        for b in self.k.iter_mut().chain([&mut self.stage, &mut self.y0, &mut self.e3, &mut self.e5]) {
            if b.len() != n {
                b.resize(n, 0.0);
            }
        }
        self.y0.copy_from_slice(y);
        let mut evals = 11;
        if !self.fsal.holds(t, y) {
            sys.rhs(t, y, &mut self.k[0]);
            evals += 1;
            self.fsal.set(t, y);
        }
        for (s, (row, c)) in A.iter().zip(C).enumerate() {
            for i in 0..n {
                let mut acc = 0.0;
                for (j, a) in row.iter().enumerate() {
                    if *a != 0.0 {
                        acc += a * self.k[j][i];
                    }
                }
                self.stage[i] = self.y0[i] + h * acc;
            }
            sys.rhs(t + c * h, &self.stage, &mut self.k[s + 1]);
        }
        for (i, yi) in y.iter_mut().enumerate() {
            let (mut sum_b, mut sum_er) = (0.0, 0.0);
            for j in 0..12 {
                sum_b += B[j] * self.k[j][i];
                sum_er += ER[j] * self.k[j][i];
            }
            *yi = self.y0[i] + h * sum_b;
            self.e3[i] = sum_b - BHH[0] * self.k[0][i] - BHH[1] * self.k[8][i] - BHH[2] * self.k[11][i];
            self.e5[i] = sum_er;
        }
        self.h = h;
        if let Some(error) = error {
            for (e, e5) in error.iter_mut().zip(&self.e5) {
                *e = h * e5;
            }
        }
        evals
    }

    /// The combined error norm of the last attempt: with E₅ = ‖h·e₅‖ and E₃ = ‖h·e₃‖ in `norm`,
    /// E₅²/√(E₅² + 0.01·E₃²) (0 when both vanish; ∞ when a scaled error or its square
    /// overflows — a tiny atol such as 1e-300 — so the step is rejected instead of the ratio
    /// ∞/∞ = NaN failing it; NaN only when an estimate is NaN).
    pub fn error_norm_with(&self, norm: &ErrorNorm, y0: &[f64], y1: &[f64]) -> f64 {
        let (mut s3, mut s5) = (0.0, 0.0);
        for i in 0..norm.len() {
            let sc = norm.scale(i, y0[i], y1[i]);
            s3 += (self.e3[i] / sc).powi(2);
            s5 += (self.e5[i] / sc).powi(2);
        }
        if s3.is_nan() || s5.is_nan() {
            return f64::NAN;
        }
        if s3.is_infinite() || s5.is_infinite() {
            return f64::INFINITY;
        }
        let deno = s5 + 0.01 * s3;
        if deno <= 0.0 {
            return 0.0;
        }
        if deno.is_infinite() {
            return f64::INFINITY;
        }
        // Hairer: |h|·err5·√(1/(N·deno)) with err5, deno sums of squares (s5/√deno ≤ √deno
        // cannot overflow where N·deno could).
        let n = norm.counted().max(1) as f64;
        self.h.abs() * (s5 / deno.sqrt()) / n.sqrt()
    }

    /// The fifth- and third-order estimates of the last attempt, without the factor h.
    pub fn estimates(&self) -> (&[f64], &[f64]) {
        (&self.e5, &self.e3)
    }

    /// The step just attempted ends at (t, y): F there will be the next step's first stage,
    /// evaluated by that step (the pair is not first-same-as-last; a retry after a rejection
    /// reuses the first stage).
    pub fn commit(&mut self, _t: f64, _y: &[f64]) {
        self.fsal.clear();
    }

    /// Forgets the first stage.
    pub fn forget(&mut self) {
        self.fsal.clear();
    }
}

impl SchemeType for Dop853 {
    const INFO: SchemeInfo =
        SchemeInfo { estimate_order: Some(8), made_for_error_control: true, ..SchemeInfo::explicit("dop853", 8, None) };
    fn with_options(_: NewtonOptions) -> Self {
        Self::default()
    }
}

impl<const D: usize> Scheme<D> for Dop853 {
    fn info(&self) -> SchemeInfo {
        Self::INFO
    }
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        _error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let t = state.t;
        stats.force_evaluations += self.attempt_ode(model, t, state.y_mut(), h, None);
        Ok(())
    }
    fn error_norm(&self, norm: &ErrorNorm, _error: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        self.error_norm_with(norm, y0, y1)
    }
    fn accept(&mut self, state: &State<D>) {
        self.commit(state.t, state.y());
    }
    fn reset(&mut self) {
        self.forget();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = −y, y ∈ R².
    struct Decay;
    impl OdeSystem for Decay {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _: f64, y: &[f64], dydt: &mut [f64]) {
            dydt.iter_mut().zip(y).for_each(|(d, y)| *d = -y);
        }
    }

    #[test]
    fn an_error_scaled_beyond_the_largest_float_is_infinite_not_nan() {
        let mut scheme = Dop853::default();
        let mut y = [1.0, 0.0];
        scheme.attempt_ode(&mut Decay, 0.0, &mut y, 0.5, None);
        // atol 1e-300, rtol 0: every scale is 1e-300, the first component's estimates
        // (~1e-6 at h = 0.5) are ~1e294 scaled and their squares overflow (this was ∞/∞ = NaN).
        let norm = ErrorNorm::uniform(2, 0.0, 1e-300);
        assert_eq!(scheme.error_norm_with(&norm, &[1.0, 0.0], &y), f64::INFINITY);
        // The same step at a sane tolerance is finite and positive.
        let norm = ErrorNorm::uniform(2, 1e-6, 1e-6);
        let e = scheme.error_norm_with(&norm, &[1.0, 0.0], &y);
        assert!(e.is_finite() && e > 0.0, "{e}");
    }
}
