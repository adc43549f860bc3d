//! A force defined by closures, with an optional potential and an optional Jacobian.

use super::{EvalContext, Force, ForceError, ForceProperties};
use crate::assembly::{BlockDeclarer, JacobianWriter};

type ForceFn<const D: usize> = dyn Fn(&EvalContext<'_, D>, &mut [[f64; D]]) + Send + Sync;
type PotentialFn<const D: usize> = dyn Fn(&EvalContext<'_, D>) -> f64 + Send + Sync;
type JacobianFn<const D: usize> = dyn Fn(&EvalContext<'_, D>, &mut JacobianWriter<'_, D>) + Send + Sync;

/// A user force f(x, v, t) from closures.
///
/// - The force closure *adds* its f to the per-particle buffer (it must not overwrite it).
/// - [`UserForce::with_potential`] gives U(x) with f = −∇U; the force is then conservative.
/// - [`UserForce::with_jacobian`] declares the D×D blocks `(i, j)` = ∂f_i/∂x_j (and ∂f_i/∂v_j)
///   the Jacobian closure writes, numbered in the order given. Without it `has_jacobian` is
///   false and implicit schemes treat the force explicitly: Newton takes its K and D as zero,
///   so it converges only linearly when the force is stiff.
///
/// Until [`UserForce::with_properties`] says otherwise the force is assumed to depend on v and
/// t and to be nonlinear, with a non-symmetric Jacobian — the choice under which no integrator
/// skips work it needs. The closures address particles by index: after
/// [`crate::system::ParticleSystem::remove_particles`] they see the renumbered particles, so
/// rebuild the force when its particles move. Declared blocks are renumbered; one that touched a
/// removed particle keeps its number but is no longer assembled.
///
/// ```
/// use stiff::assembly::JacobianWriter;
/// use stiff::force::{ForceProperties, UserForce};
/// use stiff::prelude::*;
/// // A linear spring of stiffness 2 from particle 0 to the origin, with its exact Jacobian.
/// let spring = UserForce::<2>::new("tether", |ctx, f| {
///     for r in 0..2 {
///         f[0][r] -= 2.0 * ctx.x[0][r];
///     }
/// })
/// .with_properties(ForceProperties { linear: true, symmetric_jacobian: true, ..Default::default() })
/// .with_potential(|ctx| ctx.x[0][0].powi(2) + ctx.x[0][1].powi(2))
/// .with_jacobian(vec![(0, 0)], |_ctx, jac: &mut JacobianWriter<'_, 2>| {
///     jac.add_stiffness(0, &[[-2.0, 0.0], [0.0, -2.0]]);
/// });
/// let mut sys = ParticleSystem::<2>::new();
/// sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// sys.add_force(Box::new(spring)).unwrap();
/// let (k, _d) = sys.jacobians();
/// assert_eq!(k.get_entry(0, 0).unwrap().into_value(), -2.0);
/// ```
pub struct UserForce<const D: usize> {
    name: String,
    declared: ForceProperties,
    force: Box<ForceFn<D>>,
    potential: Option<Box<PotentialFn<D>>>,
    jacobian: Option<UserJacobian<D>>,
}

struct UserJacobian<const D: usize> {
    /// Declared blocks in the user's numbering; `None` once a block's particle was removed.
    blocks: Vec<Option<(usize, usize)>>,
    write: Box<JacobianFn<D>>,
}

impl<const D: usize> UserForce<D> {
    /// A force named `name` whose closure `force` adds f(x, v, t) to its buffer.
    pub fn new(
        name: impl Into<String>,
        force: impl Fn(&EvalContext<'_, D>, &mut [[f64; D]]) + Send + Sync + 'static,
    ) -> Self {
        Self {
            name: name.into(),
            declared: ForceProperties {
                velocity_dependent: true,
                time_dependent: true,
                linear: false,
                symmetric_jacobian: false,
                ..Default::default()
            },
            force: Box::new(force),
            potential: None,
            jacobian: None,
        }
    }

    /// Declares what the force depends on. `velocity_dependent`, `time_dependent`, `linear` and
    /// `symmetric_jacobian` are taken from `properties`; `conservative` and `has_jacobian`
    /// always follow from whether a potential and a Jacobian were given.
    pub fn with_properties(mut self, properties: ForceProperties) -> Self {
        self.declared = properties;
        self
    }

    /// Sets the potential U(x) of the whole force (f = −∇U must hold). Marks the force
    /// conservative and clears `velocity_dependent` and `time_dependent`, which a potential
    /// force cannot have; setting either again is rejected when the force is added.
    pub fn with_potential(mut self, potential: impl Fn(&EvalContext<'_, D>) -> f64 + Send + Sync + 'static) -> Self {
        self.potential = Some(Box::new(potential));
        self.declared.velocity_dependent = false;
        self.declared.time_dependent = false;
        self
    }

    /// Sets the Jacobian: `blocks[b] = (i, j)` declares block `b` as ∂f_i/∂x_j (K) and
    /// ∂f_i/∂v_j (D), and `write` adds their values through the [`JacobianWriter`] by block
    /// number (`add_stiffness(b, ..)`, `add_damping(b, ..)`). Writing an undeclared block number
    /// panics. Blocks touching pinned or kinematic particles are dropped automatically.
    pub fn with_jacobian(
        mut self,
        blocks: Vec<(usize, usize)>,
        write: impl Fn(&EvalContext<'_, D>, &mut JacobianWriter<'_, D>) + Send + Sync + 'static,
    ) -> Self {
        self.jacobian = Some(UserJacobian { blocks: blocks.into_iter().map(Some).collect(), write: Box::new(write) });
        self
    }
}

impl<const D: usize> std::fmt::Debug for UserForce<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UserForce")
            .field("name", &self.name)
            .field("properties", &Force::<D>::properties(self))
            .field("jacobian_blocks", &self.jacobian.as_ref().map(|j| j.blocks.len()))
            .finish_non_exhaustive()
    }
}

impl<const D: usize> Force<D> for UserForce<D> {
    fn name(&self) -> &str {
        &self.name
    }

    // The closures may read the context's masses, and say nothing of their derivative.
    fn mass_dependence(&self) -> super::MassDependence {
        super::MassDependence::NotDifferentiable
    }

    fn properties(&self) -> ForceProperties {
        let has_jacobian = self.jacobian.is_some();
        ForceProperties {
            velocity_dependent: self.declared.velocity_dependent,
            time_dependent: self.declared.time_dependent,
            linear: self.declared.linear,
            conservative: self.potential.is_some(),
            // A force that writes nothing leaves K and D as symmetric as the others made them.
            symmetric_jacobian: self.declared.symmetric_jacobian || !has_jacobian,
            has_jacobian,
        }
    }

    fn validate(&self, n: usize) -> Result<(), ForceError> {
        if self.potential.is_some() && (self.declared.velocity_dependent || self.declared.time_dependent) {
            return Err(ForceError::InconsistentProperties {
                force: self.name.clone(),
                reason: "a potential U(x) was given, but the force is declared velocity- or time-dependent",
            });
        }
        if let Some(jac) = &self.jacobian {
            for (b, &(i, j)) in jac.blocks.iter().enumerate().filter_map(|(b, ij)| ij.as_ref().map(|ij| (b, ij))) {
                ForceError::check_particle(&self.name, b, i, n)?;
                ForceError::check_particle(&self.name, b, j, n)?;
            }
        }
        Ok(())
    }

    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        (self.force)(ctx, f);
    }

    fn potential_energy(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        self.potential.as_ref().map(|u| u(ctx))
    }

    fn declare_jacobian(&self, blocks: &mut BlockDeclarer) {
        if let Some(jac) = &self.jacobian {
            for ij in &jac.blocks {
                match *ij {
                    Some((i, j)) => blocks.block(i, j),
                    None => blocks.placeholder(),
                };
            }
        }
    }

    fn add_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        if let Some(user) = &self.jacobian {
            (user.write)(ctx, jac);
        }
    }

    fn remap_particles(&mut self, new_index: &[Option<usize>]) {
        if let Some(jac) = &mut self.jacobian {
            for ij in &mut jac.blocks {
                *ij = ij.and_then(|(i, j)| Some((new_index.get(i).copied()??, new_index.get(j).copied()??)));
            }
        }
    }
}
