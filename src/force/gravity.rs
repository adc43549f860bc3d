use super::{EvalContext, Force, ForceError, ForceParameter, ForceProperties, MassDependence, ParameterDerivatives};

/// Uniform gravity f_i = m_i·g, with potential U = −Σ m_i g·x_i. Constant: K = D = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gravity<const D: usize> {
    /// Acceleration g in m/s².
    pub g: [f64; D],
}

impl<const D: usize> Gravity<D> {
    /// Gravity with acceleration `g`.
    pub fn new(g: [f64; D]) -> Self {
        Self { g }
    }
}

impl Gravity<3> {
    /// Earth gravity along −z: g = (0, 0, −9.81).
    pub fn earth() -> Self {
        Self::new([0.0, 0.0, -9.81])
    }
}

impl Gravity<2> {
    /// Earth gravity along −y: g = (0, −9.81).
    pub fn earth_2d() -> Self {
        Self::new([0.0, -9.81])
    }
}

impl<const D: usize> Force<D> for Gravity<D> {
    fn name(&self) -> &str {
        "gravity"
    }

    fn properties(&self) -> ForceProperties {
        ForceProperties {
            linear: true,
            conservative: true,
            symmetric_jacobian: true,
            has_jacobian: true,
            ..Default::default()
        }
    }

    fn validate(&self, _n: usize) -> Result<(), ForceError> {
        for (i, &gi) in self.g.iter().enumerate() {
            ForceError::check("gravity", i, "g", gi, true, "finite")?;
        }
        Ok(())
    }

    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        for (fi, &m) in f.iter_mut().zip(ctx.masses) {
            for (fr, gr) in fi.iter_mut().zip(&self.g) {
                *fr += m * gr;
            }
        }
    }

    fn potential_energy(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        Some(-ctx.x.iter().zip(ctx.masses).map(|(x, &m)| m * super::math::dot(x, &self.g)).sum::<f64>())
    }

    /// One family `g` of D components (m/s²): ∂f_i/∂g_r = m_i·e_r.
    fn parameters(&self) -> Vec<ForceParameter> {
        vec![ForceParameter { name: "g", unit: "m/s²", count: D }]
    }

    fn parameter(&self, kind: usize, index: usize) -> Option<f64> {
        (kind == 0).then(|| self.g.get(index).copied()).flatten()
    }

    fn set_parameter(&mut self, kind: usize, index: usize, value: f64) -> Result<(), ForceError> {
        if kind != 0 || index >= D {
            return Err(ForceError::UnknownParameter { force: "gravity".into(), kind, index });
        }
        ForceError::check("gravity", index, "g", value, true, "finite")?;
        self.g[index] = value;
        Ok(())
    }

    fn add_parameter_derivatives(&self, kind: usize, ctx: &EvalContext<'_, D>, out: &mut ParameterDerivatives<'_, D>) {
        if kind != 0 {
            return;
        }
        for r in 0..D {
            if !out.wants(r) {
                continue;
            }
            for (p, &m) in ctx.masses.iter().enumerate() {
                out.add(r, p, &std::array::from_fn(|c| if c == r { m } else { 0.0 }));
            }
        }
    }

    fn mass_dependence(&self) -> MassDependence {
        MassDependence::Differentiable
    }

    /// ∂f_p/∂m_p = g.
    fn add_mass_derivatives(&self, ctx: &EvalContext<'_, D>, out: &mut ParameterDerivatives<'_, D>) {
        for p in 0..ctx.masses.len() {
            out.add(p, p, &self.g);
        }
    }
}
