use std::time::Instant;

use super::{LinearSolverChoice, PcgOptions};
use crate::integrator::{StepError, StepStats};
use crate::linsolve::{CscRef, LinearSolveError, LinearSolverKind, PcgSolver, SparseDirectSolver};
use crate::model::Model;
use crate::small_dense::invert_in_place;

/// What a factorization (or, for CG, an assembled matrix with its preconditioner) is valid for.
#[derive(Clone, Debug, PartialEq)]
struct FactorKey {
    topology: u64,
    damping: f64,
    stiffness: f64,
    project: bool,
    solver: LinearSolverChoice,
}

/// The Newton matrix A = M − α·h·D − β·h²·K over the Jacobian pattern, and its factorization.
///
/// Owns the K, D and A value arrays, a copy of the pattern, and the linear solvers; all are
/// sized when the topology changes, so refactoring allocates nothing (except in faer's LU
/// fallback).
#[derive(Default)]
pub(crate) struct SystemMatrix {
    topology: Option<u64>,
    jacobian_version: u64,
    dim: usize,
    /// Scalar dimension and stored entries of the coupled prefix (see [`crate::assembly::JacobianPattern`]).
    coupled_dim: usize,
    coupled_nnz: usize,
    block: usize,
    /// Row-major inverses of the diagonal tail's D×D blocks.
    tail_inverse: Vec<f64>,
    tail_work: Vec<f64>,
    col_offsets: Vec<usize>,
    row_indices: Vec<usize>,
    diagonal: Vec<usize>,
    a: Vec<f64>,
    direct: SparseDirectSolver,
    pcg: PcgSolver,
    key: Option<FactorKey>,
    masses: Vec<f64>,
    kind: Option<LinearSolverKind>,
}

impl SystemMatrix {
    /// Drops the factorization (the pattern and its symbolic analysis are kept).
    pub(crate) fn invalidate(&mut self) {
        self.key = None;
        self.kind = None;
    }

    /// True when the held factorization is for these coefficients, solver, masses and topology.
    pub(crate) fn holds(
        &self,
        topology: u64,
        damping: f64,
        stiffness: f64,
        project: bool,
        solver: LinearSolverChoice,
        masses: &[f64],
    ) -> bool {
        self.key == Some(FactorKey { topology, damping, stiffness, project, solver }) && self.masses == masses
    }

    /// True when the held factorization is for the same topology, solver and masses and for a
    /// step size within `ratio` of this one: |h/h₀ − 1| ≤ ratio, read from the coefficients as
    /// √(β·h²/β·h₀²) (and α·h/α·h₀ when there is damping). Such a factorization is an
    /// approximate Newton matrix.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn holds_near(
        &self,
        topology: u64,
        damping: f64,
        stiffness: f64,
        project: bool,
        solver: LinearSolverChoice,
        masses: &[f64],
        ratio: f64,
    ) -> bool {
        let Some(key) = &self.key else { return false };
        if key.topology != topology || key.project != project || key.solver != solver || self.masses != masses {
            return false;
        }
        let near = |new: f64, old: f64| {
            if old == 0.0 || new == 0.0 {
                new == old
            } else {
                (new / old - 1.0).abs() <= ratio
            }
        };
        near(stiffness.abs().sqrt(), key.stiffness.abs().sqrt()) && near(damping, key.damping)
    }

    /// The solver of the held factorization.
    pub(crate) fn kind(&self) -> Option<LinearSolverKind> {
        self.kind
    }

    /// The last assembled A, if any.
    pub(crate) fn matrix(&self) -> Option<CscRef<'_>> {
        self.topology.map(|_| CscRef::new(self.dim, &self.col_offsets, &self.row_indices, &self.a))
    }

    /// Sets the fill fraction above which the direct solver factorizes densely.
    pub(crate) fn set_dense_fraction(&mut self, fraction: f64) {
        self.direct.set_dense_fraction(fraction);
    }

    /// The direct solver (for diagnostics: factor size, supernodal or not).
    pub(crate) fn direct(&self) -> &SparseDirectSolver {
        &self.direct
    }

    fn fit_pattern<const D: usize>(&mut self, model: &mut Model<D>) {
        let topology = model.topology_version();
        if self.topology == Some(topology) {
            return;
        }
        self.jacobian_version = model.jacobian_topology_version();
        let pattern = model.pattern();
        self.dim = pattern.dim();
        self.coupled_dim = pattern.coupled_dim();
        self.coupled_nnz = pattern.coupled_nnz();
        self.block = D;
        self.col_offsets.clear();
        self.col_offsets.extend_from_slice(pattern.col_offsets());
        self.row_indices.clear();
        self.row_indices.extend_from_slice(pattern.row_indices());
        self.diagonal.clear();
        self.diagonal.extend_from_slice(pattern.diagonal_slots());
        let nnz = pattern.nnz();
        self.a.clear();
        self.a.resize(nnz, 0.0);
        self.topology = Some(topology);
        self.invalidate();
    }

    /// Assembles A = M − damping·D − stiffness·K at (x, u, t) in one pass over the forces (D only
    /// when the scene is velocity dependent) and factorizes it (or prepares CG).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn assemble_and_factor<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        t: f64,
        x: &[f64],
        u: &[f64],
        masses: &[f64],
        damping: f64,
        stiffness: f64,
        project: bool,
        solver: LinearSolverChoice,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let start = Instant::now();
        self.fit_pattern(model);
        self.invalidate();
        let props = model.properties();
        // One pass over the forces writes A itself (K and D are never formed); the masses are
        // the model's, which `masses` lists per DOF.
        let with_d = model.assemble_system_matrix(t, (x, u), &mut self.a, (-stiffness, -damping), project);
        stats.jacobian_assemblies += 1;
        stats.damping_assemblies += usize::from(with_d);
        stats.time_assembly += start.elapsed();

        let start = Instant::now();
        let topology = self.topology.expect("fitted above");
        let kind = match solver {
            LinearSolverChoice::Direct | LinearSolverChoice::Lu => {
                // Only the coupled prefix is factorized sparse; its symbolic analysis survives
                // particles joining or leaving the diagonal tail, which is inverted block by block.
                let (cd, cnnz) = (self.coupled_dim, self.coupled_nnz);
                let mut kind = LinearSolverKind::Dense;
                if cd > 0 {
                    let (cp, ri) = (&self.col_offsets[..=cd], &self.row_indices[..cnnz]);
                    // `set_pattern` compares the whole pattern; this matrix's own version is enough.
                    if !self.direct.holds_pattern(self.jacobian_version, cd, cnnz)
                        && self.direct.set_pattern(self.jacobian_version, cd, cp, ri)?
                    {
                        stats.symbolic_analyses += 1;
                    }
                    let before = self.direct.symbolic_analyses();
                    let symmetric = props.symmetric && solver == LinearSolverChoice::Direct;
                    let f = self.direct.factorize(&self.a[..cnnz], symmetric)?;
                    // The LU path analyses its own pattern on first use.
                    stats.symbolic_analyses += self.direct.symbolic_analyses() - before;
                    stats.indefinite_fallbacks += usize::from(f.indefinite_fallback);
                    kind = f.kind;
                }
                self.invert_tail()?;
                stats.factorizations += 1;
                kind
            }
            LinearSolverChoice::Pcg(PcgOptions { preconditioner, .. }) => {
                let a = CscRef::new(self.dim, &self.col_offsets, &self.row_indices, &self.a);
                self.pcg.prepare(a, preconditioner, D)?;
                LinearSolverKind::Pcg
            }
        };
        stats.time_factorization += start.elapsed();
        stats.linear_solver = Some(kind);
        self.kind = Some(kind);
        self.masses.clear();
        self.masses.extend_from_slice(masses);
        self.key = Some(FactorKey { topology, damping, stiffness, project, solver });
        Ok(())
    }

    /// Inverts the D×D blocks of the diagonal tail of A (partial pivoting).
    fn invert_tail(&mut self) -> Result<(), LinearSolveError> {
        let b = self.block;
        let n_tail = (self.dim - self.coupled_dim) / b;
        self.tail_inverse.resize(n_tail * b * b, 0.0);
        self.tail_work.resize(2 * b * b, 0.0);
        for t in 0..n_tail {
            let first = self.coupled_dim + t * b;
            let (m, inv) = self.tail_work.split_at_mut(b * b);
            for c in 0..b {
                // A tail column holds exactly its own block's b rows.
                let start = self.col_offsets[first + c];
                for r in 0..b {
                    m[r * b + c] = self.a[start + r];
                }
            }
            if m.iter().any(|v| !v.is_finite()) {
                return Err(LinearSolveError::NonFinite);
            }
            invert_in_place(m, inv, b).map_err(|e| LinearSolveError::from_block(e, first, self.dim))?;
            self.tail_inverse[t * b * b..(t + 1) * b * b].copy_from_slice(inv);
        }
        Ok(())
    }

    /// Estimates out_k = h_f·(Σ_j |K_kj|·|x_j| + Σ_j |D_kj|·|u_j|) over the free DOFs — the size
    /// of the terms whose rounding bounds how accurately h_f·f(x, u) can be evaluated — from the
    /// last assembled A = M − c_K·K − c_D·D (c_K = h_f·c_x, c_D = h_f·c_v) as
    /// Σ_j |(A − M)_kj|·(|x_j|/|c_x| + |u_j|/|c_v|), which equals it where K and D do not
    /// cancel (the x term is dropped when c_x = 0, the u term when c_v = 0 or nothing depends
    /// on v). `full[k]` maps free DOF k into the flat `x`, `u`. False when nothing is assembled.
    pub(crate) fn term_magnitudes(
        &self,
        (x, u): (&[f64], &[f64]),
        (x_scale, v_scale): (f64, f64),
        full: &[usize],
        damping: bool,
        out: &mut [f64],
    ) -> bool {
        if self.key.is_none() || out.len() != self.dim {
            return false;
        }
        let inverse = |c: f64| if c == 0.0 { 0.0 } else { 1.0 / c.abs() };
        let (wx, wu) = (inverse(x_scale), if damping { inverse(v_scale) } else { 0.0 });
        out.fill(0.0);
        for (j, &fj) in full.iter().enumerate() {
            let w = wx * x[fj].abs() + wu * u[fj].abs();
            let (s, e) = (self.col_offsets[j], self.col_offsets[j + 1]);
            for p in s..e {
                out[self.row_indices[p]] += self.a[p].abs() * w;
            }
        }
        // The diagonal holds m_k − c_K·K_kk − c_D·D_kk; the mass is not a force term.
        for (j, &slot) in self.diagonal.iter().enumerate() {
            let (fj, m) = (full[j], self.masses[j]);
            let w = wx * x[fj].abs() + wu * u[fj].abs();
            out[j] += ((self.a[slot] - m).abs() - self.a[slot].abs()) * w;
        }
        true
    }

    /// Solves A·dir = −g. For CG, `weights`, `target` and the options set the stopping test.
    pub(crate) fn solve(
        &mut self,
        g: &[f64],
        dir: &mut [f64],
        rhs: &mut [f64],
        weights: &[f64],
        target: f64,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let start = Instant::now();
        let key = self.key.as_ref().expect("factorized before solve");
        match key.solver {
            LinearSolverChoice::Direct | LinearSolverChoice::Lu => {
                for (d, gk) in dir.iter_mut().zip(g) {
                    *d = -gk;
                }
                let (head, tail) = dir.split_at_mut(self.coupled_dim);
                if !head.is_empty() {
                    self.direct.solve_in_place(head)?;
                }
                let b = self.block;
                let rhs = &mut self.tail_work[..b];
                for (x, inv) in tail.chunks_exact_mut(b).zip(self.tail_inverse.chunks_exact(b * b)) {
                    rhs.copy_from_slice(x);
                    for (i, xi) in x.iter_mut().enumerate() {
                        *xi = (0..b).map(|j| inv[i * b + j] * rhs[j]).sum();
                    }
                }
                if !tail.iter().all(|v| v.is_finite()) {
                    return Err(LinearSolveError::NonFiniteSolution { dim: self.dim }.into());
                }
            }
            LinearSolverChoice::Pcg(o) => {
                for (r, gk) in rhs.iter_mut().zip(g) {
                    *r = -gk;
                }
                dir.fill(0.0);
                let a = CscRef::new(self.dim, &self.col_offsets, &self.row_indices, &self.a);
                let out = self.pcg.solve(a, rhs, dir, weights, target, o.max_iterations);
                match out {
                    Ok(out) => stats.cg_iterations += out.iterations,
                    Err(e) => {
                        stats.time_solve += start.elapsed();
                        return Err(e.into());
                    }
                }
            }
        }
        stats.time_solve += start.elapsed();
        stats.linear_solver = self.kind;
        Ok(())
    }
}
