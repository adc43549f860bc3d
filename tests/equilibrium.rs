//! The rest shape of the hanging cloth: the static equilibrium found by minimising the
//! potential energy has a residual force below 1e-8 N (max-norm over the free particles'
//! force components), and matches where a long, strongly damped dynamic run comes to rest,
//! within the distance the two residual forces allow.

use faer::{Mat, Side};
use stiff::integrator::explicit::SymplecticEuler;
use stiff::minimize::{solve_equilibrium, EquilibriumMethod, EquilibriumOptions, FlowScheme, GradientFlow};
use stiff::scene::library::{hanging_cloth, ClothOptions};
use stiff::system::ParticleSystem;

/// n = 8 keeps L-BFGS (about 7000 iterations) and the dynamic run (80 000 steps) fast; total
/// drag 10 kg/s on the 1 kg cloth damps its slow swinging modes at about 1/s.
fn cloth_options() -> ClothOptions {
    ClothOptions::default().n(8).drag(10.0).damping(0.0)
}

fn cloth() -> ParticleSystem<3> {
    hanging_cloth(&cloth_options()).build::<3>().unwrap().0
}

/// Max-norm of the force at rest on the free particles, in N.
fn residual_force(sys: &mut ParticleSystem<3>) -> f64 {
    let (t, x) = (sys.time(), sys.state().positions_flat().to_vec());
    let v = vec![0.0; x.len()];
    let mut f = vec![0.0; x.len()];
    sys.model_mut().eval_forces(t, &x, &v, &mut f);
    let kinds = sys.model().kinds().to_vec();
    f.chunks(3)
        .zip(&kinds)
        .filter(|(_, k)| k.is_free())
        .flat_map(|(c, _)| c.iter())
        .fold(0.0, |a: f64, c| a.max(c.abs()))
}

/// Smallest eigenvalue of the Hessian ∇²E = −K at the current state (dense, dim ≤ 200).
fn smallest_hessian_eigenvalue(sys: &mut ParticleSystem<3>) -> f64 {
    hessian_eigenvalues(sys)[0]
}

fn hessian_eigenvalues(sys: &mut ParticleSystem<3>) -> Vec<f64> {
    let (k, _) = sys.jacobians();
    let dim = k.nrows();
    let mut h = Mat::<f64>::zeros(dim, dim);
    for (i, j, v) in k.triplet_iter() {
        h[(i, j)] = -v;
    }
    h.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

/// Max-norm distance between the free particles of two systems.
fn distance(a: &ParticleSystem<3>, b: &ParticleSystem<3>) -> f64 {
    a.positions()
        .iter()
        .zip(b.positions())
        .flat_map(|(p, q)| (0..3).map(move |r| (p[r] - q[r]).abs()))
        .fold(0.0, f64::max)
}

/// Runs the damped cloth from its flat start with symplectic Euler until it is at rest.
fn damped_rest() -> ParticleSystem<3> {
    let mut sys = cloth();
    sys.set_energy_tracking(false);
    let mut se = SymplecticEuler::default();
    // h = 2.5e-4 s is below the stability limit 2/ω_max ≈ 6e-4 s of the n = 8 cloth; 20 s of
    // damping at ~1/s brings the residual force from 0.15 N to ~1e-10 N.
    for _ in 0..80_000 {
        sys.step(&mut se, 2.5e-4).unwrap();
    }
    sys
}

fn equilibrium(method: EquilibriumMethod) -> (ParticleSystem<3>, stiff::minimize::EquilibriumReport) {
    let mut sys = cloth();
    let report = solve_equilibrium(&mut sys, &EquilibriumOptions::default().method(method)).unwrap();
    (sys, report)
}

/// Bound on |x₁ − x₂|∞ for two approximate minimisers with residual forces r₁, r₂ (max-norms):
/// near the minimum g(x) ≈ H(x − x*), so |x − x*|₂ ≤ |g|₂/λ_min ≤ √dim·|g|∞/λ_min for each;
/// the bound on their distance is the sum, doubled for the neglected curvature of g.
fn agreement_tolerance(sys: &mut ParticleSystem<3>, r1: f64, r2: f64) -> f64 {
    let lambda = smallest_hessian_eigenvalue(sys);
    assert!(lambda > 0.0, "the equilibrium is not a strict minimum: λ_min = {lambda}");
    let dim = (3 * (8 * 8 - 2)) as f64;
    2.0 * dim.sqrt() * (r1 + r2) / lambda
}

#[test]
fn newton_and_lbfgs_find_the_same_rest_shape_with_residual_below_1e_8() {
    let (mut newton, nr) = equilibrium(EquilibriumMethod::Newton);
    let r_newton = residual_force(&mut newton);
    println!(
        "Newton: {} iterations ({} projected, {} backtracks), residual force {r_newton:.3e} N, E = {:.12}",
        nr.iterations, nr.projected_iterations, nr.line_search_backtracks, nr.energy
    );
    assert!(r_newton < 1e-8, "residual force {r_newton:.3e} N");
    assert_eq!(r_newton, nr.residual_force);
    // Newton from the flat cloth: damped steps while the cloth swings down, then quadratic
    // convergence (measured 57 iterations against L-BFGS's ~7000); 80 flags a degradation.
    assert!(nr.iterations <= 80, "{nr:?}");

    let (mut lbfgs, lr) = equilibrium(EquilibriumMethod::Lbfgs);
    let r_lbfgs = residual_force(&mut lbfgs);
    println!("L-BFGS: {} iterations, residual force {r_lbfgs:.3e} N, E = {:.12}", lr.iterations, lr.energy);
    assert!(r_lbfgs < 1e-8, "residual force {r_lbfgs:.3e} N");

    let tolerance = agreement_tolerance(&mut newton, r_newton, r_lbfgs);
    let d = distance(&newton, &lbfgs);
    println!("Newton vs L-BFGS: distance {d:.3e} m (tolerance {tolerance:.3e} m)");
    assert!(d <= tolerance, "distance {d:.3e} m > {tolerance:.3e} m");
    // Same minimum: the energies agree to their rounding plus ½·r²/λ (negligible here).
    assert!((nr.energy - lr.energy).abs() < 1e-12 * nr.energy.abs(), "{} vs {}", nr.energy, lr.energy);
}

#[test]
fn rest_shape_matches_a_long_damped_run() {
    let (mut stat, _) = equilibrium(EquilibriumMethod::Newton);
    let r_stat = residual_force(&mut stat);
    let mut dynamic = damped_rest();
    let r_dyn = residual_force(&mut dynamic);
    let kinetic = dynamic.energy().kinetic;
    let tolerance = agreement_tolerance(&mut stat, r_stat, r_dyn);
    let d = distance(&stat, &dynamic);
    println!(
        "damped run: residual {r_dyn:.3e} N, kinetic {kinetic:.3e} J; distance {d:.3e} m (tolerance {tolerance:.3e} m)"
    );
    assert!(d <= tolerance, "distance {d:.3e} m > {tolerance:.3e} m");
    // The damped run has really come to rest (else its residual says little).
    assert!(r_dyn < 1e-8 && kinetic < 1e-18, "residual {r_dyn:.3e} N, kinetic {kinetic:.3e} J");
}

#[test]
fn backward_euler_gradient_flow_descends_to_the_rest_shape() {
    let (mut stat, _) = equilibrium(EquilibriumMethod::Newton);
    let eig = hessian_eigenvalues(&mut stat);
    println!("Hessian at rest: λ_min = {:.4} N/m, λ_max = {:.4e} N/m", eig[0], eig[eig.len() - 1]);
    let mut sys = cloth();
    // τ = 10 m/N is 4·10⁵ times forward Euler's limit 2/λ_max (λ_max = 7.6e4 N/m at the rest
    // shape); near the minimum each step shrinks the slowest mode (λ_min = 0.2 N/m) by
    // 1/(1 + τλ) = 1/3. The first step, with so large a τ, is nearly a full static solve.
    let tau = 10.0;
    let mut flow = GradientFlow::new(FlowScheme::BackwardEuler);
    let mut last = f64::INFINITY;
    let mut steps = 0;
    let mut newton_iterations = 0;
    while residual_force(&mut sys) > 1e-9 {
        let step = flow.step(&mut sys, tau).unwrap();
        // The proximal step never raises E (up to its rounding).
        assert!(step.energy_after <= step.energy_before + 1e-12 * step.energy_before.abs(), "{step:?}");
        assert!(step.energy_after <= last + 1e-12 * last.abs());
        last = step.energy_after;
        steps += 1;
        newton_iterations += step.newton_iterations;
        assert!(steps <= 100, "the flow did not reach 1e-9 N in 100 steps");
    }
    let r = residual_force(&mut sys);
    let r_stat = residual_force(&mut stat);
    let tolerance = agreement_tolerance(&mut stat, r_stat, r);
    let d = distance(&stat, &sys);
    println!("backward-Euler flow (τ = {tau}): {steps} steps, {newton_iterations} Newton iterations; distance {d:.3e} m (tolerance {tolerance:.3e} m)");
    assert!(d <= tolerance, "distance {d:.3e} m > {tolerance:.3e} m");
}
