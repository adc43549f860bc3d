//! Cost of a gradient by the discrete adjoint against the forward run it differentiates
//! (issue 15): a 100-step backward-Euler loss (h = 0.01 s, 1 s of motion) on a damped chain of 501 particles
//! (`Chain::new(501)`, k = 1e3 N/m, k_d = 1 N·s/m, falling from horizontal; a cloth's fall
//! folds it and, without step halving, Newton stalls on those steps), with 1, 10 and 1000
//! parameters (the shared stiffness; the stiffness of the first 10 springs; stiffness and
//! damping of the first 500 springs).
//!
//! `cargo bench --bench gradient` (release). Besides criterion's timings it prints, from one
//! run, the ratio (adjoint gradient time) ÷ (forward run time) for each parameter count — both
//! include the same forward simulation, so the ratio is 1 + backward/forward — and the counts
//! of the backward pass (assemblies, factorizations, solves), which do not depend on the
//! number of parameters.

use std::time::Instant;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use stiff::gradient::*;
use stiff::prelude::*;

const STEPS: usize = 100;

fn setup() -> (ParticleSystem<2>, GradientRun, TrajectoryTargets<2>) {
    let mut sys = Chain::new(501).stiffness(1e3).damping(1.0).build::<2>().expect("chain");
    let run = GradientRun::new(GradientScheme::BackwardEuler, 0.01, STEPS);
    let frames = run_states(&mut sys, &run)
        .expect("forward run")
        .iter()
        .enumerate()
        .map(|(step, s)| TargetFrame { step, positions: s.positions().to_vec(), velocities: None })
        .collect();
    let targets = TrajectoryTargets::new(frames).with_noise(1e-3, 1);
    (sys, run, targets)
}

fn parameter_sets(sys: &ParticleSystem<2>) -> Vec<(usize, Parameters)> {
    let path = |p: &str| Parameter::parse(p, sys).expect("path");
    let first = |p: &str, n: usize| path(p).only((0..n).collect());
    [
        vec![path("springs.stiffness")],
        vec![first("springs.stiffness[]", 10)],
        vec![first("springs.stiffness[]", 500), first("springs.damping[]", 500)],
    ]
    .into_iter()
    .map(|list| {
        let params = Parameters::new(sys, &list).expect("parameters");
        (params.len(), params)
    })
    .collect()
}

fn ratios() {
    let (mut sys, run, targets) = setup();
    for (count, params) in parameter_sets(&sys) {
        let reps = 3;
        let t = Instant::now();
        for _ in 0..reps {
            run_loss(&mut sys, &run, &targets).expect("forward");
        }
        let forward = t.elapsed().as_secs_f64() / reps as f64;
        let t = Instant::now();
        let mut last = None;
        for _ in 0..reps {
            last = Some(adjoint_gradient(&mut sys, &params, &run, &targets).expect("adjoint"));
        }
        let adjoint = t.elapsed().as_secs_f64() / reps as f64;
        let g = last.expect("one repetition");
        eprintln!(
            "gradient {count:>4} parameters: forward {:.1} ms, adjoint gradient {:.1} ms, ratio {:.2}; \
             backward {:?}; forward Newton iterations {}",
            1e3 * forward,
            1e3 * adjoint,
            adjoint / forward,
            g.stats.backward,
            g.stats.newton_iterations
        );
    }
}

fn bench(c: &mut Criterion) {
    ratios();
    let (mut sys, run, targets) = setup();
    let mut group = c.benchmark_group("gradient");
    group.sample_size(10);
    group.bench_function("forward", |b| b.iter(|| run_loss(&mut sys, &run, &targets).expect("forward")));
    for (count, params) in parameter_sets(&sys) {
        group.bench_with_input(BenchmarkId::new("adjoint", count), &params, |b, params| {
            b.iter(|| adjoint_gradient(&mut sys, params, &run, &targets).expect("adjoint"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
