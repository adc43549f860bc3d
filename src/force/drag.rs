use super::math::scaled_identity;
use super::{EvalContext, Force, ForceError, ForceParameter, ForceProperties, ParameterDerivatives};
use crate::assembly::JacobianWriter;

/// Linear drag f_i = −c·(v_i − w) on every particle, relative to a wind velocity `w`.
///
/// D = −c·I on each diagonal block; Rayleigh dissipation R = ½c·Σ|v_i − w|².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag<const D: usize> {
    /// Drag coefficient c in kg/s.
    pub coefficient: f64,
    /// Wind velocity w (zero for still air).
    pub wind: [f64; D],
}

impl<const D: usize> Drag<D> {
    /// Drag with coefficient `c` in still air.
    pub fn new(coefficient: f64) -> Self {
        Self { coefficient, wind: [0.0; D] }
    }

    /// Sets the wind velocity.
    pub fn with_wind(mut self, wind: [f64; D]) -> Self {
        self.wind = wind;
        self
    }
}

impl<const D: usize> Force<D> for Drag<D> {
    fn name(&self) -> &str {
        "drag"
    }

    fn properties(&self) -> ForceProperties {
        ForceProperties {
            velocity_dependent: true,
            linear: true,
            symmetric_jacobian: true,
            has_jacobian: true,
            ..Default::default()
        }
    }

    fn validate(&self, _n: usize) -> Result<(), ForceError> {
        ForceError::check("drag", 0, "coefficient", self.coefficient, self.coefficient >= 0.0, ">= 0")?;
        for &w in &self.wind {
            ForceError::check("drag", 0, "wind", w, true, "finite")?;
        }
        Ok(())
    }

    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        for (fi, vi) in f.iter_mut().zip(ctx.v) {
            for r in 0..D {
                fi[r] -= self.coefficient * (vi[r] - self.wind[r]);
            }
        }
    }

    // All of the drag is non-conservative: computed once, added to both.
    fn add_force_and_nonconservative(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]], f_nc: &mut [[f64; D]]) {
        for ((fi, ni), vi) in f.iter_mut().zip(f_nc.iter_mut()).zip(ctx.v) {
            for r in 0..D {
                let w = self.coefficient * (vi[r] - self.wind[r]);
                fi[r] -= w;
                ni[r] -= w;
            }
        }
    }

    fn has_rayleigh_dissipation(&self) -> bool {
        true
    }

    fn rayleigh_dissipation(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        let s: f64 = ctx.v.iter().map(|v| (0..D).map(|r| (v[r] - self.wind[r]).powi(2)).sum::<f64>()).sum();
        Some(0.5 * self.coefficient * s)
    }

    // Diagonal blocks of every free particle are always in the pattern, so nothing is declared.
    fn add_jacobian(&self, _ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        jac.add_damping_on_diagonal(&scaled_identity(-self.coefficient));
    }

    /// One parameter, `coefficient` c (kg/s): ∂f_i/∂c = −(v_i − w).
    fn parameters(&self) -> Vec<ForceParameter> {
        vec![ForceParameter { name: "coefficient", unit: "kg/s", count: 1 }]
    }

    fn parameter(&self, kind: usize, index: usize) -> Option<f64> {
        (kind == 0 && index == 0).then_some(self.coefficient)
    }

    fn set_parameter(&mut self, kind: usize, index: usize, value: f64) -> Result<(), ForceError> {
        if kind != 0 || index != 0 {
            return Err(ForceError::UnknownParameter { force: "drag".into(), kind, index });
        }
        ForceError::check("drag", 0, "coefficient", value, value >= 0.0, ">= 0")?;
        self.coefficient = value;
        Ok(())
    }

    fn add_parameter_derivatives(&self, kind: usize, ctx: &EvalContext<'_, D>, out: &mut ParameterDerivatives<'_, D>) {
        if kind != 0 || !out.wants(0) {
            return;
        }
        for (p, v) in ctx.v.iter().enumerate() {
            out.add(0, p, &std::array::from_fn(|r| self.wind[r] - v[r]));
        }
    }
}
