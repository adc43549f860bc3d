//! The Jacobian pattern's coupled prefix and diagonal tail, checked against fresh builds.

use stiff::assembly::{BlockSlot, JacobianPattern};
use stiff::small_dense::SmallSolveError;
use stiff::state::DofMap;

/// Per-force declared particle blocks.
type Declared = Vec<Vec<(usize, usize)>>;

/// Particles 0..6; 0–1–2 chained by springs, 3 pinned, 4 and 5 unconnected.
/// Returns (is free, is touched by a block, declarations).
fn scene() -> (Vec<bool>, Vec<bool>, Declared) {
    let free = vec![true, true, true, false, true, true];
    let declared = vec![vec![(0, 0), (0, 1), (1, 0), (1, 1), (1, 1), (1, 2), (2, 1), (2, 2)], vec![(2, 3)]];
    let mut touched = vec![false; free.len()];
    for &(i, j) in declared.iter().flatten() {
        touched[i] = true;
        touched[j] = true;
    }
    (free, touched, declared)
}

#[test]
fn coupled_first_numbering() {
    let free = [true, false, true, true, true];
    let coupled = [false, true, true, false, true];
    let dofs = DofMap::coupled_first(&free, &coupled);
    assert_eq!(dofs.n_coupled(), 2);
    assert_eq!(dofs.free_particles(), &[2, 4, 0, 3]);
    assert_eq!(dofs.free_index(1), None);
    assert_eq!(dofs.free_index(0), Some(2));
    let mut grown = dofs.clone();
    grown.push_uncoupled(true);
    grown.push_uncoupled(false);
    assert_eq!(
        grown,
        DofMap::coupled_first(
            &[true, false, true, true, true, true, false],
            &[false, true, true, false, true, false, false]
        )
    );
}

#[test]
fn prefix_holds_every_declared_block_and_the_tail_is_diagonal() {
    let (free, touched, declared) = scene();
    let dofs = DofMap::coupled_first(&free, &touched);
    let p = JacobianPattern::<2>::build(&dofs, &declared);
    assert_eq!((p.n_coupled(), p.coupled_dim(), p.dim()), (3, 6, 10));
    // Prefix: a 3-block tridiagonal (7 blocks of 4 entries); tail: 2 diagonal blocks.
    assert_eq!(p.coupled_nnz(), 7 * 4);
    assert_eq!(p.nnz(), 7 * 4 + 2 * 4);
    for col in p.coupled_dim()..p.dim() {
        let rows = &p.row_indices()[p.col_offsets()[col]..p.col_offsets()[col + 1]];
        let b = col / 2;
        assert_eq!(rows, &[2 * b, 2 * b + 1]);
    }
    for (dof, &s) in p.diagonal_slots().iter().enumerate() {
        assert!(s >= p.col_offsets()[dof] && s < p.col_offsets()[dof + 1]);
        assert_eq!(p.row_indices()[s], dof);
    }
    assert_eq!(p.force_slots(1), &[BlockSlot::Skip], "a block with a pinned particle is skipped");
}

#[test]
fn tail_updates_match_fresh_builds() {
    let (mut free, mut touched, declared) = scene();
    let dofs = DofMap::coupled_first(&free, &touched);
    let mut p = JacobianPattern::<3>::build(&dofs, &declared);
    // Three more unconnected particles, then drop two of the tail.
    for _ in 0..3 {
        free.push(true);
        touched.push(false);
    }
    let grown = DofMap::coupled_first(&free, &touched);
    assert!(p.update_tail(&grown));
    let fresh = JacobianPattern::<3>::build(&grown, &declared);
    assert_eq!(p.sparsity(), fresh.sparsity());
    assert_eq!(p.diagonal_slots(), fresh.diagonal_slots());
    assert_eq!(p.force_slots(0), fresh.force_slots(0));
    assert!(p.same_coupled_prefix(&fresh));

    free.truncate(free.len() - 2);
    touched.truncate(touched.len() - 2);
    let shrunk = DofMap::coupled_first(&free, &touched);
    assert!(p.update_tail(&shrunk));
    let fresh = JacobianPattern::<3>::build(&shrunk, &declared);
    assert_eq!(p.sparsity(), fresh.sparsity());
    assert_eq!(p.diagonal_slots(), fresh.diagonal_slots());
}

#[test]
fn declarations_are_accepted_only_when_they_give_the_same_prefix() {
    let (free, touched, declared) = scene();
    let dofs = DofMap::coupled_first(&free, &touched);
    let mut p = JacobianPattern::<3>::build(&dofs, &declared);
    let before = p.clone();
    // The same blocks, reordered and split over forces: accepted, slots re-resolved.
    let reordered = vec![vec![(2, 3)], vec![(1, 2), (0, 1)], vec![]];
    assert!(p.refresh_declarations(&dofs, &reordered));
    let fresh = JacobianPattern::<3>::build(&dofs, &reordered);
    for f in 0..3 {
        assert_eq!(p.force_slots(f), fresh.force_slots(f));
    }
    // A missing block (0–1 dropped) or a new one (0–2) changes the prefix: refused, unchanged.
    for changed in [vec![vec![(1, 2)]], vec![vec![(0, 1), (1, 2), (0, 2)]]] {
        let mut q = before.clone();
        assert!(!q.refresh_declarations(&dofs, &changed));
        assert_eq!(q.sparsity(), before.sparsity());
        assert!(!JacobianPattern::<3>::build(&dofs, &changed).same_coupled_prefix(&before));
    }
}

#[test]
fn tail_solve_is_exact_and_reports_singular_blocks() {
    let (mut free, mut touched, declared) = scene();
    free.push(true);
    touched.push(false);
    let dofs = DofMap::coupled_first(&free, &touched);
    let p = JacobianPattern::<3>::build(&dofs, &declared);
    let mut a = vec![0.0; p.nnz()];
    // Tail block b: a non-symmetric matrix needing a row swap, [[0, 2, 1], [1, 1, 0], [3, 0, 1]]·(b+1).
    let m = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
    let x_true = [1.5, -2.0, 0.25];
    let mut rhs = vec![7.0; p.dim()];
    for b in p.n_coupled()..p.dim() / 3 {
        let s = (b + 1) as f64;
        for c in 0..3 {
            for r in 0..3 {
                a[p.col_offsets()[3 * b + c] + r] = s * m[r][c];
            }
        }
        for r in 0..3 {
            rhs[3 * b + r] = (0..3).map(|c| s * m[r][c] * x_true[c]).sum();
        }
    }
    let mut x = rhs.clone();
    p.solve_tail(&a, &mut x).unwrap();
    assert!(x[..p.coupled_dim()].iter().all(|&v| v == 7.0), "the prefix is left alone");
    for b in p.n_coupled()..p.dim() / 3 {
        for r in 0..3 {
            // Partial pivoting on a 3×3 with condition number ~10: error a few ulps.
            assert!((x[3 * b + r] - x_true[r]).abs() < 1e-14, "block {b} row {r}");
        }
    }

    let last = p.dim() / 3 - 1;
    let mut singular = a.clone();
    // Third column of the last block := first + second: rank 2.
    let s = (last + 1) as f64;
    for r in 0..3 {
        singular[p.col_offsets()[3 * last + 2] + r] = s * (m[r][0] + m[r][1]);
    }
    let err = p.solve_tail(&singular, &mut rhs.clone()).unwrap_err();
    assert_eq!(err, SmallSolveError::Singular { row: 3 * last + 2 });

    let mut nan = a;
    nan[p.col_offsets()[3 * last]] = f64::NAN;
    assert_eq!(p.solve_tail(&nan, &mut rhs).unwrap_err(), SmallSolveError::NonFinite);
}
