//! Advection throughput: 10⁷ tracers in 3D, particle-steps per second for each scheme, beside a
//! STREAM-style copy of the same bytes (the tracers' 240 MB read and 240 MB written) measured
//! in the same run. Forward Euler on a uniform field moves exactly those bytes, so its time
//! over the copy's is the fraction of memory bandwidth it reaches.
//!
//! Run: `cargo bench --bench advection` (criterion; ~2 min, ~1 GB of memory).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use rayon::prelude::*;
use stiff::advection::{AdvectionOptions, AdvectionScheme, Advector, DoubleGyre, Parallelism, Tracers, UniformFlow};

const N: usize = 10_000_000;
const D: usize = 3;

fn tracers() -> Tracers<D> {
    let flat: Vec<f64> = (0..N * D).map(|i| (i % 1000) as f64 * 1e-3).collect();
    Tracers::from_flat(0.0, flat).expect("finite positions")
}

fn bench(c: &mut Criterion) {
    let bytes = (2 * N * D * std::mem::size_of::<f64>()) as u64;
    let mut g = c.benchmark_group("advection-3d-1e7");
    g.sampling_mode(SamplingMode::Flat).sample_size(10);
    g.warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(4));

    let src: Vec<f64> = (0..N * D).map(|i| i as f64).collect();
    let mut dst = vec![0.0; N * D];
    g.throughput(Throughput::Bytes(bytes));
    g.bench_function("stream-copy/sequential", |b| b.iter(|| dst.copy_from_slice(&src)));
    g.bench_function("stream-copy/rayon", |b| {
        b.iter(|| dst.par_chunks_mut(4096 * D).zip(src.par_chunks(4096 * D)).for_each(|(d, s)| d.copy_from_slice(s)))
    });
    drop((src, dst));

    g.throughput(Throughput::Elements(N as u64));
    let uniform = UniformFlow::new([0.1, -0.2, 0.3]).expect("finite");
    let gyre = DoubleGyre::shadden2005();
    let mut tr = tracers();
    for &scheme in AdvectionScheme::ALL {
        for parallelism in [Parallelism::Rayon, Parallelism::Sequential] {
            if parallelism == Parallelism::Sequential && scheme != AdvectionScheme::ForwardEuler {
                continue;
            }
            let mut adv =
                Advector::<D>::with_options(AdvectionOptions::default().scheme(scheme).parallelism(parallelism));
            let id = BenchmarkId::new(format!("uniform/{scheme}"), format!("{parallelism:?}"));
            g.bench_function(id, |b| b.iter(|| adv.step(&uniform, &mut tr, 1e-3).expect("step")));
        }
    }
    for scheme in [AdvectionScheme::ForwardEuler, AdvectionScheme::Rk4] {
        let mut adv = Advector::<D>::new(scheme);
        let id = BenchmarkId::new(format!("double-gyre/{scheme}"), "Rayon");
        g.bench_function(id, |b| b.iter(|| adv.step(&gyre, &mut tr, 1e-3).expect("step")));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
