#![allow(clippy::excessive_precision)]

use super::esdirk::{Esdirk, EsdirkMethod};
use super::esdirk_tableau::EsdirkTableau;
use super::NewtonOptions;

const K_G: f64 = 1767732205903.0 / 4055673282236.0;

/// ESDIRK3(2)4L\[2\]SA of Kennedy & Carpenter (*Appl. Numer. Math.* 44, 2003, the implicit part
/// of ARK3(2)4L\[2\]SA; also in their 2016 review, NASA/TM-2016-219173): four stages,
/// γ = 1767732205903/4055673282236 ≈ 0.43587, c = (0, 2γ, 3/5, 1), order 3, L-stable and
/// stiffly accurate, with a second-order embedded formula: the estimate is O(h³).
pub const ESDIRK3: EsdirkTableau = EsdirkTableau {
    name: "esdirk3",
    stages: 4,
    gamma: K_G,
    a: [
        [0.0; 4],
        [K_G, K_G, 0.0, 0.0],
        [2746238789719.0 / 10658868560708.0, -640167445237.0 / 6845629431997.0, K_G, 0.0],
        [
            1471266399579.0 / 7840856788654.0,
            -4482444167858.0 / 7529755066697.0,
            11266239266428.0 / 11593286722821.0,
            K_G,
        ],
    ],
    b: [
        1471266399579.0 / 7840856788654.0,
        -4482444167858.0 / 7529755066697.0,
        11266239266428.0 / 11593286722821.0,
        K_G,
    ],
    b_hat: [
        2756255671327.0 / 12835298489170.0,
        -10771552573575.0 / 22201958757719.0,
        9247589265047.0 / 10645013368117.0,
        2193209047091.0 / 5459859503100.0,
    ],
    c: [0.0, 2.0 * K_G, 3.0 / 5.0, 1.0],
    order: 3,
    embedded_order: 2,
    estimate_order: 3,
};

/// The ESDIRK3(2)4L\[2\]SA method ([`ESDIRK3`]) for [`Esdirk`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Esdirk3Method;

impl EsdirkMethod for Esdirk3Method {
    const TABLEAU: &'static EsdirkTableau = &ESDIRK3;
}

/// ESDIRK3(2)4L\[2\]SA (Kennedy & Carpenter 2003; [`ESDIRK3`]): four stages, three implicit
/// ones sharing one factorization of M − γh·D − γ²h²·K (γ ≈ 0.43587). Order 3, L-stable and
/// stiffly accurate, with a second-order embedded estimate (k = 3).
///
/// ```
/// use stiff::integrator::implicit::Esdirk3;
/// use stiff::prelude::*;
/// // x'' = −x: one step of h = 0.05 is accurate to its local error O(h^4) (measured
/// // 1.6e-7); one step of hω = 10⁴ leaves almost no energy (L-stability; measured 8.2e-8).
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let mut scheme = Esdirk3::default();
/// sys.step(&mut scheme, 0.05).unwrap();
/// assert!((sys.positions()[0][0] - 0.05f64.cos()).abs() < 1e-6);
/// let e0 = sys.energy().mechanical();
/// sys.step(&mut scheme, 1e4).unwrap();
/// assert!(sys.energy().mechanical() < 1e-6 * e0);
/// ```
pub type Esdirk3 = Esdirk<Esdirk3Method>;

impl Esdirk<Esdirk3Method> {
    /// ESDIRK3(2)4L\[2\]SA with the given Newton options.
    pub fn esdirk3(newton: NewtonOptions) -> Self {
        Self::new(newton)
    }
}
