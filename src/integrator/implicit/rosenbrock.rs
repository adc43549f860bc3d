use super::common::{check_step_end, fit, write_end, write_estimate, StartPoint};
use super::energy_guard::StepEnergy;
use super::jacobian::AssembledJacobian;
use super::rosenbrock_tableau::{RosenbrockTableau, MAX_STAGES, RODAS5P, ROS34PW2};
use std::marker::PhantomData;

use crate::integrator::implicit::{FreeDofs, NewtonOptions};
use crate::integrator::{Implicitness, Scheme, SchemeInfo, SchemeType, Stability, StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// A Rosenbrock (W-)method on the second-order system, reduced to the velocity level: one
/// assembly of K and D, one factorization of A = M − γh·D − γ²h²·K and one solve per stage, no
/// Newton iteration.
///
/// With y = (x, v), F = (v, a) and J = [[0, I], [M⁻¹K, M⁻¹D]] at (t₀, y₀), each stage of the
/// transformed tableau ([`RosenbrockTableau`]) solves (1/(γh) − J)·u_i = r_i with
/// r_i = (r_x, r_v) = F(t₀ + α_i h, Y_i) + Σ_{j<i} (c_ij/h)·u_j + γ_i h·(0, ∂a/∂t). Its block
/// rows reduce exactly to
///
/// A·w = γh·M·r_v + (M − γh·D)·r_x,  u_v = w − r_x,  u_x = γh·w,
///
/// (eliminate u_x = γh(r_x + u_v) and use γ²h²K = M − γhD − A), so K is only ever needed inside
/// A and D only in one product per stage (none when nothing depends on v). ∂a/∂t is a forward
/// difference with δ = √(ε·max(10⁻⁵, |t₀|)) (Hairer & Wanner's RODAS), taken only when the
/// scene is time dependent. y₁ = y₀ + Σ m_i u_i, the estimate e = Σ (m_i − m̂_i)·u_i. A rejected
/// attempt keeps K and D (the start is the same) and refactors for the new h only. On a linear
/// scene K and D are assembled once, and under error control h is held while the controller's
/// accumulated growth stays within `LINEAR_KEEP_RATIO`, so that the factorization is kept
/// ([`Scheme::propose_step`] below).
///
/// The methods ([`RODAS5P`], [`ROS34PW2`]) are L-stable; the stability function is that of the
/// tableau for any linear scene, whatever h (tested against the closed form). A W-method keeps
/// its order with an approximate Jacobian (springs' symmetric damping Jacobian, see
/// [`crate::force::DampingJacobian`]); Rodas5P needs the exact one for order 5.
///
/// One marker type per registry method makes each a scheme type of its own ([`Rodas5p`],
/// [`Ros34pw2`]); `Rosenbrock` alone ([`RuntimeTableau`]) runs any tableau given at run time.
pub struct Rosenbrock<M = RuntimeTableau> {
    tableau: RosenbrockTableau,
    method: PhantomData<M>,
    dofs: FreeDofs,
    jacobian: AssembledJacobian,
    /// Where K and D were assembled (a retry from the same start reuses them).
    assembled_at: StartPoint,
    /// The topology version K and D were assembled at on a linear scene: they are constant
    /// then, and kept until it moves.
    linear_assembly: Option<u64>,
    /// The controller's growth not taken since the last change of h (linear scenes).
    held_growth: f64,
    x0: Vec<f64>,
    v0: Vec<f64>,
    a_t: Vec<f64>,
    ux: [Vec<f64>; MAX_STAGES],
    uv: [Vec<f64>; MAX_STAGES],
    /// Flat all-particle stage state and accelerations.
    xs: Vec<f64>,
    vs: Vec<f64>,
    acc: Vec<f64>,
    acc_free: Vec<f64>,
    rx: Vec<f64>,
    rv: Vec<f64>,
    w: Vec<f64>,
    dw: Vec<f64>,
    x1: Vec<f64>,
    v1: Vec<f64>,
    e_x: Vec<f64>,
    e_v: Vec<f64>,
    error: Vec<f64>,
    /// Halvings of a fixed step the energy guard refused (from [`NewtonOptions::adaptive_halving`]
    /// and [`NewtonOptions::max_halvings`]; the only options a Rosenbrock method reads).
    halving: Option<usize>,
}

/// A Rosenbrock method as data: its tableau, whose facts make the scheme's [`SchemeInfo`].
pub trait RosenbrockMethod {
    /// The coefficients.
    const TABLEAU: RosenbrockTableau;
}

/// The tableau of a [`Rosenbrock`] is the one handed to [`Rosenbrock::new`].
#[derive(Clone, Copy, Debug, Default)]
pub struct RuntimeTableau;

/// Rodas5P ([`RODAS5P`]) for [`Rosenbrock`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Rodas5pMethod;

impl RosenbrockMethod for Rodas5pMethod {
    const TABLEAU: RosenbrockTableau = RODAS5P;
}

/// ROS34PW2 ([`ROS34PW2`]) for [`Rosenbrock`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Ros34pw2Method;

impl RosenbrockMethod for Ros34pw2Method {
    const TABLEAU: RosenbrockTableau = ROS34PW2;
}

/// Rodas5P (Steinebach 2023): Rosenbrock, order 5 with an embedded 4th-order estimate,
/// L-stable, one factorization and 8 solves per step, no Newton iteration.
///
/// ```
/// use stiff::integrator::implicit::Rodas5p;
/// use stiff::prelude::*;
/// // x'' = −x from x = 1 at rest, fixed steps to t = 1 against x = cos t: halving h divides
/// // the error by at least 2⁵ (order 5; measured 2^5.95), and one step of hω = 10⁴ leaves
/// // almost no energy (L-stable).
/// fn oscillator() -> ParticleSystem<2> {
///     let mut sys = ParticleSystem::<2>::new();
///     let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
///     let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
///     sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
///     sys
/// }
/// let error = |steps: usize| {
///     let (mut sys, mut scheme) = (oscillator(), Rodas5p::rodas5p());
///     for _ in 0..steps {
///         sys.step(&mut scheme, 1.0 / steps as f64).unwrap();
///     }
///     (sys.positions()[0][0] - 1f64.cos()).abs()
/// };
/// let order = (error(10) / error(20)).log2();
/// assert!(order > 4.7, "measured order {order}");
/// let mut sys = oscillator();
/// let e0 = sys.energy().mechanical();
/// sys.step(&mut Rodas5p::rodas5p(), 1e4).unwrap();
/// assert!(sys.energy().mechanical() < 1e-5 * e0); // measured 1.6e-6
/// ```
pub type Rodas5p = Rosenbrock<Rodas5pMethod>;

/// ROS34PW2 (Rang & Angermann 2005): Rosenbrock W-method, order 3 with an embedded 2nd-order
/// estimate, L-stable, one factorization and 4 solves per step, no Newton iteration.
///
/// ```
/// use stiff::integrator::implicit::Ros34pw2;
/// use stiff::prelude::*;
/// // x'' = −x from x = 1 at rest, fixed steps to t = 1 against x = cos t: halving h divides
/// // the error by about 2³ = 8 (order 3; measured 2^2.92), and one step of hω = 10⁴ leaves
/// // almost no energy (L-stable).
/// fn oscillator() -> ParticleSystem<2> {
///     let mut sys = ParticleSystem::<2>::new();
///     let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
///     let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
///     sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
///     sys
/// }
/// let error = |steps: usize| {
///     let (mut sys, mut scheme) = (oscillator(), Ros34pw2::ros34pw2());
///     for _ in 0..steps {
///         sys.step(&mut scheme, 1.0 / steps as f64).unwrap();
///     }
///     (sys.positions()[0][0] - 1f64.cos()).abs()
/// };
/// let order = (error(10) / error(20)).log2();
/// assert!((order - 3.0).abs() < 0.3, "measured order {order}");
/// let mut sys = oscillator();
/// let e0 = sys.energy().mechanical();
/// sys.step(&mut Ros34pw2::ros34pw2(), 1e4).unwrap();
/// assert!(sys.energy().mechanical() < 1e-6 * e0); // measured 8.2e-8
/// ```
pub type Ros34pw2 = Rosenbrock<Ros34pw2Method>;

const fn rosenbrock_info(t: &RosenbrockTableau) -> SchemeInfo {
    SchemeInfo {
        name: t.name,
        order: t.order,
        estimate_order: Some(t.estimate_order),
        implicitness: Implicitness::LinearlyImplicit,
        stability: Stability::LStable,
        linear_model: None,
        made_for_error_control: true,
    }
}

impl<M: RosenbrockMethod> SchemeType for Rosenbrock<M> {
    const INFO: SchemeInfo = rosenbrock_info(&M::TABLEAU);

    fn with_options(newton: NewtonOptions) -> Self {
        Self { halving: newton.halvings(), ..Self::with_tableau(M::TABLEAU) }
    }
}

impl Rosenbrock {
    /// The method of `tableau`.
    pub fn new(tableau: RosenbrockTableau) -> Self {
        Self::with_tableau(tableau)
    }
}

impl Rosenbrock<Rodas5pMethod> {
    /// Rodas5P ([`RODAS5P`]).
    pub fn rodas5p() -> Self {
        Self::with_tableau(RODAS5P)
    }
}

impl Rosenbrock<Ros34pw2Method> {
    /// ROS34PW2 ([`ROS34PW2`]).
    pub fn ros34pw2() -> Self {
        Self::with_tableau(ROS34PW2)
    }
}

impl<M> Rosenbrock<M> {
    fn with_tableau(tableau: RosenbrockTableau) -> Self {
        Self {
            tableau,
            method: PhantomData,
            dofs: FreeDofs::default(),
            jacobian: AssembledJacobian::default(),
            assembled_at: StartPoint::default(),
            linear_assembly: None,
            held_growth: 1.0,
            x0: Vec::new(),
            v0: Vec::new(),
            a_t: Vec::new(),
            ux: Default::default(),
            uv: Default::default(),
            xs: Vec::new(),
            vs: Vec::new(),
            acc: Vec::new(),
            acc_free: Vec::new(),
            rx: Vec::new(),
            rv: Vec::new(),
            w: Vec::new(),
            dw: Vec::new(),
            x1: Vec::new(),
            v1: Vec::new(),
            e_x: Vec::new(),
            e_v: Vec::new(),
            error: Vec::new(),
            halving: NewtonOptions::default().halvings(),
        }
    }

    /// The tableau.
    pub fn tableau(&self) -> &RosenbrockTableau {
        &self.tableau
    }

    /// Entries of the factor of A the last step factored (0 before the first): its fill.
    pub(crate) fn factor_len(&self) -> usize {
        self.jacobian.factor_len()
    }

    /// Free accelerations at the flat state (t, xs, vs) into `acc_free` (one force evaluation).
    fn accelerations<const D: usize>(&mut self, model: &mut Model<D>, t: f64) {
        model.eval_accelerations(t, &self.xs, &self.vs, &mut self.acc);
        self.dofs.gather(&self.acc, &mut self.acc_free);
    }

    /// One step: the stages, the end values into `state`, the estimate into `error`.
    // The right-hand side combines several per-DOF arrays: an index reads more clearly than zips.
    #[allow(clippy::needless_range_loop)]
    fn stages<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: &mut [f64],
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let t = state.t;
        self.dofs.update(model);
        let n = self.dofs.len();
        if n == 0 {
            return Ok(());
        }
        let tab = self.tableau;
        let s = tab.stages;
        fit(
            n,
            [
                &mut self.x0,
                &mut self.v0,
                &mut self.a_t,
                &mut self.acc_free,
                &mut self.rx,
                &mut self.rv,
                &mut self.w,
                &mut self.dw,
                &mut self.x1,
                &mut self.v1,
                &mut self.e_x,
                &mut self.e_v,
            ],
        );
        fit(n, self.ux[..s].iter_mut().chain(self.uv[..s].iter_mut()));
        let full = state.positions_flat().len();
        fit(full, [&mut self.acc]);
        self.xs.clear();
        self.xs.extend_from_slice(state.positions_flat());
        self.vs.clear();
        self.vs.extend_from_slice(state.velocities_flat());
        self.dofs.gather(&self.xs, &mut self.x0);
        self.dofs.gather(&self.vs, &mut self.v0);
        let topology = model.topology_version();
        let linear = model.properties().linear;
        let constant = linear && self.linear_assembly == Some(topology);
        if !constant && !self.assembled_at.holds(t, &self.x0, &self.v0) {
            self.assembled_at.clear();
            self.jacobian.assemble(model, t, (&self.xs, &self.vs), stats);
            self.assembled_at.set(t, &self.x0, &self.v0);
            self.linear_assembly = linear.then_some(topology);
        } else if !linear {
            self.linear_assembly = None;
        }
        let gh = tab.gamma * h;
        self.jacobian.factor(model, &self.dofs, (gh, gh * gh), stats)?;
        let time_dependent = model.properties().time_dependent;
        let damping = self.jacobian.has_damping();
        for i in 0..s {
            if i > 0 {
                self.x1.copy_from_slice(&self.x0);
                self.v1.copy_from_slice(&self.v0);
                for j in 0..i {
                    axpy(tab.a[i][j], &self.ux[j], &mut self.x1);
                    axpy(tab.a[i][j], &self.uv[j], &mut self.v1);
                }
                self.dofs.scatter(&self.x1, &mut self.xs);
                self.dofs.scatter(&self.v1, &mut self.vs);
            }
            self.accelerations(model, t + tab.alpha[i] * h);
            stats.force_evaluations += 1;
            if let Some(particle) = model.take_non_finite_force() {
                return Err(StepError::NonFinite { particle, quantity: "force", t: t + h });
            }
            if i == 0 && time_dependent {
                // ∂a/∂t by a forward difference at y₀ (acc_free holds a(t₀, y₀) now).
                let delta = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
                self.a_t.copy_from_slice(&self.acc_free);
                self.accelerations(model, t + delta);
                stats.force_evaluations += 1;
                if let Some(particle) = model.take_non_finite_force() {
                    return Err(StepError::NonFinite { particle, quantity: "force", t: t + h });
                }
                for (at, a) in self.a_t.iter_mut().zip(self.acc_free.iter_mut()) {
                    let a0 = *at;
                    *at = (*a - a0) / delta;
                    *a = a0;
                }
            }
            self.rx.copy_from_slice(if i == 0 { &self.v0 } else { &self.v1 });
            self.rv.copy_from_slice(&self.acc_free);
            for j in 0..i {
                let cij = tab.c[i][j] / h;
                axpy(cij, &self.ux[j], &mut self.rx);
                axpy(cij, &self.uv[j], &mut self.rv);
            }
            if time_dependent {
                axpy(h * tab.gamma_sum[i], &self.a_t, &mut self.rv);
            }
            let mass = self.dofs.masses();
            if damping {
                self.jacobian.mul_damping(&self.rx, &mut self.dw);
                for k in 0..n {
                    self.w[k] = mass[k] * (gh * self.rv[k] + self.rx[k]) - gh * self.dw[k];
                }
            } else {
                for k in 0..n {
                    self.w[k] = mass[k] * (gh * self.rv[k] + self.rx[k]);
                }
            }
            self.jacobian.solve_in_place(&mut self.w, stats)?;
            for (((ux, uv), &w), &rx) in self.ux[i].iter_mut().zip(self.uv[i].iter_mut()).zip(&self.w).zip(&self.rx) {
                *uv = w - rx;
                *ux = gh * w;
            }
        }
        self.x1.copy_from_slice(&self.x0);
        self.v1.copy_from_slice(&self.v0);
        self.e_x.fill(0.0);
        self.e_v.fill(0.0);
        for j in 0..s {
            let (m, d) = (tab.m[j], tab.m[j] - tab.m_hat[j]);
            axpy(m, &self.ux[j], &mut self.x1);
            axpy(m, &self.uv[j], &mut self.v1);
            axpy(d, &self.ux[j], &mut self.e_x);
            axpy(d, &self.uv[j], &mut self.e_v);
        }
        write_end(state, &self.dofs, &self.x1, &self.v1);
        write_estimate(&self.dofs, &self.e_x, &self.e_v, error);
        Ok(())
    }
}

/// A fixed step (`error` is `None`) computes the estimate and ignores it; on a nonlinear scene
/// it is checked by the energy guard ([`StepEnergy`], as linearized backward Euler's step): a
/// step that raises K + U + dissipated − external work by more than
/// [`super::ENERGY_GUARD_RTOL`] of the energy it exchanged is retried in halves
/// ([`NewtonOptions::adaptive_halving`], default on, up to `max_halvings`) or fails with
/// [`StepError::EnergyRise`], the state as before the step. (Without it a fixed step far
/// beyond the linearization's reach — k = 10¹⁵ N/m springs swinging at h = 1/30 s — returned
/// `Ok` with K + U at 10¹⁷² J; tests/regressions/rosenbrock_fixed_step_blow_up.rs.)
impl<const D: usize, M> Scheme<D> for Rosenbrock<M> {
    fn info(&self) -> SchemeInfo {
        rosenbrock_info(&self.tableau)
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
            Some(error) => self.stages(model, state, h, error, stats),
            None => {
                // No estimate decides a fixed step: on a nonlinear scene the energy guard does,
                // as for linearized backward Euler (the step is not converged by construction).
                let (t, linear) = (state.t, model.properties().linear);
                let energy =
                    (!linear).then(|| StepEnergy::start(model, t, state.positions_flat(), state.velocities_flat()));
                let mut error = std::mem::take(&mut self.error);
                error.resize(state.y().len(), 0.0);
                let result = self.stages(model, state, h, &mut error, stats);
                self.error = error;
                result?;
                match energy.filter(|_| !self.dofs.is_empty()) {
                    Some(energy) => {
                        check_step_end(energy, model, state, h, None, (&self.dofs, &self.x0, &self.v0), stats)
                    }
                    None => Ok(()),
                }
            }
        }
    }
    /// On a linear scene A depends on h alone, and the held factorization serves every step of
    /// the same size: after accepted steps, the controller's growth is accumulated and taken
    /// only once it exceeds `LINEAR_KEEP_RATIO` (RADAU5 keeps h for ratios in [1, 1.2] to
    /// save its LU decompositions, Hairer & Wanner, *Solving ODEs II*, §IV.8). Accumulating
    /// matters: at a held h and a steady error the PI controller keeps proposing the same
    /// small growth, and a rule that only compared each proposal with 1.2 held the steps far
    /// below their optimum (3× the steps on the oscillator bank at rtol 0.1). A held step is
    /// smaller than the controller's, so the error test holds.
    fn propose_step(&mut self, h: f64, _error_norm: f64, accepted: bool, proposal: f64) -> f64 {
        if self.linear_assembly.is_none() || !accepted || proposal < h {
            self.held_growth = 1.0;
            return proposal;
        }
        self.held_growth *= proposal / h;
        if self.held_growth <= LINEAR_KEEP_RATIO {
            return h;
        }
        let next = h * self.held_growth;
        self.held_growth = 1.0;
        next
    }
    fn reset(&mut self) {
        self.assembled_at.clear();
        self.linear_assembly = None;
        self.held_growth = 1.0;
        self.jacobian.invalidate();
    }
    fn halving(&self) -> Option<usize> {
        self.halving
    }
}

/// Largest growth of an accepted step that a Rosenbrock run on a linear scene forgoes to keep
/// its factorization ([`Scheme::propose_step`]).
pub const LINEAR_KEEP_RATIO: f64 = 1.2;

/// y += a·x (skipped for a = 0: most tableau entries of late stages are).
#[inline]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    if a != 0.0 {
        for (yk, xk) in y.iter_mut().zip(x) {
            *yk += a * xk;
        }
    }
}
