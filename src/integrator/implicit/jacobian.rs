use std::time::Instant;

use crate::integrator::implicit::FreeDofs;
use crate::integrator::{StepError, StepStats};
use crate::linsolve::{CscRef, SparseDirectSolver};
use crate::model::Model;

/// K = ∂f/∂x and D = ∂f/∂v over the free DOFs at one state, kept as two value arrays over the
/// model's Jacobian pattern, and the factorization of A = M − c_D·D − c_K·K formed from them.
///
/// For the schemes that use the Jacobian itself rather than Newton (the Rosenbrock methods of
/// [`super::Rosenbrock`]): one assembly gives both the system matrix, for any coefficients,
/// and the products D·w the velocity-level stages need. The whole pattern (coupled prefix and
/// diagonal tail) is factorized as one matrix by [`SparseDirectSolver`] (Cholesky when K and D
/// are symmetric, LDLᵀ / LU otherwise), its symbolic analysis redone only when the model's
/// topology changes. Every buffer is sized then: assembling, factorizing and solving allocate
/// nothing (faer's LU fallback excepted).
#[derive(Default)]
pub(crate) struct AssembledJacobian {
    topology: Option<u64>,
    col_offsets: Vec<usize>,
    row_indices: Vec<usize>,
    diagonal: Vec<usize>,
    k: Vec<f64>,
    d: Vec<f64>,
    a: Vec<f64>,
    /// D was assembled (some force depends on v).
    has_d: bool,
    symmetric: bool,
    direct: SparseDirectSolver,
    /// (c_D, c_K) of the held factorization.
    factored: Option<(f64, f64)>,
}

impl AssembledJacobian {
    /// Drops the assembled values and the factorization (the symbolic analysis is kept).
    pub(crate) fn invalidate(&mut self) {
        self.factored = None;
    }

    fn fit_pattern<const D: usize>(&mut self, model: &mut Model<D>) {
        let topology = model.topology_version();
        if self.topology == Some(topology) {
            return;
        }
        let pattern = model.pattern();
        self.col_offsets.clear();
        self.col_offsets.extend_from_slice(pattern.col_offsets());
        self.row_indices.clear();
        self.row_indices.extend_from_slice(pattern.row_indices());
        self.diagonal.clear();
        self.diagonal.extend_from_slice(pattern.diagonal_slots());
        let nnz = pattern.nnz();
        for b in [&mut self.k, &mut self.d, &mut self.a] {
            b.clear();
            b.resize(nnz, 0.0);
        }
        self.topology = Some(topology);
        self.factored = None;
    }

    /// Assembles K and D (D only when some force depends on v) at the flat all-particle state
    /// (t, x, v).
    pub(crate) fn assemble<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        t: f64,
        (x, v): (&[f64], &[f64]),
        stats: &mut StepStats,
    ) {
        let start = Instant::now();
        self.fit_pattern(model);
        let props = model.properties();
        self.has_d = props.velocity_dependent;
        self.symmetric = props.symmetric;
        let d = if self.has_d { Some(&mut self.d[..]) } else { None };
        model.assemble_jacobians(t, x, v, &mut self.k, d, false);
        if !self.has_d {
            self.d.fill(0.0);
        }
        self.factored = None;
        stats.jacobian_assemblies += 1;
        stats.damping_assemblies += usize::from(self.has_d);
        stats.time_assembly += start.elapsed();
    }

    /// Entries of the held Cholesky factor's storage (0 before the first factorization):
    /// the fill that prices a factorization and a solve ([`crate::integrator::Auto`]'s cost
    /// model).
    pub(crate) fn factor_len(&self) -> usize {
        self.direct.factor_len()
    }

    /// True when D is not identically zero (it was assembled).
    pub(crate) fn has_damping(&self) -> bool {
        self.has_d
    }

    /// Forms A = M − c_D·D − c_K·K from the assembled values (`dofs` gives the masses) and
    /// factorizes it; nothing is done when the held factorization has these coefficients.
    pub(crate) fn factor<const D: usize>(
        &mut self,
        model: &Model<D>,
        dofs: &FreeDofs,
        (c_d, c_k): (f64, f64),
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        if self.factored == Some((c_d, c_k)) {
            stats.factorization_reuses += 1;
            return Ok(());
        }
        let start = Instant::now();
        self.factored = None;
        for ((a, &k), &d) in self.a.iter_mut().zip(&self.k).zip(&self.d) {
            *a = -c_k * k - c_d * d;
        }
        for (&slot, &m) in self.diagonal.iter().zip(dofs.masses()) {
            self.a[slot] += m;
        }
        let dim = self.diagonal.len();
        let topology = self.topology.unwrap_or(model.topology_version());
        if self.direct.set_pattern(topology, dim, &self.col_offsets, &self.row_indices)? {
            stats.symbolic_analyses += 1;
        }
        let before = self.direct.symbolic_analyses();
        let f = self.direct.factorize(&self.a, self.symmetric)?;
        stats.symbolic_analyses += self.direct.symbolic_analyses() - before;
        stats.indefinite_fallbacks += usize::from(f.indefinite_fallback);
        stats.factorizations += 1;
        stats.linear_solver = Some(f.kind);
        stats.time_factorization += start.elapsed();
        self.factored = Some((c_d, c_k));
        Ok(())
    }

    /// Overwrites `rhs` with A⁻¹·rhs (after [`AssembledJacobian::factor`]).
    pub(crate) fn solve_in_place(&mut self, rhs: &mut [f64], stats: &mut StepStats) -> Result<(), StepError> {
        let start = Instant::now();
        let result = self.direct.solve_in_place(rhs);
        stats.time_solve += start.elapsed();
        result.map_err(StepError::from)
    }

    /// out = D·w.
    pub(crate) fn mul_damping(&self, w: &[f64], out: &mut [f64]) {
        CscRef::new(self.diagonal.len(), &self.col_offsets, &self.row_indices, &self.d).mul_vec(w, out);
    }

    /// out = K·w.
    pub(crate) fn mul_stiffness(&self, w: &[f64], out: &mut [f64]) {
        CscRef::new(self.diagonal.len(), &self.col_offsets, &self.row_indices, &self.k).mul_vec(w, out);
    }
}
