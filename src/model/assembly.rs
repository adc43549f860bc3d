//! Assembly of the Jacobians and of the Newton system matrices into the model's fixed pattern:
//! K = ∂f/∂x and D = ∂f/∂v, A = M + c_K·K + c_D·D in one pass over the forces, and the
//! quasi-Newton mode's constant matrix A₀ = M + c_K·K̄ + c_D·D̄.

use super::model::{context, ctx};
use super::Model;
use crate::assembly::JacobianWriter;
use crate::force::{EvalContext, Force};

impl<const D: usize> Model<D> {
    /// Assembles K = ∂f/∂x (and D = ∂f/∂v when `d` is given) over the free DOFs into value
    /// arrays laid out as [`Model::pattern`]. With `project_definite`, forces clamp terms that
    /// make K indefinite (compressed springs).
    pub fn assemble_jacobians(
        &mut self,
        t: f64,
        x: &[f64],
        v: &[f64],
        k: &mut [f64],
        mut d: Option<&mut [f64]>,
        project_definite: bool,
    ) {
        self.topo.refresh(&self.forces, &self.kinds);
        k.fill(0.0);
        if let Some(d) = d.as_deref_mut() {
            d.fill(0.0);
        }
        let ctx = ctx!(self, t, x, v);
        let pattern = self.topo.current_pattern().expect("refreshed above");
        for (fi, force) in self.forces.iter().enumerate() {
            if !force.properties().has_jacobian {
                continue;
            }
            let mut w = JacobianWriter::new(
                pattern.force_slots(fi),
                pattern.diagonal_slots(),
                k,
                d.as_deref_mut(),
                project_definite,
            );
            force.add_jacobian(&ctx, &mut w);
        }
    }

    /// Assembles the Newton system matrix A = M + c_K·K + c_D·D over the free DOFs straight into
    /// one value array laid out as [`Model::pattern`] (e.g. c_K = −β·h², c_D = −α·h), without
    /// forming K and D. D is skipped when no force depends on v. Returns whether D was assembled.
    pub fn assemble_system_matrix(
        &mut self,
        t: f64,
        (x, v): (&[f64], &[f64]),
        a: &mut [f64],
        (k_scale, d_scale): (f64, f64),
        project_definite: bool,
    ) -> bool {
        let write =
            |force: &dyn Force<D>, ctx: &EvalContext<'_, D>, w: &mut JacobianWriter<'_, D>| force.add_jacobian(ctx, w);
        self.assemble_mass_plus(t, (x, v), a, (k_scale, d_scale), project_definite, write)
    }

    /// Writes the constant matrix of the quasi-Newton mode, A₀ = M + k_scale·K̄ + d_scale·D̄,
    /// into `a` (the pattern's value layout): K̄, D̄ are what the forces write through
    /// [`Force::add_constant_jacobian`]; a force without one contributes its definite
    /// (projected) Jacobian at (x, v, t). Returns whether D̄ was included.
    pub fn assemble_constant_matrix(
        &mut self,
        t: f64,
        (x, v): (&[f64], &[f64]),
        a: &mut [f64],
        (k_scale, d_scale): (f64, f64),
    ) -> bool {
        let write = |force: &dyn Force<D>, ctx: &EvalContext<'_, D>, w: &mut JacobianWriter<'_, D>| {
            if !force.add_constant_jacobian(w) {
                force.add_jacobian(ctx, w);
            }
        };
        self.assemble_mass_plus(t, (x, v), a, (k_scale, d_scale), true, write)
    }

    /// M + k_scale·K + d_scale·D into `a`, each force's part written by `write` through a
    /// combined writer (D skipped when no force depends on v); returns whether D was included.
    fn assemble_mass_plus(
        &mut self,
        t: f64,
        (x, v): (&[f64], &[f64]),
        a: &mut [f64],
        (k_scale, d_scale): (f64, f64),
        project_definite: bool,
        write: impl Fn(&dyn Force<D>, &EvalContext<'_, D>, &mut JacobianWriter<'_, D>),
    ) -> bool {
        self.topo.refresh(&self.forces, &self.kinds);
        let with_d = self.properties.velocity_dependent && d_scale != 0.0;
        let d_scale = if with_d { d_scale } else { 0.0 };
        a.fill(0.0);
        let pattern = self.topo.current_pattern().expect("refreshed above");
        let dofs = self.topo.dofs();
        for (k, &slot) in pattern.diagonal_slots().iter().enumerate() {
            a[slot] = self.masses[dofs.particle(k / D)];
        }
        let ctx = ctx!(self, t, x, v);
        for (fi, force) in self.forces.iter().enumerate() {
            if !force.properties().has_jacobian {
                continue;
            }
            let (slots, diagonal) = (pattern.force_slots(fi), pattern.diagonal_slots());
            let mut w = JacobianWriter::combined(slots, diagonal, a, k_scale, d_scale, project_definite);
            write(force.as_ref(), &ctx, &mut w);
        }
        with_d
    }
}
