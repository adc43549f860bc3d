use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::linalg::cholesky::llt::{factor as llt_factor, solve as llt_solve};
use faer::linalg::lu::partial_pivoting::{factor as lu_factor, solve as lu_solve};
use faer::perm::PermRef;
use faer::{Conj, Mat, MatMut, Par};

use super::LinearSolveError;

/// Single-threaded, like the sparse solver: on 2 shared cores rayon did not pay (see `direct.rs`).
const PAR: Par = Par::Seq;

/// Which dense factorization is held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DenseFactor {
    /// Cholesky LLᵀ of a symmetric positive definite matrix.
    Cholesky,
    /// LU with partial (row) pivoting.
    Lu,
}

/// Dense direct solver (faer's dense kernels) for matrices given in the CSC form of the sparse
/// solvers: the values are scattered into a column-major `dim × dim` matrix owned by the
/// solver, which is then factorized in place.
///
/// For a symmetric matrix, Cholesky first (n³/3 flops; it reads the lower triangle only) and,
/// on a non-positive pivot, LU with partial pivoting (2n³/3 flops, backward stable in
/// practice; Golub & Van Loan, *Matrix Computations* §3.4, §4.2); a non-symmetric matrix goes
/// straight to LU. The matrix, the permutations and the scratch are sized by
/// [`DenseDirectSolver::resize`], so refactoring allocates nothing.
///
/// All-pairs forces (gravitation, electrostatics) make the Newton matrix dense: there, one
/// dense factorization beats a sparse one, whose symbolic analysis and supernodal bookkeeping
/// buy nothing when every entry is nonzero.
pub struct DenseDirectSolver {
    dim: usize,
    a: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
    factored: Option<DenseFactor>,
}

impl Default for DenseDirectSolver {
    fn default() -> Self {
        Self {
            dim: 0,
            a: Mat::new(),
            perm: Vec::new(),
            perm_inv: Vec::new(),
            mem: MemBuffer::new(StackReq::EMPTY),
            factored: None,
        }
    }
}

impl std::fmt::Debug for DenseDirectSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DenseDirectSolver").field("dim", &self.dim).field("factored", &self.factored).finish()
    }
}

impl DenseDirectSolver {
    /// An empty solver (sized on the first [`DenseDirectSolver::resize`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Matrix dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The factorization currently held, if any.
    pub fn factored(&self) -> Option<DenseFactor> {
        self.factored
    }

    /// Sizes the matrix, permutations and scratch for `dim × dim` systems (allocates only when
    /// `dim` changes).
    pub fn resize(&mut self, dim: usize) -> Result<(), LinearSolveError> {
        self.factored = None;
        if dim == self.dim && self.a.nrows() == dim {
            return Ok(());
        }
        let oom = LinearSolveError::OutOfMemory { dim, nnz: dim.saturating_mul(dim) };
        let req = StackReq::any_of(&[
            llt_factor::cholesky_in_place_scratch::<f64>(dim, PAR, Default::default()),
            llt_solve::solve_in_place_scratch::<f64>(dim, 1, PAR),
            lu_factor::lu_in_place_scratch::<usize, f64>(dim, dim, PAR, Default::default()),
            lu_solve::solve_in_place_scratch::<usize, f64>(dim, 1, PAR),
        ]);
        self.mem = MemBuffer::try_new(req).map_err(|_| oom)?;
        // The dense matrix holds dim² values, as many as the sparse pattern that selected it.
        self.a = Mat::zeros(dim, dim);
        self.perm = vec![0; dim];
        self.perm_inv = vec![0; dim];
        self.dim = dim;
        Ok(())
    }

    /// Copies the CSC matrix (full storage, `dim` as last sized) into the dense matrix.
    fn scatter(&mut self, col_offsets: &[usize], row_indices: &[usize], values: &[f64]) {
        let mut a = self.a.as_mut();
        a.fill(0.0);
        for j in 0..self.dim {
            for p in col_offsets[j]..col_offsets[j + 1] {
                a[(row_indices[p], j)] = values[p];
            }
        }
    }

    /// Factorizes the CSC matrix `(col_offsets, row_indices, values)` of dimension
    /// [`DenseDirectSolver::dim`]. With `symmetric`, Cholesky is tried first; the returned
    /// flag says whether it found the matrix not positive definite and LU ran instead.
    pub fn factorize_csc(
        &mut self,
        col_offsets: &[usize],
        row_indices: &[usize],
        values: &[f64],
        symmetric: bool,
    ) -> Result<(DenseFactor, bool), LinearSolveError> {
        self.factored = None;
        if !values.iter().all(|v| v.is_finite()) {
            return Err(LinearSolveError::NonFinite);
        }
        let mut indefinite = false;
        if symmetric {
            self.scatter(col_offsets, row_indices, values);
            let llt = llt_factor::cholesky_in_place(
                self.a.as_mut(),
                LltRegularization::default(),
                PAR,
                MemStack::new(&mut self.mem),
                Default::default(),
            );
            match llt {
                Ok(_) => {
                    self.factored = Some(DenseFactor::Cholesky);
                    return Ok((DenseFactor::Cholesky, false));
                }
                Err(LltError::NonPositivePivot { .. }) => indefinite = true,
            }
        }
        // Cholesky overwrote the lower triangle: scatter again.
        self.scatter(col_offsets, row_indices, values);
        lu_factor::lu_in_place(
            self.a.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            PAR,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        // Partial pivoting picks the largest remaining entry of each column: a zero pivot means
        // the whole remaining column vanished, i.e. the matrix is singular.
        if let Some(row) = (0..self.dim).find(|&k| self.a[(k, k)] == 0.0) {
            return Err(LinearSolveError::Singular { row, dim: self.dim });
        }
        self.factored = Some(DenseFactor::Lu);
        Ok((DenseFactor::Lu, indefinite))
    }

    /// Overwrites `rhs` with A⁻¹·rhs using the last successful factorization.
    ///
    /// # Panics
    /// When nothing is factorized or `rhs` has the wrong length (bugs in the caller).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        let dim = self.dim;
        assert_eq!(rhs.len(), dim, "right-hand side must have the matrix dimension");
        let col = MatMut::from_column_major_slice_mut(rhs, dim, 1);
        match self.factored.expect("factorize_csc succeeded before solve_in_place") {
            DenseFactor::Cholesky => {
                llt_solve::solve_in_place_with_conj(self.a.as_ref(), Conj::No, col, PAR, MemStack::new(&mut self.mem))
            }
            DenseFactor::Lu => {
                // SAFETY: `lu_in_place` wrote mutually inverse permutations of length `dim`.
                let perm = unsafe { PermRef::new_unchecked(&self.perm, &self.perm_inv, dim) };
                lu_solve::solve_in_place_with_conj(
                    self.a.as_ref(),
                    self.a.as_ref(),
                    perm,
                    Conj::No,
                    col,
                    PAR,
                    MemStack::new(&mut self.mem),
                );
            }
        }
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearSolveError::NonFiniteSolution { dim })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Full CSC of a dense `n × n` row-major matrix.
    fn csc(n: usize, a: &[f64]) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let cp = (0..=n).map(|j| j * n).collect();
        let ri = (0..n * n).map(|k| k % n).collect();
        let v = (0..n * n).map(|k| a[(k % n) * n + k / n]).collect();
        (cp, ri, v)
    }

    fn solve(
        a: &[f64],
        n: usize,
        symmetric: bool,
        b: &[f64],
    ) -> (Result<(DenseFactor, bool), LinearSolveError>, Vec<f64>) {
        let (cp, ri, v) = csc(n, a);
        let mut s = DenseDirectSolver::new();
        s.resize(n).unwrap();
        let r = s.factorize_csc(&cp, &ri, &v, symmetric);
        let mut x = b.to_vec();
        if r.is_ok() {
            s.solve_in_place(&mut x).unwrap();
        }
        (r, x)
    }

    fn assert_solves(a: &[f64], n: usize, x: &[f64], b: &[f64]) {
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum();
            // Backward-stable factorizations of well-conditioned 3×3 systems: a few ulps.
            assert!((ax - b[i]).abs() < 1e-13, "row {i}: {ax} vs {}", b[i]);
        }
    }

    #[test]
    fn positive_definite_uses_cholesky() {
        let a = [4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
        let b = [1.0, 2.0, 3.0];
        let (r, x) = solve(&a, 3, true, &b);
        assert_eq!(r.unwrap(), (DenseFactor::Cholesky, false));
        assert_solves(&a, 3, &x, &b);
    }

    #[test]
    fn indefinite_and_non_symmetric_use_lu() {
        let a = [0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0];
        let b = [1.0, 2.0, 3.0];
        let (r, x) = solve(&a, 3, true, &b);
        assert_eq!(r.unwrap(), (DenseFactor::Lu, true));
        assert_solves(&a, 3, &x, &b);
        let a = [4.0, 2.0, 0.0, 1.0, 3.0, 1.0, 0.0, 0.5, 2.0];
        let (r, x) = solve(&a, 3, false, &b);
        assert_eq!(r.unwrap(), (DenseFactor::Lu, false));
        assert_solves(&a, 3, &x, &b);
    }

    #[test]
    fn singular_and_non_finite_are_errors() {
        let a = [1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let (r, _) = solve(&a, 3, true, &[1.0, 2.0, 3.0]);
        assert!(matches!(r, Err(LinearSolveError::Singular { dim: 3, .. })), "{r:?}");
        let a = [1.0, 0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 1.0];
        let (r, _) = solve(&a, 3, true, &[1.0, 2.0, 3.0]);
        assert_eq!(r, Err(LinearSolveError::NonFinite));
    }
}
