//! Small dense linear systems: one particle's D×D block (D ≤ 3 in practice), solved on the
//! stack or in caller-owned buffers, never allocated. The one home of dense block solves: the
//! diagonal tail of the Jacobian pattern ([`crate::assembly::JacobianPattern::solve_tail`]),
//! the block-Jacobi preconditioner and the inverted tail blocks of the Newton matrix
//! ([`crate::linsolve`], [`crate::integrator::implicit`]), and the per-particle Newton blocks of
//! backward-Euler advection ([`crate::advection`]).
//!
//! One kernel, [`gauss_jordan`]: Gauss–Jordan elimination with partial pivoting reduces
//! [A | B] to [I | A⁻¹B]. It is backward stable in practice like pivoted Gaussian elimination,
//! with forward error O(κ(A)·ε) (Higham, *Accuracy and Stability of Numerical Algorithms*,
//! 2nd ed., §14.4); for D ≤ 3 the extra n³/2 flops over LU are a few multiplications.
//!
//! ```
//! let x = stiff::small_dense::solve([[2.0, 1.0], [1.0, 3.0]], [3.0, 5.0]).unwrap();
//! assert!((x[0] - 0.8).abs() < 1e-15 && (x[1] - 1.4).abs() < 1e-15);
//! assert!(stiff::small_dense::solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_err());
//! ```

/// A pivot at most this fraction of the matrix's largest entry counts as zero: a few hundred
/// ulps, far above the elimination round-off of a D ≤ 3 block unless it is singular, and
/// scale-invariant (a well-conditioned block of entries 1e-150 is solved).
pub const RELATIVE_PIVOT_TOLERANCE: f64 = 1e-13;

/// A small dense system that cannot be solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SmallSolveError {
    /// A matrix or right-hand-side entry, or the solution, is NaN or infinite.
    #[error("a matrix or right-hand-side entry, or the solution, is not finite")]
    NonFinite,
    /// The pivot of elimination step `row` is at most [`RELATIVE_PIVOT_TOLERANCE`] times the
    /// largest entry: the matrix is singular to working precision.
    #[error("the matrix is singular to working precision (the pivot of row {row} vanishes)")]
    Singular {
        /// Elimination step (row of the matrix, before any offset a caller adds) whose pivot
        /// vanished.
        row: usize,
    },
}

/// Reduces [A | B] to [I | A⁻¹B] in place by Gauss–Jordan elimination with partial pivoting:
/// `a` is the row-major n×n matrix (destroyed), `b` the row-major n×m right-hand sides
/// (overwritten with the solutions). No allocation.
///
/// # Errors
/// [`SmallSolveError::NonFinite`] for a non-finite entry of A or B or of the result;
/// [`SmallSolveError::Singular`] with the step whose pivot vanished.
pub fn gauss_jordan(a: &mut [f64], b: &mut [f64], n: usize, m: usize) -> Result<(), SmallSolveError> {
    debug_assert!(a.len() == n * n && b.len() == n * m, "a is n×n and b is n×m");
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(SmallSolveError::NonFinite);
    }
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    for col in 0..n {
        let piv = (col..n).max_by(|&p, &q| a[p * n + col].abs().total_cmp(&a[q * n + col].abs())).unwrap_or(col);
        let pivot = a[piv * n + col];
        // `<=` also catches scale = 0 (a zero matrix); entries are finite, so no NaN here.
        if pivot.abs() <= RELATIVE_PIVOT_TOLERANCE * scale {
            return Err(SmallSolveError::Singular { row: col });
        }
        if piv != col {
            for j in 0..n {
                a.swap(piv * n + j, col * n + j);
            }
            for j in 0..m {
                b.swap(piv * m + j, col * m + j);
            }
        }
        let inv = 1.0 / pivot;
        a[col * n + col..(col + 1) * n].iter_mut().for_each(|v| *v *= inv);
        b[col * m..(col + 1) * m].iter_mut().for_each(|v| *v *= inv);
        for r in (0..n).filter(|&r| r != col) {
            let f = a[r * n + col];
            if f != 0.0 {
                for j in col..n {
                    a[r * n + j] -= f * a[col * n + j];
                }
                for j in 0..m {
                    b[r * m + j] -= f * b[col * m + j];
                }
            }
        }
    }
    if b.iter().any(|v| !v.is_finite()) {
        return Err(SmallSolveError::NonFinite);
    }
    Ok(())
}

/// Solves the D×D system A·x = b on the stack ([`gauss_jordan`] with one right-hand side).
///
/// # Errors
/// As [`gauss_jordan`].
#[inline]
pub fn solve<const D: usize>(mut a: [[f64; D]; D], mut b: [f64; D]) -> Result<[f64; D], SmallSolveError> {
    gauss_jordan(a.as_flattened_mut(), &mut b, D, 1)?;
    Ok(b)
}

/// Inverts the row-major n×n matrix `m` (destroyed) into `inv` ([`gauss_jordan`] with B = I).
///
/// # Errors
/// As [`gauss_jordan`].
pub fn invert_in_place(m: &mut [f64], inv: &mut [f64], n: usize) -> Result<(), SmallSolveError> {
    inv.fill(0.0);
    for i in 0..n {
        inv[i * n + i] = 1.0;
    }
    gauss_jordan(m, inv, n, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random entries in [−1, 1].
    fn entries(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn check<const D: usize>(seed: u64) {
        let mut r = entries(seed);
        let mut solved = 0;
        for _ in 0..200 {
            let a: [[f64; D]; D] = std::array::from_fn(|_| std::array::from_fn(|_| r()));
            let x: [f64; D] = std::array::from_fn(|_| r());
            let b: [f64; D] = std::array::from_fn(|i| (0..D).map(|j| a[i][j] * x[j]).sum());
            let Ok(y) = solve(a, b) else { continue };
            solved += 1;
            // Residual relative to ‖A‖‖y‖: O(ε) up to small constants (backward stability).
            let norm = y.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            for i in 0..D {
                let res: f64 = (0..D).map(|j| a[i][j] * y[j]).sum::<f64>() - b[i];
                assert!(res.abs() < 1e-13 * D as f64 * norm, "residual {res} for {a:?}");
            }
        }
        assert!(solved > 190, "random matrices are almost surely regular: {solved}/200");
    }

    #[test]
    fn solves_random_systems() {
        check::<1>(1);
        check::<2>(2);
        check::<3>(3);
        check::<4>(4);
    }

    #[test]
    fn inverse_times_matrix_is_identity() {
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let (mut m, mut inv) = (a, [0.0; 9]);
        invert_in_place(&mut m, &mut inv, 3).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| a[i * 3 + k] * inv[k * 3 + j]).sum();
                // A well-conditioned 3×3 (κ ≈ 3): a few ulps.
                assert!((p - f64::from(u8::from(i == j))).abs() < 1e-15, "({i}, {j}): {p}");
            }
        }
    }

    #[test]
    fn singular_and_non_finite_systems_are_rejected() {
        assert_eq!(solve([[0.0]], [1.0]), Err(SmallSolveError::Singular { row: 0 }));
        assert_eq!(solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 2.0]), Err(SmallSolveError::Singular { row: 1 }));
        // Rank 2 in 3D, scaled up: the relative test still sees it.
        let s = 1e150;
        assert!(matches!(
            solve([[s, 0.0, s], [0.0, s, s], [s, s, 2.0 * s]], [1.0, 1.0, 1.0]),
            Err(SmallSolveError::Singular { row: 2 })
        ));
        let nan = [[1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(solve(nan, [1.0; 3]), Err(SmallSolveError::NonFinite));
        assert!(solve([[1.0, 1.0, 1.0, 1.0]; 4], [1.0; 4]).is_err());
        // Well-conditioned but tiny: scale-invariant, so accepted.
        let t = 1e-150;
        let x = solve([[2.0 * t, 0.0], [0.0, t]], [2.0 * t, 3.0 * t]).unwrap();
        // One rounding of each reciprocal.
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 3.0).abs() < 1e-15, "{x:?}");
        // The solution overflows.
        assert_eq!(solve([[1e-200, 0.0], [0.0, 1e-200]], [1e200, 1.0]), Err(SmallSolveError::NonFinite));
    }
}
