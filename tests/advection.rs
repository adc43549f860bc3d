//! Advection of massless particles: exact amplification on the rigid vortex, orders, field
//! Jacobians, rayon/sequential identity and error handling.

use std::f64::consts::PI;

use approx::assert_relative_eq;
use stiff::advection::{
    AdvectionError, AdvectionOptions, AdvectionScheme, Advector, DoubleGyre, FieldFn, NewtonOptions, Parallelism,
    RankineVortex, RigidVortex, Tracers, UniformFlow, VelocityField,
};

fn ring(n: usize, center: [f64; 3]) -> Tracers<3> {
    let pts: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / n as f64;
            let r = 0.5 + 0.01 * i as f64;
            [center[0] + r * a.cos(), center[1] + r * a.sin(), 0.1 * i as f64]
        })
        .collect();
    Tracers::from_points(0.0, &pts).unwrap()
}

fn radii(tr: &Tracers<3>, c: [f64; 3]) -> Vec<f64> {
    tr.positions().iter().map(|p| (p[0] - c[0]).hypot(p[1] - c[1])).collect()
}

/// |R(iθ)| of each scheme on the rotation, θ = ωh.
fn radius_factor(scheme: AdvectionScheme, theta: f64) -> f64 {
    let t2 = theta * theta;
    match scheme {
        AdvectionScheme::ForwardEuler => (1.0 + t2).sqrt(),
        AdvectionScheme::BackwardEuler => 1.0 / (1.0 + t2).sqrt(),
        AdvectionScheme::ExplicitMidpoint => (1.0 + t2 * t2 / 4.0).sqrt(),
        AdvectionScheme::Rk4 => (1.0 - t2.powi(3) / 72.0 + t2.powi(4) / 576.0).sqrt(),
    }
}

#[test]
fn rigid_vortex_radius_changes_by_the_exact_amplification_factor() {
    let c = [0.3, -0.2, 0.0];
    let (omega, h) = (2.0, 0.05);
    let vortex = RigidVortex::new(c, omega).unwrap();
    for &scheme in AdvectionScheme::ALL {
        let mut tr = ring(16, c);
        let mut adv = Advector::new(scheme);
        let factor = radius_factor(scheme, omega * h);
        for _ in 0..20 {
            let before = radii(&tr, c);
            let z_before: Vec<f64> = tr.positions().iter().map(|p| p[2]).collect();
            adv.step(&vortex, &mut tr, h).unwrap();
            for (r1, r0) in radii(&tr, c).iter().zip(&before) {
                // Per step the factor is exact in real arithmetic; rounding of a few ulps per step
                // (the radius is O(1)) stays below 1e-14 relative.
                assert_relative_eq!(r1 / r0, factor, max_relative = 1e-14);
            }
            // The axial coordinate does not move.
            assert!(tr.positions().iter().zip(&z_before).all(|(p, z)| p[2] == *z));
        }
        assert_relative_eq!(tr.time(), 20.0 * h, max_relative = 1e-14);
    }
    // The factors differ, so the test tells the schemes apart: FE grows, BE shrinks.
    assert!(radius_factor(AdvectionScheme::ForwardEuler, 0.1) > 1.0);
    assert!(radius_factor(AdvectionScheme::BackwardEuler, 0.1) < 1.0);
}

/// Error after advecting on the vortex for time T against the exact rotation.
fn rotation_error(scheme: AdvectionScheme, steps: usize) -> f64 {
    let (omega, t_end) = (1.5, 2.0);
    let vortex = RigidVortex::new([0.0; 2], omega).unwrap();
    let p0 = [[1.0, 0.0], [0.2, -0.7], [-2.0, 0.5]];
    let mut tr = Tracers::from_points(0.0, &p0).unwrap();
    Advector::new(scheme).run(&vortex, &mut tr, t_end / steps as f64, steps).unwrap();
    let (s, c) = (omega * t_end).sin_cos();
    p0.iter()
        .zip(tr.positions())
        .map(|(p, q)| {
            let exact = [c * p[0] - s * p[1], s * p[0] + c * p[1]];
            (q[0] - exact[0]).hypot(q[1] - exact[1])
        })
        .fold(0.0, f64::max)
}

#[test]
fn schemes_converge_at_their_order_on_the_rotation() {
    for &scheme in AdvectionScheme::ALL {
        let (e1, e2) = (rotation_error(scheme, 40), rotation_error(scheme, 80));
        let order = (e1 / e2).log2();
        // Halving h divides the error by 2^p up to the next term, O(h): ±0.15 at these steps
        // (θ = ωh = 0.075 and 0.0375).
        assert!((order - scheme.order() as f64).abs() < 0.15, "{scheme}: order {order} ({e1:e} → {e2:e})");
    }
}

#[test]
fn rk4_order_on_the_double_gyre() {
    // Time-dependent and nonlinear: checks that stage times are right. Reference: h/16.
    let gyre = DoubleGyre::shadden2005();
    let p0: Vec<[f64; 2]> = (0..10).map(|i| [0.1 + 0.18 * i as f64, 0.05 + 0.09 * i as f64]).collect();
    let run = |steps: usize| {
        let mut tr = Tracers::from_points(1.0, &p0).unwrap();
        Advector::new(AdvectionScheme::Rk4).run(&gyre, &mut tr, 10.0 / steps as f64, steps).unwrap();
        tr.into_flat()
    };
    let reference = run(1600);
    let err = |v: Vec<f64>| v.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let (e1, e2) = (err(run(50)), err(run(100)));
    let order = (e1 / e2).log2();
    // The reference's own error is 16⁴ times smaller than e2; ±0.3 covers the O(h⁵) term.
    assert!((order - 4.0).abs() < 0.3, "order {order} ({e1:e} → {e2:e})");
}

#[test]
fn uniform_flow_moves_every_scheme_by_h_u() {
    let u = [0.5, -1.0, 0.25];
    let flow = UniformFlow::new(u).unwrap();
    for &scheme in AdvectionScheme::ALL {
        let mut tr = ring(5, [0.0; 3]);
        let before = tr.positions().to_vec();
        let stats = Advector::new(scheme).step(&flow, &mut tr, 0.1).unwrap();
        for (q, p) in tr.positions().iter().zip(&before) {
            for c in 0..3 {
                // One rounding of p + h·u (RK4's weights sum to 6 exactly in binary).
                assert_relative_eq!(q[c], p[c] + 0.1 * u[c], epsilon = 1e-15);
            }
        }
        assert_eq!(stats.particles, 5);
        if scheme.is_implicit() {
            // Linear field: Newton's first update is exact; the next residual (≈ 1e-17) confirms
            // it without another solve.
            assert_eq!(stats.max_newton_iterations, 1);
            assert_eq!((stats.jacobian_evaluations, stats.velocity_evaluations), (5, 10));
        } else {
            assert_eq!(stats.velocity_evaluations, 5 * scheme.stages());
        }
    }
}

/// Central-difference check of a field's Jacobian at `p`: error O(δ²·|V'''|) + O(ε|V|/δ).
fn check_jacobian<F: VelocityField<2>>(field: &F, p: [f64; 2], t: f64) {
    let j = field.jacobian(&p, t).unwrap();
    let d = 1e-6;
    for c in 0..2 {
        let (mut a, mut b) = (p, p);
        a[c] += d;
        b[c] -= d;
        let (va, vb) = (field.velocity(&a, t), field.velocity(&b, t));
        for r in 0..2 {
            let fd = (va[r] - vb[r]) / (2.0 * d);
            // With |V| ≲ 1 and smooth fields, the difference is good to ~1e-9.
            assert!((fd - j[r][c]).abs() < 1e-7 * (1.0 + fd.abs()), "J[{r}][{c}] = {} vs {fd} at {p:?}", j[r][c]);
        }
    }
}

#[test]
fn built_in_jacobians_match_finite_differences() {
    let gyre = DoubleGyre::shadden2005();
    let rankine = RankineVortex::new([0.5, 0.5], 1.3, 0.4).unwrap();
    let vortex = RigidVortex::new([0.1, 0.2], -0.7).unwrap();
    for i in 0..25 {
        let p = [0.07 + 0.077 * i as f64, 0.03 + 0.038 * i as f64];
        let t = 0.37 * i as f64;
        check_jacobian(&gyre, p, t);
        check_jacobian(&vortex, p, t);
        // Away from the core boundary r = R, where the Jacobian jumps.
        let r = (p[0] - 0.5).hypot(p[1] - 0.5);
        if (r - 0.4).abs() > 1e-3 {
            check_jacobian(&rankine, p, t);
        }
    }
}

#[test]
fn double_gyre_is_divergence_free_with_invariant_walls() {
    let gyre = DoubleGyre::shadden2005();
    for i in 0..=20 {
        let s = i as f64 / 20.0;
        let t = 3.1 * s;
        let j = VelocityField::<2>::jacobian(&gyre, &[2.0 * s, 0.3 + 0.5 * s], t).unwrap();
        // Trace of ∂V/∂p: two O(π²A) terms that cancel to rounding.
        assert!((j[0][0] + j[1][1]).abs() < 1e-15, "divergence {}", j[0][0] + j[1][1]);
        // No flow through the walls: v = 0 on y ∈ {0, 1}, u = 0 on x ∈ {0, 2} (to sin(π·k) rounding).
        for y in [0.0, 1.0] {
            assert!(VelocityField::<2>::velocity(&gyre, &[2.0 * s, y], t)[1].abs() < 1e-15);
        }
        for x in [0.0, 2.0] {
            assert!(VelocityField::<2>::velocity(&gyre, &[x, s], t)[0].abs() < 1e-15);
        }
    }
}

#[test]
fn rankine_vortex_profile() {
    let v = RankineVortex::new([0.0, 0.0], 2.0 * PI, 0.5).unwrap();
    // Γ = 2π: speed r/R² inside, 1/r outside; continuous at R = 0.5 (speed 2).
    let speed = |r: f64| {
        let q: [f64; 2] = v.velocity(&[r, 0.0], 0.0);
        q[1]
    };
    assert_relative_eq!(speed(0.25), 1.0, max_relative = 1e-15);
    assert_relative_eq!(speed(0.5), 2.0, max_relative = 1e-15);
    assert_relative_eq!(speed(0.5 + 1e-12), 2.0, max_relative = 1e-11);
    assert_relative_eq!(speed(4.0), 0.25, max_relative = 1e-15);
}

/// Many particles over several chunks, in the time-dependent gyre, for every scheme.
#[test]
fn rayon_and_sequential_results_are_bitwise_identical() {
    let gyre = DoubleGyre::shadden2005();
    let n = 20_000; // several rayon chunks of 4096
    let pts: Vec<[f64; 3]> = (0..n).map(|i| [2.0 * (i as f64 + 0.5) / n as f64, (i % 97) as f64 / 97.0, 0.0]).collect();
    for &scheme in AdvectionScheme::ALL {
        let run = |parallelism| {
            let mut tr = Tracers::from_points(0.0, &pts).unwrap();
            let mut adv = Advector::with_options(AdvectionOptions::default().scheme(scheme).parallelism(parallelism));
            let stats = adv.run(&gyre, &mut tr, 0.5, 4).unwrap();
            (tr, stats)
        };
        let (seq, s_stats) = run(Parallelism::Sequential);
        let (par, p_stats) = run(Parallelism::Rayon);
        let same = seq.positions_flat().iter().zip(par.positions_flat()).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "{scheme}: rayon and sequential differ");
        assert_eq!(s_stats, p_stats);
        assert_eq!(s_stats.particles, 4 * n);
    }
}

fn field_failing_at(bad: &[usize]) -> impl VelocityField<2> + '_ {
    // Particle i starts at x = i; the field is NaN at the starting points of `bad`.
    FieldFn::new(
        move |p: &[f64; 2], _t: f64| {
            if bad.iter().any(|&b| p[0] == b as f64) {
                [f64::NAN, 0.0]
            } else {
                [0.0, 1.0]
            }
        },
    )
}

#[test]
fn non_finite_velocity_names_the_first_particle_and_leaves_tracers_unchanged() {
    let n = 10_000;
    let pts: Vec<[f64; 2]> = (0..n).map(|i| [i as f64, 0.0]).collect();
    let bad = [9000, 5000, 7];
    let field = field_failing_at(&bad);
    for parallelism in [Parallelism::Sequential, Parallelism::Rayon] {
        for &scheme in &AdvectionScheme::ALL[..3] {
            let mut tr = Tracers::from_points(0.25, &pts).unwrap();
            let mut adv = Advector::with_options(AdvectionOptions::default().scheme(scheme).parallelism(parallelism));
            let err = adv.step(&field, &mut tr, 0.1).unwrap_err();
            match &err {
                AdvectionError::NonFiniteVelocity { particle, t, position } => {
                    assert_eq!(*particle, 7, "{parallelism:?}");
                    assert_eq!(*t, 0.25);
                    assert_eq!(position, &vec![7.0, 0.0]);
                }
                e => panic!("unexpected {e}"),
            }
            assert!(err.to_string().starts_with("particle 7:"), "{err}");
            assert_eq!(tr.time(), 0.25);
            assert_eq!(tr.positions(), &pts[..]);
        }
    }
}

#[test]
fn backward_euler_without_a_jacobian_is_an_error() {
    let field = FieldFn::new(|_p: &[f64; 2], _t: f64| [1.0, 0.0]);
    let mut tr = Tracers::from_points(0.0, &[[0.0, 0.0]]).unwrap();
    let err = Advector::new(AdvectionScheme::BackwardEuler).step(&field, &mut tr, 0.1).unwrap_err();
    assert_eq!(err, AdvectionError::NoJacobian { particle: 0 });
    assert_eq!(tr.positions(), &[[0.0, 0.0]]);
    // The explicit schemes need none.
    Advector::new(AdvectionScheme::Rk4).step(&field, &mut tr, 0.1).unwrap();
}

#[test]
fn singular_newton_block_names_the_particle() {
    // V = (c·y·x, 0): I − h∂V/∂p = [[1 − hcy, −hcx], [0, 1]], singular exactly where h·c·y = 1.
    let (c, h) = (4.0, 0.5);
    let field = FieldFn::new(move |p: &[f64; 2], _t: f64| [c * p[1] * p[0], 0.0])
        .with_jacobian(move |p: &[f64; 2], _t: f64| [[c * p[1], c * p[0]], [0.0, 0.0]]);
    let pts = [[1.0, 0.1], [1.0, 0.2], [1.0, 1.0 / (h * c)], [1.0, 0.3]];
    for parallelism in [Parallelism::Sequential, Parallelism::Rayon] {
        let mut tr = Tracers::from_points(0.0, &pts).unwrap();
        let opts = AdvectionOptions::default()
            .scheme(AdvectionScheme::BackwardEuler)
            .parallelism(parallelism)
            .newton(NewtonOptions::default());
        let err = Advector::with_options(opts).step(&field, &mut tr, h).unwrap_err();
        assert_eq!(err, AdvectionError::SingularBlock { particle: 2, iteration: 1, t: h });
        assert_eq!(tr.positions(), &pts[..]);
        assert_eq!(tr.time(), 0.0);
    }
    // Without the singular particle every block is regular: the step succeeds and is the exact
    // linear solve x₁ = x₀/(1 − hcy).
    let mut tr = Tracers::from_points(0.0, &[[1.0, 0.1]]).unwrap();
    Advector::new(AdvectionScheme::BackwardEuler).step(&field, &mut tr, h).unwrap();
    assert_relative_eq!(tr.positions()[0][0], 1.0 / (1.0 - h * c * 0.1), max_relative = 1e-14);
}

#[test]
fn non_converging_newton_names_the_particle() {
    // V = −x³ with a wrong (zero) Jacobian: Newton degrades to the fixed point q = p − h q³,
    // which diverges for h·3q² > 1 — particle 1 (x = 3, h = 0.5); particle 0 (x = 0.01) converges.
    let field = FieldFn::new(|p: &[f64; 2], _t: f64| [-p[0].powi(3), 0.0])
        .with_jacobian(|_p: &[f64; 2], _t: f64| [[0.0; 2]; 2]);
    let pts = [[0.01, 0.0], [3.0, 0.0]];
    let mut tr = Tracers::from_points(0.0, &pts).unwrap();
    let opts = AdvectionOptions::default()
        .scheme(AdvectionScheme::BackwardEuler)
        .newton(NewtonOptions::default().tolerance(1e-12).max_iterations(8));
    let err = Advector::with_options(opts).step(&field, &mut tr, 0.5).unwrap_err();
    assert_eq!(err.particle(), Some(1), "{err}");
    assert!(
        matches!(
            err,
            AdvectionError::NewtonNotConverged { iterations: 8, .. } | AdvectionError::NonFiniteVelocity { .. }
        ),
        "{err}"
    );
    assert_eq!(tr.positions(), &pts[..]);
    // With the exact Jacobian −3x² Newton converges quadratically for both.
    let exact = FieldFn::new(|p: &[f64; 2], _t: f64| [-p[0].powi(3), 0.0])
        .with_jacobian(|p: &[f64; 2], _t: f64| [[-3.0 * p[0] * p[0], 0.0], [0.0, 0.0]]);
    let stats = Advector::with_options(opts).step(&exact, &mut tr, 0.5).unwrap();
    let q = tr.positions()[1][0];
    // q solves q + h q³ = 3 to the Newton tolerance (1e-12 relative, squared on the last update).
    assert!((q + 0.5 * q.powi(3) - 3.0).abs() < 1e-11);
    assert!(stats.max_newton_iterations <= 8);
}

#[test]
fn bad_input_is_an_error() {
    let vortex = RigidVortex::new([0.0; 2], 1.0).unwrap();
    let mut tr = Tracers::from_points(0.0, &[[1.0, 0.0]]).unwrap();
    let mut adv = Advector::new(AdvectionScheme::Rk4);
    assert!(matches!(adv.step(&vortex, &mut tr, f64::NAN), Err(AdvectionError::InvalidStepSize { h }) if h.is_nan()));
    assert!(matches!(adv.step(&vortex, &mut tr, f64::INFINITY), Err(AdvectionError::InvalidStepSize { .. })));
    adv.options_mut().newton.tolerance = -1.0;
    adv.options_mut().scheme = AdvectionScheme::BackwardEuler;
    assert!(matches!(adv.step(&vortex, &mut tr, 0.1), Err(AdvectionError::InvalidNewtonOptions { .. })));
    assert_eq!(tr.positions(), &[[1.0, 0.0]]);
    assert_eq!(Tracers::<3>::from_flat(0.0, vec![0.0; 4]), Err(AdvectionError::InvalidLength { len: 4, dim: 3 }));
    assert!(matches!(
        Tracers::<2>::from_flat(0.0, vec![0.0, 1.0, f64::NAN, 0.0]),
        Err(AdvectionError::NonFinitePosition { particle: 1, .. })
    ));
    assert!(matches!(Tracers::<2>::from_flat(f64::NAN, vec![]), Err(AdvectionError::NonFiniteTime { .. })));
    assert!(matches!(
        RankineVortex::new([0.0; 2], 1.0, 0.0),
        Err(AdvectionError::InvalidParameter { parameter: "core_radius", .. })
    ));
    assert!(matches!(RigidVortex::new([0.0, f64::NAN], 1.0), Err(AdvectionError::InvalidParameter { .. })));
    assert!(matches!(
        DoubleGyre::new(0.1, f64::NAN, 1.0),
        Err(AdvectionError::InvalidParameter { parameter: "epsilon", .. })
    ));
    assert!(matches!(UniformFlow::new([f64::INFINITY]), Err(AdvectionError::InvalidParameter { .. })));
    // An overflow with finite velocities is reported too.
    let fast = UniformFlow::new([1e308, 0.0]).unwrap();
    let mut tr = Tracers::from_points(0.0, &[[1e308, 0.0]]).unwrap();
    let err = Advector::new(AdvectionScheme::ForwardEuler).step(&fast, &mut tr, 10.0).unwrap_err();
    assert_eq!(err, AdvectionError::NonFiniteResult { particle: 0, t: 10.0 });
}

#[test]
fn negative_steps_run_backwards() {
    let gyre = DoubleGyre::shadden2005();
    let p0 = [[0.3, 0.4], [1.5, 0.8]];
    let mut tr = Tracers::from_points(0.0, &p0).unwrap();
    let mut adv = Advector::new(AdvectionScheme::Rk4);
    adv.run(&gyre, &mut tr, 0.05, 100).unwrap();
    adv.run(&gyre, &mut tr, -0.05, 100).unwrap();
    // Forward then backward RK4 returns to the start up to twice the global error (~1e-9 here).
    assert_relative_eq!(tr.positions_flat(), &[0.3, 0.4, 1.5, 0.8][..], epsilon = 1e-8);
    assert!(tr.time().abs() < 1e-12);
}
