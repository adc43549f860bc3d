//! Implicit integration of the hanging cloth (k = 10⁶ N/m, h = 1/30 s): time per step and its
//! split, Newton iterations, one Newton iteration against a bare faer factorization + solve of
//! the same matrix, and constant-Jacobian reuse against refactoring every step.
//!
//! `cargo bench --bench implicit` (release). Sizes: `STIFF_BENCH_SIZES=16,32,64` (default;
//! 81 and 128 work too, slowly; `STIFF_BENCH_WARMUP=3` shortens the 1 s of simulation done
//! before measuring; `STIFF_BENCH_GROUPS=steps` or `=reuse` runs one part). The figures beyond criterion's timings are printed to stderr.

#[path = "common/bare_faer.rs"]
mod bare_faer;
#[path = "../tests/common/mod.rs"]
mod common;

use std::time::{Duration, Instant};

use bare_faer::BareFaer;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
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
