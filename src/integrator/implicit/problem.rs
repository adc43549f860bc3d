use super::FreeDofs;
use crate::model::Model;
use crate::nonlinear::{AssembledMatrix, MatrixKey, MatrixPattern, NonlinearProblem};
use crate::state::State;

/// Multiple of ε·(size of the terms of g) below which a residual is rounding noise.
const ROUNDOFF_FACTOR: f64 = 16.0;

/// The nonlinear system one implicit step hands to [`super::NewtonSolver`], in the unknown
/// end-of-step velocities v of the free DOFs (length D·n_free).
///
/// Forces are evaluated at the affine maps x(v) = x̂ + c_x·v and u(v) = û + c_v·v at time
/// `t_eval`, and the residual is g(v) = M(v − v_b) − h_f·f(x(v), u(v), t_eval). Its Jacobian is
/// A = M − α·h·D − β·h²·K with α·h = h_f·c_v and β·h² = h_f·c_x. The driver knows nothing
/// else about the scheme. Pinned and kinematic particles are not unknowns: they keep the
/// positions of the state passed to the solver (kinematic ones are put on their path at
/// `t_eval` by the model).
#[derive(Clone, Copy, Debug)]
pub struct NewtonProblem<'a> {
    /// Start time of the step (reported in errors).
    pub t0: f64,
    /// End time of the step (reported when a force turns non-finite).
    pub t_end: f64,
    /// Time at which forces are evaluated.
    pub t_eval: f64,
    /// x̂ (free DOFs).
    pub x_hat: &'a [f64],
    /// c_x.
    pub x_scale: f64,
    /// û (free DOFs); `None` means zero.
    pub v_hat: Option<&'a [f64]>,
    /// c_v.
    pub v_scale: f64,
    /// v_b (free DOFs).
    pub v_base: &'a [f64],
    /// h_f.
    pub force_scale: f64,
    /// Take exactly one Newton step and accept it (linearized schemes).
    pub single_iteration: bool,
}

impl NewtonProblem<'_> {
    /// α·h, the coefficient of D in A = M − α·h·D − β·h²·K.
    pub fn damping_coefficient(&self) -> f64 {
        self.force_scale * self.v_scale
    }

    /// β·h², the coefficient of K.
    pub fn stiffness_coefficient(&self) -> f64 {
        self.force_scale * self.x_scale
    }
}

/// Evaluates residuals and incremental potentials of a [`NewtonProblem`] in owned buffers.
#[derive(Clone, Debug, Default)]
pub(crate) struct Evaluator {
    pub(crate) dofs: FreeDofs,
    /// Flat all-particle positions and velocities at the last evaluated iterate.
    pub(crate) x: Vec<f64>,
    pub(crate) u: Vec<f64>,
    force: Vec<f64>,
    /// Scratch for the round-off floor.
    terms: Vec<f64>,
}

impl Evaluator {
    /// Sizes the buffers and copies the non-free coordinates from `state`.
    pub(crate) fn prepare<const D: usize>(&mut self, model: &Model<D>, state: &State<D>) {
        self.dofs.update(model);
        self.x.clear();
        self.x.extend_from_slice(state.positions_flat());
        self.u.clear();
        self.u.extend_from_slice(state.velocities_flat());
        self.force.resize(self.x.len(), 0.0);
        self.terms.resize(self.dofs.len(), 0.0);
    }

    /// Puts x(v), u(v) into the flat buffers.
    pub(crate) fn set_point(&mut self, p: &NewtonProblem<'_>, v: &[f64]) {
        let full = self.dofs.full_indices();
        for (k, (&i, &vk)) in full.iter().zip(v).enumerate() {
            self.x[i] = p.x_hat[k] + p.x_scale * vk;
            self.u[i] = p.v_hat.map_or(0.0, |vh| vh[k]) + p.v_scale * vk;
        }
    }

    /// Puts x(0) = x̂ into the flat position buffer (velocities untouched).
    pub(crate) fn set_base_point(&mut self, p: &NewtonProblem<'_>) {
        for (k, &i) in self.dofs.full_indices().iter().enumerate() {
            self.x[i] = p.x_hat[k];
        }
    }

    /// g(v) into `g`; returns ‖g‖ (see [`super::NewtonOptions`] for the norm).
    pub(crate) fn residual<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        p: &NewtonProblem<'_>,
        v: &[f64],
        g: &mut [f64],
    ) -> f64 {
        self.set_point(p, v);
        model.eval_forces(p.t_eval, &self.x, &self.u, &mut self.force);
        let (full, mass) = (self.dofs.full_indices(), self.dofs.masses());
        for k in 0..g.len() {
            g[k] = mass[k] * (v[k] - p.v_base[k]) - p.force_scale * self.force[full[k]];
        }
        self.dofs.residual_norm(g)
    }

    /// The first particle whose force came out non-finite in the last evaluation, if any.
    pub(crate) fn first_non_finite_force<const D: usize>(&self) -> Option<usize> {
        self.dofs.full_indices().iter().find(|&&i| !self.force[i].is_finite()).map(|&i| i / D)
    }

    /// The incremental potential whose gradient is g when the scene is variational
    /// (every force is −∇U or a Rayleigh damper with R independent of x):
    /// Φ(v) = ½‖v − v_b‖²_M + (h_f/c_x)·U(x(v)) + (h_f/c_v)·R(u(v)) (Gast et al. 2015, for
    /// backward Euler Φ = ½‖v − v₀‖²_M + U(x₀ + h·v) + h·R(v)).
    pub(crate) fn potential<const D: usize>(&mut self, model: &mut Model<D>, p: &NewtonProblem<'_>, v: &[f64]) -> f64 {
        self.set_point(p, v);
        let kinetic: f64 =
            v.iter().zip(p.v_base).zip(self.dofs.masses()).map(|((vk, bk), mk)| 0.5 * mk * (vk - bk) * (vk - bk)).sum();
        let u = model.potential_energy(p.t_eval, &self.x, &self.u);
        let r = model.rayleigh_dissipation(p.t_eval, &self.x, &self.u);
        kinetic + p.force_scale / p.x_scale * u + p.force_scale / p.v_scale * r
    }
}

/// A [`NewtonProblem`] on a model, as the [`crate::nonlinear`] solvers see it: unknowns are
/// the free DOFs' end-of-step velocities, weights their masses (so norms are in m/s), the
/// system matrix A = M − α·h·D − β·h²·K over the model's Jacobian pattern, and — on a
/// variational scene — the incremental potential.
pub(crate) struct ParticleProblem<'a, 'p, const D: usize> {
    pub(crate) model: &'a mut Model<D>,
    pub(crate) eval: &'a mut Evaluator,
    pub(crate) problem: &'a NewtonProblem<'p>,
    /// Assemblies that included D.
    pub(crate) damping_assemblies: usize,
    /// The incremental potential is the line search's merit function (see
    /// [`ParticleProblem::merit_potential`]).
    pub(crate) variational: bool,
    /// The springs' geometric stiffness takes the tension linearized from the previous
    /// iterate ([`super::NewtonOptions::linearized_tension`]).
    pub(crate) linearized_tension: bool,
}

impl<const D: usize> ParticleProblem<'_, '_, D> {
    /// True when every force is −∇U or a Rayleigh damper and none depends on t: the scene's
    /// [`crate::model::SceneProperties::variational`], except that a damper with the exact,
    /// non-symmetric Jacobian (`DampingJacobian::Full`) counts too. Its R depends on x through
    /// the spring direction, so ∇Φ differs from g by O(h²·∂R/∂x) — exactly as with the symmetric
    /// treatment, whose Jacobian drops that part — and Φ stays a sound merit function: the
    /// search only runs along directions with gᵀΔv < 0, else along the definite matrix's.
    pub(crate) fn merit_potential(model: &Model<D>) -> bool {
        let p = model.properties();
        p.variational
            || model.forces().iter().all(|f| {
                let fp = f.properties();
                let potential_or_damper =
                    if fp.velocity_dependent { f.has_rayleigh_dissipation() } else { fp.conservative };
                !fp.time_dependent && potential_or_damper
            })
    }
}

impl<const D: usize> NonlinearProblem for ParticleProblem<'_, '_, D> {
    fn len(&self) -> usize {
        self.eval.dofs.len()
    }

    fn weights(&self) -> &[f64] {
        self.eval.dofs.masses()
    }

    fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
        self.eval.residual(self.model, self.problem, v, g)
    }

    fn step_norm(&self, u: &[f64]) -> f64 {
        self.eval.dofs.velocity_norm(u)
    }

    fn is_linear(&self) -> bool {
        self.model.properties().linear
    }

    fn is_symmetric(&self) -> bool {
        self.model.properties().symmetric
    }

    fn has_potential(&self) -> bool {
        self.variational
    }

    fn potential(&mut self, v: &[f64]) -> f64 {
        self.eval.potential(self.model, self.problem, v)
    }

    fn pattern(&mut self) -> MatrixPattern<'_> {
        let layout_version = self.model.topology_version();
        let symbolic_version = self.model.jacobian_topology_version();
        let pattern = self.model.pattern();
        MatrixPattern {
            layout_version,
            symbolic_version,
            dim: pattern.dim(),
            coupled_dim: pattern.coupled_dim(),
            coupled_nnz: pattern.coupled_nnz(),
            block: D,
            col_offsets: pattern.col_offsets(),
            row_indices: pattern.row_indices(),
            diagonal: pattern.diagonal_slots(),
        }
    }

    fn matrix_key(&self) -> MatrixKey {
        let p = self.problem;
        MatrixKey {
            structure: self.model.topology_version(),
            parameters: [p.damping_coefficient(), p.stiffness_coefficient().abs().sqrt()],
        }
    }

    fn write_matrix(&mut self, v: &[f64], project: bool, values: &mut [f64]) {
        let p = self.problem;
        self.eval.set_point(p, v);
        let (x, u) = (&self.eval.x, &self.eval.u);
        let scales = (-p.stiffness_coefficient(), -p.damping_coefficient());
        // One pass over the forces writes A itself (K and D are never formed).
        let with_d = self.model.assemble_system_matrix(p.t_eval, (x, u), values, scales, project);
        self.damping_assemblies += usize::from(with_d);
    }

    /// A₀ = M − α·h·D̄ − β·h²·K̄ with the forces' constant K̄, D̄ ([`crate::force::Force::add_constant_jacobian`]:
    /// Liu et al. 2013's k·(A_i A_iᵀ ⊗ I) for springs), a force without one contributing its
    /// definite Jacobian at `v`. It depends only on h, the scheme's coefficients, the masses and
    /// the topology — the [`MatrixKey`] — so the quasi-Newton mode factorizes it once for a run
    /// at fixed h.
    fn write_constant_matrix(&mut self, v: &[f64], values: &mut [f64]) {
        let p = self.problem;
        self.eval.set_point(p, v);
        let (x, u) = (&self.eval.x, &self.eval.u);
        let scales = (-p.stiffness_coefficient(), -p.damping_coefficient());
        let with_d = self.model.assemble_constant_matrix(p.t_eval, (x, u), values, scales);
        self.damping_assemblies += usize::from(with_d);
    }

    /// With [`super::NewtonOptions::linearized_tension`], the reference of the springs'
    /// geometric stiffness becomes x(`previous`) (then x is put back at `current`, where the
    /// round-off floor reads it).
    fn iterate_moved(&mut self, previous: &[f64], current: &[f64]) {
        if !self.linearized_tension {
            return;
        }
        let p = self.problem;
        if previous == current {
            // The exact model.
            self.model.set_tension_reference(p.t_eval, None);
            return;
        }
        self.eval.set_point(p, previous);
        self.model.set_tension_reference(p.t_eval, Some(&self.eval.x));
        self.eval.set_point(p, current);
    }

    /// ROUNDOFF_FACTOR·ε times the norm of m_k(|v_k| + |v_b,k|) + |g_k| + h_f·(Σ_j |K_kj|·|x_j| +
    /// Σ_j |D_kj|·|u_j|), the terms g is summed from. The force terms are estimated from the
    /// assembled A = M − c_K·K − c_D·D (c_K = h_f·c_x, c_D = h_f·c_v) as
    /// Σ_j |(A − M)_kj|·(|x_j|/|c_x| + |u_j|/|c_v|), which equals them where K and D do not
    /// cancel (the x term is dropped when c_x = 0, the u term when c_v = 0 or nothing depends on
    /// v), at the last evaluated x, u. A tolerance below it could never be met (e.g. an
    /// absolute tolerance of 0 on a scene at rest).
    fn roundoff_floor(&mut self, v: &[f64], g: &[f64], a: AssembledMatrix<'_>) -> f64 {
        let p = self.problem;
        let dofs = &self.eval.dofs;
        let (x, u, full, mass) = (&self.eval.x, &self.eval.u, dofs.full_indices(), dofs.masses());
        let terms = &mut self.eval.terms;
        let m = a.matrix;
        if m.dim() != terms.len() {
            return 0.0;
        }
        let inverse = |c: f64| if c == 0.0 { 0.0 } else { 1.0 / c.abs() };
        let damping = self.model.properties().velocity_dependent;
        let (wx, wu) = (inverse(p.x_scale), if damping { inverse(p.v_scale) } else { 0.0 });
        let (cp, ri, values) = (m.col_offsets(), m.row_indices(), m.values());
        terms.fill(0.0);
        for (j, &fj) in full.iter().enumerate() {
            let w = wx * x[fj].abs() + wu * u[fj].abs();
            for q in cp[j]..cp[j + 1] {
                terms[ri[q]] += values[q].abs() * w;
            }
        }
        // The diagonal holds m_k − c_K·K_kk − c_D·D_kk; the mass is not a force term.
        for (j, &slot) in a.diagonal.iter().enumerate() {
            let w = wx * x[full[j]].abs() + wu * u[full[j]].abs();
            terms[j] += ((values[slot] - mass[j]).abs() - values[slot].abs()) * w;
        }
        for k in 0..terms.len() {
            terms[k] += mass[k] * (v[k].abs() + p.v_base[k].abs()) + g[k].abs();
        }
        ROUNDOFF_FACTOR * f64::EPSILON * dofs.residual_norm(terms)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::force::{Drag, Gravity, HookeanSpring, HookeanSprings};
    use crate::state::OscillatingPath;
    use crate::system::ParticleSystem;

    /// Springs (stretched and compressed), gravity, drag, a pinned and a kinematic particle.
    fn scene() -> ParticleSystem<3> {
        let mut sys = ParticleSystem::<3>::new();
        let pin = sys.add_pinned([0.0, 0.0, 0.0]).unwrap();
        let kin = sys
            .add_kinematic(Arc::new(OscillatingPath {
                center: [1.0, 0.0, 0.0],
                amplitude: [0.0, 0.1, 0.0],
                frequency: 2.0,
                phase: 0.3,
            }))
            .unwrap();
        let mut free = Vec::new();
        for i in 0..4 {
            let x = [0.3 * i as f64, 0.4 + 0.1 * (i % 2) as f64, 0.05 * i as f64];
            free.push(sys.add_particle(x, [0.1 * i as f64, -0.2, 0.05], 0.2 + 0.1 * i as f64).unwrap());
        }
        let mut springs = HookeanSprings::new();
        let mut add =
            |i, j, rest| springs.add(HookeanSpring { i, j, stiffness: 50.0, rest_length: rest, damping: 0.0 });
        add(pin, free[0], 0.5);
        add(kin, free[3], 0.3);
        for w in free.windows(2) {
            add(w[0], w[1], 0.35);
        }
        add(free[0], free[2], 0.9);
        sys.add_force(Box::new(springs)).unwrap();
        sys.add_force(Box::new(Gravity::earth())).unwrap();
        sys.add_force(Box::new(Drag::new(0.7))).unwrap();
        sys
    }

    #[test]
    fn incremental_potential_gradient_is_the_residual() {
        let mut sys = scene();
        assert!(sys.model().properties().variational);
        let (model, state) = sys.parts_mut();
        let mut eval = Evaluator::default();
        eval.prepare(model, state);
        let n = eval.dofs.len();
        assert_eq!(n, 12);
        let mut x0 = vec![0.0; n];
        let mut v0 = vec![0.0; n];
        eval.dofs.gather(state.positions_flat(), &mut x0);
        eval.dofs.gather(state.velocities_flat(), &mut v0);
        let half: Vec<f64> = v0.iter().map(|v| 0.5 * v).collect();
        let h = 0.05;
        // Backward Euler, implicit midpoint and BDF2-like affine maps (c_x, û, c_v, h_f).
        let problems = [
            NewtonProblem {
                t0: 0.0,
                t_end: h,
                t_eval: h,
                x_hat: &x0,
                x_scale: h,
                v_hat: None,
                v_scale: 1.0,
                v_base: &v0,
                force_scale: h,
                single_iteration: false,
            },
            NewtonProblem {
                t0: 0.0,
                t_end: h,
                t_eval: 0.5 * h,
                x_hat: &x0,
                x_scale: 0.25 * h,
                v_hat: Some(&half),
                v_scale: 0.5,
                v_base: &v0,
                force_scale: h,
                single_iteration: false,
            },
            NewtonProblem {
                t0: 0.0,
                t_end: h,
                t_eval: h,
                x_hat: &x0,
                x_scale: 2.0 / 3.0 * h,
                v_hat: None,
                v_scale: 1.0,
                v_base: &half,
                force_scale: 2.0 / 3.0 * h,
                single_iteration: false,
            },
        ];
        let v: Vec<f64> = (0..n).map(|k| ((k as f64) * 1.7).sin()).collect();
        for p in &problems {
            let mut g = vec![0.0; n];
            eval.residual(model, p, &v, &mut g);
            let mut vp = v.clone();
            for k in 0..n {
                // Central differences: truncation ~ε²·Φ''' ≈ 1e-12, rounding ~1e-16·|Φ|/ε ≈ 1e-10.
                let eps = 1e-6;
                vp[k] = v[k] + eps;
                let up = eval.potential(model, p, &vp);
                vp[k] = v[k] - eps;
                let down = eval.potential(model, p, &vp);
                vp[k] = v[k];
                let fd = (up - down) / (2.0 * eps);
                assert!((fd - g[k]).abs() <= 1e-7 * (1.0 + g[k].abs()), "dof {k}: ∂Φ/∂v = {fd}, residual {}", g[k]);
            }
        }
    }
}
