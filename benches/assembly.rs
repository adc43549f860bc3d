//! Issue-2 benchmark: on the hanging cloth (damped, so D is assembled too) at n = 32, 64, 128,
//! force evaluation, Jacobian assembly (K and D values into the fixed pattern) and one sparse
//! matrix-vector product with the same matrix, in one run.
//!
//! Also the Newton system matrix A = M − h·D − h²·K assembled in one pass (what the implicit
//! schemes use). `cargo bench --bench assembly` — after criterion's report it prints the table
//! of medians and the ratios to SpMV (target ≤ 3).

use std::path::Path;

use criterion::{black_box, BenchmarkId, Criterion};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Accum, MatMut, MatRef, Par};
use stiff::scene::library::{hanging_cloth, ClothOptions};
use stiff::system::ParticleSystem;

const SIZES: [usize; 3] = [32, 64, 128];

fn cloth(n: usize) -> ParticleSystem<3> {
    let opts = ClothOptions::default().n(n).stiffness(1e4).damping(1.0);
    hanging_cloth(&opts).build::<3>().expect("standard scene builds").0
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("cloth");
    group.sample_size(30);
    for n in SIZES {
        let mut sys = cloth(n);
        let t = sys.time();
        let x = sys.state().positions_flat().to_vec();
        let v: Vec<f64> = (0..x.len()).map(|i| 1e-3 * (i % 7) as f64).collect();
        let model = sys.model_mut();
        let mut f = vec![0.0; x.len()];
        group.bench_with_input(BenchmarkId::new("force", n), &n, |b, _| {
            b.iter(|| model.eval_forces(t, black_box(&x), black_box(&v), &mut f))
        });
        let nnz = model.pattern().nnz();
        let (mut k, mut d) = (vec![0.0; nnz], vec![0.0; nnz]);
        group.bench_with_input(BenchmarkId::new("assembly", n), &n, |b, _| {
            b.iter(|| model.assemble_jacobians(t, black_box(&x), black_box(&v), &mut k, Some(&mut d), false))
        });
        let mut a = vec![0.0; nnz];
        let h = 1.0 / 30.0;
        group.bench_with_input(BenchmarkId::new("system", n), &n, |b, _| {
            b.iter(|| model.assemble_system_matrix(t, (black_box(&x), black_box(&v)), &mut a, (-h * h, -h), false))
        });
        let pattern = model.pattern();
        let dim = pattern.dim();
        let sym = SymbolicSparseColMatRef::new_checked(dim, dim, pattern.col_offsets(), None, pattern.row_indices());
        let a = SparseColMatRef::new(sym, &k);
        let xin: Vec<f64> = (0..dim).map(|i| (i as f64).sin()).collect();
        let mut y = vec![0.0; dim];
        group.bench_with_input(BenchmarkId::new("spmv", n), &n, |b, _| {
            b.iter(|| {
                faer::sparse::linalg::matmul::sparse_dense_matmul(
                    MatMut::from_column_major_slice_mut(&mut y, dim, 1),
                    Accum::Replace,
                    a,
                    MatRef::from_column_major_slice(black_box(&xin), dim, 1),
                    1.0,
                    Par::Seq,
                )
            })
        });
    }
    group.finish();
}

/// Median in ns of one criterion benchmark, read from its estimates file.
fn median_ns(id: &str) -> Option<f64> {
    let path = Path::new("target/criterion").join(id).join("new/estimates.json");
    let text = std::fs::read_to_string(path).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    json["median"]["point_estimate"].as_f64()
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c);
    c.final_summary();
    println!(
        "\n| n | DOFs | nnz | force (µs) | K+D (µs) | A = M − hD − h²K (µs) | SpMV (µs) | K+D / SpMV | A / SpMV |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for n in SIZES {
        let get = |what: &str| median_ns(&format!("cloth/{what}/{n}"));
        if let (Some(fe), Some(asm), Some(mv)) = (get("force"), get("assembly"), get("spmv")) {
            let nnz = cloth(n).model_mut().pattern().nnz();
            let dofs = 3 * (n * n - 2);
            println!(
                "| {n} | {dofs} | {nnz} | {:.1} | {:.1} | {:.1} | {:.2} |",
                fe / 1e3,
                asm / 1e3,
                mv / 1e3,
                asm / mv
            );
        }
    }
}
