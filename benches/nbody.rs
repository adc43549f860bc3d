//! All-pairs gravitation: one force evaluation (every pair once, both reactions) for a random
//! 3D cluster of N = 1000, 2000, 4000 bodies, sequential against rayon (bitwise identical
//! results); and one numeric factorization of the Newton matrix A = M − h²K of N = 100, 200,
//! 400 bodies (dim = 3N, every entry nonzero) by the direct solver's automatic dense backend
//! against its sparse supernodal Cholesky. `cargo bench --bench nbody` — after criterion's report it prints the tables
//! of medians, pair interactions per second and the speed-ups.

use std::path::Path;

use criterion::{black_box, BenchmarkId, Criterion};
use stiff::force::{Gravitation, Parallelism};
use stiff::linsolve::SparseDirectSolver;
use stiff::nbody::ClusterOptions;
use stiff::system::ParticleSystem;

const SIZES: [usize; 3] = [1000, 2000, 4000];
const MODES: [(&str, Parallelism); 2] = [("sequential", Parallelism::Sequential), ("rayon", Parallelism::Rayon)];
const FACTOR_SIZES: [usize; 3] = [100, 200, 400];
/// `SparseDirectSolver::set_dense_fraction` of each factorization: the default, and one that
/// keeps the full pattern sparse.
const FACTORIZATIONS: [(&str, f64); 2] = [("dense", stiff::linsolve::DEFAULT_DENSE_FRACTION), ("sparse", 2.0)];

fn cluster(n: usize, parallelism: Parallelism) -> ParticleSystem<3> {
    let bodies = ClusterOptions::default().n(n).bodies::<3>().expect("valid cluster");
    let force = Gravitation::new(1.0, 0.01).with_parallelism(parallelism);
    bodies.system(vec![Box::new(force)]).expect("valid system")
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("nbody");
    group.sample_size(10);
    for n in SIZES {
        for (name, parallelism) in MODES {
            let mut sys = cluster(n, parallelism);
            let x = sys.state().positions_flat().to_vec();
            let v = sys.state().velocities_flat().to_vec();
            let mut f = vec![0.0; x.len()];
            let model = sys.model_mut();
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| model.eval_forces(0.0, black_box(&x), black_box(&v), &mut f))
            });
        }
    }
    group.finish();

    let mut group = c.benchmark_group("nbody-factor");
    group.sample_size(10);
    for n in FACTOR_SIZES {
        let mut sys = cluster(n, Parallelism::Sequential);
        let (x, v) = (sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
        let model = sys.model_mut();
        let (dim, cp, ri) = {
            let p = model.pattern();
            (p.dim(), p.col_offsets().to_vec(), p.row_indices().to_vec())
        };
        let mut a = vec![0.0; ri.len()];
        // Small enough that A stays positive definite (close pairs are stiff: G·m²/ε³), so both
        // backends time a Cholesky factorization.
        let h = 1e-3;
        model.assemble_system_matrix(0.0, (&x, &v), &mut a, (-h * h, 0.0), false);
        for (name, dense_fraction) in FACTORIZATIONS {
            let mut solver = SparseDirectSolver::new();
            solver.set_dense_fraction(dense_fraction);
            solver.set_pattern(1, dim, &cp, &ri).expect("valid pattern");
            let f = solver.factorize(&a, true).expect("finite matrix");
            assert!(!f.indefinite_fallback, "{name}, N = {n}: A is not positive definite ({f:?})");
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| solver.factorize(black_box(&a), true).expect("finite matrix"))
            });
        }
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

#[cfg(feature = "rayon")]
fn threads() -> usize {
    rayon::current_num_threads()
}

#[cfg(not(feature = "rayon"))]
fn threads() -> usize {
    1
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c);
    c.final_summary();
    println!("\nrayon threads: {}", threads());
    println!("| N | pairs | sequential (ms) | rayon (ms) | speed-up | sequential (Mpairs/s) | rayon (Mpairs/s) |");
    println!("|---|---|---|---|---|---|---|");
    for n in SIZES {
        let pairs = (n * (n - 1) / 2) as f64;
        if let (Some(s), Some(r)) =
            (median_ns(&format!("nbody/sequential/{n}")), median_ns(&format!("nbody/rayon/{n}")))
        {
            println!(
                "| {n} | {pairs:.0} | {:.2} | {:.2} | {:.2} | {:.0} | {:.0} |",
                s / 1e6,
                r / 1e6,
                s / r,
                pairs / s * 1e3,
                pairs / r * 1e3
            );
        }
    }
    println!("\nOne factorization of A = M − h²K (dim = 3N, pattern 100% full):");
    println!("| N | dim | dense (ms) | sparse supernodal (ms) | sparse / dense |");
    println!("|---|---|---|---|---|");
    for n in FACTOR_SIZES {
        let get = |what: &str| median_ns(&format!("nbody-factor/{what}/{n}"));
        if let (Some(d), Some(s)) = (get("dense"), get("sparse")) {
            println!("| {n} | {} | {:.3} | {:.3} | {:.2} |", 3 * n, d / 1e6, s / 1e6, s / d);
        }
    }
}
