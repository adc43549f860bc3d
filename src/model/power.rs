//! The energy ledger's evaluations: the dissipated and external power at a state, alone or
//! together with the accelerations there (one pass over the forces, which the next step of a
//! scheme that starts by evaluating its start state reuses).

use super::model::context;
use super::Model;
use crate::state::{as_points_mut, ParticleKind};

impl<const D: usize> Model<D> {
    /// True when the ledger's powers are zero at every state: every force is conservative and
    /// no particle is kinematic, so nothing does work on the system but −∇U.
    pub fn power_is_zero(&self) -> bool {
        self.power_free
    }

    /// (dissipated power, external power) at a state, split so that
    /// d/dt(kinetic + potential) = external − dissipated (the potential depends on kinematic
    /// particles' positions too):
    /// - dissipated = −Σ f_d·v over free *and* kinematic particles, f_d the non-conservative part
    ///   of velocity-dependent forces (dampers, drag): their whole heat, 2R for linear dampers;
    /// - external = Σ_free f_e·v for the other non-conservative forces, minus Σ_kinematic (f − f_e)·v:
    ///   the work drivers do on the system through every interaction, dampers included.
    ///
    /// Both are NaN when some force is not finite at the state.
    pub fn power(&mut self, t: f64, x: &[f64], v: &[f64]) -> (f64, f64) {
        self.power_checked(t, x, v).unwrap_or((f64::NAN, f64::NAN))
    }

    /// [`Model::power`], or `Err(p)` naming the first particle whose power term is not finite.
    pub(crate) fn power_checked(&mut self, t: f64, x: &[f64], v: &[f64]) -> Result<(f64, f64), usize> {
        self.force_evaluations += 1;
        let ctx = context(
            &self.kinds,
            &self.masses,
            self.properties.has_kinematic,
            &mut self.x_eff,
            &mut self.v_eff,
            t,
            x,
            v,
        );
        let total = as_points_mut::<D>(&mut self.buf_total);
        let diss = as_points_mut::<D>(&mut self.buf_dissipative);
        let ext = as_points_mut::<D>(&mut self.buf_external);
        for b in [&mut *total, &mut *diss, &mut *ext] {
            b.fill([0.0; D]);
        }
        for force in &self.forces {
            if force.properties().velocity_dependent {
                force.add_nonconservative_force(&ctx, diss);
            } else {
                force.add_nonconservative_force(&ctx, ext);
            }
            if self.properties.has_kinematic {
                force.add_force(&ctx, total);
            }
        }
        split_power(&self.kinds, ctx.v, total, diss, ext)
    }

    /// Accelerations (as [`Model::eval_accelerations`] writes them, bitwise) and the ledger's
    /// power ([`Model::power`]) at (t, x, v) in one pass over the forces: the energy ledger's
    /// evaluation. `Err(p)` names the first particle whose acceleration or power term is not
    /// finite.
    pub fn eval_accelerations_and_power(
        &mut self,
        t: f64,
        x: &[f64],
        v: &[f64],
        a: &mut [f64],
    ) -> Result<(f64, f64), usize> {
        let power = self.accelerations_and_power(t, x, v);
        a.copy_from_slice(&self.primed);
        power
    }

    /// The accelerations at (t, x, v) into the priming buffer (handed to the next step by
    /// [`Model::prime_accelerations`]) and the power there, in one pass over the forces
    /// ([`crate::force::Force::add_force_and_nonconservative`]). `Err(p)` names the first
    /// particle whose acceleration or power term is not finite.
    pub(crate) fn accelerations_and_power(&mut self, t: f64, x: &[f64], v: &[f64]) -> Result<(f64, f64), usize> {
        self.force_evaluations += 1;
        self.clear_primed();
        let ctx = context(
            &self.kinds,
            &self.masses,
            self.properties.has_kinematic,
            &mut self.x_eff,
            &mut self.v_eff,
            t,
            x,
            v,
        );
        let total = as_points_mut::<D>(&mut self.primed);
        let diss = as_points_mut::<D>(&mut self.buf_dissipative);
        let ext = as_points_mut::<D>(&mut self.buf_external);
        for b in [&mut *total, &mut *diss, &mut *ext] {
            b.fill([0.0; D]);
        }
        for force in &self.forces {
            let nc = if force.properties().velocity_dependent { &mut *diss } else { &mut *ext };
            force.add_force_and_nonconservative(&ctx, total, nc);
        }
        let power = split_power(&self.kinds, ctx.v, total, diss, ext);
        let mut primed = std::mem::take(&mut self.primed);
        let bad = self.forces_to_accelerations(&mut primed);
        self.primed = primed;
        match (bad, power) {
            (Some(p), _) => Err(p),
            (None, power) => power,
        }
    }
}

/// The power split of [`Model::power`] from the total force (read for kinematic particles
/// only) and the non-conservative parts of velocity-dependent (`diss`) and other (`ext`) forces.
fn split_power<const D: usize>(
    kinds: &[ParticleKind<D>],
    v: &[[f64; D]],
    total: &[[f64; D]],
    diss: &[[f64; D]],
    ext: &[[f64; D]],
) -> Result<(f64, f64), usize> {
    let dot = |a: &[f64; D], b: &[f64; D]| (0..D).map(|r| a[r] * b[r]).sum::<f64>();
    let (mut p_diss, mut p_ext) = (0.0, 0.0);
    // The largest term, to blame when finite terms overflow the sums.
    let (mut largest, mut largest_at) = (0.0, 0);
    for (p, kind) in kinds.iter().enumerate() {
        let vp = &v[p];
        let (d, e) = match kind {
            ParticleKind::Free => (-dot(&diss[p], vp), dot(&ext[p], vp)),
            ParticleKind::Kinematic(_) => {
                let f_driver: [f64; D] = std::array::from_fn(|r| total[p][r] - ext[p][r]);
                (-dot(&diss[p], vp), -dot(&f_driver, vp))
            }
            ParticleKind::Pinned => continue,
        };
        if !(d.is_finite() && e.is_finite()) {
            return Err(p);
        }
        if d.abs().max(e.abs()) > largest {
            (largest, largest_at) = (d.abs().max(e.abs()), p);
        }
        p_diss += d;
        p_ext += e;
    }
    if p_diss.is_finite() && p_ext.is_finite() {
        Ok((p_diss, p_ext))
    } else {
        Err(largest_at)
    }
}
