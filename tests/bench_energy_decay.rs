//! Measured energy factors per step on the undamped unit oscillator match the exact ones of
//! docs/oracles.md (ρ(iθ)² from the amplification model) to 1e-10, for every registered scheme
//! with a Runge–Kutta-type or two-step model.

use stiff::analysis::StabilityModel;
use stiff::bench::energy_decay::energy_decay;
use stiff::bench::find_case;
use stiff::integrator::IntegratorKind;

#[test]
fn energy_factors_match_exact_to_1e_10() {
    let base = find_case("oscillator").expect("registered case");
    let mut checked = 0;
    for &kind in IntegratorKind::ALL {
        let Some(model) = StabilityModel::for_kind(kind) else { continue };
        let per_step = model.energy_factor_is_exact_per_step();
        let two_step = matches!(model, StabilityModel::TwoStep { .. });
        if !(per_step || two_step) {
            continue;
        }
        for theta in [0.1, 0.5, 1.0] {
            let mut case = base.clone();
            case.default_h = theta;
            // At most 200 steps, and few enough that E stays above 1e-4·E(0): Newton's absolute
            // velocity tolerance (1e-9 m/s) must not stop an implicit solve early. At least 40
            // steps: BDF2's parasitic root (|ξ₂/ξ₁| ≤ 0.32 for θ ≤ 1) has decayed below 1e-19.
            let factor = model.oscillator_energy_factor(theta);
            let steps = if factor < 1.0 { (1e-4f64.ln() / factor.ln()).floor().clamp(40.0, 200.0) } else { 200.0 };
            case.horizon = steps * theta;
            let e = energy_decay(&case, kind).unwrap();
            assert!(e.failure.is_none(), "{kind} θ={theta}: {:?}", e.failure);
            let measured = e.measured_last_factor.unwrap();
            let exact = e.exact_factor.unwrap();
            // The brief's tolerance; rounding in E_n/E_{n−1} is ~1e-15 per step here.
            assert!((measured - exact).abs() < 1e-10, "{kind} θ={theta}: measured {measured:.15} exact {exact:.15}");
            checked += 1;
        }
    }
    // Forward Euler, explicit midpoint and RK4 at least.
    assert!(checked >= 9, "only {checked} checks ran");
}

#[test]
fn forward_euler_factor_is_one_plus_theta_squared() {
    // docs/oracles.md: E multiplies by exactly 1 + θ² per step.
    let mut case = find_case("oscillator").unwrap();
    case.default_h = 0.3;
    case.horizon = 30.0;
    let e = energy_decay(&case, IntegratorKind::ForwardEuler).unwrap();
    assert!((e.measured_last_factor.unwrap() - 1.09).abs() < 1e-12);
    assert_eq!(e.phase.as_ref().map(Vec::len), Some(101));
}
