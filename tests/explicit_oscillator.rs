//! The explicit schemes on the undamped oscillator x'' = −ω²x (docs/oracles.md, "Undamped
//! oscillator, per step"), θ = hω, E = ½(v² + ω²x²) per unit mass. Every check runs on the
//! plain ODE (`ode::HarmonicOscillator`) and on a particle of mass m on an anchor spring of
//! stiffness k = mω² in a `ParticleSystem` (D = 2 and 3), where each coordinate of x − c is an
//! independent copy of the oscillator.

mod common;

use common::{det, Rng, U};
use stiff::integrator::explicit::{
    ExplicitMidpoint, ForwardEuler, Rk4, SymplecticEuler, SymplecticEulerAdjoint, VelocityVerlet,
};
use stiff::ode::HarmonicOscillator;
use stiff::prelude::*;

const OMEGA: f64 = 3.0;

/// An oscillator in either form, seen through its deviation d = x − c and velocity v.
trait Oscillator {
    /// Number of independent coordinates.
    fn dim(&self) -> usize;
    fn set(&mut self, d: &[f64], v: &[f64]);
    fn get(&self) -> (Vec<f64>, Vec<f64>);
    fn step(&mut self);
    /// ½(|v|² + ω²|d|²) as the implementation computes it.
    fn energy(&mut self) -> f64;
    /// Size of the stored numbers relative to which round-off happens: ½(|v|² + ω²(|d| + |c|)²).
    fn scale(&self) -> f64;
}

/// `ode::HarmonicOscillator` stepped through the schemes' `step_ode` / `step_second_order`.
struct Ode {
    sys: HarmonicOscillator,
    kind: IntegratorKind,
    h: f64,
    t: f64,
    y: [f64; 2],
    fe: ForwardEuler,
    se: SymplecticEuler,
    sea: SymplecticEulerAdjoint,
    mp: ExplicitMidpoint,
    rk: Rk4,
    vv: VelocityVerlet,
}

impl Ode {
    fn new(kind: IntegratorKind, theta: f64) -> Self {
        Self {
            sys: HarmonicOscillator { omega: OMEGA },
            kind,
            h: theta / OMEGA,
            t: 0.0,
            y: [0.0; 2],
            fe: ForwardEuler::default(),
            se: SymplecticEuler::default(),
            sea: SymplecticEulerAdjoint::default(),
            mp: ExplicitMidpoint::default(),
            rk: Rk4::default(),
            vv: VelocityVerlet::default(),
        }
    }
}

impl Oscillator for Ode {
    fn dim(&self) -> usize {
        1
    }
    fn set(&mut self, d: &[f64], v: &[f64]) {
        self.y = [d[0], v[0]];
    }
    fn get(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![self.y[0]], vec![self.y[1]])
    }
    fn step(&mut self) {
        let (t, h, sys) = (self.t, self.h, &mut self.sys);
        let (x, v) = self.y.split_at_mut(1);
        match self.kind {
            IntegratorKind::ForwardEuler => self.fe.step_ode(sys, t, &mut self.y, h),
            IntegratorKind::ExplicitMidpoint => self.mp.step_ode(sys, t, &mut self.y, h),
            IntegratorKind::Rk4 => self.rk.step_ode(sys, t, &mut self.y, h),
            IntegratorKind::SymplecticEuler => _ = self.se.step_second_order(sys, t, x, v, h),
            IntegratorKind::SymplecticEulerAdjoint => _ = self.sea.step_second_order(sys, t, x, v, h),
            IntegratorKind::VelocityVerlet => _ = self.vv.step_second_order(sys, t, x, v, h),
            other => unreachable!("{other} has no plain-ODE entry point"),
        }
        self.t += h;
    }
    fn energy(&mut self) -> f64 {
        self.sys.energy(self.y[0], self.y[1])
    }
    fn scale(&self) -> f64 {
        self.sys.energy(self.y[0], self.y[1])
    }
}

/// One particle of mass `M` on an anchor spring at `C` with k = Mω², in a `ParticleSystem`.
struct Particle<const D: usize> {
    sys: ParticleSystem<D>,
    integrator: Box<dyn Integrator<D>>,
    h: f64,
    anchor: [f64; D],
}

const M: f64 = 0.5;

impl<const D: usize> Particle<D> {
    fn new(kind: IntegratorKind, theta: f64) -> Self {
        let anchor: [f64; D] = std::array::from_fn(|r| [0.5, -0.25, 0.75][r]);
        let mut sys = ParticleSystem::<D>::new();
        let p = sys.add_particle(anchor, [0.0; D], M).unwrap();
        let spring = AnchorSpring { particle: p, anchor, stiffness: M * OMEGA * OMEGA };
        sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
        Self { sys, integrator: kind.build::<D>(), h: theta / OMEGA, anchor }
    }
}

impl<const D: usize> Oscillator for Particle<D> {
    fn dim(&self) -> usize {
        D
    }
    fn set(&mut self, d: &[f64], v: &[f64]) {
        let st = self.sys.state_mut();
        st.positions_mut()[0] = std::array::from_fn(|r| self.anchor[r] + d[r]);
        st.velocities_mut()[0] = std::array::from_fn(|r| v[r]);
    }
    fn get(&self) -> (Vec<f64>, Vec<f64>) {
        let (x, v) = (self.sys.positions()[0], self.sys.velocities()[0]);
        ((0..D).map(|r| x[r] - self.anchor[r]).collect(), v.to_vec())
    }
    fn step(&mut self) {
        self.sys.step(self.integrator.as_mut(), self.h).unwrap();
    }
    fn energy(&mut self) -> f64 {
        self.sys.energy().mechanical() / M
    }
    fn scale(&self) -> f64 {
        let (d, v) = self.get();
        let n2 = |a: &[f64]| a.iter().map(|c| c * c).sum::<f64>();
        let dc = n2(&d).sqrt() + n2(&self.anchor).sqrt();
        0.5 * (n2(&v) + OMEGA * OMEGA * dc * dc)
    }
}

/// Every form of the oscillator for one scheme and θ.
fn forms(kind: IntegratorKind, theta: f64) -> Vec<Box<dyn Oscillator>> {
    vec![
        Box::new(Ode::new(kind, theta)),
        Box::new(Particle::<2>::new(kind, theta)),
        Box::new(Particle::<3>::new(kind, theta)),
    ]
}

fn random_state(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>) {
    let d = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let v = (0..n).map(|_| rng.uniform(-OMEGA, OMEGA)).collect();
    (d, v)
}

/// Checks that one step from many random states multiplies E by `factor(θ)`. The step and
/// both energies are a bounded number of roundings on numbers of size ≤ amp·scale, where amp
/// bounds the scheme's map (‖R‖ ≤ Σθ^k/k! for a stage count p): tolerance c·u·amp²·scale.
fn assert_energy_factor(kind: IntegratorKind, factor: fn(f64) -> f64, stages: i32, c: f64) {
    let mut rng = Rng::new(7);
    for theta in [0.01f64, 0.3, 1.0, 1.9, 2.5] {
        let amp: f64 = (0..=stages).map(|k| theta.powi(k) / (1..=k).product::<i32>() as f64).sum();
        for mut osc in forms(kind, theta) {
            for _ in 0..20 {
                let (d, v) = random_state(&mut rng, osc.dim());
                osc.set(&d, &v);
                let (e0, s0) = (osc.energy(), osc.scale());
                osc.step();
                let e1 = osc.energy();
                let tol = c * U * amp * amp * s0;
                assert!(
                    (e1 - factor(theta) * e0).abs() <= tol,
                    "{kind} dim {} θ = {theta}: E1 = {e1}, expected {}·{e0} (error {:e} > {tol:e})",
                    osc.dim(),
                    factor(theta),
                    e1 - factor(theta) * e0
                );
            }
        }
    }
}

#[test]
fn forward_euler_energy_grows_by_one_plus_theta_squared() {
    assert_energy_factor(IntegratorKind::ForwardEuler, |th| 1.0 + th * th, 1, 32.0);
}

#[test]
fn rk4_energy_factor() {
    // RK4's map is R(hA) with R the degree-4 Taylor polynomial: |R(iθ)|² = 1 − θ⁶/72 + θ⁸/576.
    assert_energy_factor(IntegratorKind::Rk4, |th| 1.0 - th.powi(6) / 72.0 + th.powi(8) / 576.0, 4, 128.0);
}

#[test]
fn explicit_midpoint_energy_factor() {
    // |1 + iθ − θ²/2|² = 1 + θ⁴/4 (the claim in `ExplicitMidpoint`'s doc).
    assert_energy_factor(IntegratorKind::ExplicitMidpoint, |th| 1.0 + th.powi(4) / 4.0, 2, 64.0);
}

/// The one-step map of `osc` as a 2n×2n matrix over (d, v), column j the image of unit vector j
/// (the map is linear in the deviation: the anchor is a fixed point).
fn one_step_map(osc: &mut dyn Oscillator) -> Vec<Vec<f64>> {
    let n = osc.dim();
    let mut cols = Vec::new();
    for j in 0..2 * n {
        let mut e = vec![0.0; 2 * n];
        e[j] = 1.0;
        osc.set(&e[..n], &e[n..]);
        osc.step();
        let (d, v) = osc.get();
        cols.push([d, v].concat());
    }
    (0..2 * n).map(|r| (0..2 * n).map(|c| cols[c][r]).collect()).collect()
}

/// The modified energies the symplectic schemes conserve exactly (per unit mass, summed over
/// coordinates), as functions of (θ, d, v).
fn modified_energy(kind: IntegratorKind, theta: f64, d: &[f64], v: &[f64]) -> f64 {
    let w2 = OMEGA * OMEGA;
    let h = theta / OMEGA;
    d.iter()
        .zip(v)
        .map(|(&x, &v)| match kind {
            IntegratorKind::SymplecticEuler => 0.5 * (v * v + w2 * x * x - h * w2 * x * v),
            IntegratorKind::SymplecticEulerAdjoint => 0.5 * (v * v + w2 * x * x + h * w2 * x * v),
            IntegratorKind::VelocityVerlet => 0.5 * (v * v + w2 * x * x * (1.0 - theta * theta / 4.0)),
            _ => unreachable!("only the symplectic schemes have a modified energy here"),
        })
        .sum()
}

/// Lower bound of the modified energy's quadratic form relative to E = ½(v² + ω²x²): with
/// u = ωx, v² + u² ∓ θuv ≥ (1 − θ/2)(u² + v²) and v² + u²(1 − θ²/4) ≥ (1 − θ²/4)(u² + v²).
fn coercivity(kind: IntegratorKind, theta: f64) -> f64 {
    match kind {
        IntegratorKind::VelocityVerlet => 1.0 - theta * theta / 4.0,
        _ => 1.0 - theta / 2.0,
    }
}

const SYMPLECTIC: [IntegratorKind; 3] =
    [IntegratorKind::SymplecticEuler, IntegratorKind::SymplecticEulerAdjoint, IntegratorKind::VelocityVerlet];

#[test]
fn symplectic_maps_have_det_one_and_trace_two_minus_theta_squared() {
    for kind in SYMPLECTIC {
        for theta in [0.1, 0.7, 1.5, 1.9, 2.1] {
            for mut osc in forms(kind, theta) {
                let n = osc.dim();
                let map = one_step_map(osc.as_mut());
                let trace: f64 = (0..2 * n).map(|i| map[i][i]).sum();
                let det = det(map);
                // The map is n decoupled 2×2 blocks with entries ≤ 1 + θ²: each entry is exact
                // to ~3u(1 + θ²), each 2×2 determinant to ~8u(1 + θ²)², and elimination adds
                // the same again per block: tolerance 16u(1 + θ²)²·n for det, 4u(1 + θ²)·n for
                // the trace.
                let g = 1.0 + theta * theta;
                assert!(
                    (det - 1.0).abs() <= 16.0 * U * g * g * n as f64,
                    "{kind} dim {n} θ = {theta}: det = 1 + {:e}",
                    det - 1.0
                );
                let expected = n as f64 * (2.0 - theta * theta);
                assert!(
                    (trace - expected).abs() <= 4.0 * U * g * n as f64,
                    "{kind} dim {n} θ = {theta}: trace {trace} vs {expected}"
                );
            }
        }
    }
}

#[test]
fn symplectic_schemes_conserve_their_modified_energy() {
    let mut rng = Rng::new(11);
    let steps = 1000;
    for kind in SYMPLECTIC {
        for theta in [0.05, 0.8, 1.9] {
            for mut osc in forms(kind, theta) {
                let (d, v) = random_state(&mut rng, osc.dim());
                osc.set(&d, &v);
                let h0 = modified_energy(kind, theta, &d, &v);
                let s0 = osc.scale();
                let e0 = osc.energy();
                let (mut worst, mut e_spread): (f64, f64) = (0.0, 0.0);
                for _ in 0..steps {
                    osc.step();
                    let (d, v) = osc.get();
                    worst = worst.max((modified_energy(kind, theta, &d, &v) - h0).abs());
                    e_spread = e_spread.max((osc.energy() - e0).abs());
                }
                eprintln!("{kind} dim {} θ = {theta}: H drift {worst:e}, E spread {e_spread:e}", osc.dim());
                // Each step conserves H exactly in exact arithmetic and adds ≤ ~16u(1 + θ²)
                // relative to the stored scale; the orbit stays within scale/(coercivity), so
                // after N steps the drift is ≤ N·16u(1 + θ²)·scale/coercivity (linear worst case;
                // the actual drift is a random walk, far smaller).
                let tol = steps as f64 * 16.0 * U * (1.0 + theta * theta) * s0 / coercivity(kind, theta);
                assert!(worst <= tol, "{kind} dim {} θ = {theta}: drift {worst:e} > {tol:e}", osc.dim());
                // The plain energy E does vary along the same orbit (by O(θ)·E), so H, not E, is
                // what these schemes conserve.
                if theta > 0.5 {
                    assert!(e_spread > 1e3 * tol, "{kind} θ = {theta}: E varies only by {e_spread:e}");
                }
            }
        }
    }
}

/// ω²|d|² + |v|² (twice the energy per unit mass).
fn amplitude2(d: &[f64], v: &[f64]) -> f64 {
    d.iter().map(|x| OMEGA * OMEGA * x * x).sum::<f64>() + v.iter().map(|v| v * v).sum::<f64>()
}

#[test]
fn symplectic_schemes_bounded_at_1_9_for_1e5_steps() {
    let theta = 1.9;
    let steps = 100_000;
    for kind in SYMPLECTIC {
        for mut osc in forms(kind, theta) {
            let n = osc.dim();
            let d: Vec<f64> = (0..n).map(|r| 0.3 + 0.2 * r as f64).collect();
            let v: Vec<f64> = (0..n).map(|r| 1.0 - 0.5 * r as f64).collect();
            osc.set(&d, &v);
            let h0 = modified_energy(kind, theta, &d, &v);
            let c = coercivity(kind, theta);
            // From H ≥ c·½(u² + v²): ω²x² + v² ≤ 2H/c, plus the round-off drift of H bounded as
            // in `symplectic_schemes_conserve_their_modified_energy`.
            let drift = steps as f64 * 16.0 * U * (1.0 + theta * theta) * osc.scale() / c;
            let bound = 2.0 * (h0 + drift) / c;
            let mut max_a2: f64 = 0.0;
            for _ in 0..steps {
                osc.step();
                let (d, v) = osc.get();
                max_a2 = max_a2.max(amplitude2(&d, &v));
            }
            eprintln!("{kind} dim {n}: max {max_a2} bound {bound}");
            assert!(max_a2 <= bound, "{kind} dim {n}: ω²x² + v² reached {max_a2} > {bound}");
            // ...and the orbit does visit the far end of that ellipse (the bound is not loose
            // by orders of magnitude): at θ = 1.9 its long axis is ≥ half the bound.
            assert!(max_a2 >= 0.25 * bound, "{kind} dim {n}: {max_a2} vs {bound}");
        }
    }
}

#[test]
fn symplectic_schemes_grow_at_2_1_like_the_dominant_eigenvalue() {
    // det 1 and trace 2 − θ² < −2: real eigenvalues λ, 1/λ with
    // |λ| = (θ² − 2 + √((θ² − 2)² − 4))/2 ≈ 1.8773 at θ = 2.1.
    let theta: f64 = 2.1;
    let tr = theta * theta - 2.0;
    let lambda = (tr + (tr * tr - 4.0).sqrt()) / 2.0;
    let steps = 60;
    for kind in SYMPLECTIC {
        for mut osc in forms(kind, theta) {
            let n = osc.dim();
            let d: Vec<f64> = (0..n).map(|r| 1e-3 * (1.0 + r as f64)).collect();
            let v = vec![0.0; n];
            osc.set(&d, &v);
            let mut prev = amplitude2(&d, &v).sqrt();
            let mut ratio = 0.0;
            for _ in 0..steps {
                osc.step();
                let (d, v) = osc.get();
                let a = amplitude2(&d, &v).sqrt();
                ratio = a / prev;
                prev = a;
            }
            // After 60 steps the 1/λ component is λ^{-120} ≈ 1e-33 of the dominant one, so
            // the per-step ratio of the norm equals |λ| to round-off (16u(1 + θ²) per step).
            assert!(
                (ratio - lambda).abs() <= 16.0 * U * (1.0 + theta * theta) * lambda,
                "{kind} dim {n}: growth {ratio} vs |λ| = {lambda}"
            );
            assert!(prev > 1e10 * 1e-3, "{kind} dim {n}: amplitude {prev} did not blow up");
        }
    }
}

/// The particle form really is the oscillator this file assumes: a = −ω²(x − c) with ω² = k/m.
#[test]
fn particle_form_has_omega_squared_k_over_m() {
    let mut p = Particle::<3>::new(IntegratorKind::ForwardEuler, 0.1);
    p.set(&[1.0, 0.0, 0.0], &[0.0; 3]);
    let (x, v) = (p.sys.state().positions_flat().to_vec(), p.sys.state().velocities_flat().to_vec());
    let mut a = vec![0.0; 3];
    p.sys.model_mut().eval_accelerations(0.0, &x, &v, &mut a);
    assert_eq!(a, vec![-OMEGA * OMEGA, 0.0, 0.0]);
}
