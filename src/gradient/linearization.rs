//! The exact linearization of one converged step: K = ∂f/∂x and D = ∂f/∂v at the step's
//! evaluation point (every force's [`crate::force::Force::add_exact_jacobian`], no projection),
//! A = M − h_f·c_v·D − h_f·c_x·K, and solves with A or Aᵀ.
//!
//! With frozen dampers ([`crate::force::DampingJacobian::Frozen`], the default) the forces are
//! frozen at the step's reference point x̄ ([`super::StepRule::reference_point`]) while the
//! step is linearized, exactly as the forward solve was: K and D are then the frozen force's
//! (A symmetric, Cholesky), ∂f/∂p is taken along the frozen directions, and K̄ = ∂f/∂x̄
//! ([`crate::force::Force::add_damping_reference_jacobian`]) carries the dependence of the
//! frozen directions on the history.
//!
//! A factorization is reused whenever the matrix to factor is bitwise the one factored last
//! (a linear scene at fixed h: one factorization for the whole backward pass); a symmetric
//! matrix goes to Cholesky, a non-symmetric one (damped springs, whose ∂f/∂x is not
//! symmetric) to LU of Aᵀ itself, since the sparse solvers do not solve with the transpose.

use super::rule::StepRule;
use super::GradientError;
use crate::assembly::{JacobianPattern, JacobianWriter};
use crate::force::EvalContext;
use crate::linsolve::{LinearSolveError, SparseDirectSolver};
use crate::model::Model;
use crate::state::{as_points, as_points_mut, ParticleKind};

/// Counts of the linear algebra of a backward (or sensitivity) pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinearizationStats {
    /// Exact K and D assembled (one per step).
    pub jacobian_assemblies: usize,
    /// Numeric factorizations.
    pub factorizations: usize,
    /// Steps that reused the previous factorization (the matrix was bitwise the same).
    pub factorization_reuses: usize,
    /// Linear solves (one per step for the adjoint, one per step and parameter forward).
    pub solves: usize,
    /// Factorizations of a non-symmetric matrix (LU).
    pub lu_factorizations: usize,
}

impl LinearizationStats {
    /// Adds `other` to these counts.
    pub fn accumulate(&mut self, other: &Self) {
        self.jacobian_assemblies += other.jacobian_assemblies;
        self.factorizations += other.factorizations;
        self.factorization_reuses += other.factorization_reuses;
        self.solves += other.solves;
        self.lu_factorizations += other.lu_factorizations;
    }
}

pub(crate) struct Linearization<const D: usize> {
    pattern: JacobianPattern<D>,
    /// Slot of entry (j, i) for the slot of entry (i, j).
    transpose: Vec<usize>,
    k: Vec<f64>,
    d: Vec<f64>,
    a: Vec<f64>,
    /// K̄ = ∂f/∂x̄, valid while `frozen`.
    kbar: Vec<f64>,
    /// Whether some force is frozen at x̄ (between [`Linearization::freeze`] and
    /// [`Linearization::thaw`]), with x̄ over the free DOFs and over all particles.
    frozen: bool,
    x_ref: Vec<f64>,
    x_ref_full: Vec<f64>,
    /// The values handed to the solver (A or Aᵀ) and whether they are in `factored`.
    to_factor: Vec<f64>,
    factored: Vec<f64>,
    has_factor: bool,
    solver: SparseDirectSolver,
    /// Evaluation point over all particles.
    pub(crate) x: Vec<f64>,
    pub(crate) u: Vec<f64>,
    pub(crate) t: f64,
    /// Mass of each free DOF.
    pub(crate) mass: Vec<f64>,
    pub(crate) stats: LinearizationStats,
}

impl<const D: usize> Linearization<D> {
    /// Prepares for `model` (whose DOFs must be refreshed); `x`, `u` start as `x0`, `v0` (all
    /// particles), which give the non-free particles' coordinates.
    pub(crate) fn new(model: &mut Model<D>, full: &[usize], x0: &[f64], v0: &[f64]) -> Result<Self, GradientError> {
        for (i, f) in model.forces().iter().enumerate() {
            if !f.properties().has_jacobian {
                return Err(GradientError::NoJacobian { force: i, name: f.name().to_string() });
            }
        }
        let pattern = model.pattern().clone();
        let (cp, ri) = (pattern.col_offsets(), pattern.row_indices());
        let mut transpose = vec![0; pattern.nnz()];
        for j in 0..pattern.dim() {
            for s in cp[j]..cp[j + 1] {
                let i = ri[s];
                let col = &ri[cp[i]..cp[i + 1]];
                // The pattern is structurally symmetric (JacobianPattern declares block pairs).
                transpose[s] = cp[i] + col.binary_search(&j).expect("structurally symmetric pattern");
            }
        }
        let nnz = pattern.nnz();
        let mass = (0..full.len()).map(|k| model.dof_mass(k)).collect();
        Ok(Self {
            pattern,
            transpose,
            k: vec![0.0; nnz],
            d: vec![0.0; nnz],
            a: vec![0.0; nnz],
            kbar: vec![0.0; nnz],
            frozen: false,
            x_ref: vec![0.0; full.len()],
            x_ref_full: x0.to_vec(),
            to_factor: vec![0.0; nnz],
            factored: vec![0.0; nnz],
            has_factor: false,
            solver: SparseDirectSolver::new(),
            x: x0.to_vec(),
            u: v0.to_vec(),
            t: 0.0,
            mass,
            stats: LinearizationStats::default(),
        })
    }

    /// Sets the evaluation point of a step from its history and converged v₊ (free DOFs):
    /// x_e = x̂ + c_x·v₊, u_e = û + c_v·v₊ as Newton evaluated them, kinematic particles on
    /// their path at t_e. `x_hat`, `u_hat` are the rule's history terms.
    pub(crate) fn set_point(
        &mut self,
        model: &Model<D>,
        rule: &StepRule,
        full: &[usize],
        (x_hat, u_hat): (&[f64], Option<&[f64]>),
        v_end: &[f64],
    ) {
        for (k, &i) in full.iter().enumerate() {
            self.x[i] = x_hat[k] + rule.x_scale * v_end[k];
            self.u[i] = u_hat.map_or(0.0, |u| u[k]) + rule.v_scale * v_end[k];
        }
        self.t = rule.t_eval;
        let (xp, up) = (as_points_mut::<D>(&mut self.x), as_points_mut::<D>(&mut self.u));
        for (p, kind) in model.kinds().iter().enumerate() {
            if let ParticleKind::Kinematic(path) = kind {
                xp[p] = path.position(self.t);
                up[p] = path.velocity(self.t);
            }
        }
    }

    /// Freezes the model's dampers at the rule's reference point x̄ of the history `xs`, `vs`
    /// (free DOFs; the others as at the current point, set by [`Linearization::set_point`]
    /// first), as the forward solve froze them; true when some force froze. The caller must
    /// [`Linearization::thaw`] whatever happens next.
    pub(crate) fn freeze(
        &mut self,
        model: &mut Model<D>,
        rule: &StepRule,
        full: &[usize],
        xs: [&[f64]; 2],
        vs: [&[f64]; 2],
    ) -> bool {
        rule.reference_point(xs, vs, &mut self.x_ref);
        self.x_ref_full.copy_from_slice(&self.x);
        for (k, &i) in full.iter().enumerate() {
            self.x_ref_full[i] = self.x_ref[k];
        }
        self.frozen = model.freeze_damping_directions(rule.t_eval, Some(&self.x_ref_full));
        self.frozen
    }

    /// Thaws what [`Linearization::freeze`] froze.
    pub(crate) fn thaw(&mut self, model: &mut Model<D>) {
        if self.frozen {
            model.freeze_damping_directions(self.t, None);
            self.frozen = false;
        }
    }

    /// True between a [`Linearization::freeze`] that froze some force and its thaw: K̄ is set.
    pub(crate) fn frozen(&self) -> bool {
        self.frozen
    }

    /// The evaluation context at the current point.
    pub(crate) fn context<'a>(&'a self, model: &'a Model<D>) -> EvalContext<'a, D> {
        EvalContext { t: self.t, x: as_points(&self.x), v: as_points(&self.u), masses: model.masses() }
    }

    /// Assembles the exact K and D at the current point, and A = M − c_D·D − c_K·K.
    pub(crate) fn assemble(&mut self, model: &Model<D>, rule: &StepRule) {
        self.k.fill(0.0);
        self.d.fill(0.0);
        let ctx = EvalContext { t: self.t, x: as_points(&self.x), v: as_points(&self.u), masses: model.masses() };
        for (fi, force) in model.forces().iter().enumerate() {
            let mut w = JacobianWriter::new(
                self.pattern.force_slots(fi),
                self.pattern.diagonal_slots(),
                &mut self.k,
                Some(&mut self.d),
                false,
            );
            force.add_exact_jacobian(&ctx, &mut w);
        }
        if self.frozen {
            self.kbar.fill(0.0);
            for (fi, force) in model.forces().iter().enumerate() {
                let slots = self.pattern.force_slots(fi);
                let mut w = JacobianWriter::new(slots, self.pattern.diagonal_slots(), &mut self.kbar, None, false);
                force.add_damping_reference_jacobian(&ctx, &mut w);
            }
        }
        let (cd, ck) = (rule.damping_coefficient(), rule.stiffness_coefficient());
        for ((a, k), d) in self.a.iter_mut().zip(&self.k).zip(&self.d) {
            *a = -ck * k - cd * d;
        }
        for (kdof, &slot) in self.pattern.diagonal_slots().iter().enumerate() {
            self.a[slot] += self.mass[kdof];
        }
        self.stats.jacobian_assemblies += 1;
    }

    /// Factors A (or Aᵀ with `transposed`), unless the matrix is bitwise the one factored last.
    pub(crate) fn factor(&mut self, transposed: bool, step: usize) -> Result<(), GradientError> {
        let symmetric = self.transpose.iter().enumerate().all(|(s, &t)| self.a[s] == self.a[t]);
        if transposed && !symmetric {
            for (s, &t) in self.transpose.iter().enumerate() {
                self.to_factor[s] = self.a[t];
            }
        } else {
            self.to_factor.copy_from_slice(&self.a);
        }
        if self.has_factor && self.to_factor == self.factored {
            self.stats.factorization_reuses += 1;
            return Ok(());
        }
        self.has_factor = false;
        let wrap = |source| GradientError::LinearSolve { step, source };
        let (dim, cp, ri) = (self.pattern.dim(), self.pattern.col_offsets(), self.pattern.row_indices());
        self.solver.set_pattern(0, dim, cp, ri).map_err(wrap)?;
        self.solver.factorize(&self.to_factor, symmetric).map_err(wrap)?;
        std::mem::swap(&mut self.factored, &mut self.to_factor);
        self.has_factor = true;
        self.stats.factorizations += 1;
        self.stats.lu_factorizations += usize::from(!symmetric);
        Ok(())
    }

    /// Solves in place with the factored matrix.
    pub(crate) fn solve(&mut self, rhs: &mut [f64], step: usize) -> Result<(), GradientError> {
        self.stats.solves += 1;
        self.solver.solve_in_place(rhs).map_err(|source: LinearSolveError| GradientError::LinearSolve { step, source })
    }

    /// out = Kᵀ·y (`transposed`) or K·y.
    pub(crate) fn k_mul(&self, y: &[f64], out: &mut [f64], transposed: bool) {
        self.mul(&self.k, y, out, transposed);
    }

    /// out = K̄ᵀ·y or K̄·y (K̄ = ∂f/∂x̄; only while [`Linearization::frozen`]).
    pub(crate) fn kbar_mul(&self, y: &[f64], out: &mut [f64], transposed: bool) {
        self.mul(&self.kbar, y, out, transposed);
    }

    /// out = Dᵀ·y or D·y.
    pub(crate) fn d_mul(&self, y: &[f64], out: &mut [f64], transposed: bool) {
        self.mul(&self.d, y, out, transposed);
    }

    fn mul(&self, values: &[f64], y: &[f64], out: &mut [f64], transposed: bool) {
        let (cp, ri) = (self.pattern.col_offsets(), self.pattern.row_indices());
        if transposed {
            for (j, o) in out.iter_mut().enumerate() {
                *o = (cp[j]..cp[j + 1]).map(|s| values[s] * y[ri[s]]).sum();
            }
        } else {
            out.fill(0.0);
            for (j, &yj) in y.iter().enumerate() {
                for s in cp[j]..cp[j + 1] {
                    out[ri[s]] += values[s] * yj;
                }
            }
        }
    }
}
