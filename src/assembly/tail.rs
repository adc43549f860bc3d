//! Direct solve of the diagonal tail of a [`JacobianPattern`]: one D×D system per uncoupled
//! free particle, so emitted particles never enter the sparse factorization.

use super::JacobianPattern;
use crate::small_dense::{self, SmallSolveError};

impl<const D: usize> JacobianPattern<D> {
    /// Solves `A x = b` on the diagonal tail, in place in `rhs`, where `values` are the entries of
    /// a matrix A laid out on this pattern (e.g. M − a·h·D − b·h²·K) and `rhs` is the full
    /// right-hand side over all free DOFs. Only entries `coupled_dim()..dim()` of `rhs` are read
    /// and overwritten; the coupled prefix is left to the sparse solver.
    ///
    /// Each D×D block is solved by [`small_dense::solve`] (Gauss–Jordan with partial pivoting,
    /// exact up to round-off). No allocation.
    ///
    /// # Errors
    /// [`SmallSolveError::NonFinite`] for a NaN or infinite entry; [`SmallSolveError::Singular`]
    /// with the DOF (row of A) of the vanishing pivot when a block is singular.
    pub fn solve_tail(&self, values: &[f64], rhs: &mut [f64]) -> Result<(), SmallSolveError> {
        let offsets = self.col_offsets();
        for b in self.n_coupled()..self.dim() / D {
            let a: [[f64; D]; D] = std::array::from_fn(|r| std::array::from_fn(|c| values[offsets[D * b + c] + r]));
            let x = &mut rhs[D * b..D * b + D];
            let rhs_block: [f64; D] = std::array::from_fn(|r| x[r]);
            let solution = small_dense::solve(a, rhs_block).map_err(|e| match e {
                SmallSolveError::Singular { row } => SmallSolveError::Singular { row: D * b + row },
                other => other,
            })?;
            x.copy_from_slice(&solution);
        }
        Ok(())
    }
}
