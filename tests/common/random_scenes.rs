//! Random scenes and finite-difference helpers shared by the force tests.

use std::sync::Arc;

use nalgebra_sparse::CscMatrix;
use proptest::prelude::*;
use stiff::assembly::JacobianWriter;
use stiff::force::{
    AnchorSpring, AnchorSprings, Coulomb, DampingJacobian, Drag, EvalContext, Force, ForceProperties, Gravitation,
    Gravity, HookeanSpring, HookeanSprings, UserForce, ZeroLengthSpring, ZeroLengthSprings,
};
use stiff::model::Model;
use stiff::prelude::ParticleSystem;
use stiff::state::{as_points, LinearPath};

/// Number of particles in a random scene.
pub const N: usize = 6;

/// Spring topology of a random scene: a chain plus three chords.
pub const EDGES: [(usize, usize); 8] = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (0, 2), (1, 4), (0, 5)];

/// A random scene: 3D coordinates (the 2D scene uses the first two), masses, which particles
/// are not free (particles 0 and 1 never are; see [`particles`]) and uniform numbers in [0, 1) for the force parameters.
#[derive(Clone, Debug)]
pub struct Scene {
    pub x: Vec<[f64; 3]>,
    pub v: Vec<[f64; 3]>,
    pub m: Vec<f64>,
    pub pinned: Vec<bool>,
    pub u: Vec<f64>,
}

impl Scene {
    /// Parameter `k` mapped from [0, 1) to [lo, hi).
    pub fn param(&self, k: usize, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.u[k % self.u.len()]
    }
}

fn point() -> impl Strategy<Value = [f64; 3]> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
}

/// Smallest distance between two particles of the 2D projection (a lower bound for 3D).
fn min_distance_2d(x: &[[f64; 3]]) -> f64 {
    let mut d = f64::INFINITY;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            d = d.min(((x[i][0] - x[j][0]).powi(2) + (x[i][1] - x[j][1]).powi(2)).sqrt());
        }
    }
    d
}

/// Random scenes whose particles are at least 0.05 apart (close encounters are tested on
/// purpose elsewhere; accidental ones would only waste FD resolution).
pub fn scene() -> impl Strategy<Value = Scene> {
    (
        prop::collection::vec(point(), N),
        prop::collection::vec(point(), N),
        prop::collection::vec(0.5..2.0f64, N),
        prop::collection::vec(prop::bool::weighted(0.25), N),
        prop::collection::vec(0.0..1.0f64, 48),
    )
        .prop_filter("particles too close", |(x, ..)| min_distance_2d(x) > 0.05)
        .prop_map(|(x, v, m, mut pinned, u)| {
            pinned[0] = false;
            pinned[1] = false;
            Scene { x, v, m, pinned, u }
        })
}

pub fn first<const D: usize>(p: &[f64; 3]) -> [f64; D] {
    std::array::from_fn(|r| p[r])
}

/// A unit vector in R^D from two uniform numbers (angles).
pub fn unit<const D: usize>(a: f64, b: f64) -> [f64; D] {
    let theta = 2.0 * std::f64::consts::PI * a;
    let phi = (2.0 * b - 1.0).acos();
    let p = if D == 2 {
        [theta.cos(), theta.sin(), 0.0]
    } else {
        [phi.sin() * theta.cos(), phi.sin() * theta.sin(), phi.cos()]
    };
    first(&p)
}

/// The scene's particles. Non-free ones alternate between pinned (even index) and kinematic
/// on a straight path through their scene position (odd index); both keep their scene mass,
/// so they are heavy sources for gravitation.
pub fn particles<const D: usize>(s: &Scene) -> ParticleSystem<D> {
    let mut sys = ParticleSystem::<D>::new();
    for p in 0..s.x.len() {
        if s.pinned[p] {
            let q = if p % 2 == 0 {
                sys.add_pinned(first(&s.x[p])).unwrap()
            } else {
                sys.add_kinematic(Arc::new(LinearPath { origin: first(&s.x[p]), velocity: first(&s.v[p]) })).unwrap()
            };
            sys.set_mass(q, s.m[p]).unwrap();
        } else {
            sys.add_particle(first(&s.x[p]), first(&s.v[p]), s.m[p]).unwrap();
        }
    }
    sys
}

/// `particles` plus one force.
pub fn system<const D: usize>(s: &Scene, force: Box<dyn Force<D>>) -> ParticleSystem<D> {
    let mut sys = particles(s);
    sys.add_force(force).unwrap();
    sys
}

/// Distance between particles i and j of a system.
pub fn distance<const D: usize>(sys: &ParticleSystem<D>, i: usize, j: usize) -> f64 {
    let (a, b) = (sys.positions()[i], sys.positions()[j]);
    (0..D).map(|r| (a[r] - b[r]).powi(2)).sum::<f64>().sqrt()
}

/// Smallest distance between two particles of a system.
pub fn min_distance<const D: usize>(sys: &ParticleSystem<D>) -> f64 {
    let mut d = f64::INFINITY;
    for i in 0..sys.len() {
        for j in i + 1..sys.len() {
            d = d.min(distance(sys, i, j));
        }
    }
    d
}

/// Hookean springs on [`EDGES`] with rest lengths ℓ·factor, factor in [lo, hi)
/// (factor < 1 stretched, > 1 compressed), stiffness in [1, 10), damping `damping`·[0.5, 5).
pub fn hookean<const D: usize>(s: &Scene, lo: f64, hi: f64, damping: f64, mode: DampingJacobian) -> HookeanSprings {
    let sys = particles::<D>(s);
    let springs = EDGES
        .iter()
        .enumerate()
        .map(|(e, &(i, j))| HookeanSpring {
            i,
            j,
            stiffness: s.param(3 * e, 1.0, 10.0),
            rest_length: distance(&sys, i, j) * s.param(3 * e + 1, lo, hi),
            damping: damping * s.param(3 * e + 2, 0.5, 5.0),
        })
        .collect();
    HookeanSprings::from_springs(springs).with_damping_jacobian(mode)
}

/// The user force of the tests: a quartic spring between particles 0 and 1,
/// U = ¼k|x₀ − x₁|⁴, f₀ = −k|d|²d = −f₁, and a cubic drag on particle 2, f₂ = −c|v₂|²v₂,
/// with its exact Jacobian when `with_jacobian`:
/// ∂f₀/∂x₀ = −k(|d|²I + 2ddᵀ), ∂f₂/∂v₂ = −c(|v₂|²I + 2v₂v₂ᵀ).
pub fn user_force<const D: usize>(k: f64, c: f64, with_jacobian: bool) -> UserForce<D> {
    let force = UserForce::<D>::new("quartic spring + cubic drag", move |ctx, f| {
        let d: [f64; D] = std::array::from_fn(|r| ctx.x[0][r] - ctx.x[1][r]);
        let d2: f64 = d.iter().map(|a| a * a).sum();
        let v = ctx.v[2];
        let v2: f64 = v.iter().map(|a| a * a).sum();
        for r in 0..D {
            f[0][r] -= k * d2 * d[r];
            f[1][r] += k * d2 * d[r];
            f[2][r] -= c * v2 * v[r];
        }
    })
    .with_properties(ForceProperties { velocity_dependent: true, symmetric_jacobian: true, ..Default::default() });
    if !with_jacobian {
        return force;
    }
    force.with_jacobian(vec![(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)], move |ctx, jac: &mut JacobianWriter<'_, D>| {
        let d: [f64; D] = std::array::from_fn(|r| ctx.x[0][r] - ctx.x[1][r]);
        let d2: f64 = d.iter().map(|a| a * a).sum();
        let kb: [[f64; D]; D] =
            std::array::from_fn(|r| std::array::from_fn(|q| -k * (if r == q { d2 } else { 0.0 } + 2.0 * d[r] * d[q])));
        jac.add_pair_stiffness(0, &kb);
        let v = ctx.v[2];
        let v2: f64 = v.iter().map(|a| a * a).sum();
        let db: [[f64; D]; D] =
            std::array::from_fn(|r| std::array::from_fn(|q| -c * (if r == q { v2 } else { 0.0 } + 2.0 * v[r] * v[q])));
        jac.add_damping(4, &db);
    })
}

/// The quartic spring of [`user_force`] alone, with its potential (conservative).
pub fn user_potential_force<const D: usize>(k: f64) -> UserForce<D> {
    UserForce::<D>::new("quartic spring", move |ctx, f| {
        let d: [f64; D] = std::array::from_fn(|r| ctx.x[0][r] - ctx.x[1][r]);
        let d2: f64 = d.iter().map(|a| a * a).sum();
        for r in 0..D {
            f[0][r] -= k * d2 * d[r];
            f[1][r] += k * d2 * d[r];
        }
    })
    .with_potential(move |ctx| {
        let d2: f64 = (0..D).map(|r| (ctx.x[0][r] - ctx.x[1][r]).powi(2)).sum();
        0.25 * k * d2 * d2
    })
}

/// How a force's K is to be checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KTarget {
    /// K = ∂f/∂x of the whole force.
    Total,
    /// K = ∂f_c/∂x of the conservative part only (dampers' x-dependence dropped).
    Conservative,
}

/// Every built-in force configured from the scene, with what its K must match.
pub fn all_forces<const D: usize>(s: &Scene) -> Vec<(&'static str, Box<dyn Force<D>>, KTarget)> {
    let g: [f64; D] = std::array::from_fn(|r| s.param(40 + r, -10.0, 10.0));
    let wind: [f64; D] = std::array::from_fn(|r| s.param(43 + r, -2.0, 2.0));
    let softening = if s.u[46] < 0.5 { 0.0 } else { s.param(47, 0.05, 0.3) };
    let charges: Vec<f64> =
        (0..N).map(|p| if p > 1 && s.u[30 + p] < 0.2 { 0.0 } else { s.param(36 + p, -1.0, 1.0) }).collect();
    let zero_length = ZeroLengthSprings::from_springs(
        EDGES
            .iter()
            .enumerate()
            .map(|(e, &(i, j))| ZeroLengthSpring { i, j, stiffness: s.param(e, 1.0, 10.0) })
            .collect(),
    );
    let anchors = AnchorSprings::from_springs(
        (0..N)
            .map(|p| AnchorSpring {
                particle: p,
                anchor: std::array::from_fn(|r| s.param(p + r, -1.0, 1.0)),
                stiffness: s.param(10 + p, 1.0, 10.0),
            })
            .collect(),
    );
    vec![
        ("gravity", Box::new(Gravity::new(g)), KTarget::Total),
        ("drag with wind", Box::new(Drag::new(s.param(20, 0.1, 3.0)).with_wind(wind)), KTarget::Total),
        ("hookean, undamped", Box::new(hookean::<D>(s, 0.3, 3.0, 0.0, DampingJacobian::Symmetric)), KTarget::Total),
        ("hookean, damped, full", Box::new(hookean::<D>(s, 0.3, 3.0, 1.0, DampingJacobian::Full)), KTarget::Total),
        (
            "hookean, damped, symmetric",
            Box::new(hookean::<D>(s, 0.3, 3.0, 1.0, DampingJacobian::Symmetric)),
            KTarget::Conservative,
        ),
        ("zero-length springs", Box::new(zero_length), KTarget::Total),
        ("anchor springs", Box::new(anchors), KTarget::Total),
        ("gravitation, all", Box::new(Gravitation::new(s.param(21, 0.5, 2.0), softening)), KTarget::Total),
        (
            "gravitation, among",
            Box::new(Gravitation::new(s.param(22, 0.5, 2.0), softening).among(vec![4, 0, 2, 5])),
            KTarget::Total,
        ),
        ("coulomb", Box::new(Coulomb::new(s.param(23, 0.5, 2.0), softening, charges)), KTarget::Total),
        ("user force", Box::new(user_force::<D>(s.param(24, 0.5, 2.0), s.param(25, 0.5, 2.0), true)), KTarget::Total),
    ]
}

/// Dense copy of a sparse matrix.
pub fn dense(m: &CscMatrix<f64>) -> Vec<Vec<f64>> {
    let mut a = vec![vec![0.0; m.ncols()]; m.nrows()];
    for (r, c, &v) in m.triplet_iter() {
        a[r][c] += v;
    }
    a
}

/// Sum of the non-conservative parts of every force ([`Force::add_nonconservative_force`]),
/// flat over all particles. The scenes are evaluated at their initial time, where kinematic
/// particles sit on their paths, so the raw state is what the forces see.
pub fn nonconservative<const D: usize>(model: &Model<D>, t: f64, x: &[f64], v: &[f64]) -> Vec<f64> {
    let ctx = EvalContext { t, x: as_points(x), v: as_points(v), masses: model.masses() };
    let mut f = vec![[0.0; D]; model.n_particles()];
    for force in model.forces() {
        force.add_nonconservative_force(&ctx, &mut f);
    }
    f.concat()
}

/// The part of f that velocity-dependent forces do not conserve (dampers, drag).
pub fn velocity_dependent_part<const D: usize>(model: &Model<D>, t: f64, x: &[f64], v: &[f64]) -> Vec<f64> {
    let ctx = EvalContext { t, x: as_points(x), v: as_points(v), masses: model.masses() };
    let mut f = vec![[0.0; D]; model.n_particles()];
    for force in model.forces().iter().filter(|f| f.properties().velocity_dependent) {
        force.add_nonconservative_force(&ctx, &mut f);
    }
    f.concat()
}

/// Total force, or its conservative part (total minus non-conservative), flat over all particles.
pub fn forces<const D: usize>(model: &mut Model<D>, t: f64, x: &[f64], v: &[f64], target: KTarget) -> Vec<f64> {
    let mut f = vec![0.0; x.len()];
    model.eval_forces(t, x, v, &mut f);
    if target == KTarget::Conservative {
        for (a, b) in f.iter_mut().zip(nonconservative(model, t, x, v)) {
            *a -= b;
        }
    }
    f
}

/// Flat index (into x or v) of free DOF k.
pub fn flat_of_dof<const D: usize>(model: &Model<D>, k: usize) -> usize {
    D * model.dofs().particle(k / D) + k % D
}

/// Central difference (g(y + h·e) − g(y − h·e))/Δ, where Δ = (y+h) − (y−h) as rounded, so
/// the rounding of the perturbed coordinate does not enter the quotient.
pub fn central<T>(
    y: &mut [f64],
    idx: usize,
    h: f64,
    mut g: impl FnMut(&[f64]) -> T,
    diff: impl Fn(T, T, f64) -> T,
) -> T {
    let y0 = y[idx];
    y[idx] = y0 + h;
    let plus_at = y[idx];
    let gp = g(y);
    y[idx] = y0 - h;
    let minus_at = y[idx];
    let gm = g(y);
    y[idx] = y0;
    diff(gp, gm, plus_at - minus_at)
}

/// Columns of the free-DOF Jacobian of `target` forces by central differences in x
/// (`wrt_velocity = false`) or v, step `h`. Returns a dense `n_free·D` square matrix.
pub fn fd_jacobian<const D: usize>(
    sys: &mut ParticleSystem<D>,
    target: KTarget,
    wrt_velocity: bool,
    h: f64,
) -> Vec<Vec<f64>> {
    let t = sys.time();
    let mut x = sys.state().positions_flat().to_vec();
    let mut v = sys.state().velocities_flat().to_vec();
    let model = sys.model_mut();
    let n = D * model.dofs().n_free();
    let mut jac = vec![vec![0.0; n]; n];
    for col in 0..n {
        let idx = flat_of_dof(model, col);
        let diff = |a: Vec<f64>, b: Vec<f64>, step: f64| -> Vec<f64> {
            a.iter().zip(&b).map(|(p, m)| (p - m) / step).collect()
        };
        let column = if wrt_velocity {
            central(&mut v, idx, h, |v| forces(model, t, &x, v, target), diff)
        } else {
            central(&mut x, idx, h, |x| forces(model, t, x, &v, target), diff)
        };
        for (row, jr) in jac.iter_mut().enumerate() {
            jr[col] = column[flat_of_dof(model, row)];
        }
    }
    jac
}

/// Largest absolute entry.
pub fn max_abs(a: &[Vec<f64>]) -> f64 {
    a.iter().flatten().fold(0.0, |m, v| m.max(v.abs()))
}

/// Checks |a − b| ≤ tol·max(max|a|, max|b|) + floor entrywise.
pub fn assert_matrices_close(
    what: &str,
    a: &[Vec<f64>],
    b: &[Vec<f64>],
    tol: f64,
    floor: f64,
) -> Result<(), TestCaseError> {
    let scale = max_abs(a).max(max_abs(b));
    for (r, (ar, br)) in a.iter().zip(b).enumerate() {
        for (c, (x, y)) in ar.iter().zip(br).enumerate() {
            prop_assert!(
                (x - y).abs() <= tol * scale + floor,
                "{what}: entry ({r}, {c}) is {x}, finite differences give {y} (scale {scale:e}, tol {tol:e}, floor {floor:e})"
            );
        }
    }
    Ok(())
}
