//! The differentiable parameters of [`super::HookeanSprings`]: stiffness k, damping k_d and
//! rest length L of each spring.
//!
//! With d = x_i − x_j, ℓ = |d|, d̂ = d/ℓ and u = v_i − v_j, the force
//! f_i = −[k(ℓ − L) + k_d(u·d̂)]d̂ = −f_j has ∂f_i/∂k = −(ℓ − L)d̂, ∂f_i/∂k_d = −(u·d̂)d̂ and
//! ∂f_i/∂L = k·d̂ (a spring with coincident endpoints exerts no force and has no derivative).

use super::math::{dot, norm, sub};
use super::{EvalContext, ForceError, ForceParameter, HookeanSpring, ParameterDerivatives};

const NAME: &str = "hookean springs";

/// Families, in their numbering: 0 stiffness, 1 damping, 2 rest length; one scalar per spring.
pub(super) fn families(count: usize) -> Vec<ForceParameter> {
    vec![
        ForceParameter { name: "stiffness", unit: "N/m", count },
        ForceParameter { name: "damping", unit: "N·s/m", count },
        ForceParameter { name: "rest_length", unit: "m", count },
    ]
}

pub(super) fn get(s: &HookeanSpring, kind: usize) -> Option<f64> {
    match kind {
        0 => Some(s.stiffness),
        1 => Some(s.damping),
        2 => Some(s.rest_length),
        _ => None,
    }
}

pub(super) fn set(s: Option<&mut HookeanSpring>, kind: usize, index: usize, value: f64) -> Result<(), ForceError> {
    let unknown = || ForceError::UnknownParameter { force: NAME.into(), kind, index };
    let s = s.ok_or_else(unknown)?;
    let (name, field) = match kind {
        0 => ("stiffness", &mut s.stiffness),
        1 => ("damping", &mut s.damping),
        2 => ("rest_length", &mut s.rest_length),
        _ => return Err(unknown()),
    };
    ForceError::check(NAME, index, name, value, value >= 0.0, ">= 0")?;
    *field = value;
    Ok(())
}

pub(super) fn add_derivatives<const D: usize>(
    springs: &[HookeanSpring],
    kind: usize,
    ctx: &EvalContext<'_, D>,
    out: &mut ParameterDerivatives<'_, D>,
) {
    if kind > 2 {
        return;
    }
    for (e, s) in springs.iter().enumerate() {
        if !out.wants(e) {
            continue;
        }
        let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
        let l = norm(&d);
        if l == 0.0 {
            continue;
        }
        let n: [f64; D] = std::array::from_fn(|r| d[r] / l);
        let scale = match kind {
            0 => -(l - s.rest_length),
            1 => -dot(&sub(&ctx.v[s.i], &ctx.v[s.j]), &n),
            _ => s.stiffness,
        };
        out.add_pair(e, s.i, s.j, &std::array::from_fn(|r| scale * n[r]));
    }
}
