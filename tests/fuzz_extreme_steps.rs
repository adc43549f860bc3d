//! Property: on random small scenes with extreme parameters — stiffness up to 1e15 N/m, mass
//! ratios up to 1e8, steps up to 10 s, springs compressed to 1 % of their rest length, heavy
//! damping — every integrator of the registry, fixed-step and error-controlled, either takes
//! its step (a finite state, t advanced by h) or fails with a typed error and leaves the state
//! bit-identical (time, positions, velocities): the contract of `ParticleSystem::step` and
//! `AdaptiveStepper::step`.
//!
//! `cargo test` tries 64 scenes (a few seconds); `STIFF_FUZZ_CASES=N` tries N and prints the
//! counts of steps taken and errors by kind.

use std::collections::BTreeMap;
use std::sync::Mutex;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
use stiff::prelude::*;

/// A random scene: up to 8 particles on a chain plus chords, some pinned.
#[derive(Clone, Debug)]
struct Extreme {
    x: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
    /// log10 of each mass, in [−4, 4]: ratios up to 1e8.
    log_mass: Vec<f64>,
    pinned: Vec<bool>,
    /// (i, j, log10 k in [0, 15], rest length over the initial length in [1, 100], log10
    /// damping in [−3, 3] or none).
    springs: Vec<(usize, usize, f64, f64, Option<f64>)>,
    gravity: bool,
    /// log10 h in [−6, 1]: up to 10 s.
    log_h: f64,
    integrator: usize,
    dimension: usize,
}

fn extreme() -> impl Strategy<Value = Extreme> {
    (2..=8usize).prop_flat_map(|n| {
        let point = || [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64];
        (
            prop::collection::vec(point(), n),
            prop::collection::vec(point(), n),
            prop::collection::vec(-4.0..4.0f64, n),
            prop::collection::vec(prop::bool::weighted(0.2), n),
            prop::collection::vec(
                // Half the springs at the stiff end; a third at rest, the others compressed.
                (
                    0..n,
                    0..n,
                    prop_oneof![0.0..15.0f64, 12.0..15.0f64],
                    prop_oneof![Just(1.0), 1.0..100.0f64, 50.0..100.0f64],
                    prop::option::of(-3.0..3.0f64),
                ),
                1..2 * n,
            ),
            any::<bool>(),
            prop_oneof![-6.0..1.0f64, -1.0..1.0f64],
            0..IntegratorKind::ALL.len(),
            prop_oneof![Just(2usize), Just(3usize)],
        )
            .prop_map(|(x, v, log_mass, pinned, springs, gravity, log_h, integrator, dimension)| Extreme {
                x,
                v,
                log_mass,
                pinned,
                springs,
                gravity,
                log_h,
                integrator,
                dimension,
            })
    })
}

fn build<const D: usize>(s: &Extreme) -> ParticleSystem<D> {
    let mut sys = ParticleSystem::<D>::new();
    for p in 0..s.x.len() {
        let x: [f64; D] = std::array::from_fn(|r| s.x[p][r]);
        let v: [f64; D] = std::array::from_fn(|r| s.v[p][r]);
        if s.pinned[p] {
            sys.add_pinned(x).unwrap();
        } else {
            sys.add_particle(x, v, 10f64.powf(s.log_mass[p])).unwrap();
        }
    }
    let mut springs = HookeanSprings::new();
    for &(i, j, log_k, stretch, damping) in &s.springs {
        if i == j {
            continue;
        }
        let d: f64 = (0..D).map(|r| (s.x[i][r] - s.x[j][r]).powi(2)).sum::<f64>().sqrt();
        // A rest length `stretch` times the distance: the spring starts compressed to 1/stretch.
        springs.add(HookeanSpring {
            i,
            j,
            stiffness: 10f64.powf(log_k),
            rest_length: d * stretch,
            damping: damping.map_or(0.0, |c| 10f64.powf(c)),
        });
    }
    sys.add_force(Box::new(springs)).unwrap();
    if s.gravity {
        sys.add_force(Box::new(Gravity::new(std::array::from_fn(|r| if r + 1 == D { -9.81 } else { 0.0 })))).unwrap();
    }
    sys
}

/// (t, every component of y) as bits: what "bit-identical" compares.
fn snapshot<const D: usize>(sys: &ParticleSystem<D>) -> (u64, Vec<u64>) {
    (sys.time().to_bits(), sys.state().y().iter().map(|c| c.to_bits()).collect())
}

fn error_name(debug: &str) -> String {
    debug.split(|c: char| !c.is_alphanumeric()).next().unwrap_or("?").to_string()
}

/// Up to `STEPS` steps of one scheme; returns what ended the case.
fn fixed_steps<const D: usize>(s: &Extreme) -> Result<String, TestCaseError> {
    const STEPS: usize = 8;
    let mut sys = build::<D>(s);
    let kind = IntegratorKind::ALL[s.integrator];
    let mut integrator = kind.build::<D>();
    let h = 10f64.powf(s.log_h);
    for _ in 0..STEPS {
        let before = snapshot(&sys);
        let t0 = sys.time();
        match sys.step(integrator.as_mut(), h) {
            Ok(_) => {
                prop_assert_eq!(sys.time(), t0 + h);
                prop_assert!(sys.state().y().iter().all(|c| c.is_finite()), "{kind}: non-finite state accepted");
            }
            Err(e) => {
                prop_assert!(snapshot(&sys) == before, "{kind}: state changed by the failed step ({e})");
                return Ok(format!("{kind}: {}", error_name(&format!("{e:?}"))));
            }
        }
    }
    Ok(format!("{kind}: {STEPS} steps"))
}

/// Up to `STEPS` accepted error-controlled steps towards t = 10·h.
fn adaptive_steps<const D: usize>(s: &Extreme) -> Result<String, TestCaseError> {
    const STEPS: usize = 20;
    let mut sys = build::<D>(s);
    let kind = IntegratorKind::ALL[s.integrator];
    let options = AdaptiveOptions::default().max_steps(STEPS);
    let mut stepper = AdaptiveStepper::new(embedded_scheme::<D>(kind, &options), options).unwrap();
    let t_end = 10.0 * 10f64.powf(s.log_h);
    for _ in 0..STEPS {
        let before = snapshot(&sys);
        match stepper.step(&mut sys, t_end) {
            Ok(h) => {
                // The last step lands on t_end up to rounding (`reached`: 4 ulps).
                prop_assert!(h > 0.0 && sys.time() <= t_end * (1.0 + 4.0 * f64::EPSILON));
                prop_assert!(sys.state().y().iter().all(|c| c.is_finite()), "adaptive {kind}: non-finite state");
                if stiff::integrator::adaptive::reached(sys.time(), t_end) {
                    return Ok(format!("adaptive {kind}: reached t_end"));
                }
            }
            Err(e) => {
                prop_assert!(snapshot(&sys) == before, "adaptive {kind}: state changed by the failure ({e})");
                return Ok(format!("adaptive {kind}: {}", error_name(&format!("{e:?}"))));
            }
        }
    }
    Ok(format!("adaptive {kind}: {STEPS} steps"))
}

#[test]
fn extreme_scenes_step_or_fail_with_the_state_untouched() {
    let cases: u32 = std::env::var("STIFF_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(64);
    let tally = Mutex::new(BTreeMap::<String, usize>::new());
    let mut runner = TestRunner::new(Config { cases, failure_persistence: None, ..Config::default() });
    let result = runner.run(&(extreme(), any::<bool>()), |(s, adaptive)| {
        let what = match (s.dimension, adaptive) {
            (2, false) => fixed_steps::<2>(&s)?,
            (2, true) => adaptive_steps::<2>(&s)?,
            (_, false) => fixed_steps::<3>(&s)?,
            (_, true) => adaptive_steps::<3>(&s)?,
        };
        // Group by outcome, not by scheme, in the printed counts.
        let outcome = what.split(": ").nth(1).unwrap_or("?").to_string();
        let mode = if adaptive { "adaptive" } else { "fixed" };
        *tally.lock().unwrap_or_else(|e| e.into_inner()).entry(format!("{mode}: {outcome}")).or_default() += 1;
        Ok(())
    });
    let tally = tally.into_inner().unwrap_or_else(|e| e.into_inner());
    if std::env::var("STIFF_FUZZ_CASES").is_ok() {
        println!("scenes tried {}", tally.values().sum::<usize>());
        for (what, n) in &tally {
            println!("{n:>8}  {what}");
        }
    }
    if let Err(e) = result {
        panic!("{e}");
    }
}
