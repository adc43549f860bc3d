use crate::linsolve::CscRef;

/// The fixed sparse pattern a problem writes its system matrix into: full storage of a
/// structurally symmetric matrix in compressed sparse columns with sorted rows and every
/// diagonal entry present.
///
/// The first `coupled_dim` rows and columns (`coupled_nnz` stored entries) are factorized
/// sparse; the rest is a block-diagonal tail of `block × block` blocks, one per column group,
/// each tail column holding exactly its own block's rows (so it is inverted block by block).
/// A problem without a tail sets `coupled_dim = dim`.
#[derive(Clone, Copy, Debug)]
pub struct MatrixPattern<'a> {
    /// Changes whenever anything below changes (the layout is then copied again).
    pub layout_version: u64,
    /// Changes whenever the coupled prefix changes (its symbolic analysis is then redone).
    pub symbolic_version: u64,
    /// Number of unknowns.
    pub dim: usize,
    /// Dimension of the coupled prefix.
    pub coupled_dim: usize,
    /// Stored entries of the coupled prefix.
    pub coupled_nnz: usize,
    /// Block size of the diagonal tail.
    pub block: usize,
    /// Column offsets (`dim + 1`).
    pub col_offsets: &'a [usize],
    /// Row indices.
    pub row_indices: &'a [usize],
    /// Slot of each diagonal entry in the value array.
    pub diagonal: &'a [usize],
}

/// What a system matrix depends on besides the iterate, so that a held factorization can be
/// recognised: an identifier of everything structural, and up to two parameters that scale
/// like the step size of the time step the problem comes from (for
/// A = M − α·h·D − β·h²·K: α·h and √(β·h²)). A factorization is *held* for equal keys (and
/// equal [`NonlinearProblem::weights`]), and *near* when the structure matches and every
/// parameter ratio is within [`super::NewtonSettings::reuse_step_ratio`] of 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatrixKey {
    /// Changes whenever the matrix changes for a reason other than the iterate and the
    /// parameters (a topology or mass change).
    pub structure: u64,
    /// Step-size-like parameters.
    pub parameters: [f64; 2],
}

/// The last assembled system matrix, as the solver holds it.
#[derive(Clone, Copy, Debug)]
pub struct AssembledMatrix<'a> {
    /// The matrix.
    pub matrix: CscRef<'a>,
    /// Slot of each diagonal entry in its values.
    pub diagonal: &'a [usize],
}

/// A nonlinear system g(v) = 0 in n unknowns, as Newton's method sees it: the residual, its
/// Jacobian (the *system matrix*) written into a fixed sparse pattern, and optionally a
/// potential Φ with ∇Φ = g for the line search. Nothing here knows about particles or time.
///
/// Norms are weighted by positive per-unknown weights w (masses, for a mechanical problem):
/// ‖g‖ = √(Σ g_k²/w_k / Σw) for residuals and ‖u‖ = √(Σ w_k u_k² / Σw) for iterates and
/// updates, so that both are in the units of v. A problem may define other norms.
pub trait NonlinearProblem {
    /// Number of unknowns.
    fn len(&self) -> usize;

    /// True when there is no unknown.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Positive weights of the norms, one per unknown.
    fn weights(&self) -> &[f64];

    /// Writes g(v) into `g` and returns ‖g‖ (non-finite when g is).
    fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64;

    /// The norm of an iterate or an update u (the weighted RMS √(Σ w_k u_k² / Σw) by default).
    fn step_norm(&self, u: &[f64]) -> f64 {
        let w = self.weights();
        let total: f64 = w.iter().sum();
        let s: f64 = u.iter().zip(w).map(|(uk, wk)| wk * uk * uk).sum();
        (s / total).sqrt()
    }

    /// g is affine in v with a matrix that depends only on the [`MatrixKey`]: one Newton step
    /// solves the problem, and a factorization can be kept.
    fn is_linear(&self) -> bool;

    /// The system matrix is symmetric (Cholesky or LDLᵀ apply).
    fn is_symmetric(&self) -> bool;

    /// The problem has a potential Φ with ∇Φ = g ([`NonlinearProblem::potential`]).
    fn has_potential(&self) -> bool {
        false
    }

    /// Φ(v); called only when [`NonlinearProblem::has_potential`].
    fn potential(&mut self, v: &[f64]) -> f64 {
        let _ = v;
        f64::NAN
    }

    /// The pattern of the system matrix.
    fn pattern(&mut self) -> MatrixPattern<'_>;

    /// The key of the system matrix (see [`MatrixKey`]).
    fn matrix_key(&self) -> MatrixKey;

    /// Writes the system matrix at `v` into `values` (laid out as [`NonlinearProblem::pattern`]).
    /// With `project`, a positive definite approximation where the problem has one (e.g.
    /// springs clamping their compressed cross term).
    fn write_matrix(&mut self, v: &[f64], project: bool, values: &mut [f64]);

    /// Writes a positive definite matrix for [`super::QuasiNewton`]'s initial Hessian into
    /// `values` (laid out as [`NonlinearProblem::pattern`]): one that stays valid while
    /// [`NonlinearProblem::matrix_key`] is unchanged, so that its factorization is kept across
    /// solves — for springs, Liu et al. 2013's M + h²·Σ k·(A_i A_iᵀ ⊗ I). The default writes the
    /// definite (projected) system matrix at `v`, the start of the solve that factors it.
    fn write_constant_matrix(&mut self, v: &[f64], values: &mut [f64]) {
        self.write_matrix(v, true, values);
    }

    /// Newton moved its iterate from `previous` to `current` (after the globalization
    /// accepted it, before the next matrix is written). A problem whose system matrix is a
    /// model linearized along the path — e.g. springs whose geometric stiffness takes the
    /// tension linearized from the previous iterate, the mixed (primal–dual) Newton of nearly
    /// inextensible springs — updates it here; `previous == current` (Newton passes it once
    /// the residual is within 1 % of its first value) asks for the exact matrix at `current`.
    /// The default does nothing.
    fn iterate_moved(&mut self, previous: &[f64], current: &[f64]) {
        let _ = (previous, current);
    }

    /// The level below which ‖g‖ at `v` cannot be resolved in floating point (a tolerance
    /// below it passes), estimated with the last assembled matrix; 0 by default.
    fn roundoff_floor(&mut self, v: &[f64], g: &[f64], matrix: AssembledMatrix<'_>) -> f64 {
        let _ = (v, g, matrix);
        0.0
    }
}
