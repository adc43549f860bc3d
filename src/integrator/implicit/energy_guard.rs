//! The energy guard of steps that are not converged by construction (linearized backward
//! Euler: one Newton iteration; the budgeted mode): a step may not create energy. The math and
//! the tolerance are documented on [`StepEnergy`] (backward Euler's balance) and
//! [`ResidualWork`] (BDF2's budgeted steps: the residual's work in BDF2's balance).

use crate::integrator::StepError;
use crate::model::Model;

/// Relative tolerance of the energy guard: a step may raise its energy balance by at most this
/// share of the energy it exchanged ([`StepEnergy`], docs/oracles.md).
pub const ENERGY_GUARD_RTOL: f64 = 0.05;

/// Relative rounding allowance of the energy guard, against K₀ + K₁ + |U₀| + |U₁|.
pub const ENERGY_GUARD_ROUNDING: f64 = 1e-10;

/// The energy terms of one step as the energy guard measures them: the balance before, the
/// changes, and the dissipation and external work over the step taken at its end (backward
/// Euler's quadrature).
///
/// **The balance.** Over a step from (t₀, x₀, v₀) to (t₁, x₁, v₁) of size h the guard measures
///
/// ΔB = (K₁ + U₁) − (K₀ + U₀) + h·P_d(t₁, x₁, v₁) − h·P_e(t₁, x₁, v₁),
///
/// K the kinetic and U the potential energy, P_d the dissipated and P_e the external power of
/// the energy ledger ([`crate::model::Model::power`]), both taken at the end of the step: backward
/// Euler's own quadrature. For a step with residual g(v₁) = M(v₁ − v₀) − h·f(x₁, v₁, t₁)
/// (x₁ = x₀ + h·v₁, free particles) this is the exact identity
///
/// ΔB = v₁ᵀg(v₁) − ½‖v₁ − v₀‖²_M − [U(x₀) − U(x₁) − ∇U(x₁)·(x₀ − x₁)],
///
/// so converged backward Euler (g = 0) never raises ΔB where U is convex along the step (the
/// bracket, a Bregman divergence, is ≥ 0) and raises it only through the non-convex part
/// (compressed springs: ½ΔxᵀH₋Δx), while an unconverged step's rise is the work v₁ᵀg of the
/// residual it leaves. The ledger's trapezoid rule ½h·(P₀ + P₁) is *not* used: on converged
/// backward Euler it is off by ½h·(P_d0 − P_d1), as large as the step's whole dissipation when
/// h·k_d/m ≫ 1 (an overdamped step stops the particles: P_d1 ≈ 0), which no relative tolerance
/// could tell from a blow-up.
///
/// **The tolerance.** A step passes when ΔB ≤ [`ENERGY_GUARD_RTOL`]·S + 10⁻¹⁰·(K₀ + K₁ + |U₀| + |U₁|),
/// with S = |K₁ − K₀| + |U₁ − U₀| + h·|P_d1| + h·|P_e1| the energy the step exchanged. Every
/// term of ΔB is bounded by S, so ΔB/S ≤ 1 always, and a blow-up — energy from nothing, most of
/// the exchange unaccounted — sits near 1: the attempts the guard refuses on the quick suite and
/// the k = 10¹² cloth have ΔB/S up to 1.00, median 0.08–1.00. Converged backward Euler has no
/// quadrature error in this balance (the identity above) and stays ≤ 0 on convex steps: ΔB/S < 0
/// on every step of the oscillators, chains and jelly at h = 0.1, 1/30 and 0.01, and of the
/// cloths with k ≤ 10⁴ at h ≤ 1/30. Where it rises, it rises through non-convexity (compressed,
/// rotating springs: +0.08 on the damped 16×16 cloth and +0.17 on the damped 8×8 k = 10⁴ cloth
/// at h = 0.1; +0.76, +0.46 and +0.006 on the damped 8×8 k = 10⁶ cloth at h = 0.1, 1/30 and
/// 0.01) or through the residual
/// Newton leaves (+0.95 on the k = 10¹² cloth at the default tolerances, whose relative residual
/// test is against ‖g(v₀)‖ ≈ 10¹¹ m/s; −0.02 with `residual_rtol` = 10⁻¹³).
/// [`ENERGY_GUARD_RTOL`] = 0.05 is therefore no bound on backward Euler's own behaviour on such
/// steps: there a linearized step is refused where converged backward Euler would have created
/// energy too, and the step is halved (both rises shrink as O(h²)). What it bounds: every accepted
/// step leaves at most 1/20 of the energy it moved unaccounted, and a run's accepted rises sum to
/// at most 5 % of the energy its steps exchanged. The second term is rounding: U is a sum of one
/// term per element, each with relative error ε ≈ 1.1e-16, so 10⁻¹⁰ leaves room for 10⁶ elements
/// of cancelling sums. Figures from `cargo run --release --example energy_guard` (docs/oracles.md).
/// S is a sum of transfers, each proportional to the step for smooth motion, so the budgets of
/// a step taken in halves ([`super::NewtonOptions::adaptive_halving`]) add up to about the
/// whole step's: checking each accepted sub-step does not compound the tolerance.
///
/// **Not covered.** Kinematic particles add an O(h²) mismatch between ∇U·Δx_kin and the
/// drivers' end-point work (part of S's scale); a potential that depends on t explicitly is
/// not in the balance at all (as in the ledger).
///
/// ```
/// use stiff::integrator::implicit::{StepEnergy, ENERGY_GUARD_RTOL};
/// // A step that turned 1 J of potential into 1.5 J of kinetic energy created 0.5 J.
/// let e = StepEnergy {
///     kinetic_before: 0.0,
///     potential_before: 1.0,
///     kinetic_after: 1.5,
///     potential_after: 0.0,
///     dissipated: 0.0,
///     external_work: 0.0,
/// };
/// assert_eq!(e.rise(), 0.5);
/// assert_eq!(e.exchange(), 2.5);
/// assert!(e.rise() > e.allowed_rise() && e.allowed_rise() > ENERGY_GUARD_RTOL * 2.5);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepEnergy {
    /// K₀ in J.
    pub kinetic_before: f64,
    /// U₀ in J.
    pub potential_before: f64,
    /// K₁ in J.
    pub kinetic_after: f64,
    /// U₁ in J.
    pub potential_after: f64,
    /// h·P_d(t₁, x₁, v₁) in J.
    pub dissipated: f64,
    /// h·P_e(t₁, x₁, v₁) in J.
    pub external_work: f64,
}

impl StepEnergy {
    /// The start of a step: K₀ and U₀ at (t, x, v) (full layout, as in [`crate::state::State`]).
    pub fn start<const D: usize>(model: &mut Model<D>, t: f64, x: &[f64], v: &[f64]) -> Self {
        Self {
            kinetic_before: model.kinetic_energy(v),
            potential_before: model.potential_energy(t, x, v),
            ..Self::default()
        }
    }

    /// The end of a step of size `h` at (t1, x1, v1): K₁, U₁ and the dissipation and external
    /// work over the step (one force evaluation for the power, none when it is zero).
    pub fn finish<const D: usize>(&mut self, model: &mut Model<D>, h: f64, t1: f64, x1: &[f64], v1: &[f64]) {
        self.kinetic_after = model.kinetic_energy(v1);
        self.potential_after = model.potential_energy(t1, x1, v1);
        let (p_d, p_e) = if model.power_is_zero() { (0.0, 0.0) } else { model.power(t1, x1, v1) };
        self.dissipated = h * p_d;
        self.external_work = h * p_e;
    }

    /// K₀ + U₀.
    pub fn before(&self) -> f64 {
        self.kinetic_before + self.potential_before
    }

    /// K₁ + U₁ + dissipated − external work.
    pub fn after(&self) -> f64 {
        self.kinetic_after + self.potential_after + self.dissipated - self.external_work
    }

    /// ΔB = after − before, summed term by term (no cancellation of the large U's first).
    pub fn rise(&self) -> f64 {
        (self.kinetic_after - self.kinetic_before) + (self.potential_after - self.potential_before) + self.dissipated
            - self.external_work
    }

    /// S = |ΔK| + |ΔU| + |dissipated| + |external work|: the energy the step exchanged.
    pub fn exchange(&self) -> f64 {
        (self.kinetic_after - self.kinetic_before).abs()
            + (self.potential_after - self.potential_before).abs()
            + self.dissipated.abs()
            + self.external_work.abs()
    }

    /// The largest rise the guard accepts: [`ENERGY_GUARD_RTOL`]·S plus the rounding allowance
    /// [`ENERGY_GUARD_ROUNDING`]·(K₀ + K₁ + |U₀| + |U₁|).
    pub fn allowed_rise(&self) -> f64 {
        let size = self.kinetic_before + self.kinetic_after + self.potential_before.abs() + self.potential_after.abs();
        ENERGY_GUARD_RTOL * self.exchange() + ENERGY_GUARD_ROUNDING * size
    }

    /// True when the rise is finite and at most [`StepEnergy::allowed_rise`].
    pub fn passes(&self) -> bool {
        let rise = self.rise();
        rise.is_finite() && rise <= self.allowed_rise()
    }

    /// `Ok` when the step [`StepEnergy::passes`], else [`StepError::EnergyRise`] for the step
    /// from `t` of size `h`.
    pub fn check(&self, t: f64, h: f64) -> Result<(), StepError> {
        if self.passes() {
            return Ok(());
        }
        Err(StepError::EnergyRise {
            t,
            h,
            before: self.before(),
            after: self.after(),
            allowed: self.before() + self.allowed_rise(),
        })
    }
}

/// The energy guard of BDF2's budgeted steps: the work the residual an unconverged step leaves
/// does in BDF2's own energy balance, against the tolerance of [`StepEnergy`].
///
/// **What it measures.** A step of variable-step BDF2 ([`super::Bdf2`]) solves
/// g(v₊) = M(v₊ − v̄) − γh·f(x₊, v₊, t₊) = 0 with x₊ = x̄ + γh·v₊; a budgeted step accepts an
/// iterate with g ≠ 0, i.e. the exact BDF2 step of the system with the extra impulse g
/// (force g/(γh)). The guard measures that impulse's work in BDF2's balance,
///
/// W = v₊ᵀg(v₊)/γ (γ = (1+ω)/(1+2ω), ω = h/h₋; 2/3 at constant step, 1 for the backward-Euler
/// start, where W = v₁ᵀg is the residual term of [`StepEnergy`]'s identity),
///
/// and a step passes when W ≤ [`ENERGY_GUARD_RTOL`]·S + [`ENERGY_GUARD_ROUNDING`]·(K₀ + K₁ +
/// |U₀| + |U₁|), S the energy the step exchanged as in [`StepEnergy`] (end-point quadrature —
/// only as the scale). Converged BDF2 (g = 0) passes by construction, whatever its own
/// quadrature of the energy does.
///
/// **The identity** (constant step, ω = 1, D y₊ = (3/2)y₊ − 2y_n + ½y_{n−1}: BDF2 is
/// Dx₊ = h·v₊ and M·Dv₊ − h·f = (3/2)·g). Dahlquist's G-norm identity
/// (Dy₊)ᵀAy₊ = G_A(y₊, y_n) − G_A(y_n, y_{n−1}) + ¼‖y₊ − 2y_n + y_{n−1}‖²_A,
/// G_A(a, b) = ¼(‖a‖²_A + ‖2a − b‖²_A) (= ½‖a‖²_A at a = b), applied to v₊ᵀ(M·Dv₊ − h·f) with
/// f = −Kx − Cv + f_e (K, C ≽ 0, linear forces) gives for E_G = G_M(v₊, v_n) + G_K(x₊, x_n),
/// BDF2's energy (→ K + U for smooth motion),
///
/// E_G(n+1) − E_G(n) + h·P_d(t₊) − h·P_e(t₊) = (3/2)·v₊ᵀg − ¼(‖Δ²v‖²_M + ‖Δ²x‖²_K),
///
/// P_d = v₊ᵀCv₊, P_e = v₊ᵀf_e, Δ²y = y₊ − 2y_n + y_{n−1}: converged BDF2's G-energy never rises
/// (G-stability), and an unconverged step's rise is at most W = (3/2)·v₊ᵀg. With a nonlinear U
/// the balance has a further term, U's deviation from its quadratic model along the steps
/// (as the Bregman term of [`StepEnergy`]), which belongs to BDF2 and not to the budget. The
/// identity is checked numerically in tests/energy_guard.rs.
///
/// **Why this measure.** Backward Euler's ΔB of [`StepEnergy`] is not BDF2's balance and would
/// refuse converged BDF2 steps; BDF2's G-energy balance itself (the left side above, with
/// ½(U(x₊) + U(2x₊ − x_n)) for the potential part) is exact only for quadratic U and costs four
/// potential evaluations. Measured on the quick suite's damped 8×8 k = 10⁶ cloth (budget 10,
/// h = 1/30, every constant-step attempt): the G-energy balance follows W to within 0.01·S
/// (W/S up to 3.5 on the first full step, G-balance/S 5.7) and would refuse 33 attempts where
/// W refuses 40, so W — exact for converged BDF2, one force evaluation — is the guard. Its
/// refusals there are real: the budget's residual does work of up to 3.5 times the energy the
/// step exchanged (docs/oracles.md).
///
/// ```
/// use stiff::integrator::implicit::{ResidualWork, StepEnergy};
/// // A step that exchanged 2.5 J and whose residual did 0.5 J of work is refused.
/// let energy = StepEnergy { kinetic_after: 1.5, potential_before: 1.0, ..StepEnergy::default() };
/// let w = ResidualWork { energy, work: 0.5 };
/// assert!(!w.passes());
/// assert!(ResidualWork { energy, work: 0.1 }.passes());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ResidualWork {
    /// The step's energy terms (for the scale S and the reported balance).
    pub energy: StepEnergy,
    /// W = v₊ᵀg(v₊)/γ in J.
    pub work: f64,
}

impl ResidualWork {
    /// W = v₊ᵀg/γ of the free DOFs, with g_k = m_k(v₊ₖ − v̄ₖ) − c·f_k, c = γh (`masses`, `v1`,
    /// `v_bar` and the end forces `f` of the free DOFs; `h_over_c` = 1/γ).
    pub fn work_of(masses: &[f64], v1: &[f64], v_bar: &[f64], f: impl Fn(usize) -> f64, c: f64, h_over_c: f64) -> f64 {
        let mut w = 0.0;
        for k in 0..v1.len() {
            w += v1[k] * (masses[k] * (v1[k] - v_bar[k]) - c * f(k));
        }
        h_over_c * w
    }

    /// The rise the guard counts: W.
    pub fn rise(&self) -> f64 {
        self.work
    }

    /// As [`StepEnergy::allowed_rise`].
    pub fn allowed_rise(&self) -> f64 {
        self.energy.allowed_rise()
    }

    /// True when W is finite and at most [`ResidualWork::allowed_rise`].
    pub fn passes(&self) -> bool {
        self.work.is_finite() && self.work <= self.allowed_rise()
    }

    /// `Ok` when the step [`ResidualWork::passes`], else [`StepError::EnergyRise`] for the step
    /// from `t` of size `h`, with `before` = K₀ + U₀ and `after` = K₀ + U₀ + W.
    pub fn check(&self, t: f64, h: f64) -> Result<(), StepError> {
        if self.passes() {
            return Ok(());
        }
        let before = self.energy.before();
        Err(StepError::EnergyRise { t, h, before, after: before + self.work, allowed: before + self.allowed_rise() })
    }
}
