//! Fitting spring stiffness k and damping k_d to a recorded motion (issue 15): the record is
//! simulated with known parameters, the fit starts far from them (k ×2, k_d ×0.5) and must
//! recover them.
//!
//! - Noise-free records: within 1 % (the target). The minimum is exact (L = 0 at the
//!   truth), so L-BFGS converges to it up to its gradient tolerance; observed errors are far
//!   below 1 %.
//! - Noisy records (Gaussian σ on every observed coordinate, seeded): the least-squares
//!   estimate scatters around the truth with the Gauss–Newton standard errors
//!   ([`standard_errors`]); each parameter must lie within 4 standard errors of the truth
//!   (a 6e-5 two-sided tail for a normal error; the seed is fixed, so the test is
//!   deterministic) and the standard errors themselves must be small (below 5 % of the value),
//!   so the bound is not vacuous.

use stiff::fit::{fit, standard_errors, FitOptions};
use stiff::gradient::*;
use stiff::prelude::*;
use stiff::state::State;

const K: f64 = 200.0;
const KD: f64 = 0.8;

fn chain(k: f64, kd: f64) -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    let mut prev = sys.add_pinned([0.0, 0.0]).unwrap();
    let mut springs = HookeanSprings::new();
    for i in 1..6 {
        let p = sys.add_particle([0.3 * i as f64, 0.1 * i as f64], [0.0, 0.0], 0.1).unwrap();
        springs.add(HookeanSpring { i: prev, j: p, stiffness: k, rest_length: 0.3, damping: kd });
        prev = p;
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::earth_2d())).unwrap();
    sys
}

fn record<const D: usize>(states: &[State<D>]) -> TrajectoryTargets<D> {
    TrajectoryTargets::new(
        states
            .iter()
            .enumerate()
            .map(|(step, s)| TargetFrame { step, positions: s.positions().to_vec(), velocities: None })
            .collect(),
    )
}

fn params<const D: usize>(sys: &ParticleSystem<D>) -> Parameters {
    let list = ["springs.stiffness", "springs.damping"].map(|p| Parameter::parse(p, sys).unwrap());
    Parameters::new(sys, &list).unwrap()
}

#[test]
fn chain_fit_recovers_stiffness_and_damping_from_frames_of_the_default_integrator() {
    // The record is made as a user makes it: the default backward Euler (its spring dampers
    // frozen within each step, `DampingJacobian::Frozen`), not the gradient's own run. The
    // default gradient run differentiates that trajectory, so the fit recovers the truth; the
    // exact-direction gradients (`with_frozen_damping(false)`) fit another model.
    let h = 1.0 / 60.0;
    let mut truth = chain(K, KD);
    let mut be = BackwardEuler::new(GradientRun::newton_options());
    let mut states = vec![truth.state().clone()];
    for _ in 0..60 {
        truth.step(&mut be, h).unwrap();
        states.push(truth.state().clone());
    }
    let targets = record(&states);
    let errors_of = |run: GradientRun| {
        let mut sys = chain(2.0 * K, 0.5 * KD);
        let p = params(&sys);
        let report = fit(&mut sys, &p, &run, &targets, &FitOptions::default()).unwrap();
        println!("frozen damping {}:\n{report}", run.frozen_damping);
        report.relative_errors(&[K, KD])
    };
    let run = GradientRun::new(GradientScheme::BackwardEuler, h, 60);
    let errors = errors_of(run);
    assert!(errors.iter().all(|&e| e < 0.01), "relative errors {errors:?}");
    let exact = errors_of(run.with_frozen_damping(false));
    println!("exact-direction fit of the frozen record: relative errors {exact:?}");
    assert!(exact[1] > 0.01, "the exact-direction model fits the frozen record too: {exact:?}");
}

#[test]
fn chain_fit_recovers_stiffness_and_damping_from_a_noise_free_record() {
    for scheme in [GradientScheme::BackwardEuler, GradientScheme::ImplicitMidpoint] {
        let mut truth = chain(K, KD);
        let run = GradientRun::new(scheme, 1.0 / 60.0, 60);
        let targets = record(&run_states(&mut truth, &run).unwrap());
        let mut sys = chain(2.0 * K, 0.5 * KD);
        let p = params(&sys);
        let report = fit(&mut sys, &p, &run, &targets, &FitOptions::default()).unwrap();
        println!("{scheme}:\n{report}");
        let errors = report.relative_errors(&[K, KD]);
        assert!(errors.iter().all(|&e| e < 0.01), "{scheme}: relative errors {errors:?}");
        assert!(report.loss < 1e-6 * report.initial_loss, "{report}");
        assert_eq!(p.values(&sys), report.values, "the fitted values are applied");
        assert!(report.evaluations >= report.iterations as usize);
    }
}

#[test]
fn cloth_fit_recovers_stiffness_and_damping_from_a_noise_free_record() {
    let build = |k: f64, kd: f64| Cloth::new(5).stiffness(k).damping(kd).build().unwrap();
    let (k, kd) = (500.0, 1.5);
    let mut truth = build(k, kd);
    let run = GradientRun::new(GradientScheme::BackwardEuler, 1.0 / 30.0, 30);
    let targets = record(&run_states(&mut truth, &run).unwrap());
    let mut sys = build(2.0 * k, 0.5 * kd);
    let p = params(&sys);
    let report = fit(&mut sys, &p, &run, &targets, &FitOptions::default()).unwrap();
    println!("{report}");
    let errors = report.relative_errors(&[k, kd]);
    assert!(errors.iter().all(|&e| e < 0.01), "relative errors {errors:?}");
}

#[test]
fn chain_fit_to_a_noisy_record_lies_within_its_standard_errors() {
    let mut truth = chain(K, KD);
    let run = GradientRun::new(GradientScheme::BackwardEuler, 1.0 / 60.0, 60);
    let sigma = 2e-3;
    let targets = record(&run_states(&mut truth, &run).unwrap()).with_noise(sigma, 7);
    let mut sys = chain(2.0 * K, 0.5 * KD);
    let p = params(&sys);
    let report = fit(&mut sys, &p, &run, &targets, &FitOptions::default()).unwrap();
    let u = standard_errors(&mut sys, &p, &run, &targets).unwrap();
    println!("{report}standard errors {:?}, noise estimate {:.3e}", u.standard_errors, u.noise);
    // The residual noise estimate recovers σ (the pinned particle's coordinates are noise only,
    // like the others): within 20 % for ~700 observations.
    assert!((u.noise / sigma - 1.0).abs() < 0.2, "noise estimate {} vs σ = {sigma}", u.noise);
    for ((&value, &se), truth) in report.values.iter().zip(&u.standard_errors).zip([K, KD]) {
        assert!(se < 0.05 * truth, "standard error {se} of {truth}");
        assert!((value - truth).abs() <= 4.0 * se, "{value} vs {truth} ± {se}");
    }
}

#[test]
fn fit_errors_are_typed() {
    let mut sys = chain(K, KD);
    let run = GradientRun::new(GradientScheme::BackwardEuler, 1.0 / 60.0, 5);
    let targets = record(&run_states(&mut sys, &run).unwrap());
    let p = params(&sys);
    let options = FitOptions::default().transforms(Some(vec![stiff::fit::Transform::Log]));
    assert!(matches!(fit(&mut sys, &p, &run, &targets, &options), Err(stiff::fit::FitError::TransformCount { .. })));
    // Already at the minimum: returns at once with the values unchanged.
    let report = fit(&mut sys, &p, &run, &targets, &FitOptions::default()).unwrap();
    assert_eq!(report.iterations, 0);
    assert_eq!(report.values, vec![K, KD]);
}
