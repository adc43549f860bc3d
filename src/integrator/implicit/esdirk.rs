use std::marker::PhantomData;

use super::common::{
    end_derivative, fit, free_accelerations, velocity_stage, write_end, write_estimate, ImplicitSolver, StartPoint,
};
use super::esdirk_tableau::{EsdirkTableau, MAX_STAGES};
use super::{NewtonOptions, NewtonSolver};
use crate::integrator::adaptive::AdaptiveOptions;
use crate::integrator::{Implicitness, Scheme, SchemeInfo, SchemeType, Stability, StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// An ESDIRK method: its tableau as data. One marker type per method makes each a scheme type
/// of its own ([`Esdirk`]`<M>`, e.g. [`super::TrBdf2`]); its facts follow from the tableau.
pub trait EsdirkMethod {
    /// The coefficients.
    const TABLEAU: &'static EsdirkTableau;
}

/// An ESDIRK scheme on the second-order system, each implicit stage solved by the
/// velocity-level Newton of [`crate::integrator::implicit`].
///
/// Stage i (i ≥ 2) of y = (x, v), F = (v, a):
///
/// X_i = x₀ + h·Σ_{j<i} a_ij·V_j + γh·V_i,  V_i = v₀ + h·Σ_{j<i} a_ij·A_j + γh·A_i,
/// A_i = M⁻¹f(X_i, V_i, t + c_i·h),
///
/// a Newton problem in V_i with A = M − γh·D − γ²h²·K — the same matrix for every stage,
/// since all diagonal coefficients are γ, so one factorization serves all stages of a step
/// (modified Newton; [`crate::integrator::StepStats::factorization_reuses`] counts the others)
/// and, under error control, later steps while h changes by at most 30 % (see
/// [`super::adaptive_newton_options`]). A_i = (V_i − v̂_i)/(γh) follows from the converged
/// stage without another evaluation. The first stage is y₀ itself, with a₀ carried over from the
/// previous step's last stage (stiffly accurate: y₁ is the last stage). Newton's guess for a
/// stage extrapolates the previous stages' accelerations. The estimate is
/// e = h·Σ(b_i − b̂_i)·(V_i, A_i), of the tableau's estimate order (not computed for a fixed
/// step). All tableaux here are L-stable (Kennedy & Carpenter, NASA/TM-2016-219173).
pub struct Esdirk<M> {
    solver: ImplicitSolver,
    x0: Vec<f64>,
    v0: Vec<f64>,
    start: StartPoint,
    /// V_i and A_i of the stages (stage 0: v₀, a₀).
    stage_v: [Vec<f64>; MAX_STAGES],
    stage_a: [Vec<f64>; MAX_STAGES],
    x_hat: Vec<f64>,
    v_base: Vec<f64>,
    x1: Vec<f64>,
    e_x: Vec<f64>,
    e_v: Vec<f64>,
    full: Vec<f64>,
    end: Vec<f64>,
    has_end: bool,
    /// The last attempt succeeded with free DOFs.
    attempted: bool,
    method: PhantomData<M>,
}

impl<M: EsdirkMethod> Default for Esdirk<M> {
    fn default() -> Self {
        Self::new(NewtonOptions::default())
    }
}

impl<M: EsdirkMethod> Esdirk<M> {
    /// The scheme with `newton` as the base of its Newton options (fixed-step use takes them as
    /// they are; error control adapts them, see [`super::adaptive_newton_options`]).
    pub fn new(newton: NewtonOptions) -> Self {
        Self {
            solver: ImplicitSolver::new(newton),
            x0: Vec::new(),
            v0: Vec::new(),
            start: StartPoint::default(),
            stage_v: Default::default(),
            stage_a: Default::default(),
            x_hat: Vec::new(),
            v_base: Vec::new(),
            x1: Vec::new(),
            e_x: Vec::new(),
            e_v: Vec::new(),
            full: Vec::new(),
            end: Vec::new(),
            has_end: false,
            attempted: false,
            method: PhantomData,
        }
    }

    /// The tableau.
    pub fn tableau(&self) -> &'static EsdirkTableau {
        M::TABLEAU
    }

    /// The Newton options.
    pub fn options(&self) -> &NewtonOptions {
        self.solver.newton.options()
    }

    /// Replaces the Newton options (drops the held factorization).
    pub fn set_options(&mut self, options: NewtonOptions) {
        self.solver.set_options(options);
    }

    /// The Newton solver.
    pub fn newton(&self) -> &NewtonSolver {
        &self.solver.newton
    }

    /// One attempt: the stages, the end values into `state`, the estimate into `error` when
    /// asked for.
    // Several parallel per-DOF arrays are combined: an index reads more clearly than zips.
    #[allow(clippy::needless_range_loop)]
    fn stages<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.has_end = false;
        self.attempted = false;
        let t = state.t;
        let newton = &mut self.solver.newton;
        let n = newton.prepare(model, state).len();
        if n == 0 {
            return Ok(());
        }
        let tab = M::TABLEAU;
        let s = tab.stages;
        fit(
            n,
            [&mut self.x0, &mut self.v0, &mut self.x_hat, &mut self.v_base, &mut self.x1, &mut self.e_x, &mut self.e_v],
        );
        fit(n, self.stage_v[..s].iter_mut().chain(self.stage_a[..s].iter_mut()));
        let dofs = newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        if !self.start.holds(t, &self.x0, &self.v0) {
            free_accelerations(model, state, dofs, &mut self.full, &mut self.stage_a[0]);
            stats.force_evaluations += 1;
            self.start.set(t, &self.x0, &self.v0);
        }
        self.stage_v[0].copy_from_slice(&self.v0);
        let gh = tab.gamma * h;
        for i in 1..s {
            let row = &tab.a[i];
            for k in 0..n {
                let (mut sx, mut sv) = (0.0, 0.0);
                for j in 0..i {
                    sx += row[j] * self.stage_v[j][k];
                    sv += row[j] * self.stage_a[j][k];
                }
                self.x_hat[k] = self.x0[k] + h * sx;
                self.v_base[k] = self.v0[k] + h * sv;
            }
            let problem = velocity_stage(t, h, t + tab.c[i] * h, &self.x_hat, gh, &self.v_base);
            // Newton starts from V_i = v̂_i + γh·Ã_i, Ã_i extrapolated linearly in c from the two
            // previous stage accelerations (the first implicit stage has only a₀): on the damped
            // chain this halves the Newton iterations per stage against starting from V_{i−1}.
            let extrapolate = i >= 2 && tab.c[i - 1] != tab.c[i - 2];
            let w = if extrapolate { (tab.c[i] - tab.c[i - 1]) / (tab.c[i - 1] - tab.c[i - 2]) } else { 0.0 };
            let guess = &mut self.stage_v[i];
            for k in 0..n {
                let (a1, a2) = (self.stage_a[i - 1][k], if extrapolate { self.stage_a[i - 2][k] } else { 0.0 });
                guess[k] = self.v_base[k] + gh * (a1 + w * (a1 - a2));
            }
            newton.solve(model, &problem, &self.stage_v[i], stats)?;
            let vi = &mut self.stage_v[i];
            vi.copy_from_slice(newton.solution());
            for k in 0..n {
                self.stage_a[i][k] = (vi[k] - self.v_base[k]) / gh;
            }
        }
        // Stiffly accurate: y₁ is the last stage.
        let last = s - 1;
        for k in 0..n {
            self.x1[k] = self.x_hat[k] + gh * self.stage_v[last][k];
        }
        let dofs = newton.dofs();
        write_end(state, dofs, &self.x1, &self.stage_v[last]);
        if let Some(error) = error {
            for k in 0..n {
                let (mut ex, mut ev) = (0.0, 0.0);
                for j in 0..s {
                    let d = tab.b[j] - tab.b_hat[j];
                    ex += d * self.stage_v[j][k];
                    ev += d * self.stage_a[j][k];
                }
                self.e_x[k] = h * ex;
                self.e_v[k] = h * ev;
            }
            write_estimate(dofs, &self.e_x, &self.e_v, error);
            end_derivative(model, state, t + h, dofs, &self.stage_a[last], &mut self.end);
            self.has_end = true;
        }
        self.attempted = true;
        Ok(())
    }
}

impl<M: EsdirkMethod> SchemeType for Esdirk<M> {
    const INFO: SchemeInfo = SchemeInfo {
        name: M::TABLEAU.name,
        order: M::TABLEAU.order,
        estimate_order: Some(M::TABLEAU.estimate_order),
        implicitness: Implicitness::Implicit,
        stability: Stability::LStable,
        linear_model: None,
        made_for_error_control: true,
    };
    fn with_options(newton: NewtonOptions) -> Self {
        Self::new(newton)
    }
}

impl<const D: usize, M: EsdirkMethod> Scheme<D> for Esdirk<M> {
    fn info(&self) -> SchemeInfo {
        Self::INFO
    }
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.stages(model, state, h, error, stats)
    }
    /// The last stage's acceleration is the next step's first.
    fn accept(&mut self, state: &State<D>) {
        if !self.attempted {
            return;
        }
        let last = M::TABLEAU.stages - 1;
        self.start.set(state.t, &self.x1, &self.stage_v[last]);
        self.stage_a.swap(0, last);
        self.attempted = false;
    }
    fn reject(&mut self) {
        self.has_end = false;
        self.attempted = false;
    }
    fn reset(&mut self) {
        self.start.clear();
        self.has_end = false;
        self.attempted = false;
        self.solver.newton.reset();
    }
    fn end_derivative(&self) -> Option<&[f64]> {
        self.has_end.then_some(&self.end[..])
    }
    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        self.solver.set_tolerances(options);
    }
    fn halving(&self) -> Option<usize> {
        self.solver.halving()
    }
}
