//! Every built-in parameter family's ∂f/∂p ([`Force::add_parameter_derivatives`]) and every
//! mass derivative ∂f/∂m ([`Force::add_mass_derivatives`]) against central finite differences
//! of [`Force::add_force`] after [`Force::set_parameter`] (or a changed mass), on a 2D and a 3D
//! state with stretched, compressed and moving damped springs, drag with wind, and gravity.
//!
//! Step and tolerance: the forces are affine in each of k, k_d, L (f = −[k(ℓ − L) + k_d u·d̂]d̂),
//! c, g and m, so the central difference has no truncation error and ε can be large:
//! ε = 1e-3·max(|p|, 1) (1e-3·m for masses). What remains is round-off, ~ε_mach·|f|/ε ≈ 2e-11
//! with |f| ≈ 100 N here. Every entry is held to 1e-8 of the largest entry of its column (plus
//! 1e-12 absolute): 100× that round-off against columns ≥ 0.1, far below a wrong sign or factor.

use stiff::force::{
    Drag, EvalContext, Force, Gravity, HookeanSpring, HookeanSprings, MassDependence, ParameterDerivatives,
    ParameterSlots,
};

fn springs(n: usize) -> HookeanSprings {
    let mut s = HookeanSprings::new();
    for i in 0..n - 1 {
        // Alternately stretched and compressed (rest lengths around the ~1 m spacing).
        let rest = if i % 2 == 0 { 0.8 } else { 1.3 };
        s.add(HookeanSpring {
            i,
            j: i + 1,
            stiffness: 50.0 + 10.0 * i as f64,
            rest_length: rest,
            damping: 0.7 + 0.1 * i as f64,
        });
    }
    s.add(HookeanSpring { i: 0, j: n - 1, stiffness: 20.0, rest_length: 2.0, damping: 0.3 });
    s
}

fn state<const D: usize>(n: usize) -> (Vec<[f64; D]>, Vec<[f64; D]>, Vec<f64>) {
    let x = (0..n).map(|i| std::array::from_fn(|r| i as f64 + 0.3 * ((i * 7 + r * 3) as f64).sin())).collect();
    let v = (0..n).map(|i| std::array::from_fn(|r| ((i * 5 + r * 11) as f64).cos())).collect();
    let m = (0..n).map(|i| 0.5 + 0.25 * i as f64).collect();
    (x, v, m)
}

fn force_of<const D: usize>(force: &dyn Force<D>, x: &[[f64; D]], v: &[[f64; D]], m: &[f64]) -> Vec<f64> {
    let mut f = vec![[0.0; D]; x.len()];
    force.add_force(&EvalContext { t: 0.3, x, v, masses: m }, &mut f);
    f.into_iter().flatten().collect()
}

fn assert_columns_close(what: &str, analytic: &[f64], fd: &[f64]) {
    let scale = fd.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    for (e, (a, b)) in analytic.iter().zip(fd).enumerate() {
        assert!((a - b).abs() <= 1e-8 * scale + 1e-12, "{what}: entry {e}: analytic {a:e} vs finite differences {b:e}");
    }
}

fn check_families<const D: usize>(mut force: Box<dyn Force<D>>) {
    let n = 5;
    let (x, v, m) = state::<D>(n);
    let ctx = EvalContext { t: 0.3, x: &x, v: &v, masses: &m };
    let families = force.parameters();
    assert!(!families.is_empty(), "{} declares parameters", force.name());
    for (kind, family) in families.iter().enumerate() {
        for index in 0..family.count {
            let mut slots = ParameterSlots::none(family.count);
            slots.set(index, 0, 1.0);
            let mut column = vec![0.0; D * n];
            force.add_parameter_derivatives(kind, &ctx, &mut ParameterDerivatives::columns(&slots, &mut column, n));
            let p = force.parameter(kind, index).unwrap();
            let eps = 1e-3 * p.abs().max(1.0);
            let mut at = |q: f64| {
                force.set_parameter(kind, index, q).unwrap();
                let f = force_of(force.as_ref(), &x, &v, &m);
                force.set_parameter(kind, index, p).unwrap();
                f
            };
            let (fp, fm) = (at(p + eps), at(p - eps));
            let fd: Vec<f64> = fp.iter().zip(&fm).map(|(a, b)| (a - b) / (2.0 * eps)).collect();
            assert!(fd.iter().any(|&e| e != 0.0), "{} {}[{index}]: f depends on it", force.name(), family.name);
            assert_columns_close(&format!("{} (D = {D}) {}[{index}]", force.name(), family.name), &column, &fd);
        }
        assert!(force.parameter(kind, family.count).is_none(), "out of range");
        assert!(force.set_parameter(kind, family.count, 1.0).is_err(), "out of range");
    }
    assert!(force.set_parameter(families.len(), 0, 1.0).is_err(), "no such family");

    match force.mass_dependence() {
        MassDependence::Differentiable => {
            let mut slots = ParameterSlots::none(n);
            for p in 0..n {
                slots.set(p, p, 1.0);
            }
            let mut columns = vec![0.0; D * n * n];
            force.add_mass_derivatives(&ctx, &mut ParameterDerivatives::columns(&slots, &mut columns, n));
            for p in 0..n {
                let eps = 1e-3 * m[p];
                let at = |d: f64| {
                    let mut mm = m.clone();
                    mm[p] += d;
                    force_of(force.as_ref(), &x, &v, &mm)
                };
                let (fp, fm) = (at(eps), at(-eps));
                let fd: Vec<f64> = fp.iter().zip(&fm).map(|(a, b)| (a - b) / (2.0 * eps)).collect();
                assert_columns_close(
                    &format!("{} ∂f/∂m[{p}]", force.name()),
                    &columns[D * n * p..D * n * (p + 1)],
                    &fd,
                );
            }
        }
        MassDependence::None => {
            let mut mm = m.clone();
            mm.iter_mut().for_each(|x| *x *= 3.0);
            assert_eq!(
                force_of(force.as_ref(), &x, &v, &m),
                force_of(force.as_ref(), &x, &v, &mm),
                "{}: f does not read masses",
                force.name()
            );
        }
        MassDependence::NotDifferentiable => {}
    }
}

#[test]
fn springs_drag_and_gravity_parameter_derivatives_match_finite_differences() {
    check_families::<2>(Box::new(springs(5)));
    check_families::<3>(Box::new(springs(5)));
    check_families::<2>(Box::new(Drag::new(0.4).with_wind([0.5, -0.2])));
    check_families::<3>(Box::new(Drag::new(0.4)));
    check_families::<2>(Box::new(Gravity::earth_2d()));
    check_families::<3>(Box::new(Gravity::earth()));
}

#[test]
fn invalid_parameter_values_are_refused_and_leave_the_force_unchanged() {
    let mut s: Box<dyn Force<2>> = Box::new(springs(4));
    for (kind, family) in s.parameters().iter().enumerate() {
        let before = s.parameter(kind, 0).unwrap();
        for bad in [f64::NAN, f64::INFINITY, -1.0] {
            if s.set_parameter(kind, 0, bad).is_ok() {
                // Only a family whose negative values are physical may accept −1.
                assert!(bad == -1.0, "{}: {bad} accepted", family.name);
                s.set_parameter(kind, 0, before).unwrap();
            } else {
                assert_eq!(s.parameter(kind, 0), Some(before), "{}: unchanged after refusing {bad}", family.name);
            }
        }
    }
}
