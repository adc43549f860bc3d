//! Implicit integration of the hanging cloth (k = 10⁶ N/m, h = 1/30 s): time per step and its
//! split, Newton iterations, one Newton iteration against a bare faer factorization + solve of
//! the same matrix, and constant-Jacobian reuse against refactoring every step.
//!
//! `cargo bench --bench implicit` (release). Sizes: `STIFF_BENCH_SIZES=16,32,64` (default;
//! 81 and 128 work too, slowly; `STIFF_BENCH_WARMUP=3` shortens the 1 s of simulation done
//! before measuring; `STIFF_BENCH_GROUPS=steps` or `=reuse` runs one part). The figures beyond criterion's timings are printed to stderr.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use stiff::linsolve::CscRef;
use stiff::prelude::*;

const H: f64 = 1.0 / 30.0;
const K: f64 = 1e6;

fn sizes() -> Vec<usize> {
    std::env::var("STIFF_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![16, 32, 64])
}

/// Steps simulated before measuring: `STIFF_BENCH_WARMUP` (default 30, i.e. 1 s — past the
/// hardest steps of the fall from flat; fewer make n = 128 affordable, at harder steps).
fn warm_up_steps() -> usize {
    std::env::var("STIFF_BENCH_WARMUP").ok().and_then(|s| s.trim().parse().ok()).unwrap_or(30)
}

/// Whether the group `name` runs: all unless `STIFF_BENCH_GROUPS` lists some (comma-separated:
/// `steps` for the cloth steps and the bare faer ratio, `reuse` for the constant Jacobian), so
/// that a large size can be measured in one part without the other's slow warm-up.
fn group_enabled(name: &str) -> bool {
    std::env::var("STIFF_BENCH_GROUPS").map_or(true, |g| g.split(',').any(|x| x.trim() == name))
}

fn cloth(n: usize) -> ParticleSystem<3> {
    let mut sys = common::cloth(n, K, 0.1);
    sys.set_energy_tracking(false);
    sys
}

fn options() -> NewtonOptions {
    NewtonOptions::default().adaptive_halving(true)
}

/// Bare faer: symbolic analysis once, then numeric LLᵀ — or LDLᵀ directly when the matrix is
/// known to be indefinite — and one solve per call, Par::Seq, preallocated scratch: what one
/// Newton iteration cannot do with less.
struct BareFaer {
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
    fn new(a: CscRef<'_>) -> Self {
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

    fn factor_and_solve(&mut self) {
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

fn per(d: Duration, n: usize) -> f64 {
    d.as_secs_f64() * 1e3 / n.max(1) as f64
}

fn cloth_steps(c: &mut Criterion) {
    if !group_enabled("steps") {
        return;
    }
    let mut group = c.benchmark_group("cloth backward-euler step");
    group.sample_size(10).warm_up_time(Duration::from_millis(100)).measurement_time(Duration::from_secs(3));
    for n in sizes() {
        let mut sys = cloth(n);
        let mut be = BackwardEuler::new(options());
        // Measured after the warm-up (see `warm_up_steps`).
        for _ in 0..warm_up_steps() {
            sys.step(&mut be, H).unwrap();
        }
        let mut total = StepStats::default();
        let mut wall = Duration::ZERO;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_custom(|iters| {
                let start = Instant::now();
                for _ in 0..iters {
                    total.accumulate(&sys.step(&mut be, H).unwrap());
                }
                let e = start.elapsed();
                wall += e;
                e
            })
        });
        let steps = total.steps;
        let other = wall.saturating_sub(total.time_assembly + total.time_factorization + total.time_solve);
        eprintln!(
            "[cloth n={n}] {steps} steps: {:.2} ms/step = assembly {:.2} + factorization {:.2} + solve {:.2} + forces/line search/other {:.2}; \
             {:.2} Newton iterations/step, {:.2} factorizations/step, {} indefinite fallbacks, {} halvings",
            per(wall, steps),
            per(total.time_assembly, steps),
            per(total.time_factorization, steps),
            per(total.time_solve, steps),
            per(other, steps),
            total.newton_iterations as f64 / steps as f64,
            total.factorizations as f64 / steps as f64,
            total.indefinite_fallbacks,
            total.step_halvings,
        );

        // The same run's last Newton matrix, factored and solved by bare faer.
        let mut bare = BareFaer::new(be.newton().system_matrix().unwrap());
        let mut bare_time = Duration::ZERO;
        let mut bare_calls = 0;
        group.bench_with_input(BenchmarkId::new("bare faer factor+solve", n), &n, |b, _| {
            b.iter_custom(|iters| {
                let start = Instant::now();
                for _ in 0..iters {
                    bare.factor_and_solve();
                }
                let e = start.elapsed();
                bare_time += e;
                bare_calls += iters as usize;
                e
            })
        });
        let iteration = per(wall, total.newton_iterations);
        let bare_ms = per(bare_time, bare_calls);
        eprintln!(
            "[cloth n={n}] one Newton iteration {iteration:.2} ms vs bare faer numeric factorization + solve {bare_ms:.2} ms: ratio {:.2} \
             (factorizations per iteration {:.2})",
            iteration / bare_ms,
            total.factorizations as f64 / total.newton_iterations as f64,
        );
    }
    group.finish();
}

fn constant_jacobian(c: &mut Criterion) {
    if !group_enabled("reuse") {
        return;
    }
    let mut group = c.benchmark_group("linear cloth step");
    group.sample_size(20).warm_up_time(Duration::from_millis(200)).measurement_time(Duration::from_secs(2));
    for n in sizes() {
        let mut means = [0.0; 2];
        for (i, reuse) in [true, false].into_iter().enumerate() {
            let mut sys = common::linear_cloth(n);
            sys.set_energy_tracking(false);
            let options = common::relative_only().reuse_linear_factorization(reuse);
            let mut be = BackwardEuler::new(options);
            sys.step(&mut be, H).unwrap();
            let (mut wall, mut steps) = (Duration::ZERO, 0);
            let label = if reuse { "reuse factorization" } else { "refactor every step" };
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                b.iter_custom(|iters| {
                    let start = Instant::now();
                    for _ in 0..iters {
                        sys.step(&mut be, H).unwrap();
                    }
                    let e = start.elapsed();
                    wall += e;
                    steps += iters as usize;
                    e
                })
            });
            means[i] = per(wall, steps);
        }
        eprintln!(
            "[linear cloth n={n}] reuse {:.3} ms/step, refactor {:.3} ms/step: reuse is {:.1}x faster",
            means[0],
            means[1],
            means[1] / means[0]
        );
    }
    group.finish();
}

criterion_group!(benches, cloth_steps, constant_jacobian);
criterion_main!(benches);
