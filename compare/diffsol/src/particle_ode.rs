//! A stiff particle system as a diffsol ODE: y = (x, v) over the free DOFs (in stiff's
//! [`stiff::state::DofMap`] order), F(y) = (v, M⁻¹f(x, v)), with the exact sparse Jacobian
//!
//! J = [[0, I], [M⁻¹K, M⁻¹D]]
//!
//! assembled from stiff's K = ∂f/∂x and D = ∂f/∂v over its Jacobian pattern (no finite
//! differences, no colouring). [`exact_jacobian_system`] rebuilds stiff's springs with
//! [`DampingJacobian::Full`] (today's default) so that K is exact whatever the default.

use std::cell::RefCell;

use diffsol::{
    ConstantOp, FaerContext, FaerSparseMat, FaerVec, Matrix, NonLinearOp, NonLinearOpJacobian, OdeEquations,
    OdeEquationsRef, Op, ParameterisedOp, UnitCallable,
};
use faer::sparse::SymbolicSparseColMat;
use stiff::bench::case_scene::CaseScene;
use stiff::force::{DampingJacobian, HookeanSpring, HookeanSprings};
use stiff::scene::{ForceSpec, SceneError};
use stiff::system::ParticleSystem;

type M = FaerSparseMat<f64>;
type V = FaerVec<f64>;

/// Mutable evaluation state behind the `&self` of diffsol's operators.
struct Work {
    sys: ParticleSystem<3>,
    x: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    k: Vec<f64>,
    d: Vec<f64>,
}

/// The scene of `scene` with every spring set's Jacobian exact ([`DampingJacobian::Full`]):
/// the same springs (rest lengths defaulting to the distance at t = 0, as the scene builder
/// does), the same forces in the same order, so F is unchanged.
pub fn exact_jacobian_system(scene: &CaseScene) -> Result<ParticleSystem<3>, SceneError> {
    system_with_damping(scene, DampingJacobian::Full)
}

/// The scene of `scene` with every spring set's damper Jacobian `mode` (F unchanged).
pub fn system_with_damping(scene: &CaseScene, mode: DampingJacobian) -> Result<ParticleSystem<3>, SceneError> {
    let mut sys = scene.build()?;
    let x = sys.positions().to_vec();
    for (f, spec) in scene.file.forces.iter().enumerate() {
        let ForceSpec::Springs(s) = spec else { continue };
        let springs = s
            .springs
            .iter()
            .map(|s| HookeanSpring {
                i: s.i,
                j: s.j,
                stiffness: s.stiffness,
                rest_length: s
                    .rest_length
                    .unwrap_or_else(|| (0..3).map(|r| (x[s.i][r] - x[s.j][r]).powi(2)).sum::<f64>().sqrt()),
                damping: s.damping,
            })
            .collect();
        sys.forces_mut()[f] = Box::new(HookeanSprings::from_springs(springs).with_damping_jacobian(mode));
    }
    Ok(sys)
}

/// How often diffsol called the operators.
#[derive(Clone, Copy, Debug, Default)]
pub struct Evaluations {
    /// F(y).
    pub rhs: usize,
    /// J(y) assembled.
    pub jacobians: usize,
    /// J(y)·v products.
    pub jac_muls: usize,
}

/// The equations: free DOFs, their masses, K's pattern and the Jacobian's sparsity.
pub struct ParticleOde {
    work: RefCell<Work>,
    /// Flat all-particle index of each free DOF.
    full: Vec<usize>,
    inv_mass: Vec<f64>,
    /// K (and D) pattern over the free DOFs: column offsets and row indices.
    k_cols: Vec<usize>,
    k_rows: Vec<usize>,
    sparsity: SymbolicSparseColMat<usize>,
    y0: Vec<f64>,
    t0: f64,
    ctx: FaerContext,
    /// Evaluations of F, of J (assembled) and of J·v products, for the report.
    pub evaluations: RefCell<Evaluations>,
}

impl ParticleOde {
    /// The ODE of `sys` at its current state.
    pub fn new(mut sys: ParticleSystem<3>) -> Self {
        let model = sys.model_mut();
        model.refresh_dofs();
        let dofs = model.dofs();
        let n = 3 * dofs.n_free();
        let full: Vec<usize> = (0..n).map(|k| 3 * dofs.particle(k / 3) + k % 3).collect();
        let inv_mass: Vec<f64> = (0..n).map(|k| 1.0 / model.dof_mass(k)).collect();
        let pattern = model.pattern();
        let (k_cols, k_rows) = (pattern.col_offsets().to_vec(), pattern.row_indices().to_vec());
        let nnz = k_rows.len();
        // J's columns: x-columns j hold M⁻¹K's column j in rows n + i; v-columns hold the
        // identity's row j, then M⁻¹D's column j in rows n + i (rows stay sorted).
        let mut col_ptr = Vec::with_capacity(2 * n + 1);
        let mut row_idx = Vec::with_capacity(2 * nnz + n);
        col_ptr.push(0);
        for j in 0..n {
            row_idx.extend(k_rows[k_cols[j]..k_cols[j + 1]].iter().map(|i| n + i));
            col_ptr.push(row_idx.len());
        }
        for j in 0..n {
            row_idx.push(j);
            row_idx.extend(k_rows[k_cols[j]..k_cols[j + 1]].iter().map(|i| n + i));
            col_ptr.push(row_idx.len());
        }
        let sparsity = SymbolicSparseColMat::new_checked(2 * n, 2 * n, col_ptr, None, row_idx);
        let (xs, vs) = (sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
        let y0: Vec<f64> = full.iter().map(|&i| xs[i]).chain(full.iter().map(|&i| vs[i])).collect();
        let t0 = sys.time();
        let len = xs.len();
        let work = Work { sys, x: xs, v: vs, a: vec![0.0; len], k: vec![0.0; nnz], d: vec![0.0; nnz] };
        Self {
            work: RefCell::new(work),
            full,
            inv_mass,
            k_cols,
            k_rows,
            sparsity,
            y0,
            t0,
            ctx: FaerContext::default(),
            evaluations: RefCell::new(Evaluations::default()),
        }
    }

    /// Number of free DOFs n (the state has 2n components).
    pub fn n(&self) -> usize {
        self.full.len()
    }

    /// Flat all-particle positions for the state `y` (pinned particles where they started).
    pub fn positions(&self, y: &[f64]) -> Vec<[f64; 3]> {
        let mut x = self.work.borrow().x.clone();
        for (k, &i) in self.full.iter().enumerate() {
            x[i] = y[k];
        }
        x.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
    }

    /// Writes the free DOFs of `y` into the work state's flat x and v.
    fn load(&self, w: &mut Work, y: &V) {
        let n = self.n();
        for (k, &i) in self.full.iter().enumerate() {
            w.x[i] = y[k];
            w.v[i] = y[n + k];
        }
    }
}

/// F(y) = (v, M⁻¹f).
pub struct Rhs<'a>(&'a ParticleOde);

/// y(t₀).
pub struct Init<'a>(&'a ParticleOde);

macro_rules! op {
    ($t:ty) => {
        impl Op for $t {
            type T = f64;
            type V = V;
            type M = M;
            type C = FaerContext;
            fn context(&self) -> &FaerContext {
                &self.0.ctx
            }
            fn nstates(&self) -> usize {
                2 * self.0.n()
            }
            fn nout(&self) -> usize {
                2 * self.0.n()
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    };
}
op!(Rhs<'_>);
op!(Init<'_>);

impl NonLinearOp for Rhs<'_> {
    fn call_inplace(&self, y: &V, t: f64, out: &mut V) {
        let e = self.0;
        let w = &mut *e.work.borrow_mut();
        e.load(w, y);
        w.sys.model_mut().eval_accelerations(t, &w.x, &w.v, &mut w.a);
        let n = e.n();
        for (k, &i) in e.full.iter().enumerate() {
            out[k] = y[n + k];
            out[n + k] = w.a[i];
        }
        e.evaluations.borrow_mut().rhs += 1;
    }
}

impl NonLinearOpJacobian for Rhs<'_> {
    fn jac_mul_inplace(&self, y: &V, t: f64, dir: &V, out: &mut V) {
        let e = self.0;
        let w = &mut *e.work.borrow_mut();
        e.load(w, y);
        let Work { sys, x, v, k, d, .. } = w;
        sys.model_mut().assemble_jacobians(t, x, v, k, Some(d), false);
        let n = e.n();
        for i in 0..n {
            out[i] = dir[n + i];
            out[n + i] = 0.0;
        }
        for j in 0..n {
            for p in e.k_cols[j]..e.k_cols[j + 1] {
                let i = e.k_rows[p];
                out[n + i] += e.inv_mass[i] * (k[p] * dir[j] + d[p] * dir[n + j]);
            }
        }
        e.evaluations.borrow_mut().jac_muls += 1;
    }

    fn jacobian_sparsity(&self) -> Option<<M as Matrix>::Sparsity> {
        Some(self.0.sparsity.clone())
    }

    fn jacobian_inplace(&self, y: &V, t: f64, jac: &mut M) {
        let e = self.0;
        let w = &mut *e.work.borrow_mut();
        e.load(w, y);
        let Work { sys, x, v, k, d, .. } = w;
        sys.model_mut().assemble_jacobians(t, x, v, k, Some(d), false);
        let n = e.n();
        let values = jac.inner_mut()[0].val_mut();
        let mut s = 0;
        for j in 0..n {
            let range = e.k_cols[j]..e.k_cols[j + 1];
            for (&i, kp) in e.k_rows[range.clone()].iter().zip(&k[range]) {
                values[s] = e.inv_mass[i] * kp;
                s += 1;
            }
        }
        for j in 0..n {
            values[s] = 1.0;
            s += 1;
            let range = e.k_cols[j]..e.k_cols[j + 1];
            for (&i, dp) in e.k_rows[range.clone()].iter().zip(&d[range]) {
                values[s] = e.inv_mass[i] * dp;
                s += 1;
            }
        }
        e.evaluations.borrow_mut().jacobians += 1;
    }
}

impl ConstantOp for Init<'_> {
    fn call_inplace(&self, _t: f64, y: &mut V) {
        for (k, v) in self.0.y0.iter().enumerate() {
            y[k] = *v;
        }
    }
}

impl Op for ParticleOde {
    type T = f64;
    type V = V;
    type M = M;
    type C = FaerContext;
    fn context(&self) -> &FaerContext {
        &self.ctx
    }
    fn nstates(&self) -> usize {
        2 * self.n()
    }
    fn nout(&self) -> usize {
        2 * self.n()
    }
    fn nparams(&self) -> usize {
        0
    }
}

impl<'a> OdeEquationsRef<'a> for ParticleOde {
    type Mass = ParameterisedOp<'a, UnitCallable<M>>;
    type Rhs = Rhs<'a>;
    type Root = ParameterisedOp<'a, UnitCallable<M>>;
    type Init = Init<'a>;
    type Out = ParameterisedOp<'a, UnitCallable<M>>;
    type Reset = ParameterisedOp<'a, UnitCallable<M>>;
}

impl OdeEquations for ParticleOde {
    fn rhs(&self) -> Rhs<'_> {
        Rhs(self)
    }
    fn mass(&self) -> Option<<Self as OdeEquationsRef<'_>>::Mass> {
        None
    }
    fn init(&self) -> Init<'_> {
        Init(self)
    }
    fn set_params(&mut self, _p: &V) {}
    fn get_params(&self, _p: &mut V) {}
}

impl ParticleOde {
    /// The start time.
    pub fn t0(&self) -> f64 {
        self.t0
    }
}

#[cfg(test)]
mod tests {
    use diffsol::{MatrixCommon, Vector};
    use stiff::bench::find_case;

    use super::*;

    /// J from `jacobian_inplace` against central differences of F, column by column, at a
    /// perturbed state (so that springs are stretched, compressed and moving).
    fn check_jacobian(case: &str) {
        let scene = find_case(case).expect("registry case").scene;
        let ode = ParticleOde::new(exact_jacobian_system(&scene).expect("registry scenes build"));
        let mut plain = scene.build().expect("registry scenes build");
        let n2 = 2 * ode.n();
        let ctx = FaerContext::default();
        let y: Vec<f64> = ode.y0.iter().enumerate().map(|(i, v)| v + 1e-2 * (0.7 * i as f64).sin()).collect();
        let y = V::from_vec(y, ctx);
        let (rhs, t) = (Rhs(&ode), 0.0);
        let mut jac = M::new_from_sparsity(n2, n2, rhs.jacobian_sparsity(), ctx);
        rhs.jacobian_inplace(&y, t, &mut jac);
        // Same F as the scene as built (the exact-Jacobian springs change only J).
        let mut f = V::zeros(n2, ctx);
        rhs.call_inplace(&y, t, &mut f);
        let (mut x, mut v) = (ode.work.borrow().x.clone(), ode.work.borrow().v.clone());
        for (k, &i) in ode.full.iter().enumerate() {
            x[i] = y[k];
            v[i] = y[n2 / 2 + k];
        }
        let mut a = vec![0.0; x.len()];
        plain.model_mut().eval_accelerations(t, &x, &v, &mut a);
        for (k, &i) in ode.full.iter().enumerate() {
            assert_eq!(f[n2 / 2 + k], a[i], "{case}: acceleration of DOF {k}");
        }
        let dense = jac.inner()[0].to_dense();
        let scale =
            (0..n2).flat_map(|j| (0..n2).map(move |i| (i, j))).fold(0.0f64, |m, (i, j)| m.max(dense[(i, j)].abs()));
        let (mut plus, mut minus) = (V::zeros(n2, ctx), V::zeros(n2, ctx));
        let mut worst = 0.0f64;
        for j in 0..n2 {
            let h = 1e-6 * (1.0 + y[j].abs());
            let mut yp = y.clone();
            yp[j] += h;
            let mut ym = y.clone();
            ym[j] -= h;
            rhs.call_inplace(&yp, t, &mut plus);
            rhs.call_inplace(&ym, t, &mut minus);
            for i in 0..n2 {
                let fd = (plus[i] - minus[i]) / (2.0 * h);
                worst = worst.max((fd - dense[(i, j)]).abs());
            }
        }
        // Central differences with h ≈ 1e-6 m: truncation O(h²·|F'''|) and round-off
        // O(ε·|F|/h) ≈ 1e-10·|F| are both far below 1e-6 of the largest entry (≈ k/m).
        assert!(worst <= 1e-6 * scale, "{case}: max |J − J_fd| = {worst:e}, max |J| = {scale:e}");
    }

    #[test]
    fn jacobian_matches_finite_differences_on_the_damped_cloth() {
        check_jacobian("cloth-8-k1e4");
    }

    #[test]
    fn jacobian_matches_finite_differences_on_the_damped_chain() {
        check_jacobian("chain-100-damped");
    }
}
