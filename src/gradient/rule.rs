use crate::integrator::implicit::{BackwardEuler, Bdf2, ImplicitMidpoint, NewtonOptions, NewtonProblem};
use crate::integrator::Integrator;

/// The implicit schemes whose discrete adjoint is implemented, each reproducing its
/// integrator's steps exactly (same Newton problem, same guess, same arithmetic).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GradientScheme {
    /// [`BackwardEuler`]: x₁ = x₀ + h·v₁, M(v₁ − v₀) = h·f(x₁, v₁, t₀ + h).
    #[default]
    BackwardEuler,
    /// [`Bdf2`]: started by one backward-Euler step, then variable-step BDF2 on (x, v).
    Bdf2,
    /// [`ImplicitMidpoint`]: M(v₁ − v₀) = h·f(x_m, v_m, t₀ + h/2) with v_m = (v₀ + v₁)/2,
    /// x_m = (x₀ + x₁)/2, x₁ = x₀ + h·v_m.
    ImplicitMidpoint,
}

impl GradientScheme {
    /// Every scheme, in the order of the README's table.
    pub const ALL: [GradientScheme; 3] = [Self::BackwardEuler, Self::Bdf2, Self::ImplicitMidpoint];

    /// The command-line name (the integrator registry's).
    pub fn name(self) -> &'static str {
        match self {
            Self::BackwardEuler => "backward-euler",
            Self::Bdf2 => "bdf2",
            Self::ImplicitMidpoint => "implicit-midpoint",
        }
    }

    /// Parses [`GradientScheme::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The integrator whose trajectory this scheme differentiates by default: the scheme as it
    /// runs, freezing the direction of [`crate::force::DampingJacobian::Frozen`] spring dampers
    /// (the default) within each step ([`GradientRun::frozen_damping`] true).
    ///
    /// [`GradientRun::frozen_damping`]: super::GradientRun::frozen_damping
    pub fn integrator<const D: usize>(self, options: NewtonOptions) -> Box<dyn Integrator<D>> {
        self.integrator_with(options, true)
    }

    /// The integrator of a run with [`GradientRun::frozen_damping`] = `frozen_damping`: with
    /// false, the schemes' `with_frozen_damping(false)`, whose steps see the exact damper force.
    ///
    /// [`GradientRun::frozen_damping`]: super::GradientRun::frozen_damping
    pub fn integrator_with<const D: usize>(
        self,
        options: NewtonOptions,
        frozen_damping: bool,
    ) -> Box<dyn Integrator<D>> {
        match self {
            Self::BackwardEuler => Box::new(BackwardEuler::new(options).with_frozen_damping(frozen_damping)),
            Self::Bdf2 => Box::new(Bdf2::new(options).with_frozen_damping(frozen_damping)),
            Self::ImplicitMidpoint => Box::new(ImplicitMidpoint::new(options).with_frozen_damping(frozen_damping)),
        }
    }

    /// The rule of step `step` (0: the first) from time `t` with step size `h`; `h_prev` is the
    /// previous step's size (read by BDF2 from its second step on).
    pub fn rule(self, step: usize, t: f64, h: f64, h_prev: f64) -> StepRule {
        match self {
            Self::BackwardEuler => StepRule::backward_euler(t, h),
            Self::Bdf2 if step == 0 => StepRule::backward_euler(t, h),
            Self::Bdf2 => StepRule::bdf2(t, h, h_prev),
            Self::ImplicitMidpoint => StepRule::implicit_midpoint(t, h),
        }
    }
}

impl std::fmt::Display for GradientScheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One implicit step as affine data over the free DOFs. With the history
/// y_{n−j} = (x_{n−j}, v_{n−j}), j < `depth`, and the unknown end velocity v₊:
///
/// - evaluation point x_e = Σ a_j·x_{n−j} + Σ b_j·v_{n−j} + c_x·v₊, u_e = Σ e_j·v_{n−j} + c_v·v₊;
/// - residual G(v₊) = M(v₊ − v_b) − h_f·f(x_e, u_e, t_e), v_b = Σ g_j·v_{n−j};
/// - end position x₊ = Σ p_j·x_{n−j} + r·(v₊ + Σ q_j·v_{n−j}).
///
/// | scheme | a | b | c_x | e | c_v | g | h_f | t_e | p | q | r |
/// |---|---|---|---|---|---|---|---|---|---|---|---|
/// | backward Euler | 1 | 0 | h | 0 | 1 | 1 | h | t + h | 1 | 0 | h |
/// | implicit midpoint | 1 | h/4 | h/4 | 1/2 | 1/2 | 1 | h | t + h/2 | 1 | 1 | h/2 |
/// | BDF2 (ω = h/h₋₁) | a₀, a₁ | 0 | γh | 0 | 1 | a₀, a₁ | γh | t + h | a₀, a₁ | 0 | γh |
///
/// with γ = (1+ω)/(1+2ω), a₀ = (1+ω)²/(1+2ω), a₁ = −ω²/(1+2ω). The Newton matrix is
/// A = ∂G/∂v₊ = M − h_f·c_v·D − h_f·c_x·K.
///
/// Frozen dampers ([`crate::force::DampingJacobian::Frozen`]) read their direction at the
/// reference point x̄ = Σ α_j·x_{n−j} + Σ β_j·v_{n−j}, the one the integrators freeze at:
///
/// | scheme | α | β |
/// |---|---|---|
/// | backward Euler (and BDF2's first step) | 1 | 0 |
/// | implicit midpoint | 1 | h/2 |
/// | BDF2 | 1 + ω, −ω | 0 |
///
/// so f = f(x_e, u_e, t_e; x̄); K and D are then the frozen force's (K without the damper's
/// x-part: A is symmetric), and the history gets the extra term −h_f·K̄·∂x̄/∂y_{n−j} with
/// K̄ = ∂f/∂x̄ ([`crate::force::Force::add_damping_reference_jacobian`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRule {
    /// History states read: 1, or 2 for BDF2.
    pub depth: usize,
    /// a_j.
    pub x_from_x: [f64; 2],
    /// b_j.
    pub x_from_v: [f64; 2],
    /// c_x.
    pub x_scale: f64,
    /// e_j.
    pub u_from_v: [f64; 2],
    /// c_v.
    pub v_scale: f64,
    /// g_j.
    pub base_from_v: [f64; 2],
    /// h_f.
    pub force_scale: f64,
    /// t_e.
    pub t_eval: f64,
    /// Start time t of the step.
    pub t_start: f64,
    /// End time t + h.
    pub t_end: f64,
    /// p_j.
    pub end_from_x: [f64; 2],
    /// q_j.
    pub end_from_v: [f64; 2],
    /// r.
    pub end_scale: f64,
    /// α_j, the frozen dampers' reference point's coefficients of x_{n−j}.
    pub ref_from_x: [f64; 2],
    /// β_j, its coefficients of v_{n−j}.
    pub ref_from_v: [f64; 2],
}

impl StepRule {
    /// Backward Euler from t with step h.
    pub fn backward_euler(t: f64, h: f64) -> Self {
        Self {
            depth: 1,
            x_from_x: [1.0, 0.0],
            x_from_v: [0.0; 2],
            x_scale: h,
            u_from_v: [0.0; 2],
            v_scale: 1.0,
            base_from_v: [1.0, 0.0],
            force_scale: h,
            t_eval: t + h,
            t_start: t,
            t_end: t + h,
            end_from_x: [1.0, 0.0],
            end_from_v: [0.0; 2],
            end_scale: h,
            ref_from_x: [1.0, 0.0],
            ref_from_v: [0.0; 2],
        }
    }

    /// Implicit midpoint from t with step h.
    pub fn implicit_midpoint(t: f64, h: f64) -> Self {
        Self {
            depth: 1,
            x_from_x: [1.0, 0.0],
            x_from_v: [0.25 * h, 0.0],
            x_scale: 0.25 * h,
            u_from_v: [0.5, 0.0],
            v_scale: 0.5,
            base_from_v: [1.0, 0.0],
            force_scale: h,
            t_eval: t + 0.5 * h,
            t_start: t,
            t_end: t + h,
            end_from_x: [1.0, 0.0],
            end_from_v: [1.0, 0.0],
            end_scale: 0.5 * h,
            ref_from_x: [1.0, 0.0],
            ref_from_v: [0.5 * h, 0.0],
        }
    }

    /// Variable-step BDF2 from t with step h after a step of size `h_prev`.
    pub fn bdf2(t: f64, h: f64, h_prev: f64) -> Self {
        // The coefficients exactly as `Bdf2` computes them, so that the steps agree bitwise.
        let w = h / h_prev;
        let gamma = (1.0 + w) / (1.0 + 2.0 * w);
        let a0 = (1.0 + w) * (1.0 + w) / (1.0 + 2.0 * w);
        let a1 = -w * w / (1.0 + 2.0 * w);
        let gh = gamma * h;
        Self {
            depth: 2,
            x_from_x: [a0, a1],
            x_from_v: [0.0; 2],
            x_scale: gh,
            u_from_v: [0.0; 2],
            v_scale: 1.0,
            base_from_v: [a0, a1],
            force_scale: gh,
            t_eval: t + h,
            t_start: t,
            t_end: t + h,
            end_from_x: [a0, a1],
            end_from_v: [0.0; 2],
            end_scale: gh,
            ref_from_x: [1.0 + w, -w],
            ref_from_v: [0.0; 2],
        }
    }

    /// The step size h.
    pub fn h(&self) -> f64 {
        self.t_end - self.t_start
    }

    /// h_f·c_v, the coefficient of D in A.
    pub fn damping_coefficient(&self) -> f64 {
        self.force_scale * self.v_scale
    }

    /// h_f·c_x, the coefficient of K in A.
    pub fn stiffness_coefficient(&self) -> f64 {
        self.force_scale * self.x_scale
    }

    /// True when u_e has a part from the history (implicit midpoint).
    pub(crate) fn has_u_history(&self) -> bool {
        self.u_from_v[..self.depth].iter().any(|&e| e != 0.0)
    }

    /// The Newton problem of this step, with x̂, û and v_b already combined from the history
    /// by [`combine`] (see [`StepRule::history_terms`]).
    pub(crate) fn problem<'a>(
        &self,
        x_hat: &'a [f64],
        u_hat: Option<&'a [f64]>,
        v_base: &'a [f64],
    ) -> NewtonProblem<'a> {
        NewtonProblem {
            t0: self.t_start,
            t_end: self.t_end,
            t_eval: self.t_eval,
            x_hat,
            x_scale: self.x_scale,
            v_hat: u_hat,
            v_scale: self.v_scale,
            v_base,
            force_scale: self.force_scale,
            single_iteration: false,
        }
    }

    /// x̂ = Σ a_j·x_{n−j} + Σ b_j·v_{n−j}, û = Σ e_j·v_{n−j}, v_b = Σ g_j·v_{n−j} into the three
    /// outputs; `xs[j]`, `vs[j]` are the history (only `j < depth` is read).
    pub(crate) fn history_terms(
        &self,
        xs: [&[f64]; 2],
        vs: [&[f64]; 2],
        x_hat: &mut [f64],
        u_hat: &mut [f64],
        v_base: &mut [f64],
    ) {
        let d = self.depth;
        combine(&[(&self.x_from_x[..d], &xs[..d]), (&self.x_from_v[..d], &vs[..d])], x_hat);
        combine(&[(&self.u_from_v[..d], &vs[..d])], u_hat);
        combine(&[(&self.base_from_v[..d], &vs[..d])], v_base);
    }

    /// x̄ = Σ α_j·x_{n−j} + Σ β_j·v_{n−j} into `x_ref`, computed as the integrators do
    /// (x_n + ω(x_n − x_{n−1}) + β₀·v_n, with ω = −α₁), so that the frozen directions agree
    /// bitwise.
    pub(crate) fn reference_point(&self, xs: [&[f64]; 2], vs: [&[f64]; 2], x_ref: &mut [f64]) {
        let w = if self.depth > 1 { -self.ref_from_x[1] } else { 0.0 };
        let b = self.ref_from_v[0];
        for (k, x) in x_ref.iter_mut().enumerate() {
            let mut r = xs[0][k];
            if w != 0.0 {
                r += w * (xs[0][k] - xs[1][k]);
            }
            if b != 0.0 {
                r += b * vs[0][k];
            }
            *x = r;
        }
    }

    /// x₊ = Σ p_j·x_{n−j} + r·(v₊ + Σ q_j·v_{n−j}) into `x_end`.
    pub(crate) fn end_position(&self, xs: [&[f64]; 2], vs: [&[f64]; 2], v_end: &[f64], x_end: &mut [f64]) {
        let d = self.depth;
        combine(&[(&self.end_from_x[..d], &xs[..d])], x_end);
        let q = &self.end_from_v[..d];
        let r = self.end_scale;
        for (k, xe) in x_end.iter_mut().enumerate() {
            let mut s = v_end[k];
            for (&qj, vj) in q.iter().zip(&vs[..d]) {
                if qj != 0.0 {
                    s += qj * vj[k];
                }
            }
            *xe += r * s;
        }
    }
}

/// out = Σ c_j·w_j over the nonzero coefficients, summed left to right (so that 1·x is x and
/// a two-term sum is a₀·x₀ + a₁·x₁ bitwise, as the integrators compute them); zero when every
/// coefficient is.
pub(crate) fn combine(terms: &[(&[f64], &[&[f64]])], out: &mut [f64]) {
    let mut first = true;
    for (coefficients, vectors) in terms {
        for (&c, w) in coefficients.iter().zip(vectors.iter()) {
            if c == 0.0 {
                continue;
            }
            if first {
                if c == 1.0 {
                    out.copy_from_slice(w);
                } else {
                    out.iter_mut().zip(w.iter()).for_each(|(o, x)| *o = c * x);
                }
                first = false;
            } else {
                out.iter_mut().zip(w.iter()).for_each(|(o, x)| *o += c * x);
            }
        }
    }
    if first {
        out.fill(0.0);
    }
}
