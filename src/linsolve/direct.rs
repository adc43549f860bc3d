use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::{LdltError, LdltRegularization};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::linalg::{LuError, SupernodalThreshold};

/// The symbolic Cholesky parameters used for every Newton matrix.
///
/// faer's AUTO switches to the supernodal factorization above 40 flops per factor entry;
/// measured here, supernodal wins well below that (16×16 cloth: about 5× faster per
/// factorization than the simplicial one AUTO picks), while banded systems (chains, ~4 flops
/// per entry) stay faster simplicial. A quarter of AUTO's ratio separates the two.
pub fn cholesky_symbolic_params() -> CholeskySymbolicParams<'static> {
    CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold(0.25), ..Default::default() }
}
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use super::{CscRef, DenseDirectSolver, LinearSolveError, LinearSolverKind};

/// faer runs single-threaded: on this project's 2-core machines rayon made numeric Cholesky
/// slower (cloth n = 128: 240 ms with `Par::rayon(2)` against 195 ms sequential; n = 32: 5.2
/// against 3.5 ms), and the machine is shared.
const PAR: Par = Par::Seq;

/// Patterns with fewer rows are always factorized sparse: below it both backends take
/// microseconds, and the sparse one reports which factorization (LLᵀ, LDLᵀ, LU) succeeded.
pub const DENSE_MIN_DIM: usize = 64;

/// Default fill fraction nnz/dim² above which a pattern is factorized dense
/// ([`SparseDirectSolver::set_dense_fraction`]).
pub const DEFAULT_DENSE_FRACTION: f64 = 0.25;

/// The pattern stored by [`SparseDirectSolver::set_pattern`], viewed without re-validation.
fn validated<'a>(dim: usize, col_offsets: &'a [usize], row_indices: &'a [usize]) -> SymbolicSparseColMatRef<'a, usize> {
    // SAFETY: only called on the solver's own `col_offsets`/`row_indices`, which passed
    // `new_checked` in `set_pattern` and are not modified until the next `set_pattern`.
    unsafe { SymbolicSparseColMatRef::new_unchecked(dim, dim, col_offsets, None, row_indices) }
}

/// Scratch for numeric LLᵀ / LDLᵀ with `sym` and for solves with up to `columns` right-hand sides.
fn cholesky_scratch(sym: &SymbolicCholesky<usize>, columns: usize) -> StackReq {
    StackReq::any_of(&[
        sym.factorize_numeric_llt_scratch::<f64>(PAR, Default::default()),
        sym.factorize_numeric_ldlt_scratch::<f64>(PAR, Default::default()),
        sym.solve_in_place_scratch::<f64>(columns.max(1), PAR),
    ])
}

/// What one numeric factorization did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Factorization {
    /// The factorization that succeeded.
    pub kind: LinearSolverKind,
    /// The matrix was found not positive definite: by a failed LLᵀ, or — when LLᵀ was skipped
    /// because the previous matrix was indefinite — by a non-positive pivot of LDLᵀ.
    pub indefinite_fallback: bool,
}

/// True when a pivot of the LDLᵀ factor in `l_values` is not positive, i.e. the factorized
/// matrix is not positive definite (Sylvester's law of inertia: A and D have the same inertia).
fn has_nonpositive_pivot(sym: &SymbolicCholesky<usize>, l_values: &[f64]) -> bool {
    match sym.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let f = s.factor();
            (0..s.nrows())
                .any(|j| f.col_range(j).zip(f.row_idx_of_col_raw(j)).any(|(p, &i)| i == j && l_values[p] <= 0.0))
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let ldlt = SupernodalLdltRef::new(s, l_values);
            (0..s.n_supernodes()).any(|k| {
                let block = ldlt.supernode(k).val();
                (0..block.ncols()).any(|i| block[(i, i)] <= 0.0)
            })
        }
    }
}

/// Sparse direct solver for a fixed, structurally symmetric pattern in full CSC storage.
///
/// The symbolic analysis (AMD ordering, elimination tree, supernodal/simplicial choice by
/// faer's `SupernodalThreshold::AUTO`) runs once per pattern, keyed by a caller-chosen
/// version number (the model's `topology_version`). Every numeric factorization reuses it and
/// writes into preallocated storage: the factor values and one scratch buffer sized for LLᵀ,
/// LDLᵀ and the solve, so refactoring never allocates.
///
/// Strategy for a symmetric matrix: LLᵀ first (the cheapest positive-definiteness test); on a
/// non-positive pivot, LDLᵀ without pivoting on the same symbolic structure; on a zero pivot,
/// sparse LU with partial pivoting. After an indefinite matrix the next one goes to LDLᵀ
/// directly (Newton iterates near compressed springs stay indefinite, and a failed LLᵀ can cost
/// a whole factorization); the signs of D then tell whether it was definite, and LLᵀ is tried
/// first again once one is. A matrix declared non-symmetric goes straight to LU. LU
/// analyses its pattern on first use and is the one path that may allocate (faer grows its
/// numeric storage as pivoting requires).
///
/// **Dense patterns** — nnz > f·dim² with f = [`DEFAULT_DENSE_FRACTION`] (settable) and
/// dim ≥ [`DENSE_MIN_DIM`], as all-pairs forces make them — go to a [`DenseDirectSolver`]
/// instead (dense Cholesky, LU for indefinite or non-symmetric matrices), chosen once per
/// pattern in [`SparseDirectSolver::set_pattern`] and reported as [`LinearSolverKind::Dense`].
/// Sparse elimination gains nothing there (the factor fills in completely) and pays for its
/// index structures.
pub struct SparseDirectSolver {
    key: Option<u64>,
    dim: usize,
    col_offsets: Vec<usize>,
    row_indices: Vec<usize>,
    cholesky: Option<SymbolicCholesky<usize>>,
    l_values: Vec<f64>,
    mem: MemBuffer,
    lu_symbolic: Option<SymbolicLu<usize>>,
    lu_numeric: NumericLu<usize, f64>,
    lu_mem: MemBuffer,
    factored: Option<LinearSolverKind>,
    /// The last symmetric matrix was not positive definite.
    expect_indefinite: bool,
    symbolic_analyses: usize,
    dense_fraction: f64,
    dense: Option<DenseDirectSolver>,
    /// Right-hand sides the Cholesky scratch `mem` is sized to solve at once.
    rhs_columns: usize,
}

impl Default for SparseDirectSolver {
    fn default() -> Self {
        Self {
            key: None,
            dim: 0,
            col_offsets: vec![0],
            row_indices: Vec::new(),
            cholesky: None,
            l_values: Vec::new(),
            mem: MemBuffer::new(StackReq::EMPTY),
            lu_symbolic: None,
            lu_numeric: NumericLu::new(),
            lu_mem: MemBuffer::new(StackReq::EMPTY),
            factored: None,
            expect_indefinite: false,
            symbolic_analyses: 0,
            dense_fraction: DEFAULT_DENSE_FRACTION,
            dense: None,
            rhs_columns: 1,
        }
    }
}

impl SparseDirectSolver {
    /// An empty solver (analyses on the first [`SparseDirectSolver::set_pattern`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the fill fraction above which patterns (with at least [`DENSE_MIN_DIM`] rows) are
    /// factorized dense (default [`DEFAULT_DENSE_FRACTION`]; above 1: never, 0: always). A
    /// change takes effect at the next [`SparseDirectSolver::set_pattern`], which re-analyses.
    pub fn set_dense_fraction(&mut self, fraction: f64) {
        if fraction != self.dense_fraction {
            self.dense_fraction = fraction;
            self.key = None;
        }
    }

    /// True when the current pattern is factorized dense.
    pub fn is_dense(&self) -> bool {
        self.dense.is_some()
    }

    /// Makes `(col_offsets, row_indices)` the pattern of later factorizations. When `key` equals
    /// the key of the current pattern and the pattern is the same (an O(nnz) comparison),
    /// nothing happens and `false` is returned; otherwise the pattern is copied, analysed
    /// symbolically for Cholesky (or, when it is dense, the dense matrix is sized), and `true`
    /// is returned.
    ///
    /// The pattern must be structurally symmetric, with sorted rows and every diagonal entry
    /// present (as [`crate::assembly::JacobianPattern`] guarantees).
    pub fn set_pattern(
        &mut self,
        key: u64,
        dim: usize,
        col_offsets: &[usize],
        row_indices: &[usize],
    ) -> Result<bool, LinearSolveError> {
        // The key is the caller's version counter; the pattern itself is compared too, so a
        // solver handed to another model with a colliding counter cannot reuse a wrong analysis.
        if self.key == Some(key)
            && self.dim == dim
            && self.col_offsets == col_offsets
            && self.row_indices == row_indices
        {
            return Ok(false);
        }
        self.key = None;
        self.factored = None;
        self.expect_indefinite = false;
        self.lu_symbolic = None;
        // faer's numeric LU keeps the previous pattern's column pointers: a factor of another
        // dimension must start from a fresh one (else its solve indexes the old layout).
        self.lu_numeric = NumericLu::new();
        self.dim = dim;
        self.col_offsets.clear();
        self.col_offsets.extend_from_slice(col_offsets);
        self.row_indices.clear();
        self.row_indices.extend_from_slice(row_indices);
        let oom = LinearSolveError::OutOfMemory { dim, nnz: row_indices.len() };
        // Validates the invariants that `symbolic()` and the dense scatter later assume.
        let checked = SymbolicSparseColMatRef::new_checked(dim, dim, &self.col_offsets, None, &self.row_indices);
        let fill = row_indices.len() as f64 / (dim as f64 * dim as f64);
        if dim >= DENSE_MIN_DIM && fill > self.dense_fraction {
            // Keep the dense solver's storage when only the pattern's key changed.
            let mut dense = self.dense.take().unwrap_or_default();
            dense.resize(dim)?;
            self.dense = Some(dense);
            self.cholesky = None;
            self.l_values.clear();
            self.key = Some(key);
            self.symbolic_analyses += 1;
            return Ok(true);
        }
        self.dense = None;
        let sym = factorize_symbolic_cholesky(checked, Side::Lower, SymmetricOrdering::Amd, cholesky_symbolic_params())
            .map_err(|_| oom.clone())?;
        self.l_values.clear();
        self.l_values.resize(sym.len_val(), 0.0);
        self.mem = MemBuffer::try_new(cholesky_scratch(&sym, self.rhs_columns)).map_err(|_| oom)?;
        self.cholesky = Some(sym);
        self.key = Some(key);
        self.symbolic_analyses += 1;
        Ok(true)
    }

    /// True when the current pattern was set with `key` and has `dim` rows and `nnz` entries:
    /// for a caller that owns the pattern and versions it, the O(1) form of the test
    /// [`SparseDirectSolver::set_pattern`] makes by comparing the whole pattern.
    pub fn holds_pattern(&self, key: u64, dim: usize, nnz: usize) -> bool {
        self.key == Some(key) && self.dim == dim && self.row_indices.len() == nnz
    }

    /// Dimension of the current pattern.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of symbolic analyses done so far (Cholesky and LU).
    pub fn symbolic_analyses(&self) -> usize {
        self.symbolic_analyses
    }

    /// Length of the Cholesky factor storage (padded supernodal blocks count; dim² when dense).
    pub fn factor_len(&self) -> usize {
        if self.dense.is_some() {
            return self.dim * self.dim;
        }
        self.l_values.len()
    }

    /// True when the symbolic analysis chose the supernodal factorization.
    pub fn is_supernodal(&self) -> bool {
        matches!(self.cholesky.as_ref().map(|s| s.raw()), Some(SymbolicCholeskyRaw::Supernodal(_)))
    }

    /// The factorization currently held, if any.
    pub fn factored(&self) -> Option<LinearSolverKind> {
        self.factored
    }

    /// Factorizes the matrix with the current pattern and `values` (full storage).
    ///
    /// `symmetric` says whether the values are symmetric; when false only LU is tried.
    pub fn factorize(&mut self, values: &[f64], symmetric: bool) -> Result<Factorization, LinearSolveError> {
        assert_eq!(values.len(), self.row_indices.len(), "values must match the pattern");
        self.factored = None;
        if !values.iter().all(|v| v.is_finite()) {
            return Err(LinearSolveError::NonFinite);
        }
        if let Some(dense) = &mut self.dense {
            let (_, indefinite_fallback) =
                dense.factorize_csc(&self.col_offsets, &self.row_indices, values, symmetric)?;
            self.factored = Some(LinearSolverKind::Dense);
            return Ok(Factorization { kind: LinearSolverKind::Dense, indefinite_fallback });
        }
        let sym = self.cholesky.as_ref().expect("set_pattern is called before factorize");
        let a = SparseColMatRef::new(validated(self.dim, &self.col_offsets, &self.row_indices), values);
        let mut indefinite_fallback = false;
        if symmetric {
            let skip_llt = self.expect_indefinite;
            if !skip_llt {
                let llt = sym.factorize_numeric_llt::<f64>(
                    &mut self.l_values,
                    a,
                    Side::Lower,
                    LltRegularization::default(),
                    PAR,
                    MemStack::new(&mut self.mem),
                    Default::default(),
                );
                match llt {
                    Ok(_) => {
                        self.factored = Some(LinearSolverKind::Cholesky);
                        return Ok(Factorization { kind: LinearSolverKind::Cholesky, indefinite_fallback });
                    }
                    Err(LltError::NonPositivePivot { .. }) => indefinite_fallback = true,
                }
            }
            let ldlt = sym.factorize_numeric_ldlt::<f64>(
                &mut self.l_values,
                a,
                Side::Lower,
                LdltRegularization::default(),
                PAR,
                MemStack::new(&mut self.mem),
                Default::default(),
            );
            match ldlt {
                Ok(_) => {
                    if skip_llt {
                        indefinite_fallback = has_nonpositive_pivot(sym, &self.l_values);
                    }
                    self.expect_indefinite = indefinite_fallback;
                    self.factored = Some(LinearSolverKind::Ldlt);
                    return Ok(Factorization { kind: LinearSolverKind::Ldlt, indefinite_fallback });
                }
                Err(LdltError::ZeroPivot { .. }) => {
                    // A zero pivot: not definite (even if LLᵀ was skipped, no D to read).
                    indefinite_fallback = true;
                    self.expect_indefinite = true;
                }
            }
        }
        self.factorize_lu(values)?;
        self.factored = Some(LinearSolverKind::Lu);
        Ok(Factorization { kind: LinearSolverKind::Lu, indefinite_fallback })
    }

    fn factorize_lu(&mut self, values: &[f64]) -> Result<(), LinearSolveError> {
        let (dim, nnz) = (self.dim, self.row_indices.len());
        let oom = LinearSolveError::OutOfMemory { dim, nnz };
        if self.lu_symbolic.is_none() {
            let pattern = validated(dim, &self.col_offsets, &self.row_indices);
            let lsym = factorize_symbolic_lu(pattern, Default::default()).map_err(|_| oom.clone())?;
            let req = StackReq::any_of(&[
                lsym.factorize_numeric_lu_scratch::<f64>(PAR, Default::default()),
                lsym.solve_in_place_scratch::<f64>(1, PAR),
            ]);
            self.lu_mem = MemBuffer::try_new(req).map_err(|_| oom.clone())?;
            self.lu_symbolic = Some(lsym);
            self.symbolic_analyses += 1;
        }
        let lsym = self.lu_symbolic.as_ref().expect("analysed above");
        let a = SparseColMatRef::new(validated(dim, &self.col_offsets, &self.row_indices), values);
        match lsym.factorize_numeric_lu::<f64>(
            &mut self.lu_numeric,
            a,
            PAR,
            MemStack::new(&mut self.lu_mem),
            Default::default(),
        ) {
            Ok(_) => Ok(()),
            Err(LuError::SymbolicSingular { index }) => Err(LinearSolveError::Singular { row: index, dim }),
            Err(LuError::Generic(_)) => Err(oom),
        }
    }

    /// Overwrites `rhs` with A⁻¹·rhs using the last successful factorization.
    ///
    /// Returns [`LinearSolveError::NonFiniteSolution`] when the result is not finite (a
    /// numerically singular matrix that no pivot test caught).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        let dim = self.dim;
        assert_eq!(rhs.len(), dim, "right-hand side must have the matrix dimension");
        let kind = self.factored.expect("factorize succeeded before solve_in_place");
        let col = MatMut::from_column_major_slice_mut(rhs, dim, 1);
        match kind {
            LinearSolverKind::Cholesky => {
                let sym = self.cholesky.as_ref().expect("analysed");
                LltRef::new(sym, &self.l_values).solve_in_place_with_conj(
                    Conj::No,
                    col,
                    PAR,
                    MemStack::new(&mut self.mem),
                );
            }
            LinearSolverKind::Ldlt => {
                let sym = self.cholesky.as_ref().expect("analysed");
                LdltRef::new(sym, &self.l_values).solve_in_place_with_conj(
                    Conj::No,
                    col,
                    PAR,
                    MemStack::new(&mut self.mem),
                );
            }
            LinearSolverKind::Lu => {
                let lsym = self.lu_symbolic.as_ref().expect("analysed");
                LuRef::new_unchecked(lsym, &self.lu_numeric).solve_in_place_with_conj(
                    Conj::No,
                    col,
                    PAR,
                    MemStack::new(&mut self.lu_mem),
                );
            }
            LinearSolverKind::Dense => {
                return self.dense.as_mut().expect("dense pattern").solve_in_place(rhs);
            }
            LinearSolverKind::Pcg | LinearSolverKind::Gmres => unreachable!("not produced by this solver"),
        }
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearSolveError::NonFiniteSolution { dim })
        }
    }

    /// Overwrites the `columns` right-hand sides stored column-major in `rhs` (each of the
    /// matrix dimension) with A⁻¹·rhs, in one pass over the factor for Cholesky and LDLᵀ. The
    /// scratch grows on the first call with more columns than before, and never again.
    pub fn solve_columns_in_place(&mut self, rhs: &mut [f64], columns: usize) -> Result<(), LinearSolveError> {
        let dim = self.dim;
        assert_eq!(rhs.len(), dim * columns, "right-hand sides must be `columns` columns of the matrix dimension");
        let kind = self.factored.expect("factorize succeeded before solve_columns_in_place");
        let sym = match (kind, &self.cholesky) {
            (LinearSolverKind::Cholesky | LinearSolverKind::Ldlt, Some(sym)) => sym,
            _ => {
                for column in rhs.chunks_exact_mut(dim.max(1)) {
                    self.solve_in_place(column)?;
                }
                return Ok(());
            }
        };
        if columns > self.rhs_columns {
            let oom = LinearSolveError::OutOfMemory { dim, nnz: self.row_indices.len() };
            self.mem = MemBuffer::try_new(cholesky_scratch(sym, columns)).map_err(|_| oom)?;
            self.rhs_columns = columns;
        }
        let block = MatMut::from_column_major_slice_mut(rhs, dim, columns);
        let stack = MemStack::new(&mut self.mem);
        if kind == LinearSolverKind::Cholesky {
            LltRef::new(sym, &self.l_values).solve_in_place_with_conj(Conj::No, block, PAR, stack);
        } else {
            LdltRef::new(sym, &self.l_values).solve_in_place_with_conj(Conj::No, block, PAR, stack);
        }
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearSolveError::NonFiniteSolution { dim })
        }
    }

    /// Factorizes `a` and solves `a·x = b` in place of `b` (a convenience for one-off solves).
    pub fn factorize_and_solve(
        &mut self,
        key: u64,
        a: CscRef<'_>,
        symmetric: bool,
        b: &mut [f64],
    ) -> Result<Factorization, LinearSolveError> {
        self.set_pattern(key, a.dim(), a.col_offsets(), a.row_indices())?;
        let f = self.factorize(a.values(), symmetric)?;
        self.solve_in_place(b)?;
        Ok(f)
    }
}

#[cfg(test)]
#[path = "direct_tests.rs"]
mod tests;
