//! Shared pieces of the nonlinear solvers' unit tests (compiled for tests only).

use super::{Globalization, LinearSolverChoice, NewtonSettings};

/// The full-storage pattern of an n×n tridiagonal matrix in compressed sparse columns: column
/// offsets, row indices and the slot of each diagonal entry.
pub(crate) fn tridiagonal_pattern(n: usize) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let (mut col_offsets, mut row_indices, mut diagonal) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        for i in j.saturating_sub(1)..(j + 2).min(n) {
            if i == j {
                diagonal.push(row_indices.len());
            }
            row_indices.push(i);
        }
        col_offsets.push(row_indices.len());
    }
    (col_offsets, row_indices, diagonal)
}

/// Tight Newton settings for the unit tests: absolute tolerances 1e-12 on the residual and the
/// update, 40 iterations, a direct solver, no factorization reuse across iterations.
pub(crate) fn newton_settings(globalization: Globalization) -> NewtonSettings {
    NewtonSettings {
        residual_rtol: 0.0,
        residual_atol: 1e-12,
        update_test: true,
        update_rtol: 0.0,
        update_atol: 1e-12,
        max_iterations: 40,
        single_iteration: false,
        globalization,
        max_backtracks: 12,
        modified_newton: false,
        modified_newton_contraction: 0.5,
        reuse_step_ratio: 0.0,
        project_definite: false,
        definite: globalization == Globalization::Descent,
        linear_solver: LinearSolverChoice::Direct,
        dense_fraction: 2.0,
        reuse_linear_factorization: true,
        predicted_convergence: false,
        stall_limit: 0,
    }
}
