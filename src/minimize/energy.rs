use super::MinimizeError;
use crate::force::EvalContext;
use crate::model::Model;
use crate::state::{as_points, as_points_mut, State};

/// The potential energy of a scene as a function of its free coordinates, E(p) = Σ U(x(p), t),
/// with pinned particles where they are, kinematic ones on their path at the state's time t,
/// and every particle at rest (v = 0).
///
/// p holds the free particles' positions in [`crate::state::DofMap`] order (`D` coordinates
/// per free particle), the order of the Jacobian pattern, so ∇²E = −K over the same pattern.
/// The gradient is ∇E = −f(x(p), 0, t) on the free particles. That holds when every force is
/// −∇U at rest, which [`StaticEnergy::new`] checks: a force must be conservative with a
/// potential, or velocity dependent with a Rayleigh dissipation (a damper, drag) whose
/// non-potential part vanishes at rest — drag towards a nonzero wind does not.
pub struct StaticEnergy<'a, const D: usize> {
    model: &'a mut Model<D>,
    t: f64,
    buf: &'a mut EnergyBuffers,
    energy_evaluations: usize,
    gradient_evaluations: usize,
}

/// The work vectors of a [`StaticEnergy`], kept by callers that build one per step (so steps
/// do not allocate) together with the topology version whose forces were last checked.
#[derive(Clone, Debug, Default)]
pub struct EnergyBuffers {
    x: Vec<f64>,
    v: Vec<f64>,
    f: Vec<f64>,
    free: Vec<usize>,
    checked: Option<u64>,
}

impl EnergyBuffers {
    /// The free particles of the last [`StaticEnergy`] built on these buffers, in the order of
    /// its unknowns.
    pub fn free_particles(&self) -> &[usize] {
        &self.free
    }
}

impl<'a, const D: usize> StaticEnergy<'a, D> {
    /// The energy of `model` around `state` (whose positions fix the non-free particles and
    /// give the starting point [`StaticEnergy::start`]), working in `buffers`. Errors when a
    /// force does not qualify (see the type's docs; checked once per topology version of the
    /// model) or the state's positions are not finite.
    pub fn new(
        model: &'a mut Model<D>,
        state: &State<D>,
        buffers: &'a mut EnergyBuffers,
    ) -> Result<Self, MinimizeError> {
        model.refresh_dofs();
        let n = D * model.n_particles();
        let buf = buffers;
        buf.free.clear();
        buf.free.extend_from_slice(model.dofs().free_particles());
        buf.x.clear();
        buf.x.extend_from_slice(state.positions_flat());
        buf.v.clear();
        buf.v.resize(n, 0.0);
        buf.f.resize(n, 0.0);
        if let Some(p) = as_points::<D>(&buf.x).iter().position(|x| !x.iter().all(|c| c.is_finite())) {
            return Err(MinimizeError::NonFinite { quantity: "position", particle: Some(p), iteration: 0 });
        }
        let version = model.topology_version();
        let mut e = Self { t: state.t, buf, energy_evaluations: 0, gradient_evaluations: 0, model };
        if e.buf.checked != Some(version) {
            e.buf.checked = None;
            e.check_conservative()?;
            e.buf.checked = Some(version);
        }
        Ok(e)
    }

    fn check_conservative(&mut self) -> Result<(), MinimizeError> {
        let b = &mut *self.buf;
        let ctx = EvalContext { t: self.t, x: as_points(&b.x), v: as_points(&b.v), masses: self.model.masses() };
        let at_rest = as_points_mut::<D>(&mut b.f);
        for (index, force) in self.model.forces().iter().enumerate() {
            let props = force.properties();
            let fail = |reason| MinimizeError::NonConservative { force: index, name: force.name().to_string(), reason };
            if props.conservative {
                if force.potential_energy(&ctx).is_none() {
                    return Err(fail("it reports no potential energy"));
                }
            } else if props.velocity_dependent && force.has_rayleigh_dissipation() {
                at_rest.fill([0.0; D]);
                force.add_nonconservative_force(&ctx, at_rest);
                if at_rest.iter().flatten().any(|&c| c != 0.0) {
                    return Err(fail("its non-potential part does not vanish at rest (e.g. drag towards a wind)"));
                }
            } else {
                return Err(fail("it has no potential (a driving, time-dependent or user force without one)"));
            }
        }
        Ok(())
    }

    /// Number of unknowns: `D` times the number of free particles.
    pub fn dim(&self) -> usize {
        D * self.buf.free.len()
    }

    /// The free particles, in the order of the unknowns.
    pub fn free_particles(&self) -> &[usize] {
        &self.buf.free
    }

    /// The time t the energy is evaluated at.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The model.
    pub fn model(&mut self) -> &mut Model<D> {
        self.model
    }

    /// The model, read-only.
    pub fn model_ref(&self) -> &Model<D> {
        self.model
    }

    /// Energy evaluations so far.
    pub fn energy_evaluations(&self) -> usize {
        self.energy_evaluations
    }

    /// Gradient evaluations so far.
    pub fn gradient_evaluations(&self) -> usize {
        self.gradient_evaluations
    }

    /// Writes the free coordinates of the starting state into `p`.
    pub fn start(&self, p: &mut [f64]) {
        let x = as_points::<D>(&self.buf.x);
        for (k, &q) in self.buf.free.iter().enumerate() {
            p[D * k..D * k + D].copy_from_slice(&x[q]);
        }
    }

    fn scatter(&mut self, p: &[f64]) {
        debug_assert_eq!(p.len(), self.dim());
        let x = as_points_mut::<D>(&mut self.buf.x);
        for (k, &q) in self.buf.free.iter().enumerate() {
            x[q].copy_from_slice(&p[D * k..D * k + D]);
        }
    }

    /// The full positions (all particles, flat) of the last evaluation.
    pub fn positions(&self) -> &[f64] {
        &self.buf.x
    }

    /// E(p) (may be non-finite; callers turn that into [`MinimizeError::NonFinite`]).
    pub fn energy(&mut self, p: &[f64]) -> f64 {
        self.scatter(p);
        self.energy_evaluations += 1;
        self.model.potential_energy(self.t, &self.buf.x, &self.buf.v)
    }

    /// g = ∇E(p) = −f on the free particles; returns max|g| or, when a component is not
    /// finite, the first free particle concerned.
    pub fn gradient(&mut self, p: &[f64], g: &mut [f64]) -> Result<f64, usize> {
        self.scatter(p);
        self.gradient_evaluations += 1;
        let b = &mut *self.buf;
        self.model.eval_forces(self.t, &b.x, &b.v, &mut b.f);
        let f = as_points::<D>(&b.f);
        let mut max: f64 = 0.0;
        for (k, &q) in b.free.iter().enumerate() {
            for r in 0..D {
                let c = -f[q][r];
                if !c.is_finite() {
                    return Err(q);
                }
                g[D * k + r] = c;
                max = max.max(c.abs());
            }
        }
        Ok(max)
    }

    /// H = ∇²E(p) = −K(x(p), 0, t) into `h` laid out as [`Model::pattern`]; with `project`,
    /// forces clamp the terms that make −K indefinite (compressed springs), so H ⪰ 0 for
    /// springs and gravity.
    pub fn hessian(&mut self, p: &[f64], h: &mut [f64], project: bool) {
        self.scatter(p);
        self.model.assemble_jacobians(self.t, &self.buf.x, &self.buf.v, h, None, project);
        h.iter_mut().for_each(|c| *c = -*c);
    }
}
