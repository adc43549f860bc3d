use super::bdf_history::{coefficients, gamma, DifferenceHistory, MAX_ORDER, NDF_KAPPA};
use super::common::{
    adaptive_newton_options, end_derivative, fit, free_accelerations, write_end, write_estimate, StartPoint,
};
use crate::integrator::adaptive::AdaptiveOptions;
use crate::integrator::implicit::{NewtonOptions, NewtonProblem, NewtonSolver};
use crate::integrator::{Implicitness, Scheme, SchemeInfo, SchemeType, Stability, StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// Most growth of the step in one change (SciPy's and ode15s' MAX_FACTOR).
const MAX_GROWTH: f64 = 10.0;

/// Least shrink after a rejection.
const MIN_SHRINK: f64 = 0.2;

/// Newton iterations per attempt (CVODE's maxcor is 3: a corrector that needs more is better
/// restarted with a fresh matrix or a smaller step).
const NEWTON_ITERATIONS: usize = 4;

/// Steps after which a nonlinear scene's factorization is refreshed even when Newton still
/// converges with it (CVODE's msbp is 20; at 50 the damped 100-particle chain at rtol 3.2e-8
/// takes the same 4 045 steps to the same error with 85 factorizations instead of 204, and
/// Newton's contraction test still refreshes a matrix that stops converging).
const REFACTOR_STEPS: usize = 50;

/// The corrector family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BdfFamily {
    /// Backward differentiation formulas (κ = 0).
    Bdf,
    /// Klopfenstein–Shampine numerical differentiation formulas (ode15s' default): the same
    /// work as BDF, error constants smaller by up to 26 % at orders 1–4.
    Ndf,
}

/// Variable-order (1–5), variable-step BDF or NDF in the quasi-constant-step form of Shampine &
/// Reichelt (*The MATLAB ODE Suite*, 1997; the difference history is in
/// `src/integrator/implicit/bdf_history.rs`), each step solved by the velocity-level Newton of
/// [`crate::integrator::implicit`].
///
/// With y = (x, v) the corrector d = (h/α_q)·F(y⁽⁰⁾ + d) − ψ has the position rows
/// x = x⁽⁰⁾ − ψ_x + c·v (c = h/α_q), so it is the Newton problem in the end velocities
/// M(v − v̄) − c·f(x̂ + c·v, v) = 0, x̂ = x⁽⁰⁾ − ψ_x, v̄ = v⁽⁰⁾ − ψ_v, whose matrix
/// A = M − c·D − c²·K is the exact reduction of the first-order Newton matrix I − c·J. The
/// predicted v⁽⁰⁾ is Newton's guess. The local error estimate is C_q·d.
///
/// **Factorizations** follow CVODE (Hindmarsh et al., *ACM TOMS* 31, 2005, §2.1): modified
/// Newton keeps the factorization across iterations and steps while c changes by at most 30 %
/// ([`NewtonOptions::reuse_step_ratio`]) and Newton contracts; it is refreshed after
/// `REFACTOR_STEPS` (50) steps on a nonlinear scene, and after a convergence failure with an old
/// factorization the attempt is retried at once with a fresh one (the driver shrinks h only if
/// that fails too). Linear scenes keep one factorization while c does not move. As in CVODE,
/// a step's Newton may end after its first update without a residual at the result, when the
/// contraction observed earlier with the held factorization bounds what the update leaves
/// ([`NewtonOptions::predicted_convergence`]): one force evaluation and one solve per step.
///
/// **Order and step** (Shampine & Reichelt §2.3): after q + 1 steps at the same h and order,
/// the errors of orders q − 1, q, q + 1 (C_{q−1}·D_q, C_q·d, C_{q+1}·D_{q+2}) give step factors
/// ‖e‖^(−1/(k+1)), and the order with the largest is taken (growth ≤ `MAX_GROWTH`). A
/// rejection shrinks h by safety·err^(−1/(q+1)) ≥ `MIN_SHRINK` and, from the second in a row,
/// lowers the order. A fresh start is order 1 with D₁ = h·F(y₀).
///
/// ```
/// use stiff::integrator::implicit::VariableBdf;
/// use stiff::prelude::*;
/// // x'' = −x from x = 1 at rest over one period 2π under error control at 10⁻⁸: the NDF
/// // climbs to high order and takes 128 steps (backward Euler, order 1, needs 33 065 at this
/// // tolerance), ending within 6.2e-7 of the exact x(2π) = 1.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0)?;
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring])))?;
/// let options = AdaptiveOptions::with_tolerances(1e-8, 1e-8);
/// let mut stepper = AdaptiveStepper::new(Box::new(VariableBdf::ndf()), options)?;
/// let stats = stepper.run_until(&mut sys, std::f64::consts::TAU, |_, _| {})?;
/// let error = (sys.positions()[0][0] - 1.0).abs();
/// assert!(error < 1e-5, "error {error:e}");
/// assert!(stats.accepted < 1000, "{} steps", stats.accepted);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct VariableBdf {
    family: BdfFamily,
    /// Orders allowed (fixed-order runs set both).
    min_order: usize,
    max_order: usize,
    newton: NewtonSolver,
    base: NewtonOptions,
    rtol: f64,
    atol_x: f64,
    atol_v: f64,
    history: DifferenceHistory,
    /// Order of the next attempt.
    order: usize,
    /// Accepted steps since the last change of h or order.
    equal_steps: usize,
    /// Consecutive error-test rejections.
    rejections: usize,
    /// Accepted steps since the last factorization.
    since_factorization: usize,
    /// Newton iterations of the last attempt.
    last_iterations: usize,
    start: StartPoint,
    gammas: [f64; MAX_ORDER + 1],
    x0: Vec<f64>,
    v0: Vec<f64>,
    a0: Vec<f64>,
    y0: Vec<f64>,
    f0: Vec<f64>,
    x_hat: Vec<f64>,
    v_bar: Vec<f64>,
    guess: Vec<f64>,
    /// y = (x, v) of the last attempt's result, its correction d and its accelerations.
    y1: Vec<f64>,
    d: Vec<f64>,
    a1: Vec<f64>,
    e_x: Vec<f64>,
    e_v: Vec<f64>,
    full: Vec<f64>,
    end: Vec<f64>,
    has_end: bool,
    /// The estimate of fixed steps (computed and ignored).
    error_buf: Vec<f64>,
    h_try: f64,
    /// The attempt's result is ready to be accepted.
    pending: bool,
    /// Newton's carried-rate convergence test ([`NewtonOptions::predicted_convergence`]).
    predicted: bool,
}

impl VariableBdf {
    /// The scheme of `family` with orders 1–5 and `newton` as the base of its Newton options.
    pub fn new(family: BdfFamily, newton: NewtonOptions) -> Self {
        Self {
            family,
            min_order: 1,
            max_order: MAX_ORDER,
            newton: NewtonSolver::new(newton),
            base: newton,
            rtol: 1e-6,
            atol_x: 1e-6,
            atol_v: 1e-6,
            history: DifferenceHistory::default(),
            order: 1,
            equal_steps: 0,
            rejections: 0,
            since_factorization: 0,
            last_iterations: 0,
            start: StartPoint::default(),
            gammas: std::array::from_fn(gamma),
            x0: Vec::new(),
            v0: Vec::new(),
            a0: Vec::new(),
            y0: Vec::new(),
            f0: Vec::new(),
            x_hat: Vec::new(),
            v_bar: Vec::new(),
            guess: Vec::new(),
            y1: Vec::new(),
            d: Vec::new(),
            a1: Vec::new(),
            e_x: Vec::new(),
            e_v: Vec::new(),
            full: Vec::new(),
            end: Vec::new(),
            has_end: false,
            error_buf: Vec::new(),
            h_try: 0.0,
            pending: false,
            predicted: true,
        }
    }

    /// NDF, orders 1–5 (the default of the `vbdf` registry entry).
    pub fn ndf() -> Self {
        Self::new(BdfFamily::Ndf, NewtonOptions::default())
    }

    /// BDF, orders 1–5.
    pub fn bdf() -> Self {
        Self::new(BdfFamily::Bdf, NewtonOptions::default())
    }

    /// Restricts the orders to `min..=max` (clamped to 1–5; `min = max` gives a fixed-order
    /// method, which starts at order 1 unless [`VariableBdf::seed_history`] gives it a history).
    pub fn with_orders(mut self, min: usize, max: usize) -> Self {
        self.max_order = max.clamp(1, MAX_ORDER);
        self.min_order = min.clamp(1, self.max_order);
        self
    }

    /// Whether a step's Newton solve may end after its first update by CVODE's carried-rate
    /// test, without a residual at the result ([`NewtonOptions::predicted_convergence`];
    /// default true: one force evaluation per step instead of two on the damped chains).
    pub fn with_predicted_convergence(mut self, on: bool) -> Self {
        self.predicted = on;
        self
    }

    /// The order the next attempt uses.
    pub fn current_order(&self) -> usize {
        self.order
    }

    /// The Newton solver.
    pub fn newton(&self) -> &NewtonSolver {
        &self.newton
    }

    fn kappa(&self, q: usize) -> f64 {
        match self.family {
            BdfFamily::Bdf => 0.0,
            BdfFamily::Ndf => NDF_KAPPA[q],
        }
    }

    /// Gives the scheme the values y_{n−1}, …, y_{n−q} (free DOFs, positions then velocities of
    /// each: `past[i] = (x, v)` at t − (i+1)·h) before the state the next attempt starts from,
    /// e.g. from a known solution: it then runs at order q = `past.len()` (within the allowed
    /// orders) with step h from the start.
    pub fn seed_history<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &State<D>,
        h: f64,
        past: &[(&[f64], &[f64])],
    ) {
        let n = self.newton.prepare(model, state).len();
        self.fit_buffers(n);
        let dofs = self.newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        self.start.set(state.t, &self.x0, &self.v0);
        let mut values: Vec<Vec<f64>> = Vec::with_capacity(past.len() + 1);
        values.push([&self.x0[..], &self.v0[..]].concat());
        for (x, v) in past {
            values.push([*x, *v].concat());
        }
        let refs: Vec<&[f64]> = values.iter().map(|v| &v[..]).collect();
        self.history.from_values(&refs, h);
        self.order = past.len().clamp(self.min_order, self.max_order);
        self.equal_steps = 0;
        self.rejections = 0;
    }

    fn fit_buffers(&mut self, n: usize) {
        fit(
            n,
            [
                &mut self.x0,
                &mut self.v0,
                &mut self.a0,
                &mut self.x_hat,
                &mut self.v_bar,
                &mut self.guess,
                &mut self.a1,
                &mut self.e_x,
                &mut self.e_v,
            ],
        );
        fit(2 * n, [&mut self.y0, &mut self.f0, &mut self.y1, &mut self.d]);
        if self.history.len() != 2 * n {
            self.history.resize(2 * n);
            self.start.clear();
        }
    }

    /// The weighted RMS norm of `e` over the free components, scales from y1 (as the driver's
    /// [`crate::integrator::adaptive::ErrorNorm`], whose counted components these are).
    fn norm(&self, e: impl Iterator<Item = f64>) -> f64 {
        let n = self.y1.len() / 2;
        let mut sum = 0.0;
        for (i, ei) in e.enumerate() {
            let atol = if i < n { self.atol_x } else { self.atol_v };
            let r = ei / (atol + self.rtol * self.y1[i].abs());
            sum += r * r;
        }
        if self.y1.is_empty() {
            0.0
        } else {
            (sum / self.y1.len() as f64).sqrt()
        }
    }

    // Several parallel per-DOF arrays are combined: an index reads more clearly than zips.
    #[allow(clippy::needless_range_loop)]
    fn attempt_step<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: &mut [f64],
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.has_end = false;
        self.pending = false;
        self.h_try = h;
        let t = state.t;
        let n = self.newton.prepare(model, state).len();
        if n == 0 {
            return Ok(());
        }
        self.fit_buffers(n);
        let dofs = self.newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        if !self.start.holds(t, &self.x0, &self.v0) {
            free_accelerations(model, state, dofs, &mut self.full, &mut self.a0);
            stats.force_evaluations += 1;
            self.y0[..n].copy_from_slice(&self.x0);
            self.y0[n..].copy_from_slice(&self.v0);
            self.f0[..n].copy_from_slice(&self.v0);
            self.f0[n..].copy_from_slice(&self.a0);
            self.history.start(&self.y0, &self.f0, h);
            self.order = self.min_order;
            self.equal_steps = 0;
            self.rejections = 0;
            self.start.set(t, &self.x0, &self.v0);
        }
        let q = self.order;
        self.history.rescale(q, h);
        let coef = coefficients(q, self.kappa(q));
        let c = h / coef.alpha;
        // y⁽⁰⁾ into y1 (d is formed from it after the solve), ψ into d.
        self.history.predict(q, coef.alpha, &self.gammas, &mut self.y1, &mut self.d);
        {
            let (pred_x, pred_v) = self.y1.split_at(n);
            let (psi_x, psi_v) = self.d.split_at(n);
            for (((xh, vb), (px, pv)), (sx, sv)) in
                self.x_hat.iter_mut().zip(&mut self.v_bar).zip(pred_x.iter().zip(pred_v)).zip(psi_x.iter().zip(psi_v))
            {
                *xh = px - sx;
                *vb = pv - sv;
            }
        }
        self.guess.copy_from_slice(&self.y1[n..]);
        let problem = NewtonProblem {
            t0: t,
            t_end: t + h,
            t_eval: t + h,
            x_hat: &self.x_hat,
            x_scale: c,
            v_hat: None,
            v_scale: 1.0,
            v_base: &self.v_bar,
            force_scale: c,
            single_iteration: false,
        };
        let nonlinear = !model.properties().linear;
        if nonlinear && self.since_factorization >= REFACTOR_STEPS {
            self.newton.reset();
            self.since_factorization = 0;
        }
        let (factorizations, iterations) = (stats.factorizations, stats.newton_iterations);
        let mut result = self.newton.solve(model, &problem, &self.guess, stats);
        let stale = stats.factorizations == factorizations && stats.newton_iterations > iterations;
        if stale
            && matches!(result, Err(StepError::NewtonNotConverged { .. } | StepError::NewtonUpdateNotConverged { .. }))
        {
            // Failed with an old factorization: CVODE refreshes it and retries the same step.
            self.newton.reset();
            result = self.newton.solve(model, &problem, &self.guess, stats);
        }
        if stats.factorizations > factorizations {
            self.since_factorization = 0;
        }
        self.last_iterations = stats.newton_iterations - iterations;
        result?;
        let v1 = &self.newton.solution()[..n];
        let (ec, inv_c) = (coef.error_constant, 1.0 / c);
        // One pass over sub-slices of length n (no bounds checks, no division: this loop was
        // 10 % of a step on a 100-particle chain with per-element indexing and /c).
        let (y1x, y1v) = self.y1.split_at_mut(n);
        let (y1x, y1v) = (&mut y1x[..n], &mut y1v[..n]);
        let (dx, dv) = self.d.split_at_mut(n);
        let (dx, dv) = (&mut dx[..n], &mut dv[..n]);
        let (x_hat, v_bar, a1) = (&self.x_hat[..n], &self.v_bar[..n], &mut self.a1[..n]);
        let (e_x, e_v) = (&mut self.e_x[..n], &mut self.e_v[..n]);
        for k in 0..n {
            let x1 = x_hat[k] + c * v1[k];
            dx[k] = x1 - y1x[k];
            dv[k] = v1[k] - y1v[k];
            y1x[k] = x1;
            y1v[k] = v1[k];
            a1[k] = (v1[k] - v_bar[k]) * inv_c;
            e_x[k] = ec * dx[k];
            e_v[k] = ec * dv[k];
        }
        let dofs = self.newton.dofs();
        write_end(state, dofs, &self.y1[..n], v1);
        write_estimate(dofs, &self.e_x, &self.e_v, error);
        end_derivative(model, state, t + h, dofs, &self.a1, &mut self.end);
        self.has_end = true;
        self.pending = true;
        Ok(())
    }

    fn commit(&mut self, t: f64) {
        if !self.pending {
            return;
        }
        self.pending = false;
        self.history.accept(self.order, &self.d);
        let n = self.x0.len();
        self.start.set(t, &self.y1[..n], &self.y1[n..]);
        self.equal_steps += 1;
        self.rejections = 0;
        self.since_factorization += 1;
    }

    /// The next step and order after an accepted attempt of size h with error norm `err`.
    fn choose_after_accept(&mut self, h: f64, err: f64) -> f64 {
        let q = self.order;
        if self.equal_steps < q + 1 {
            return h;
        }
        let safety = 0.9 * (2 * NEWTON_ITERATIONS + 1) as f64 / (2 * NEWTON_ITERATIONS + self.last_iterations) as f64;
        let factor = |norm: f64, k: usize| if norm > 0.0 { norm.powf(-1.0 / (k + 1) as f64) } else { f64::INFINITY };
        let mut best = (factor(err, q), q);
        if q > self.min_order {
            let cm = coefficients(q - 1, self.kappa(q - 1)).error_constant;
            let e = self.norm(self.history.get(q).iter().map(|d| cm * d));
            let f = factor(e, q - 1);
            if f > best.0 {
                best = (f, q - 1);
            }
        }
        if q < self.max_order {
            let cp = coefficients(q + 1, self.kappa(q + 1)).error_constant;
            let e = self.norm(self.history.get(q + 2).iter().map(|d| cp * d));
            let f = factor(e, q + 1);
            if f > best.0 {
                best = (f, q + 1);
            }
        }
        self.order = best.1;
        self.equal_steps = 0;
        h * (safety * best.0).min(MAX_GROWTH)
    }

    /// The order of a fixed step (no error test): it climbs one per step after q + 1 equal
    /// steps — to 2 freely, to q + 1 > 2 only when C_{q+1}·D_{q+2} passes the tolerances — and
    /// drops one per step while order q > 2's own estimate C_q·d of the last step fails them.
    /// Orders 1–2 are L-stable, orders 3–5 only A(α)-stable: on an unresolved, lightly damped
    /// mode outside the sector (a 10³ N/m spring at h = 1/30) order 5 grows without bound, so
    /// a fixed step takes a high order only where the error-controlled scheme would accept it.
    fn choose_fixed_step_order(&mut self) {
        let q = self.order;
        if self.equal_steps == 0 || self.e_x.is_empty() {
            return;
        }
        let floor = self.min_order.max(2);
        let last = self.norm(self.e_x.iter().chain(&self.e_v).copied());
        if q > floor && (last.is_nan() || last > 1.0) {
            self.order = q - 1;
            self.equal_steps = 0;
            return;
        }
        if q >= self.max_order || self.equal_steps <= q {
            return;
        }
        let resolved = q < floor || {
            let cp = coefficients(q + 1, self.kappa(q + 1)).error_constant;
            self.norm(self.history.get(q + 2).iter().map(|d| cp * d)) <= 1.0
        };
        if resolved {
            self.order = q + 1;
        }
    }

    /// The retry size after the error test rejected an attempt of size h with norm `err`.
    fn choose_after_reject(&mut self, h: f64, err: f64) -> f64 {
        self.rejections += 1;
        let q = self.order;
        let safety = 0.9 * (2 * NEWTON_ITERATIONS + 1) as f64 / (2 * NEWTON_ITERATIONS + self.last_iterations) as f64;
        let factor =
            if err.is_finite() { (safety * err.powf(-1.0 / (q + 1) as f64)).max(MIN_SHRINK) } else { MIN_SHRINK };
        if self.rejections >= 2 && q > self.min_order {
            self.order = q - 1;
        }
        self.equal_steps = 0;
        h * factor.min(1.0)
    }
}

/// The stability class of the BDF or NDF of order `q`: L-stable at orders 1–2, A(α)-stable
/// above with α (rounded down) 86°, 73°, 51° for the BDF (Hairer & Wanner II, §V.2, Table 2.3)
/// and 80°, 66°, 51° for the NDF (Shampine & Reichelt 1997, Table 1; the NDF5 is the BDF5).
/// Both keep R(z) → 0 as z → −∞ (the roots of ξ^q).
pub const fn bdf_stability(family: BdfFamily, q: usize) -> Stability {
    let degrees = match (family, q) {
        (_, 0..=2) => return Stability::LStable,
        (BdfFamily::Bdf, 3) => 86,
        (BdfFamily::Bdf, 4) => 73,
        (BdfFamily::Ndf, 3) => 80,
        (BdfFamily::Ndf, 4) => 66,
        _ => 51,
    };
    Stability::AAlpha { degrees }
}

/// The NDF of orders 1–5 ([`BdfFamily::Ndf`]), the registry's `vbdf`: the order is chosen per
/// step, so its class is that of its highest order, A(51°) ([`bdf_stability`]); a run limited
/// to orders 1–2 ([`VariableBdf::with_orders`]) is L-stable.
impl SchemeType for VariableBdf {
    const INFO: SchemeInfo = SchemeInfo {
        name: "vbdf",
        order: MAX_ORDER,
        estimate_order: Some(MAX_ORDER + 1),
        implicitness: Implicitness::Implicit,
        stability: bdf_stability(BdfFamily::Ndf, MAX_ORDER),
        linear_model: None,
        made_for_error_control: true,
    };

    fn with_options(newton: NewtonOptions) -> Self {
        Self::new(BdfFamily::Ndf, newton)
    }
}

/// A fixed step (`error` `None`) runs at the current order (`VariableBdf::choose_fixed_step_order`:
/// up to 2 freely, above only while the estimates pass the tolerances), unless
/// [`VariableBdf::seed_history`] seeded it; the estimate is not a test.
impl<const D: usize> Scheme<D> for VariableBdf {
    /// The current order, its estimate order q + 1 (the controller's exponent), and the class
    /// of the highest order allowed (the order may climb to it at any step).
    fn info(&self) -> SchemeInfo {
        let name = match self.family {
            BdfFamily::Bdf => "vbdf-bdf",
            BdfFamily::Ndf => "vbdf",
        };
        SchemeInfo {
            name,
            order: self.order,
            estimate_order: Some(self.order + 1),
            stability: bdf_stability(self.family, self.max_order),
            ..<Self as SchemeType>::INFO
        }
    }
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        match error {
            Some(error) => self.attempt_step(model, state, h, error, stats),
            None => {
                self.choose_fixed_step_order();
                let mut error = std::mem::take(&mut self.error_buf);
                error.resize(state.y().len(), 0.0);
                let result = self.attempt_step(model, state, h, &mut error, stats);
                self.error_buf = error;
                result
            }
        }
    }
    fn accept(&mut self, state: &State<D>) {
        self.commit(state.t);
    }
    fn reject(&mut self) {
        self.pending = false;
        self.has_end = false;
    }
    fn propose_step(&mut self, h: f64, error_norm: f64, accepted: bool, _proposal: f64) -> f64 {
        if accepted {
            self.choose_after_accept(h, error_norm)
        } else {
            self.choose_after_reject(h, error_norm)
        }
    }
    fn reset(&mut self) {
        self.start.clear();
        self.pending = false;
        self.has_end = false;
        self.newton.reset();
    }
    fn end_derivative(&self) -> Option<&[f64]> {
        self.has_end.then_some(&self.end[..])
    }
    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        self.rtol = options.rtol;
        self.atol_x = options.atol;
        self.atol_v = options.velocity_atol();
        let newton = NewtonOptions {
            max_iterations: NEWTON_ITERATIONS,
            predicted_convergence: self.predicted,
            ..adaptive_newton_options(options, self.base)
        };
        self.newton.set_options(newton);
    }
}
