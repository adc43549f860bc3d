use super::equilibrium::check_jacobians;
use super::newton::{self, NewtonSettings, NewtonWorkspace, Proximal};
use super::{EnergyBuffers, MinimizeError, StaticEnergy};
use crate::setters::chainable_setters;
use crate::system::ParticleSystem;

/// How [`GradientFlow`] discretises ṗ = −∇E(p) in pseudo-time with step τ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FlowScheme {
    /// p₁ = p₀ − τ·∇E(p₀): gradient descent with step τ. First order; on E = ½λ|p|² the
    /// amplification is 1 − τλ, stable for τ < 2/λ_max(∇²E).
    ForwardEuler,
    /// p₁ = p₀ − τ·∇E(p₁), i.e. p₁ = argmin E(p) + |p − p₀|²/(2τ) (the proximal step), solved
    /// by Newton on the sparse Hessian −K + I/τ with a line search on that energy: one linear
    /// solve per Newton iteration. First order; amplification 1/(1 + τλ), so E decreases for
    /// every τ > 0 (Ambrosio, Gigli & Savaré, *Gradient Flows*, 2008, §2.2 — the minimizing
    /// movement). Needs every force's Jacobian.
    BackwardEuler,
}

/// Newton settings of [`FlowScheme::BackwardEuler`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct FlowOptions {
    /// A step is solved when max|∇E(p₁) + (p₁ − p₀)/τ| is at most this times max|∇E(p₀)|
    /// (default 1e-10).
    pub newton_rtol: f64,
    /// Newton iterations per step before [`MinimizeError::NotConverged`] (default 100: as τ
    /// grows the step approaches a full static solve, tens of iterations from a far start).
    pub max_newton_iterations: usize,
    /// Step halvings per line search (default 30).
    pub max_backtracks: usize,
}

chainable_setters!(FlowOptions { newton_rtol: f64, max_newton_iterations: usize, max_backtracks: usize });

impl Default for FlowOptions {
    fn default() -> Self {
        Self { newton_rtol: 1e-10, max_newton_iterations: 100, max_backtracks: 30 }
    }
}

/// What one [`GradientFlow::step`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlowStep {
    /// E before the step.
    pub energy_before: f64,
    /// E after the step.
    pub energy_after: f64,
    /// Max-norm of ∇E (the force on the free particles) before the step.
    pub gradient_before: f64,
    /// Newton iterations (implicit schemes).
    pub newton_iterations: usize,
    /// Numeric factorizations (implicit schemes).
    pub factorizations: usize,
}

/// Gradient flow ṗ = −∇E(p) of a conservative scene's potential energy (see [`StaticEnergy`]:
/// pinned and kinematic particles held, forces evaluated at rest), stepped in pseudo-time.
///
/// Moves the free particles' positions only; velocities and the system's time are untouched.
/// The flow decreases E monotonically and ends at a minimum — an over-damped relaxation, the
/// classic way to bring a scene to rest. Buffers are owned and sized on first use.
pub struct GradientFlow {
    scheme: FlowScheme,
    options: FlowOptions,
    buffers: EnergyBuffers,
    newton: NewtonWorkspace,
    p: Vec<f64>,
    p0: Vec<f64>,
    g: Vec<f64>,
}

impl GradientFlow {
    /// A flow stepped with `scheme` and default [`FlowOptions`].
    pub fn new(scheme: FlowScheme) -> Self {
        Self::with_options(scheme, FlowOptions::default())
    }

    /// A flow stepped with `scheme` and `options`.
    pub fn with_options(scheme: FlowScheme, options: FlowOptions) -> Self {
        Self {
            scheme,
            options,
            buffers: EnergyBuffers::default(),
            newton: NewtonWorkspace::default(),
            p: Vec::new(),
            p0: Vec::new(),
            g: Vec::new(),
        }
    }

    /// The scheme.
    pub fn scheme(&self) -> FlowScheme {
        self.scheme
    }

    /// Takes one step of pseudo-time `tau`. Errors on a non-positive τ, a scene without
    /// energy, and non-finite energies or forces (the system is then unchanged).
    pub fn step<const D: usize>(&mut self, sys: &mut ParticleSystem<D>, tau: f64) -> Result<FlowStep, MinimizeError> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(MinimizeError::InvalidOption { name: "tau", value: tau, requirement: "positive and finite" });
        }
        let o = self.options;
        if !(o.newton_rtol.is_finite() && o.newton_rtol > 0.0) {
            let (name, requirement) = ("newton_rtol", "positive and finite");
            return Err(MinimizeError::InvalidOption { name, value: o.newton_rtol, requirement });
        }
        sys.validate()?;
        let (model, state) = sys.parts_mut();
        let mut energy = StaticEnergy::new(model, state, &mut self.buffers)?;
        let n = energy.dim();
        self.p.resize(n, 0.0);
        self.g.resize(n, 0.0);
        energy.start(&mut self.p);
        let energy_before = finite_energy(&mut energy, &self.p, 0)?;
        let gradient_before = gradient(&mut energy, &self.p, &mut self.g, 0)?;
        let mut out = FlowStep { energy_before, gradient_before, ..FlowStep::default() };
        match self.scheme {
            FlowScheme::ForwardEuler => {
                for (p, g) in self.p.iter_mut().zip(&self.g) {
                    *p -= tau * g;
                }
            }
            FlowScheme::BackwardEuler if gradient_before > 0.0 => {
                check_jacobians(&energy)?;
                self.p0.clear();
                self.p0.extend_from_slice(&self.p);
                // From p₀, Newton's first step is the linearly implicit (Rosenbrock) step.
                let settings = NewtonSettings {
                    method: "backward Euler",
                    tolerance: o.newton_rtol * gradient_before,
                    max_iterations: o.max_newton_iterations,
                    max_backtracks: o.max_backtracks,
                };
                let prox = Proximal { shift: 1.0 / tau, anchor: &self.p0 };
                let progress = newton::minimize(&mut self.newton, &mut energy, &mut self.p, Some(prox), &settings)?;
                out.newton_iterations = progress.iterations;
                out.factorizations = progress.factorizations;
            }
            FlowScheme::BackwardEuler => {}
        }
        out.energy_after = finite_energy(&mut energy, &self.p, 1)?;
        let x = sys.state_mut().positions_mut();
        for (k, &q) in self.buffers.free_particles().iter().enumerate() {
            x[q].copy_from_slice(&self.p[D * k..D * k + D]);
        }
        Ok(out)
    }
}

fn finite_energy<const D: usize>(
    e: &mut StaticEnergy<'_, D>,
    p: &[f64],
    iteration: usize,
) -> Result<f64, MinimizeError> {
    let u = e.energy(p);
    if u.is_finite() {
        Ok(u)
    } else {
        Err(MinimizeError::NonFinite { quantity: "energy", particle: None, iteration })
    }
}

fn gradient<const D: usize>(
    e: &mut StaticEnergy<'_, D>,
    p: &[f64],
    g: &mut [f64],
    iteration: usize,
) -> Result<f64, MinimizeError> {
    e.gradient(p, g).map_err(|q| MinimizeError::NonFinite { quantity: "force", particle: Some(q), iteration })
}
