use super::jacobian::AssembledJacobian;
use crate::integrator::implicit::FreeDofs;
use crate::integrator::StepStats;
use crate::model::Model;
use crate::state::State;

/// Power iterations of the first estimate (from a fixed start).
const FIRST_ITERATIONS: usize = 20;

/// Power iterations of later estimates, warm-started from the last eigenvector: the stiffest
/// mode moves slowly along a run.
const LATER_ITERATIONS: usize = 4;

/// An estimate of the spectral radius ρ of the Jacobian J = [[0, I], [M⁻¹K, M⁻¹D]] of a
/// particle system: what limits an explicit scheme's step to h ≤ R/ρ (R its stability radius).
///
/// ρ_K and ρ_D are the largest |eigenvalues| of M^(−½)·K·M^(−½) and M^(−½)·D·M^(−½), by power
/// iteration on the assembled K and D (Golub & Van Loan, *Matrix Computations*, §7.3);
/// a mode with those stiffness and damping rates has λ² − ρ_D·λ − ρ_K = 0 in magnitude, so
/// ρ = (ρ_D + √(ρ_D² + 4ρ_K))/2: √ρ_K for an undamped spring, ρ_D for an overdamped one.
/// The first estimate iterates `FIRST_ITERATIONS` times from an alternating start (which
/// weighs the high-frequency modes), later ones `LATER_ITERATIONS` times from the last
/// eigenvectors. Power iteration approaches ρ from below; the estimate is a rate, not a bound.
#[derive(Default)]
pub struct StiffnessEstimate {
    dofs: FreeDofs,
    jacobian: AssembledJacobian,
    x: Vec<f64>,
    v: Vec<f64>,
    wk: Vec<f64>,
    wd: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    inv_sqrt_mass: Vec<f64>,
    warm: bool,
}

impl StiffnessEstimate {
    /// Forgets the eigenvectors (the next estimate starts afresh).
    pub fn reset(&mut self) {
        self.warm = false;
    }

    /// ρ at (t, state): one assembly of K and D and a few products with each (counted in
    /// `stats`; the products are not).
    pub fn spectral_radius<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &State<D>,
        stats: &mut StepStats,
    ) -> f64 {
        if self.dofs.update(model) {
            self.warm = false;
        }
        let n = self.dofs.len();
        if n == 0 {
            return 0.0;
        }
        self.x.clear();
        self.x.extend_from_slice(state.positions_flat());
        self.v.clear();
        self.v.extend_from_slice(state.velocities_flat());
        self.jacobian.assemble(model, state.t, (&self.x, &self.v), stats);
        for b in [&mut self.u, &mut self.y, &mut self.inv_sqrt_mass] {
            b.resize(n, 0.0);
        }
        for (w, m) in self.inv_sqrt_mass.iter_mut().zip(self.dofs.masses()) {
            *w = 1.0 / m.sqrt();
        }
        let iterations = if self.warm { LATER_ITERATIONS } else { FIRST_ITERATIONS };
        if !self.warm || self.wk.len() != n {
            for w in [&mut self.wk, &mut self.wd] {
                w.clear();
                w.extend((0..n).map(|k| if (k / D).is_multiple_of(2) { 1.0 } else { -1.0 }));
            }
        }
        self.warm = true;
        let rho_k = self.power(iterations, false);
        let rho_d = if self.jacobian.has_damping() { self.power(iterations, true) } else { 0.0 };
        0.5 * (rho_d + (rho_d * rho_d + 4.0 * rho_k).sqrt())
    }

    /// |λ_max| of M^(−½)·K·M^(−½) (or of D) by `iterations` steps of power iteration on `wk`
    /// (or `wd`), which ends normalized.
    fn power(&mut self, iterations: usize, damping: bool) -> f64 {
        let mut w = std::mem::take(if damping { &mut self.wd } else { &mut self.wk });
        let mut lambda: f64 = 0.0;
        for _ in 0..iterations {
            let norm = w.iter().map(|a| a * a).sum::<f64>().sqrt();
            if !(norm > 0.0 && norm.is_finite()) {
                break;
            }
            for ((u, wk), s) in self.u.iter_mut().zip(&w).zip(&self.inv_sqrt_mass) {
                *u = s * wk / norm;
            }
            if damping {
                self.jacobian.mul_damping(&self.u, &mut self.y);
            } else {
                self.jacobian.mul_stiffness(&self.u, &mut self.y);
            }
            // w ← M^(−½)·K·u; λ = (w/‖w‖)·(M^(−½)KM^(−½))(w/‖w‖), the Rayleigh quotient.
            let mut dot = 0.0;
            for (((wk, y), s), u) in w.iter_mut().zip(&self.y).zip(&self.inv_sqrt_mass).zip(&self.u) {
                dot += u * y;
                *wk = s * y;
            }
            lambda = dot.abs();
        }
        if damping {
            self.wd = w;
        } else {
            self.wk = w;
        }
        if lambda.is_finite() {
            lambda
        } else {
            0.0
        }
    }
}
