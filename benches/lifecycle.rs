//! Issue-5 benchmarks for the particle lifecycle and surface sampling.
//!
//! `topology/*` on the hanging cloth (n = 32, 64): the refresh of the Jacobian pattern after
//! emitting and then removing 10 unconnected particles (`emit_remove_10`: two cheap updates that
//! keep the coupled prefix), against what a change of the coupled structure costs (`full_build`:
//! pin and free a cloth particle, two full builds) and the symbolic Cholesky of the coupled
//! prefix that the cheap path lets an implicit integrator keep (`symbolic`).
//!
//! `sampling/iterate/n` — one Witkin–Heckbert iteration on a converged sphere sampling of n
//! particles (σ̂ = 0.1, 0.05, 0.025): time per particle stays flat because neighbours come from
//! a hashed grid, not all pairs.
//!
//! `cargo bench --bench lifecycle`

use criterion::{BenchmarkId, Criterion};
use faer::sparse::linalg::solvers::SymbolicLlt;
use faer::sparse::SymbolicSparseColMatRef;
use faer::Side;
use stiff::sampling::{SamplerOptions, Sphere, SurfaceSampler};
use stiff::scene::library::{hanging_cloth, ClothOptions};
use stiff::state::ParticleKind;
use stiff::system::ParticleSystem;

fn cloth(n: usize) -> ParticleSystem<3> {
    let opts = ClothOptions::default().n(n).stiffness(1e4).damping(1.0);
    hanging_cloth(&opts).build::<3>().expect("standard scene builds").0
}

fn topology(c: &mut Criterion) {
    let mut group = c.benchmark_group("topology");
    group.sample_size(20);
    for n in [32, 64] {
        let mut sys = cloth(n);
        sys.model_mut().pattern();
        let drops: Vec<([f64; 3], [f64; 3], f64)> =
            (0..10).map(|k| ([0.1 * k as f64, -1.0, 0.5], [0.0, 0.0, 1.0], 1e-3)).collect();
        group.bench_with_input(BenchmarkId::new("emit_remove_10", n), &n, |b, _| {
            b.iter(|| {
                let added = sys.add_particles(drops.iter().copied()).unwrap();
                sys.model_mut().pattern();
                let doomed: Vec<usize> = added.collect();
                sys.remove_particles(&doomed).unwrap();
                sys.model_mut().pattern().nnz()
            })
        });
        let builds = sys.model().pattern_builds();
        assert_eq!(builds, 1, "emission never rebuilds the coupled prefix");
        let p = n + 1;
        group.bench_with_input(BenchmarkId::new("full_build", n), &n, |b, _| {
            b.iter(|| {
                sys.set_kind(p, ParticleKind::Pinned).unwrap();
                sys.model_mut().pattern();
                sys.set_kind(p, ParticleKind::Free).unwrap();
                sys.model_mut().pattern().nnz()
            })
        });
        let pattern = sys.model_mut().pattern().clone();
        let nc = pattern.coupled_dim();
        group.bench_with_input(BenchmarkId::new("symbolic", n), &n, |b, _| {
            b.iter(|| {
                let sym = SymbolicSparseColMatRef::new_checked(
                    nc,
                    nc,
                    &pattern.col_offsets()[..=nc],
                    None,
                    &pattern.row_indices()[..pattern.coupled_nnz()],
                );
                SymbolicLlt::try_new(sym, Side::Lower).unwrap()
            })
        });
    }
    group.finish();
}

fn sampling(c: &mut Criterion) {
    let mut group = c.benchmark_group("sampling");
    group.sample_size(10);
    for sigma in [0.1, 0.05, 0.025] {
        let sphere = Sphere { center: [0.0; 3], radius: 1.0 };
        let mut s = SurfaceSampler::new(sphere, SamplerOptions::new(sigma), &[[0.0, 0.0, 1.0]]).unwrap();
        s.run(2000).unwrap();
        let n = s.len();
        group.throughput(criterion::Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("iterate", n), &n, |b, _| b.iter(|| s.iterate().unwrap().particles));
    }
    group.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    topology(&mut c);
    sampling(&mut c);
    c.final_summary();
}
