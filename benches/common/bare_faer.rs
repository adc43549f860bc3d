//! Bare faer beside `stiff`'s step, shared by `benches/implicit.rs` and
//! `examples/budgeted_cloth.rs` (included with `#[path]`): the denominator of their
//! "step ÷ bare factorization" ratios.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use stiff::linsolve::CscRef;

/// Bare faer: symbolic analysis once, then numeric LLᵀ — or LDLᵀ directly when the matrix is
/// known to be indefinite — and one solve per call, Par::Seq, preallocated scratch: what one
/// Newton iteration cannot do with less.
pub struct BareFaer {
    dim: usize,
    col_offsets: Vec<usize>,
    row_indices: Vec<usize>,
    values: Vec<f64>,
    symbolic: faer::sparse::linalg::cholesky::SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    mem: MemBuffer,
    rhs: Vec<f64>,
    definite: bool,
}

impl BareFaer {
    /// Copies `a` and analyses it symbolically (the Newton solver's symbolic parameters).
    pub fn new(a: CscRef<'_>) -> Self {
        let (col_offsets, row_indices, values) =
            (a.col_offsets().to_vec(), a.row_indices().to_vec(), a.values().to_vec());
        let pattern = SymbolicSparseColMatRef::new_checked(a.dim(), a.dim(), &col_offsets, None, &row_indices);
        let symbolic = factorize_symbolic_cholesky(
            pattern,
            Side::Lower,
            SymmetricOrdering::Amd,
            // The same symbolic choice as the Newton solver, so the ratio compares like with like.
            stiff::linsolve::cholesky_symbolic_params(),
        )
        .unwrap();
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let l_values = vec![0.0; symbolic.len_val()];
        let mut bare = Self {
            dim: a.dim(),
            col_offsets,
            row_indices,
            values,
            symbolic,
            l_values,
            mem: MemBuffer::new(req),
            rhs: vec![1.0; a.dim()],
            definite: true,
        };
        bare.definite = bare.try_llt();
        bare
    }

    fn try_llt(&mut self) -> bool {
        let pattern =
            SymbolicSparseColMatRef::new_checked(self.dim, self.dim, &self.col_offsets, None, &self.row_indices);
        self.symbolic
            .factorize_numeric_llt::<f64>(
                &mut self.l_values,
                SparseColMatRef::new(pattern, &self.values),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.mem),
                Default::default(),
            )
            .is_ok()
    }

    /// One numeric factorization (LLᵀ, or LDLᵀ when `a` was found indefinite) and one solve.
    pub fn factor_and_solve(&mut self) {
        let pattern =
            SymbolicSparseColMatRef::new_checked(self.dim, self.dim, &self.col_offsets, None, &self.row_indices);
        let a = SparseColMatRef::new(pattern, &self.values);
        self.rhs.fill(1.0);
        let rhs = MatMut::from_column_major_slice_mut(&mut self.rhs, self.dim, 1);
        if self.definite {
            let llt = self
                .symbolic
                .factorize_numeric_llt::<f64>(
                    &mut self.l_values,
                    a,
                    Side::Lower,
                    LltRegularization::default(),
                    Par::Seq,
                    MemStack::new(&mut self.mem),
                    Default::default(),
                )
                .unwrap();
            llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.mem));
        } else {
            let ldlt = self
                .symbolic
                .factorize_numeric_ldlt::<f64>(
                    &mut self.l_values,
                    a,
                    Side::Lower,
                    LdltRegularization::default(),
                    Par::Seq,
                    MemStack::new(&mut self.mem),
                    Default::default(),
                )
                .unwrap();
            ldlt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.mem));
        }
    }
}
