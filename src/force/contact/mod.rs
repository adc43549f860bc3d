//! Smooth contact with fixed obstacles (ground planes, spheres) by a C² penalty potential.

mod friction;
mod obstacle;
mod penalty;

pub use friction::ContactFriction;
pub use obstacle::{Obstacle, Proximity};
pub use penalty::ContactPenalty;

use friction::friction_terms;

use super::{DampingJacobian, EvalContext, Force, ForceError, ForceProperties};
use crate::assembly::{BlockDeclarer, JacobianWriter};

/// Contact of every particle with fixed obstacles: U = Σ_i Σ_o ψ(δ − φ_o(x_i)).
///
/// φ_o is obstacle o's signed distance ([`Obstacle`]), ψ the C² penalty of
/// [`ContactPenalty`] (stiffness k, layer thickness δ). Per particle and obstacle in contact
/// (φ < δ), with depth p = δ − φ, normal n = ∇φ and ∇²φ = κ(I − nnᵀ):
///
/// f = ψ′(p)·n,  ∂f/∂x = −ψ″(p)·nnᵀ + ψ′(p)·κ·(I − nnᵀ).
///
/// The second term (a sphere's curvature; zero for a plane) is positive semi-definite, so it is
/// dropped when the integrator asks for a definite K ([`JacobianWriter::project_definite`]).
/// Conservative, symmetric, velocity-independent: every implicit scheme solves with it, the
/// line search descends on its potential, and the energy ledger counts it as potential energy.
/// How deep a resting particle sits is [`ContactPenalty::rest_distance`].
///
/// With [`Contact::with_friction`], smoothed Coulomb friction ([`ContactFriction`]) acts at
/// every contact as well: the force is then velocity-dependent and not conservative (the
/// ledger counts the friction's work as dissipated), D is exact and symmetric, and the
/// friction's dependence on x enters K only with [`DampingJacobian::Full`] (non-symmetric, so
/// an LU solve; [`DampingJacobian::Frozen`] acts as `Full` here, friction is never frozen);
/// the default [`DampingJacobian::Symmetric`] drops it.
///
/// ```
/// use stiff::prelude::*;
/// use stiff::force::{Contact, ContactPenalty, Obstacle};
/// let mut sys = ParticleSystem::<3>::new();
/// sys.add_particle([0.0, 0.0, 0.2], [0.0; 3], 0.01).unwrap();
/// sys.add_force(Box::new(Gravity::earth())).unwrap();
/// let contact = Contact::new(ContactPenalty::new(1e3, 0.01)).with(Obstacle::ground(0.0));
/// let rest = contact.penalty().rest_distance(0.01 * 9.81);
/// sys.add_force(Box::new(contact)).unwrap();
/// let mut be = BackwardEuler::default();
/// sys.run_until(&mut be, 1.0 / 30.0, 3.0, |_, _| {}).unwrap();
/// assert!((sys.positions()[0][2] - rest).abs() < 1e-6);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Contact<const D: usize> {
    obstacles: Vec<Obstacle<D>>,
    penalty: ContactPenalty,
    friction: Option<ContactFriction>,
    friction_jacobian: DampingJacobian,
}

impl<const D: usize> Contact<D> {
    /// Contact with no obstacle yet, using `penalty`.
    pub fn new(penalty: ContactPenalty) -> Self {
        Self { obstacles: Vec::new(), penalty, friction: None, friction_jacobian: DampingJacobian::Symmetric }
    }

    /// Adds smoothed Coulomb friction at every contact (a coefficient of 0 removes it).
    pub fn with_friction(mut self, friction: ContactFriction) -> Self {
        self.friction = (friction.coefficient != 0.0).then_some(friction);
        self
    }

    /// Chooses whether the friction's x-dependence enters K (default
    /// [`DampingJacobian::Symmetric`]: it does not).
    pub fn with_friction_jacobian(mut self, mode: DampingJacobian) -> Self {
        self.friction_jacobian = mode;
        self
    }

    /// The friction, if any.
    pub fn friction(&self) -> Option<ContactFriction> {
        self.friction
    }

    /// Adds an obstacle.
    pub fn with(mut self, obstacle: Obstacle<D>) -> Self {
        self.obstacles.push(obstacle);
        self
    }

    /// Adds an obstacle; returns its index.
    pub fn add(&mut self, obstacle: Obstacle<D>) -> usize {
        self.obstacles.push(obstacle);
        self.obstacles.len() - 1
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle<D>] {
        &self.obstacles
    }

    /// The penalty.
    pub fn penalty(&self) -> ContactPenalty {
        self.penalty
    }

    /// The smallest signed distance of any of `points` to any obstacle, as
    /// (distance, point index, obstacle index); `None` without points or obstacles.
    pub fn closest(&self, points: &[[f64; D]]) -> Option<(f64, usize, usize)> {
        let mut best: Option<(f64, usize, usize)> = None;
        for (i, x) in points.iter().enumerate() {
            for (o, obstacle) in self.obstacles.iter().enumerate() {
                let d = obstacle.distance(x);
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, i, o));
                }
            }
        }
        best
    }

    /// (depth p, proximity) of `x` for each obstacle whose layer it is in.
    #[inline]
    fn contacts<'a>(&'a self, x: &'a [f64; D]) -> impl Iterator<Item = (f64, Proximity<D>)> + 'a {
        let delta = self.penalty.thickness;
        self.obstacles.iter().filter_map(move |o| {
            // The cheap distance first: most particles are far from most obstacles.
            if o.distance(x) >= delta {
                return None;
            }
            o.proximity(x).map(|p| (delta - p.distance, p))
        })
    }
}

const NAME: &str = "contact";

impl<const D: usize> Force<D> for Contact<D> {
    fn name(&self) -> &str {
        NAME
    }

    fn properties(&self) -> ForceProperties {
        let friction = self.friction.is_some();
        ForceProperties {
            velocity_dependent: friction,
            conservative: !friction,
            symmetric_jacobian: !(friction && self.friction_jacobian != DampingJacobian::Symmetric),
            has_jacobian: true,
            ..Default::default()
        }
    }

    fn validate(&self, _n: usize) -> Result<(), ForceError> {
        let p = self.penalty;
        ForceError::check(NAME, 0, "stiffness", p.stiffness, p.stiffness >= 0.0, ">= 0")?;
        ForceError::check(NAME, 0, "thickness", p.thickness, p.thickness > 0.0, "> 0")?;
        if let Some(fr) = &self.friction {
            ForceError::check(NAME, 0, "friction", fr.coefficient, fr.coefficient >= 0.0, ">= 0")?;
            ForceError::check(NAME, 0, "slip_speed", fr.slip_speed, fr.slip_speed > 0.0, "> 0")?;
        }
        for (e, o) in self.obstacles.iter().enumerate() {
            for (what, value, positive) in o.parameters() {
                ForceError::check(NAME, e, what, value, !positive || value > 0.0, "finite, and > 0 for a radius")?;
            }
            if let Obstacle::Plane { normal, .. } = o {
                let l = super::math::norm(normal);
                ForceError::check(NAME, e, "|normal|", l, (l - 1.0).abs() <= 1e-9, "a unit normal")?;
            }
        }
        Ok(())
    }

    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        for ((x, v), fi) in ctx.x.iter().zip(ctx.v).zip(f.iter_mut()) {
            for (p, prox) in self.contacts(x) {
                let mag = self.penalty.force(p);
                for (fr, nr) in fi.iter_mut().zip(&prox.normal) {
                    *fr += mag * nr;
                }
                if let Some(fr) = &self.friction {
                    let t = friction_terms(fr, mag, self.penalty.stiffness_at(p), &prox.normal, prox.curvature, v);
                    (0..D).for_each(|r| fi[r] += t.force[r]);
                }
            }
        }
    }

    fn add_nonconservative_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        let Some(fr) = &self.friction else { return };
        for ((x, v), fi) in ctx.x.iter().zip(ctx.v).zip(f.iter_mut()) {
            for (p, prox) in self.contacts(x) {
                let (fn_, kn) = (self.penalty.force(p), self.penalty.stiffness_at(p));
                let t = friction_terms(fr, fn_, kn, &prox.normal, prox.curvature, v);
                (0..D).for_each(|r| fi[r] += t.force[r]);
            }
        }
    }

    fn has_rayleigh_dissipation(&self) -> bool {
        true
    }

    /// R = Σ μF_n(√(|u|² + v_ε²) − v_ε) over contacts (not quadratic: friction is not linear in
    /// v, but f = −∂R/∂v is what the incremental potential needs).
    fn rayleigh_dissipation(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        let Some(fr) = &self.friction else { return Some(0.0) };
        let mut r = 0.0;
        for (x, v) in ctx.x.iter().zip(ctx.v) {
            for (p, prox) in self.contacts(x) {
                let (fn_, kn) = (self.penalty.force(p), self.penalty.stiffness_at(p));
                r += friction_terms(fr, fn_, kn, &prox.normal, prox.curvature, v).dissipation;
            }
        }
        Some(r)
    }

    fn potential_energy(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        let delta = self.penalty.thickness;
        let mut u = 0.0;
        for x in ctx.x {
            for o in &self.obstacles {
                u += self.penalty.energy(delta - o.distance(x));
            }
        }
        Some(u)
    }

    fn declare_jacobian(&self, blocks: &mut BlockDeclarer) {
        // Any particle may touch an obstacle: one diagonal block each, numbered by particle.
        for p in 0..blocks.n_particles() {
            blocks.block(p, p);
        }
    }

    fn add_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        let project = jac.project_definite();
        let want_d = jac.wants_damping();
        // Friction is never frozen: `Frozen` writes the exact Jacobian, as `Full`.
        let full = self.friction_jacobian != DampingJacobian::Symmetric;
        for (i, (x, v)) in ctx.x.iter().zip(ctx.v).enumerate() {
            if !jac.is_active(i) {
                continue;
            }
            let mut block = [[0.0; D]; D];
            let mut damping = [[0.0; D]; D];
            let mut any = false;
            for (p, prox) in self.contacts(x) {
                if let Some(fr) = &self.friction {
                    let (fn_, kn) = (self.penalty.force(p), self.penalty.stiffness_at(p));
                    let t = friction_terms(fr, fn_, kn, &prox.normal, prox.curvature, v);
                    for r in 0..D {
                        for c in 0..D {
                            damping[r][c] += t.damping[r][c];
                            if full {
                                block[r][c] += t.stiffness[r][c];
                            }
                        }
                    }
                }
                let (force, stiffness) = (self.penalty.force(p), self.penalty.stiffness_at(p));
                // K = iso·I + outer·nnᵀ with iso = ψ′κ, outer = −ψ″ − ψ′κ.
                let iso = if project { 0.0 } else { force * prox.curvature };
                let outer = -stiffness - iso;
                let n = prox.normal;
                for (r, row) in block.iter_mut().enumerate() {
                    row[r] += iso;
                    for (c, e) in row.iter_mut().enumerate() {
                        *e += outer * n[r] * n[c];
                    }
                }
                any = true;
            }
            if any {
                jac.add_stiffness(i, &block);
                if want_d && self.friction.is_some() {
                    jac.add_damping(i, &damping);
                }
            }
        }
    }
}
