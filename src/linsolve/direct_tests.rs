//! Unit tests of [`super::SparseDirectSolver`] (split from direct.rs to keep it under ~600 lines).

use super::*;

/// Full CSC of a dense `n × n` row-major matrix (every entry stored).
fn dense_csc(n: usize, a: &[f64]) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let cp = (0..=n).map(|j| j * n).collect();
    let ri = (0..n * n).map(|k| k % n).collect();
    let v = (0..n * n).map(|k| a[(k % n) * n + k / n]).collect();
    (cp, ri, v)
}

fn solve(a: &[f64], n: usize, symmetric: bool, b: &[f64]) -> (Result<Factorization, LinearSolveError>, Vec<f64>) {
    let (cp, ri, v) = dense_csc(n, a);
    let mut s = SparseDirectSolver::new();
    let mut x = b.to_vec();
    let r = s.factorize_and_solve(1, CscRef::new(n, &cp, &ri, &v), symmetric, &mut x);
    (r, x)
}

fn assert_solves(a: &[f64], n: usize, x: &[f64], b: &[f64]) {
    for i in 0..n {
        let ax: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum();
        // Backward-stable factorizations of these well-conditioned 3×3 systems: a few ulps.
        assert!((ax - b[i]).abs() < 1e-13, "row {i}: {ax} vs {}", b[i]);
    }
}

#[test]
fn positive_definite_uses_cholesky() {
    let a = [4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
    let b = [1.0, 2.0, 3.0];
    let (r, x) = solve(&a, 3, true, &b);
    assert_eq!(r.unwrap(), Factorization { kind: LinearSolverKind::Cholesky, indefinite_fallback: false });
    assert_solves(&a, 3, &x, &b);
}

#[test]
fn indefinite_falls_back_to_ldlt() {
    let a = [4.0, 1.0, 0.0, 1.0, -3.0, 1.0, 0.0, 1.0, 2.0];
    let b = [1.0, 2.0, 3.0];
    let (r, x) = solve(&a, 3, true, &b);
    assert_eq!(r.unwrap(), Factorization { kind: LinearSolverKind::Ldlt, indefinite_fallback: true });
    assert_solves(&a, 3, &x, &b);
}

#[test]
fn zero_pivot_falls_back_to_lu() {
    // Symmetric and non-singular, but every symmetric ordering meets a zero leading pivot.
    let a = [0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0];
    let b = [1.0, 2.0, 3.0];
    let (r, x) = solve(&a, 3, true, &b);
    assert_eq!(r.unwrap(), Factorization { kind: LinearSolverKind::Lu, indefinite_fallback: true });
    assert_solves(&a, 3, &x, &b);
}

#[test]
fn non_symmetric_goes_to_lu() {
    let a = [4.0, 2.0, 0.0, 1.0, 3.0, 1.0, 0.0, 0.5, 2.0];
    let b = [1.0, 2.0, 3.0];
    let (r, x) = solve(&a, 3, false, &b);
    assert_eq!(r.unwrap(), Factorization { kind: LinearSolverKind::Lu, indefinite_fallback: false });
    assert_solves(&a, 3, &x, &b);
}

#[test]
fn singular_and_non_finite_are_errors() {
    let a = [1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let (r, _) = solve(&a, 3, true, &[1.0, 2.0, 3.0]);
    assert!(matches!(r, Err(LinearSolveError::Singular { .. } | LinearSolveError::NonFiniteSolution { .. })), "{r:?}");
    let a = [1.0, 0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 1.0];
    let (r, _) = solve(&a, 3, true, &[1.0, 2.0, 3.0]);
    assert_eq!(r, Err(LinearSolveError::NonFinite));
}

#[test]
fn dense_patterns_use_the_dense_backend() {
    // A 70×70 SPD matrix with every entry stored: 100% fill, at least DENSE_MIN_DIM rows.
    let n = 70;
    let a: Vec<f64> =
        (0..n * n).map(|k| if k / n == k % n { n as f64 } else { 1.0 / (1.0 + (k / n + k % n) as f64) }).collect();
    let (cp, ri, v) = dense_csc(n, &a);
    let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let mut dense = SparseDirectSolver::new();
    let mut x_dense = b.clone();
    let f = dense.factorize_and_solve(1, CscRef::new(n, &cp, &ri, &v), true, &mut x_dense).unwrap();
    assert_eq!(f, Factorization { kind: LinearSolverKind::Dense, indefinite_fallback: false });
    assert!(dense.is_dense());
    let mut sparse = SparseDirectSolver::new();
    sparse.set_dense_fraction(2.0);
    let mut x_sparse = b.clone();
    let f = sparse.factorize_and_solve(1, CscRef::new(n, &cp, &ri, &v), true, &mut x_sparse).unwrap();
    assert_eq!(f.kind, LinearSolverKind::Cholesky);
    for (p, q) in x_dense.iter().zip(&x_sparse) {
        // Diagonally dominant (condition number below 2): both solutions within a few ulps.
        assert!((p - q).abs() < 1e-14, "{p} vs {q}");
    }
    // The indefinite case goes to dense LU.
    let mut a2 = a.clone();
    a2[0] = -(n as f64);
    let (cp, ri, v) = dense_csc(n, &a2);
    let mut x = b.clone();
    let f = dense.factorize_and_solve(2, CscRef::new(n, &cp, &ri, &v), true, &mut x).unwrap();
    assert_eq!(f, Factorization { kind: LinearSolverKind::Dense, indefinite_fallback: true });
    assert_solves(&a2, n, &x, &b);
    // Below DENSE_MIN_DIM a full pattern stays sparse.
    let (r, _) = solve(&[4.0, 1.0, 1.0, 3.0], 2, true, &[1.0, 1.0]);
    assert_eq!(r.unwrap().kind, LinearSolverKind::Cholesky);
}

#[test]
fn after_an_indefinite_matrix_ldlt_goes_first_and_reads_the_pivots() {
    let n = 70;
    let spd: Vec<f64> =
        (0..n * n).map(|k| if k / n == k % n { n as f64 } else { 1.0 / (1.0 + (k / n + k % n) as f64) }).collect();
    let mut indefinite = spd.clone();
    indefinite[(n - 1) * n + n - 1] = -(n as f64);
    let (cp, ri, _) = dense_csc(n, &spd);
    // A 3×3 pattern is factorized simplicial, a full 70×70 one supernodal.
    let small_spd = [4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
    let small_indefinite = [4.0, 1.0, 0.0, 1.0, -3.0, 1.0, 0.0, 1.0, 2.0];
    let (scp, sri, _) = dense_csc(3, &small_spd);
    for (dim, cp, ri, spd, indefinite, supernodal) in
        [(3, &scp, &sri, &small_spd[..], &small_indefinite[..], false), (n, &cp, &ri, &spd[..], &indefinite[..], true)]
    {
        let mut s = SparseDirectSolver::new();
        s.set_dense_fraction(2.0);
        s.set_pattern(1, dim, cp, ri).unwrap();
        assert_eq!(s.is_supernodal(), supernodal);
        let values = |a: &[f64]| dense_csc(dim, a).2;
        let f = |s: &mut SparseDirectSolver, a: &[f64]| s.factorize(&values(a), true).unwrap();
        let fallback = |kind| Factorization { kind, indefinite_fallback: true };
        let definite = |kind| Factorization { kind, indefinite_fallback: false };
        assert_eq!(f(&mut s, spd), definite(LinearSolverKind::Cholesky));
        assert_eq!(f(&mut s, indefinite), fallback(LinearSolverKind::Ldlt));
        // LLᵀ skipped: the negative pivot of D reports the indefinite matrix.
        assert_eq!(f(&mut s, indefinite), fallback(LinearSolverKind::Ldlt));
        // LLᵀ skipped, all pivots positive: definite, so LLᵀ goes first again.
        assert_eq!(f(&mut s, spd), definite(LinearSolverKind::Ldlt));
        let mut x = vec![1.0; dim];
        s.solve_in_place(&mut x).unwrap();
        assert_solves(spd, dim, &x, &vec![1.0; dim]);
        assert_eq!(f(&mut s, spd), definite(LinearSolverKind::Cholesky));
    }
}

#[test]
fn symbolic_analysis_once_per_key() {
    let a = [4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
    let (cp, ri, v) = dense_csc(3, &a);
    let mut s = SparseDirectSolver::new();
    for _ in 0..3 {
        let mut x = vec![1.0; 3];
        s.factorize_and_solve(7, CscRef::new(3, &cp, &ri, &v), true, &mut x).unwrap();
    }
    assert_eq!(s.symbolic_analyses(), 1);
    let mut x = vec![1.0; 3];
    s.factorize_and_solve(8, CscRef::new(3, &cp, &ri, &v), true, &mut x).unwrap();
    assert_eq!(s.symbolic_analyses(), 2);
}
