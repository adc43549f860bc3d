//! Smooth contact (`stiff::force::Contact`): Jacobians against finite differences near, at and
//! inside the contact distance; the projected K is definite; a cloth dropped on the ground at
//! h = 1/30 with backward Euler comes to rest above it within the documented penetration bound
//! (`ContactPenalty::rest_distance`) with a ledger that never gains energy; an energy-conserving
//! run keeps the balance K + U (contact potential included); the scene-file entry and the
//! drape builder.

use stiff::force::{Contact, ContactFriction, ContactPenalty, DampingJacobian, Obstacle};
use stiff::prelude::*;
use stiff::scene::library::{cloth_drape, hanging_cloth, ClothOptions, DrapeOptions};

const K_CONTACT: f64 = 2.0e3;
const DELTA: f64 = 0.01;

fn contact<const D: usize>(sphere_center: [f64; D], radius: f64) -> Contact<D> {
    Contact::new(ContactPenalty::new(K_CONTACT, DELTA))
        .with(Obstacle::ground(0.0))
        .with(Obstacle::sphere(sphere_center, radius))
}

/// Unit vector from two numbers (a direction in the plane or in space).
fn direction<const D: usize>(a: f64, b: f64) -> [f64; D] {
    let v: [f64; D] = std::array::from_fn(|r| match r {
        0 => a.cos() * b.sin(),
        1 => a.sin() * b.sin(),
        _ => b.cos(),
    });
    let l = v.iter().map(|c| c * c).sum::<f64>().sqrt();
    v.map(|c| c / l)
}

/// Particles at signed distances `gaps` from the sphere (in directions away from the ground),
/// and as many at the same heights above the ground far from the sphere; one pinned particle
/// in contact (its blocks must be skipped).
fn system_at<const D: usize>(gaps: &[f64]) -> (ParticleSystem<D>, [f64; D], f64) {
    system_with::<D>(gaps, None)
}

/// As [`system_at`], with friction (exact Jacobian) and velocities of 0.3 m/s in varied
/// directions (slip both above and below the slip speed).
fn system_with<const D: usize>(gaps: &[f64], friction: Option<ContactFriction>) -> (ParticleSystem<D>, [f64; D], f64) {
    let mut center = [0.0; D];
    center[D - 1] = 1.0;
    let radius = 0.3;
    let mut sys = ParticleSystem::<D>::new();
    for (k, &g) in gaps.iter().enumerate() {
        let mut dir = direction::<D>(0.7 + 1.3 * k as f64, 0.4 + 0.1 * k as f64);
        dir[D - 1] = dir[D - 1].abs();
        let x: [f64; D] = std::array::from_fn(|r| center[r] + (radius + g) * dir[r]);
        let speed = if friction.is_some() { 0.3 * (k % 3) as f64 / 2.0 + 1e-3 } else { 0.0 };
        let v = direction::<D>(2.1 * k as f64, 1.0 + 0.3 * k as f64).map(|c| speed * c);
        sys.add_particle(x, v, 0.01).unwrap();
        let mut far = [5.0 + k as f64; D];
        far[D - 1] = g;
        sys.add_particle(far, v.map(|c| -0.5 * c), 0.01).unwrap();
    }
    let mut pinned = [-3.0; D];
    pinned[D - 1] = 0.5 * DELTA;
    sys.add_pinned(pinned).unwrap();
    let mut force = contact::<D>(center, radius);
    if let Some(fr) = friction {
        force = force.with_friction(fr).with_friction_jacobian(DampingJacobian::Full);
    }
    sys.add_force(Box::new(force)).unwrap();
    (sys, center, radius)
}

/// Dense K over the free DOFs from the system's assembly.
fn assembled_k<const D: usize>(sys: &mut ParticleSystem<D>, project: bool) -> Vec<Vec<f64>> {
    let (t, x, v) = (sys.time(), sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
    let model = sys.model_mut();
    let mut k = vec![0.0; model.pattern().nnz()];
    model.assemble_jacobians(t, &x, &v, &mut k, None, project);
    let csc = model.pattern().to_csc(&k);
    let n = csc.nrows();
    let mut dense = vec![vec![0.0; n]; n];
    for (i, j, v) in csc.triplet_iter() {
        dense[i][j] += v;
    }
    dense
}

/// Central differences of the forces on the free particles (all particles but the last,
/// pinned one, so free DOF order is flat order).
fn fd_k<const D: usize>(sys: &mut ParticleSystem<D>, h: f64) -> Vec<Vec<f64>> {
    fd_jacobian(sys, h, false)
}

/// Central differences in x (K) or in v (D).
fn fd_jacobian<const D: usize>(sys: &mut ParticleSystem<D>, h: f64, wrt_v: bool) -> Vec<Vec<f64>> {
    let t = sys.time();
    let mut x = sys.state().positions_flat().to_vec();
    let mut v = sys.state().velocities_flat().to_vec();
    let n_free = D * (sys.len() - 1);
    let model = sys.model_mut();
    let mut k = vec![vec![0.0; n_free]; n_free];
    let (mut fp, mut fm) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    for c in 0..n_free {
        let y = if wrt_v { &mut v } else { &mut x };
        let y0 = y[c];
        y[c] = y0 + h;
        model.eval_forces(t, &x, &v, &mut fp);
        let y = if wrt_v { &mut v } else { &mut x };
        y[c] = y0 - h;
        model.eval_forces(t, &x, &v, &mut fm);
        let y = if wrt_v { &mut v } else { &mut x };
        y[c] = y0;
        for (r, row) in k.iter_mut().enumerate() {
            row[c] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    k
}

/// Step 1e-8 m = 1e-6·δ. Where ψ‴ is smooth the central difference errs by (h²/6)·ψ‴ ≈
/// 1e-12·k; straddling a join of ψ (φ = δ, where ψ‴ jumps from 0 to k/δ, and φ = 0) it errs by
/// up to k·h/(4δ) = 2.5e-7·k, and round-off adds ε·|f|/h ≲ 1e-8·k. Held to 1e-5·k: 40× above
/// the worst of these, far below any wrong term (ψ″ = k·p/δ is ≥ 0.01·k a hundredth of the layer
/// in, and a dropped curvature term ψ′/r is ≥ 1e-3·k there).
const FD_STEP: f64 = 1e-8;
const FD_TOL: f64 = 1e-5 * K_CONTACT;

fn check<const D: usize>() {
    // Outside, just outside, at, just inside the contact distance δ; in the layer; at the
    // surface; below it.
    let gaps = [2.0 * DELTA, DELTA + 1e-6, DELTA, DELTA - 1e-6, 0.6 * DELTA, 0.1 * DELTA, 0.0, -0.5 * DELTA];
    let (mut sys, ..) = system_at::<D>(&gaps);
    let k = assembled_k(&mut sys, false);
    let fd = fd_k(&mut sys, FD_STEP);
    let mut largest: f64 = 0.0;
    for (r, (a, b)) in k.iter().zip(&fd).enumerate() {
        for (c, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= FD_TOL, "D = {D}: K[{r}][{c}] = {x:e}, finite differences {y:e}");
            largest = largest.max(x.abs());
        }
    }
    // Not vacuous: the deepest particles feel the full stiffness k.
    assert!(largest >= K_CONTACT, "largest |K| entry {largest:e}");
    // The curvature term makes −K indefinite near the sphere; the projected K drops it.
    let projected = assembled_k(&mut sys, true);
    let n = projected.len();
    let minus = faer::Mat::<f64>::from_fn(n, n, |i, j| -projected[i][j]);
    let lambda = minus.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
    assert!(lambda[0] >= -1e-9 * K_CONTACT, "D = {D}: λ_min(−K projected) = {:e}", lambda[0]);
    let full = faer::Mat::<f64>::from_fn(n, n, |i, j| -k[i][j]);
    let lambda_full = full.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
    assert!(lambda_full[0] < 0.0, "D = {D}: the unprojected sphere contact has a negative curvature mode");
}

#[test]
fn jacobians_match_finite_differences_near_and_at_the_contact_distance() {
    check::<2>();
    check::<3>();
}

/// Dense D over the free DOFs.
fn assembled_d<const D: usize>(sys: &mut ParticleSystem<D>) -> Vec<Vec<f64>> {
    let (_, d) = sys.jacobians();
    let n = d.nrows();
    let mut dense = vec![vec![0.0; n]; n];
    for (i, j, v) in d.triplet_iter() {
        dense[i][j] += v;
    }
    dense
}

/// Friction (μ = 0.5, v_ε = 0.05 m/s) with the exact K: K and D against central differences.
/// Friction forces are ≤ μ·F_n ≈ 0.5·k·δ and vary on the scales δ (through F_n) and v_ε (through
/// u/s): with step 1e-8 in x the error budget of the penalty test holds (the friction's
/// ψ‴-like jumps are μ times the penalty's); in v a step of 1e-7 m/s = 2e-6·v_ε gives a
/// truncation of (h/v_ε)²·μF_n/v_ε ≈ 4e-12·k·δ/v_ε, held to 1e-6 of the largest entry.
fn check_friction<const D: usize>() {
    let gaps = [2.0 * DELTA, DELTA, DELTA - 1e-6, 0.6 * DELTA, 0.1 * DELTA, 0.0, -0.5 * DELTA];
    let (mut sys, ..) = system_with::<D>(&gaps, Some(ContactFriction::new(0.5, 0.05)));
    let k = assembled_k(&mut sys, false);
    let fd = fd_jacobian(&mut sys, FD_STEP, false);
    for (r, (a, b)) in k.iter().zip(&fd).enumerate() {
        for (c, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= FD_TOL, "D = {D}: friction K[{r}][{c}] = {x:e}, finite differences {y:e}");
        }
    }
    let d = assembled_d(&mut sys);
    let fd = fd_jacobian(&mut sys, 1e-7, true);
    let largest = d.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(largest > 1.0, "D is not vacuous: {largest}");
    for (r, (a, b)) in d.iter().zip(&fd).enumerate() {
        for (c, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= 1e-6 * largest, "D = {D}: friction D[{r}][{c}] = {x:e}, finite differences {y:e}");
            assert!((x - d[c][r]).abs() <= 1e-12 * largest, "D is symmetric");
        }
    }
}

#[test]
fn friction_jacobians_match_finite_differences() {
    check_friction::<2>();
    check_friction::<3>();
}

#[test]
fn forces_are_minus_the_gradient_of_the_potential() {
    let (mut sys, ..) = system_at::<3>(&[DELTA - 1e-3, 0.3 * DELTA, -0.2 * DELTA]);
    let t = sys.time();
    let mut x = sys.state().positions_flat().to_vec();
    let v = sys.state().velocities_flat().to_vec();
    let model = sys.model_mut();
    let mut f = vec![0.0; x.len()];
    model.eval_forces(t, &x, &v, &mut f);
    // Step 1e-7 m: truncation (h²/6)ψ‴ ≲ 1e-11 N, round-off ε·U/h ≲ 1e-10 N; held to 1e-7 N,
    // against forces of 0.01–20 N.
    let h = 1e-7;
    for c in 0..x.len() - 3 {
        let x0 = x[c];
        x[c] = x0 + h;
        let up = model.potential_energy(t, &x, &v);
        x[c] = x0 - h;
        let down = model.potential_energy(t, &x, &v);
        x[c] = x0;
        let grad = (up - down) / (2.0 * h);
        assert!((f[c] + grad).abs() < 1e-7, "dof {c}: f = {}, −∂U/∂x = {}", f[c], -grad);
    }
}

/// A flat cloth 0.3 m above the ground, slightly tilted, free, 10×10: dropped with backward
/// Euler at h = 1/30 s for 4 s.
#[test]
fn cloth_dropped_on_the_ground_comes_to_rest_above_it() {
    let n = 10;
    let mut scene = hanging_cloth(&ClothOptions::default().n(n).stiffness(1e4).drag(0.1));
    for p in &mut scene.particles {
        p.pinned = false;
        p.position[2] = 0.3 + 0.1 * p.position[0];
    }
    let (mut sys, _) = scene.build::<3>().unwrap();
    let penalty = ContactPenalty::new(1e3, 0.01);
    sys.add_force(Box::new(Contact::new(penalty).with(Obstacle::ground(0.0)))).unwrap();
    let e0 = sys.energy().balance();
    let mut be = BackwardEuler::default();
    let h = 1.0 / 30.0;
    let (mut rises, mut last, mut lowest) = (0.0f64, e0, f64::INFINITY);
    while sys.time() < 4.0 - 1e-9 {
        sys.step(&mut be, h).unwrap();
        lowest = lowest.min(sys.positions().iter().map(|x| x[2]).fold(f64::INFINITY, f64::min));
        let b = sys.energy().balance();
        rises = rises.max(b - last);
        last = b;
    }
    let m = 1.0 / (n * n) as f64;
    let bound = penalty.rest_distance(m * 9.81);
    let end = sys.energy();
    let speed = sys.velocities().iter().map(|v| v.iter().map(|c| c * c).sum::<f64>().sqrt()).fold(0.0, f64::max);
    // At rest: the kinetic energy is a vanishing fraction of the 2.9 J the cloth lost.
    assert!(end.kinetic < 1e-6 && speed < 1e-2, "kinetic {:e} J, max speed {speed:e} m/s", end.kinetic);
    // Every particle rests at the documented distance φ = δ − √(2δmg/k), which is above the
    // surface; Newton's tolerance and the last creep of the settling cloth allow 1e-4 m.
    for (p, x) in sys.positions().iter().enumerate() {
        assert!((x[2] - bound).abs() < 1e-4, "particle {p} at z = {:e}, rest distance {bound:e}", x[2]);
    }
    assert!(bound > 0.0 && lowest > 0.0, "lowest z during the fall {lowest:e} (above the surface)");
    // The ledger: backward Euler only removes energy. Its balance never rises by more than the
    // Newton tolerance's share (1e-9 of the 2.9 J scale per step) and ends below the start by
    // at most the whole drop.
    assert!(rises <= 1e-6, "the balance rose by {rises:e} J in one step");
    assert!(end.balance() <= e0 && e0 - end.balance() <= e0 - end.potential + 1e-9);
}

/// The balance K + U (contact potential included) is conserved by an accurate run: RK4 at a
/// step 1/20 of the contact's period, a ball bouncing on the ground and off a sphere.
#[test]
fn contact_energy_is_conserved_by_an_accurate_run() {
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle([0.03, 0.0, 0.2], [0.4, 0.0, 0.0], 0.01).unwrap();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    sys.add_force(Box::new(
        Contact::new(ContactPenalty::new(1e3, 0.01))
            .with(Obstacle::ground(0.0))
            .with(Obstacle::sphere([0.25, 0.0, 0.1], 0.1)),
    ))
    .unwrap();
    let e0 = sys.energy();
    let mut rk4 = Rk4::default();
    // ω = √(k/m) = 316 rad/s: h = 1e-4 s gives hω = 0.03, RK4's energy error ~ θ⁶/72 per step.
    let mut touched = false;
    sys.run_until(&mut rk4, 1e-4, 1.0, |s, _| touched |= s.positions()[0][2] < 0.01).unwrap();
    let e1 = sys.energy();
    assert!(touched, "the ball reached the ground");
    let scale = e0.kinetic.abs() + e0.potential.abs();
    // The penalty's ψ‴ jumps at the layer's edges: RK4 loses its order across them, leaving an
    // O(h²) error per crossing; a few crossings stay below 1e-6 of the energy.
    assert!((e1.balance() - e0.balance()).abs() < 1e-6 * scale, "{e0:?} -> {e1:?}");
}

#[test]
fn scene_file_entry_builds_a_contact_force() {
    let text = r#"{"dimension": 3,
      "particles": [{"position": [0, 0, 0.002], "mass": 0.01}],
      "forces": [{"type": "gravity", "g": [0, 0, -9.81]},
                 {"type": "contact", "stiffness": 1e3, "thickness": 0.01,
                  "obstacles": [{"type": "plane", "normal": [0, 0, 2]},
                                {"type": "sphere", "center": [1, 0, 0], "radius": 0.5}]}],
      "run": {"integrator": "backward-euler", "dt": 0.0333, "t_end": 1}}"#;
    let (mut sys, _) = stiff::scene::SceneFile::from_json_str(text).unwrap().build::<3>().unwrap();
    assert_eq!(sys.model().forces()[1].name(), "contact");
    // Depth 8 mm into the 1 cm layer: ψ = k·p³/(6δ).
    let expected = 1e3 * 0.008f64.powi(3) / 0.06;
    let u = sys.energy().potential - 0.01 * 9.81 * 0.002;
    assert!((u - expected).abs() < 1e-15, "{u} vs {expected}");

    for (bad, needle) in [
        (r#"{"type": "plane", "normal": [0, 0, 0]}"#, "normal"),
        (r#"{"type": "sphere", "center": [0, 0, 0], "radius": -1}"#, "radius"),
        (r#"{"type": "sphere", "center": [0, 0], "radius": 1}"#, "center"),
        (r#"{"type": "cube", "size": 1}"#, "obstacle type"),
    ] {
        let text = text.replace(r#"{"type": "sphere", "center": [1, 0, 0], "radius": 0.5}"#, bad);
        let err = stiff::scene::load_str(&text).err().unwrap_or_else(|| panic!("{bad} was accepted")).to_string();
        assert!(err.contains(needle) && err.contains("obstacles[1]"), "{bad}: {err}");
    }
}

#[test]
fn drape_builder_drops_a_cloth_onto_a_sphere() {
    let opts = DrapeOptions::default().n(7);
    let scene = cloth_drape(&opts);
    let (mut sys, run) = scene.build::<3>().unwrap();
    assert_eq!(run.integrator, IntegratorKind::BackwardEuler);
    assert!(sys.model().kinds().iter().all(|k| k.is_free()));
    let mut be = BackwardEuler::default();
    sys.run_until(&mut be, run.dt, 2.0, |_, _| {}).unwrap();
    // The centre particle rests on the sphere's top (z = 2R + δ − p*), the corners lower.
    let centre = sys.positions()[(opts.n / 2) * opts.n + opts.n / 2][2];
    let top = 2.0 * opts.sphere_radius;
    assert!(centre > top - 0.01 && centre < top + opts.contact_thickness, "centre at z = {centre}");
    assert!(sys.positions()[0][2] < centre - 0.1, "corner at z = {}", sys.positions()[0][2]);
}
