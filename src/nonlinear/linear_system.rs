use std::time::Instant;

use super::{AssembledMatrix, LinearSolverChoice, MatrixKey, MatrixPattern, PcgOptions, SolveStats};
use crate::linsolve::{CscRef, LinearSolveError, LinearSolverKind, PcgSolver, SparseDirectSolver};
use crate::small_dense::invert_in_place;

/// What a factorization (or, for CG, an assembled matrix with its preconditioner) is valid for.
#[derive(Clone, Copy, Debug, PartialEq)]
struct HeldKey {
    key: MatrixKey,
    project: bool,
    solver: LinearSolverChoice,
}

/// A system matrix over a problem's fixed pattern, and its factorization.
///
/// Owns a copy of the pattern, the value array the problem writes into, and the linear
/// solvers; all are sized when the pattern's layout changes, so refactoring allocates nothing
/// (except in faer's LU fallback). The coupled prefix is factorized sparse (its symbolic
/// analysis survives layout changes that keep it), the diagonal tail block by block.
#[derive(Default)]
pub(crate) struct LinearSystem {
    layout: Option<u64>,
    symbolic_version: u64,
    dim: usize,
    coupled_dim: usize,
    coupled_nnz: usize,
    block: usize,
    /// Row-major inverses of the diagonal tail's blocks.
    tail_inverse: Vec<f64>,
    tail_work: Vec<f64>,
    col_offsets: Vec<usize>,
    row_indices: Vec<usize>,
    diagonal: Vec<usize>,
    values: Vec<f64>,
    direct: SparseDirectSolver,
    pcg: PcgSolver,
    held: Option<HeldKey>,
    weights: Vec<f64>,
    kind: Option<LinearSolverKind>,
}

impl LinearSystem {
    /// Drops the factorization (the pattern and its symbolic analysis are kept).
    pub(crate) fn invalidate(&mut self) {
        self.held = None;
        self.kind = None;
    }

    /// True when the held factorization is for this key, projection, solver and weights.
    pub(crate) fn holds(&self, key: MatrixKey, project: bool, solver: LinearSolverChoice, weights: &[f64]) -> bool {
        self.held == Some(HeldKey { key, project, solver }) && self.weights == weights
    }

    /// True when the held factorization has the same structure, projection, solver and weights
    /// and parameters within `ratio`: |p/p₀ − 1| ≤ ratio for each (zero only matches zero).
    /// Such a factorization is of an approximate system matrix.
    pub(crate) fn holds_near(
        &self,
        key: MatrixKey,
        project: bool,
        solver: LinearSolverChoice,
        weights: &[f64],
        ratio: f64,
    ) -> bool {
        let Some(held) = &self.held else { return false };
        if held.key.structure != key.structure
            || held.project != project
            || held.solver != solver
            || self.weights != weights
        {
            return false;
        }
        let near = |new: f64, old: f64| {
            if old == 0.0 || new == 0.0 {
                new == old
            } else {
                (new / old - 1.0).abs() <= ratio
            }
        };
        held.key.parameters.iter().zip(&key.parameters).all(|(&old, &new)| near(new, old))
    }

    /// The solver of the held factorization.
    pub(crate) fn kind(&self) -> Option<LinearSolverKind> {
        self.kind
    }

    /// The last written matrix, if any.
    pub(crate) fn matrix(&self) -> Option<CscRef<'_>> {
        self.layout.map(|_| CscRef::new(self.dim, &self.col_offsets, &self.row_indices, &self.values))
    }

    /// The matrix of the held factorization, if one is held.
    pub(crate) fn assembled(&self) -> Option<AssembledMatrix<'_>> {
        self.held?;
        Some(AssembledMatrix { matrix: self.matrix()?, diagonal: &self.diagonal })
    }

    /// Sets the fill fraction above which the direct solver factorizes densely.
    pub(crate) fn set_dense_fraction(&mut self, fraction: f64) {
        self.direct.set_dense_fraction(fraction);
    }

    /// The direct solver (for diagnostics: factor size, supernodal or not).
    pub(crate) fn direct(&self) -> &SparseDirectSolver {
        &self.direct
    }

    /// Copies `pattern` unless its layout is the one held; drops the factorization either way
    /// (the caller is about to write new values).
    pub(crate) fn fit(&mut self, pattern: MatrixPattern<'_>) {
        self.invalidate();
        if self.layout == Some(pattern.layout_version) {
            return;
        }
        self.symbolic_version = pattern.symbolic_version;
        self.dim = pattern.dim;
        self.coupled_dim = pattern.coupled_dim;
        self.coupled_nnz = pattern.coupled_nnz;
        self.block = pattern.block.max(1);
        self.col_offsets.clear();
        self.col_offsets.extend_from_slice(pattern.col_offsets);
        self.row_indices.clear();
        self.row_indices.extend_from_slice(pattern.row_indices);
        self.diagonal.clear();
        self.diagonal.extend_from_slice(pattern.diagonal);
        self.values.clear();
        self.values.resize(pattern.row_indices.len(), 0.0);
        self.layout = Some(pattern.layout_version);
    }

    /// The value array the problem writes the matrix into.
    pub(crate) fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// Adds `extra` to every diagonal entry (the factorization is dropped).
    pub(crate) fn shift_diagonal(&mut self, extra: f64) {
        self.invalidate();
        for &s in &self.diagonal {
            self.values[s] += extra;
        }
    }

    /// max_k |A_kk| (at least the smallest positive normal number).
    pub(crate) fn diagonal_scale(&self) -> f64 {
        self.diagonal.iter().map(|&s| self.values[s].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE)
    }

    /// Factorizes the written matrix (or prepares CG) and records it as held for `key`;
    /// returns whether it was found not positive definite (direct solvers only).
    pub(crate) fn factor(
        &mut self,
        key: MatrixKey,
        project: bool,
        solver: LinearSolverChoice,
        symmetric: bool,
        weights: &[f64],
        stats: &mut SolveStats,
    ) -> Result<bool, LinearSolveError> {
        let start = Instant::now();
        self.invalidate();
        let mut indefinite = false;
        let kind = match solver {
            LinearSolverChoice::Direct | LinearSolverChoice::Lu => {
                let (cd, cnnz) = (self.coupled_dim, self.coupled_nnz);
                let mut kind = LinearSolverKind::Dense;
                if cd > 0 {
                    let (cp, ri) = (&self.col_offsets[..=cd], &self.row_indices[..cnnz]);
                    // `set_pattern` compares the whole pattern; this matrix's own version is enough.
                    if !self.direct.holds_pattern(self.symbolic_version, cd, cnnz)
                        && self.direct.set_pattern(self.symbolic_version, cd, cp, ri)?
                    {
                        stats.symbolic_analyses += 1;
                    }
                    let before = self.direct.symbolic_analyses();
                    let f = self
                        .direct
                        .factorize(&self.values[..cnnz], symmetric && solver == LinearSolverChoice::Direct)?;
                    // The LU path analyses its own pattern on first use.
                    stats.symbolic_analyses += self.direct.symbolic_analyses() - before;
                    stats.indefinite_fallbacks += usize::from(f.indefinite_fallback);
                    indefinite = f.indefinite_fallback;
                    kind = f.kind;
                }
                self.invert_tail()?;
                stats.factorizations += 1;
                kind
            }
            LinearSolverChoice::Pcg(PcgOptions { preconditioner, .. }) => {
                let a = CscRef::new(self.dim, &self.col_offsets, &self.row_indices, &self.values);
                self.pcg.prepare(a, preconditioner, self.block)?;
                LinearSolverKind::Pcg
            }
        };
        stats.time_factorization += start.elapsed();
        stats.linear_solver = Some(kind);
        self.kind = Some(kind);
        self.weights.clear();
        self.weights.extend_from_slice(weights);
        self.held = Some(HeldKey { key, project, solver });
        Ok(indefinite)
    }

    /// Inverts the blocks of the diagonal tail (partial pivoting).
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
                    m[r * b + c] = self.values[start + r];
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

    /// Solves A·dir = −g with the held factorization. For CG, `cg_weights` (the residual norm's
    /// weights), `target` and the options set the stopping test.
    pub(crate) fn solve(
        &mut self,
        g: &[f64],
        dir: &mut [f64],
        rhs: &mut [f64],
        cg_weights: &[f64],
        target: f64,
        stats: &mut SolveStats,
    ) -> Result<(), LinearSolveError> {
        let start = Instant::now();
        let held = self.held.as_ref().expect("factorized before solve");
        match held.solver {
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
                    return Err(LinearSolveError::NonFiniteSolution { dim: self.dim });
                }
            }
            LinearSolverChoice::Pcg(o) => {
                for (r, gk) in rhs.iter_mut().zip(g) {
                    *r = -gk;
                }
                dir.fill(0.0);
                let a = CscRef::new(self.dim, &self.col_offsets, &self.row_indices, &self.values);
                let out = self.pcg.solve(a, rhs, dir, cg_weights, target, o.max_iterations);
                match out {
                    Ok(out) => stats.cg_iterations += out.iterations,
                    Err(e) => {
                        stats.time_solve += start.elapsed();
                        return Err(e);
                    }
                }
            }
        }
        stats.time_solve += start.elapsed();
        stats.linear_solver = self.kind;
        Ok(())
    }
}
