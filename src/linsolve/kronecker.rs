//! Solves with a matrix that is a Kronecker product A = L ⊗ I_b in interleaved order (entry
//! (I·b + α, J·b + β) = L_IJ·δ_αβ), through the b-times smaller scalar matrix L.
//!
//! Such matrices are what a particle system's *isotropic* matrices look like: the mass matrix,
//! isotropic drag, and Liu, Bouaziz, Eisemann & Kavan's constant spring matrix
//! M + h²·Σ k·(A_i A_iᵀ ⊗ I) (*Fast Simulation of Mass-Spring Systems*, SIGGRAPH Asia 2013,
//! §4: "the system matrix is the same for the x, y and z coordinates"), the initial Hessian of
//! the budgeted quasi-Newton mode. Factorizing L instead of A costs about b³ less (the factor
//! of L has 1/b² of A's entries, each column b² less work), and a solve of A is one solve of L
//! with b right-hand sides (the coordinates), b times less than a solve of A with one.
//!
//! Detection is exact: every stored entry off the coordinate diagonal (α ≠ β) must be zero
//! and the b coordinate copies of each L_IJ bitwise equal, so the reduced solve is the solve of
//! A itself, not an approximation. Assembly writes the same sum into each coordinate's slot in
//! the same order, which makes them equal when the matrix is isotropic; any anisotropic entry
//! (a stretched spring's Hessian, a non-isotropic force) fails the test and the caller
//! factorizes A.

use super::{CscRef, Factorization, LinearSolveError, SparseDirectSolver};

/// The scalar factor L of a matrix A = L ⊗ I_b (module docs), with its own sparse direct
/// solver. Pattern arrays and the coordinate scratch are sized when A's pattern changes, so
/// refactoring and solving allocate nothing.
#[derive(Default)]
pub struct KroneckerSolver {
    /// The pattern key (the caller's version counter) L was built for.
    key: Option<u64>,
    block: usize,
    col_offsets: Vec<usize>,
    row_indices: Vec<usize>,
    values: Vec<f64>,
    /// For each slot of L, the slot of A at (I·b, J·b) it copies.
    source: Vec<usize>,
    /// The coordinates as b columns of length dim(L) (column-major).
    columns: Vec<f64>,
    direct: SparseDirectSolver,
}

impl KroneckerSolver {
    /// An empty solver.
    pub fn new() -> Self {
        Self::default()
    }

    /// True when `a` is L ⊗ I_`block` exactly (module docs). O(nnz), no allocation; false for
    /// `block` < 2 or a dimension that is not a multiple of it.
    pub fn is_kronecker(a: CscRef<'_>, block: usize) -> bool {
        let (n, cp, ri, v) = (a.dim(), a.col_offsets(), a.row_indices(), a.values());
        if block < 2 || n % block != 0 {
            return false;
        }
        for jb in (0..n).step_by(block) {
            let base = &ri[cp[jb]..cp[jb + 1]];
            let base_values = &v[cp[jb]..cp[jb + 1]];
            for beta in 0..block {
                let c = jb + beta;
                // Merge column c's coordinate-β entries with column J·b's coordinate-0 ones:
                // both are sorted by block row I.
                let mut k0 = 0;
                for q in cp[c]..cp[c + 1] {
                    let r = ri[q];
                    if r % block != beta {
                        if v[q] != 0.0 {
                            return false;
                        }
                        continue;
                    }
                    let block_row = r / block;
                    while k0 < base.len() && (base[k0] % block != 0 || base[k0] / block < block_row) {
                        if base[k0] % block == 0 && base_values[k0] != 0.0 {
                            // L_IJ stored for coordinate 0 but absent for coordinate β.
                            return false;
                        }
                        k0 += 1;
                    }
                    let matched = k0 < base.len() && base[k0] / block == block_row;
                    let reference = if matched { base_values[k0] } else { 0.0 };
                    if v[q] != reference {
                        return false;
                    }
                    if matched {
                        k0 += 1;
                    }
                }
                if base[k0..].iter().zip(&base_values[k0..]).any(|(&r, &x)| r % block == 0 && x != 0.0) {
                    return false;
                }
            }
        }
        true
    }

    /// Builds L's pattern from A's (when `key` or the layout changed) and factorizes L with
    /// A's values. The caller has checked [`KroneckerSolver::is_kronecker`]. Returns the
    /// factorization and whether a symbolic analysis ran.
    pub fn factorize(
        &mut self,
        key: u64,
        a: CscRef<'_>,
        block: usize,
        symmetric: bool,
    ) -> Result<(Factorization, bool), LinearSolveError> {
        let (n, cp, ri) = (a.dim(), a.col_offsets(), a.row_indices());
        let m = n / block;
        if self.key != Some(key) || self.block != block || self.col_offsets.len() != m + 1 {
            self.col_offsets.clear();
            self.row_indices.clear();
            self.source.clear();
            self.col_offsets.push(0);
            for j in 0..m {
                let c = j * block;
                for (q, &r) in ri.iter().enumerate().take(cp[c + 1]).skip(cp[c]) {
                    if r % block == 0 {
                        self.row_indices.push(r / block);
                        self.source.push(q);
                    }
                }
                self.col_offsets.push(self.row_indices.len());
            }
            self.values.clear();
            self.values.resize(self.row_indices.len(), 0.0);
            self.columns.clear();
            self.columns.resize(n, 0.0);
            self.block = block;
            self.key = Some(key);
        }
        for (x, &q) in self.values.iter_mut().zip(&self.source) {
            *x = a.values()[q];
        }
        let analysed = self.direct.set_pattern(key, m, &self.col_offsets, &self.row_indices)?;
        let f = self.direct.factorize(&self.values, symmetric)?;
        Ok((f, analysed))
    }

    /// Overwrites `x` (interleaved, length b·dim(L)) with A⁻¹·x: the coordinates gathered into b
    /// columns, one solve of L with b right-hand sides, scattered back.
    pub fn solve_in_place(&mut self, x: &mut [f64]) -> Result<(), LinearSolveError> {
        let b = self.block;
        let m = x.len() / b;
        for (i, xi) in x.iter().enumerate() {
            self.columns[(i % b) * m + i / b] = *xi;
        }
        self.direct.solve_columns_in_place(&mut self.columns, b)?;
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = self.columns[(i % b) * m + i / b];
        }
        Ok(())
    }

    /// The direct solver of L (for diagnostics: its dimension and factor size).
    pub fn direct(&self) -> &SparseDirectSolver {
        &self.direct
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Full CSC of L ⊗ I_b from a dense symmetric L (row-major), keeping every entry of each
    /// stored block (the zeros off the coordinate diagonal too, as a Jacobian pattern does).
    fn kron_csc(l: &[f64], m: usize, b: usize) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let (mut cp, mut ri, mut v) = (vec![0], vec![], vec![]);
        for jb in 0..m {
            for beta in 0..b {
                for ib in 0..m {
                    if l[ib * m + jb] == 0.0 && ib != jb {
                        continue;
                    }
                    for alpha in 0..b {
                        ri.push(ib * b + alpha);
                        v.push(if alpha == beta { l[ib * m + jb] } else { 0.0 });
                    }
                }
                cp.push(ri.len());
            }
        }
        (cp, ri, v)
    }

    fn laplacian(m: usize) -> Vec<f64> {
        let mut l = vec![0.0; m * m];
        for i in 0..m {
            l[i * m + i] = 3.0 + i as f64 * 0.1;
            if i + 1 < m {
                l[i * m + i + 1] = -1.0;
                l[(i + 1) * m + i] = -1.0;
            }
        }
        l
    }

    #[test]
    fn solves_as_the_full_matrix() {
        let (m, b) = (7, 3);
        let (cp, ri, v) = kron_csc(&laplacian(m), m, b);
        let a = CscRef::new(m * b, &cp, &ri, &v);
        assert!(KroneckerSolver::is_kronecker(a, b));
        let mut kron = KroneckerSolver::new();
        let (f, analysed) = kron.factorize(1, a, b, true).unwrap();
        assert!(analysed);
        assert_eq!(f.kind, crate::linsolve::LinearSolverKind::Cholesky);
        assert_eq!(kron.direct().dim(), m);
        let rhs: Vec<f64> = (0..m * b).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = rhs.clone();
        kron.solve_in_place(&mut x).unwrap();
        let mut full = rhs.clone();
        let mut direct = SparseDirectSolver::new();
        direct.factorize_and_solve(1, a, true, &mut full).unwrap();
        for (p, q) in x.iter().zip(&full) {
            approx::assert_relative_eq!(p, q, max_relative = 1e-12);
        }
        // Refactoring with the same key analyses nothing.
        assert!(!kron.factorize(1, a, b, true).unwrap().1);
    }

    #[test]
    fn anisotropic_matrices_are_refused() {
        let (m, b) = (5, 3);
        let (cp, ri, v) = kron_csc(&laplacian(m), m, b);
        for (slot, bump) in [(0, 1e-9), (1, 1e-300), (ri.len() - 1, 1.0)] {
            let mut w = v.clone();
            w[slot] += bump;
            assert!(!KroneckerSolver::is_kronecker(CscRef::new(m * b, &cp, &ri, &w), b), "slot {slot}");
        }
        assert!(!KroneckerSolver::is_kronecker(CscRef::new(m * b, &cp, &ri, &v), 2), "15 is not a multiple of 2");
        assert!(!KroneckerSolver::is_kronecker(CscRef::new(m * b, &cp, &ri, &v), 1));
    }
}
