//! Differentiable parameters of forces, and the sink their derivatives ∂f/∂p are written to.
//!
//! A force that supports gradients ([`crate::gradient`]) lists its parameter families with
//! [`crate::force::Force::parameters`] (the stiffness of every spring, a drag coefficient),
//! reads and sets them by index, and writes ∂f/∂p as sparse D-vector blocks: block
//! `(p, particle)` = ∂f_particle/∂p. What the sink does with a block depends on the caller —
//! the adjoint contracts it with the adjoint vector λ at once (cost independent of how many
//! parameters there are), forward sensitivities store it as a column — so a force writes each
//! block once, through [`ParameterDerivatives::add`], and never knows which.

/// One family of differentiable scalars of a force: one per element (the stiffness of each
/// spring) or one for the whole force (a drag coefficient).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ForceParameter {
    /// Name, as used in parameter paths (`springs.stiffness`).
    pub name: &'static str,
    /// SI unit, for reports.
    pub unit: &'static str,
    /// Number of scalars in the family (its indices are `0..count`).
    pub count: usize,
}

/// How f depends on the particle masses its [`crate::force::EvalContext`] carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MassDependence {
    /// f does not read the masses (the default).
    #[default]
    None,
    /// f reads them and [`crate::force::Force::add_mass_derivatives`] writes ∂f/∂m (gravity).
    Differentiable,
    /// f reads them but provides no derivative: masses cannot be differentiated in a scene
    /// with this force.
    NotDifferentiable,
}

/// Where the selected parameters of one family go: for each index of the family, the slot of
/// the gradient (or sensitivity column) it feeds and the weight ∂(element value)/∂(slot value).
/// Unselected indices have no slot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParameterSlots {
    slot: Vec<u32>,
    weight: Vec<f64>,
}

const NO_SLOT: u32 = u32::MAX;

impl ParameterSlots {
    /// No index of a family of `count` selected.
    pub fn none(count: usize) -> Self {
        Self { slot: vec![NO_SLOT; count], weight: vec![0.0; count] }
    }

    /// Sends index `index` to `slot` with weight `weight`.
    ///
    /// # Panics
    /// When `index` is out of range or `slot` does not fit in 32 bits (a bug in the caller:
    /// [`crate::gradient::Parameters`] checks both).
    pub fn set(&mut self, index: usize, slot: usize, weight: f64) {
        self.slot[index] = u32::try_from(slot).ok().filter(|&s| s != NO_SLOT).expect("parameter slot fits in u32");
        self.weight[index] = weight;
    }

    /// Number of indices of the family.
    pub fn len(&self) -> usize {
        self.slot.len()
    }

    /// True for an empty family.
    pub fn is_empty(&self) -> bool {
        self.slot.is_empty()
    }

    /// The slot and weight of `index`, when it is selected.
    #[inline]
    pub fn get(&self, index: usize) -> Option<(usize, f64)> {
        match self.slot.get(index) {
            Some(&s) if s != NO_SLOT => Some((s as usize, self.weight[index])),
            _ => None,
        }
    }
}

enum Sink<'a, const D: usize> {
    /// grad[slot] += weight·λ_particle·block.
    Contract { lambda: &'a [[f64; D]], grad: &'a mut [f64] },
    /// columns[slot][particle] += weight·block (one column of D·n per slot).
    Columns { columns: &'a mut [f64], stride: usize },
}

/// Receives ∂f/∂p of one parameter family, block by block: `add(index, particle, block)` means
/// ∂f_particle/∂p_index += block. Writes for unselected indices are dropped; a force may ask
/// [`ParameterDerivatives::wants`] first to skip the work.
pub struct ParameterDerivatives<'a, const D: usize> {
    slots: &'a ParameterSlots,
    sink: Sink<'a, D>,
}

impl<'a, const D: usize> ParameterDerivatives<'a, D> {
    /// A sink that adds weight·λ_particle·block to `grad[slot]`: the contraction λᵀ·∂f/∂p the
    /// adjoint needs, for every selected parameter in one pass.
    pub fn contract(slots: &'a ParameterSlots, lambda: &'a [[f64; D]], grad: &'a mut [f64]) -> Self {
        Self { slots, sink: Sink::Contract { lambda, grad } }
    }

    /// A sink that adds weight·block into column `slot` of `columns` (column-major, each
    /// column D·n long over all particles, `n = lambda.len()`): ∂f/∂p as dense columns, for
    /// forward sensitivities of a few parameters.
    pub fn columns(slots: &'a ParameterSlots, columns: &'a mut [f64], n_particles: usize) -> Self {
        Self { slots, sink: Sink::Columns { columns, stride: D * n_particles } }
    }

    /// True when index `index` of the family is selected.
    #[inline]
    pub fn wants(&self, index: usize) -> bool {
        self.slots.get(index).is_some()
    }

    /// ∂f_particle/∂p_index += block.
    #[inline]
    pub fn add(&mut self, index: usize, particle: usize, block: &[f64; D]) {
        let Some((slot, weight)) = self.slots.get(index) else { return };
        match &mut self.sink {
            Sink::Contract { lambda, grad } => {
                let l = &lambda[particle];
                grad[slot] += weight * (0..D).map(|r| l[r] * block[r]).sum::<f64>();
            }
            Sink::Columns { columns, stride } => {
                let c = &mut columns[slot * *stride + D * particle..][..D];
                for (e, b) in c.iter_mut().zip(block) {
                    *e += weight * b;
                }
            }
        }
    }

    /// The block of a two-particle interaction: ∂f_i/∂p += block, ∂f_j/∂p −= block.
    #[inline]
    pub fn add_pair(&mut self, index: usize, i: usize, j: usize, block: &[f64; D]) {
        let Some((slot, weight)) = self.slots.get(index) else { return };
        match &mut self.sink {
            Sink::Contract { lambda, grad } => {
                let (li, lj) = (&lambda[i], &lambda[j]);
                grad[slot] += weight * (0..D).map(|r| (li[r] - lj[r]) * block[r]).sum::<f64>();
            }
            Sink::Columns { .. } => {
                self.add(index, i, block);
                let neg: [f64; D] = std::array::from_fn(|r| -block[r]);
                self.add(index, j, &neg);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contraction_and_columns_agree() {
        let mut slots = ParameterSlots::none(3);
        slots.set(0, 1, 2.0);
        slots.set(2, 0, 1.0);
        let lambda = [[1.0, 2.0], [3.0, -1.0], [0.5, 0.0]];
        let mut grad = [0.0; 2];
        let mut columns = [0.0; 12];
        let blocks = [(0, 0, 1, [1.0, 1.0]), (1, 1, 2, [5.0, 5.0]), (2, 2, 0, [-1.0, 4.0])];
        {
            let mut c = ParameterDerivatives::contract(&slots, &lambda, &mut grad);
            for &(index, i, j, b) in &blocks {
                c.add_pair(index, i, j, &b);
            }
        }
        {
            let mut c = ParameterDerivatives::columns(&slots, &mut columns, 3);
            for &(index, i, j, b) in &blocks {
                c.add_pair(index, i, j, &b);
            }
        }
        for (slot, g) in grad.iter().enumerate() {
            let col = &columns[6 * slot..6 * slot + 6];
            let dot: f64 = lambda.iter().flatten().zip(col).map(|(l, c)| l * c).sum();
            assert_eq!(*g, dot, "slot {slot}");
        }
        // Index 1 is unselected; index 0 feeds slot 1 with weight 2: 2·(λ₀ − λ₁)·(1, 1) = 2·(−2 + 3).
        assert_eq!(grad[1], 2.0);
    }
}
