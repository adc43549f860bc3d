use std::time::Instant;

use super::{AssembledMatrix, LinearSolverChoice, MatrixKey, MatrixPattern, PcgOptions, SolveStats};
use crate::linsolve::{
    CscRef, Gmres, KroneckerSolver, LinearSolveError, LinearSolverKind, PcgSolver, SparseDirectSolver,
};
use crate::small_dense::invert_in_place;

/// Krylov vectors kept per GMRES cycle (restart length m of GMRES(m)).
const GMRES_RESTART: usize = 40;

/// GMRES iterations per linear solve before falling back to LU on the exact matrix.
const GMRES_MAX_ITERATIONS: usize = 120;

/// |P_ij − P_ji| ≤ this·(max(|P_ij|, |P_ji|) + max_k |P_kk|) counts as symmetric: the assembly
/// sums the two triangles in different orders, so they may differ in the last bits (and
/// entries that cancel may differ by rounding of the larger terms they are summed from).
const SYMMETRY_RTOL: f64 = 1e-12;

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
///
/// **Krylov mode** (non-symmetric A over a structurally symmetric pattern): the values hold A
/// and a second array holds its symmetric part P = (A + Aᵀ)/2; the factorization is P's
/// Cholesky (or, when P is indefinite, LDLᵀ) factor, and
/// each solve runs right-preconditioned GMRES on A with it — the exact Newton direction, to
/// the forcing tolerance the caller gives, at the price of a few triangular solves instead of
/// a sparse LU. When GMRES does not reach the tolerance in [`GMRES_MAX_ITERATIONS`], A is
/// factorized by LU and solved directly (counted as a factorization).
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
    /// Krylov mode: the preconditioner matrix P, over the same pattern.
    precond_values: Vec<f64>,
    /// Slot of entry (j, i) for each slot of (i, j) (the symmetry check of P).
    transpose: Vec<usize>,
    /// `transpose` and `precond_values` are built for the current layout.
    transpose_ready: bool,
    gmres: Gmres,
    /// The held factorization is of `precond_values`, and solves run GMRES on `values`.
    krylov: bool,
    /// Krylov mode: the preconditioner's factor is a Cholesky factor (P positive definite).
    precond_definite: bool,
    /// Krylov mode: the kind of the preconditioner's own factorization (Cholesky, LDLᵀ, …).
    precond_kind: Option<LinearSolverKind>,
    /// GMRES iterations of the last Krylov solve (`usize::MAX` after a fallback).
    last_krylov_iterations: usize,
    direct: SparseDirectSolver,
    /// The factor of L when the written head is L ⊗ I_block ([`KroneckerSolver`]).
    kron: KroneckerSolver,
    /// The held factorization is `kron`'s (the head was a Kronecker product), not `direct`'s.
    reduced: bool,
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
        self.krylov = false;
    }

    /// True when solves run GMRES on the exact matrix with a factorized preconditioner.
    pub(crate) fn is_krylov(&self) -> bool {
        self.krylov
    }

    /// GMRES iterations of the last Krylov solve (`usize::MAX` when it fell back to LU).
    pub(crate) fn last_krylov_iterations(&self) -> usize {
        self.last_krylov_iterations
    }

    /// Krylov mode: the value array of A, to rewrite A at a new iterate while the factor of P
    /// is kept (GMRES then corrects for P's staleness).
    pub(crate) fn krylov_values_mut(&mut self) -> &mut [f64] {
        &mut self.values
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
        if self.reduced {
            self.kron.direct()
        } else {
            &self.direct
        }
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
        // The transpose map and P's values are built on first use (Krylov mode, symmetry tests):
        // a symmetric problem's solver never pays for them.
        self.precond_values.clear();
        self.transpose.clear();
        self.transpose_ready = false;
        self.layout = Some(pattern.layout_version);
    }

    /// Builds the slot of each entry's transpose and sizes P's values, once per layout.
    fn ensure_transpose(&mut self) {
        if self.transpose_ready {
            return;
        }
        let nnz = self.row_indices.len();
        self.precond_values.resize(nnz, 0.0);
        self.transpose.resize(nnz, usize::MAX);
        // One sweep over the columns: (j, i) is sought in column i at increasing j, so a cursor
        // per column only moves forward — O(nnz), not a binary search per entry.
        let mut cursor = self.col_offsets[..self.dim].to_vec();
        for j in 0..self.dim {
            for q in self.col_offsets[j]..self.col_offsets[j + 1] {
                let i = self.row_indices[q];
                let end = self.col_offsets[i + 1];
                while cursor[i] < end && self.row_indices[cursor[i]] < j {
                    cursor[i] += 1;
                }
                if cursor[i] < end && self.row_indices[cursor[i]] == j {
                    self.transpose[q] = cursor[i];
                }
            }
        }
        self.transpose_ready = true;
    }

    /// Writes P = (A + Aᵀ)/2 from the written A (every entry's transpose must be stored).
    pub(crate) fn symmetric_part_into_precond(&mut self) {
        self.ensure_transpose();
        for (q, &t) in self.transpose.iter().enumerate() {
            self.precond_values[q] =
                if t == usize::MAX { self.values[q] } else { 0.5 * (self.values[q] + self.values[t]) };
        }
    }

    /// Krylov mode: the preconditioner's factor is of a positive definite P (Cholesky
    /// succeeded), so that −P⁻¹g descends a potential whose gradient is g.
    pub(crate) fn precond_is_definite(&self) -> bool {
        self.krylov && self.precond_definite
    }

    /// True when the written P is symmetric to rounding (every entry's transpose is stored).
    pub(crate) fn precond_is_symmetric(&self) -> bool {
        debug_assert!(self.transpose_ready, "P is written before it is tested");
        symmetric_to_rounding(&self.precond_values, &self.transpose, &self.diagonal)
    }

    /// True when the written A is symmetric to rounding (e.g. the projected matrix of a problem
    /// whose exact matrix is not symmetric): Cholesky then applies.
    pub(crate) fn values_are_symmetric(&mut self) -> bool {
        self.ensure_transpose();
        symmetric_to_rounding(&self.values, &self.transpose, &self.diagonal)
    }

    /// Krylov mode: factorizes the written P (Cholesky, else LDLᵀ, else LU on its own
    /// values) as the preconditioner of GMRES on the written A, held for `key`.
    pub(crate) fn factor_preconditioner(
        &mut self,
        key: MatrixKey,
        project: bool,
        weights: &[f64],
        stats: &mut SolveStats,
    ) -> Result<bool, LinearSolveError> {
        std::mem::swap(&mut self.values, &mut self.precond_values);
        let result = self.factor(key, project, LinearSolverChoice::Direct, true, weights, stats);
        std::mem::swap(&mut self.values, &mut self.precond_values);
        let indefinite = result?;
        self.precond_kind = self.kind;
        self.krylov = true;
        self.precond_definite = !indefinite;
        self.last_krylov_iterations = 0;
        self.kind = Some(LinearSolverKind::Gmres);
        stats.linear_solver = self.kind;
        Ok(indefinite)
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
                let head = CscRef::new(cd, &self.col_offsets[..=cd], &self.row_indices[..cnnz], &self.values[..cnnz]);
                // An isotropic matrix (the budgeted mode's constant one) is L ⊗ I: factorize L.
                self.reduced = cd > 0
                    && symmetric
                    && solver == LinearSolverChoice::Direct
                    && KroneckerSolver::is_kronecker(head, self.block);
                if self.reduced {
                    let (f, analysed) = self.kron.factorize(self.symbolic_version, head, self.block, true)?;
                    stats.symbolic_analyses += usize::from(analysed);
                    stats.indefinite_fallbacks += usize::from(f.indefinite_fallback);
                    indefinite = f.indefinite_fallback;
                    kind = f.kind;
                } else if cd > 0 {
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
        if self.krylov {
            let result = self.solve_krylov(g, dir, rhs, cg_weights, target, stats);
            stats.time_solve += start.elapsed();
            return result;
        }
        match held.solver {
            LinearSolverChoice::Direct | LinearSolverChoice::Lu => {
                for (d, gk) in dir.iter_mut().zip(g) {
                    *d = -gk;
                }
                let (head, tail) = dir.split_at_mut(self.coupled_dim);
                if !head.is_empty() {
                    solve_head(&mut self.direct, &mut self.kron, self.reduced, head)?;
                }
                apply_tail(tail, &self.tail_inverse, self.block, &mut self.tail_work);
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

    /// Krylov mode: from now on solves are reported as the preconditioner's own factorization
    /// (simplified Newton solves with P alone, no GMRES).
    pub(crate) fn report_preconditioner_solves(&mut self) {
        if self.krylov {
            self.kind = self.precond_kind;
        }
    }

    /// Krylov mode: dir = −P⁻¹g with the held factor of the definite matrix P — the direction of
    /// the definite approximation, which descends a potential where A's may not.
    pub(crate) fn solve_preconditioner(
        &mut self,
        g: &[f64],
        dir: &mut [f64],
        stats: &mut SolveStats,
    ) -> Result<(), LinearSolveError> {
        for (d, gk) in dir.iter_mut().zip(g) {
            *d = -gk;
        }
        self.solve_factor_in_place(dir, stats)
    }

    /// x ← F⁻¹x with the held direct factorization F (sparse head and inverted tail blocks),
    /// whatever the values array holds now: the trust region factors the definite matrix, then
    /// overwrites the values with the exact one for its products.
    pub(crate) fn solve_factor_in_place(
        &mut self,
        x: &mut [f64],
        stats: &mut SolveStats,
    ) -> Result<(), LinearSolveError> {
        let start = Instant::now();
        let (head, tail) = x.split_at_mut(self.coupled_dim);
        if !head.is_empty() {
            solve_head(&mut self.direct, &mut self.kron, self.reduced, head)?;
        }
        apply_tail(tail, &self.tail_inverse, self.block, &mut self.tail_work);
        stats.time_solve += start.elapsed();
        if !x.iter().all(|v| v.is_finite()) {
            return Err(LinearSolveError::NonFiniteSolution { dim: self.dim });
        }
        Ok(())
    }

    /// out = A·u with the written values (full storage: every stored entry once).
    pub(crate) fn multiply(&self, u: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        let (cp, ri, values) = (&self.col_offsets, &self.row_indices, &self.values);
        for (j, &uj) in u.iter().enumerate() {
            for q in cp[j]..cp[j + 1] {
                out[ri[q]] += values[q] * uj;
            }
        }
    }

    /// Krylov mode: GMRES on A·dir = −g, right-preconditioned with the factor of P, to
    /// ‖A·dir + g‖ ≤ `target` in the weighted norm of `weights`; on failure, LU on A.
    fn solve_krylov(
        &mut self,
        g: &[f64],
        dir: &mut [f64],
        rhs: &mut [f64],
        weights: &[f64],
        target: f64,
        stats: &mut SolveStats,
    ) -> Result<(), LinearSolveError> {
        for (r, gk) in rhs.iter_mut().zip(g) {
            *r = -gk;
        }
        dir.fill(0.0);
        let (cp, ri, values) = (&self.col_offsets, &self.row_indices, &self.values);
        let matvec = |u: &[f64], out: &mut [f64]| {
            out.fill(0.0);
            for (j, &uj) in u.iter().enumerate() {
                for q in cp[j]..cp[j + 1] {
                    out[ri[q]] += values[q] * uj;
                }
            }
        };
        let (direct, kron, tail_inverse, tail_work) =
            (&mut self.direct, &mut self.kron, &self.tail_inverse, &mut self.tail_work);
        let (coupled_dim, block, reduced) = (self.coupled_dim, self.block, self.reduced);
        let precond = |r: &mut [f64]| {
            let (head, tail) = r.split_at_mut(coupled_dim);
            if !head.is_empty() {
                solve_head(direct, kron, reduced, head)?;
            }
            apply_tail(tail, tail_inverse, block, tail_work);
            Ok(())
        };
        let out = self.gmres.solve(matvec, precond, rhs, dir, weights, target, GMRES_RESTART, GMRES_MAX_ITERATIONS);
        match out {
            Ok(out) => {
                self.last_krylov_iterations = out.iterations;
                stats.krylov_iterations += out.iterations;
                stats.linear_solver = self.kind;
                Ok(())
            }
            Err(LinearSolveError::KrylovNotConverged { iterations, .. }) => {
                stats.krylov_iterations += iterations;
                stats.krylov_fallbacks += 1;
                self.last_krylov_iterations = usize::MAX;
                // LU on the exact matrix: its tail is P's (uncoupled particles carry no spring).
                let cnnz = self.coupled_nnz;
                if self.coupled_dim > 0 {
                    if self.reduced || !self.direct.holds_pattern(self.symbolic_version, self.coupled_dim, cnnz) {
                        // The preconditioner was factorized reduced: A needs the full pattern.
                        let (cp, ri) = (&self.col_offsets[..=self.coupled_dim], &self.row_indices[..cnnz]);
                        if self.direct.set_pattern(self.symbolic_version, self.coupled_dim, cp, ri)? {
                            stats.symbolic_analyses += 1;
                        }
                        self.reduced = false;
                    }
                    self.direct.factorize(&self.values[..cnnz], false)?;
                }
                self.invert_tail()?;
                stats.factorizations += 1;
                self.krylov = false;
                self.kind = Some(LinearSolverKind::Lu);
                self.solve(g, dir, rhs, weights, target, stats)
            }
            Err(e) => Err(e),
        }
    }
}

/// Every stored entry's transpose is stored and equal to it within [`SYMMETRY_RTOL`].
fn symmetric_to_rounding(p: &[f64], transpose: &[usize], diagonal: &[usize]) -> bool {
    // Entries that cancel to rounding level are compared against the diagonal's scale.
    let floor = SYMMETRY_RTOL * diagonal.iter().map(|&d| p[d].abs()).fold(0.0, f64::max);
    transpose
        .iter()
        .enumerate()
        .all(|(q, &t)| t != usize::MAX && (p[q] - p[t]).abs() <= SYMMETRY_RTOL * p[q].abs().max(p[t].abs()) + floor)
}

/// x ← F⁻¹x with the held factor of the coupled head: L's when the head was reduced.
fn solve_head(
    direct: &mut SparseDirectSolver,
    kron: &mut KroneckerSolver,
    reduced: bool,
    head: &mut [f64],
) -> Result<(), LinearSolveError> {
    if reduced {
        kron.solve_in_place(head)
    } else {
        direct.solve_in_place(head)
    }
}

/// Applies the inverted diagonal blocks (row-major b×b, one per block of `x`) in place.
fn apply_tail(x: &mut [f64], inverses: &[f64], b: usize, scratch: &mut [f64]) {
    let rhs = &mut scratch[..b];
    for (x, inv) in x.chunks_exact_mut(b).zip(inverses.chunks_exact(b * b)) {
        rhs.copy_from_slice(x);
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = (0..b).map(|j| inv[i * b + j] * rhs[j]).sum();
        }
    }
}
