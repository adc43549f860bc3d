//! The registry of benchmark cases, shared by `stiff bench`, the criterion benches and the
//! tests.

use super::case_scene::{oscillator_scene, CaseScene, ExactSolution};
use crate::scene::library::{
    hanging_cloth, jelly_cube, stiff_chain, BankOptions, ChainOptions, ClothOptions, JellyOptions, OscillatorBank,
};

/// Which suite a case belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Suite {
    /// A subset that finishes in under two minutes on two cores (release build).
    Quick,
    /// Every case.
    Full,
}

/// A family of cases that differ only in stiffness (the stiffness sweep).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SweepFamily {
    /// The hanging chain, N = 100.
    Chain,
    /// The hanging cloth, n = 8.
    Cloth,
}

impl SweepFamily {
    /// Name used in file names and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Chain => "chain",
            Self::Cloth => "cloth",
        }
    }
}

/// How the reference positions at T are obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReferenceKind {
    /// The closed-form solution of a linear scene.
    Exact,
    /// An error-controlled DOP853 run checked by a looser one (see [`super::reference`]).
    Dop853Pair,
}

/// One benchmark case: a scene, a horizon and how to judge a run of it.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchCase {
    /// Unique name (used by `--case`).
    pub name: String,
    /// One line saying what the case is.
    pub description: String,
    /// The scene.
    pub scene: CaseScene,
    /// Horizon T in s: errors are measured at T and stability over [0, T].
    pub horizon: f64,
    /// The step size of the table's "error at default h" and of the energy series.
    pub default_h: f64,
    /// The largest step tried by the stability search.
    pub h_max: f64,
    /// Part of the quick suite (every case is part of the full suite).
    pub quick: bool,
    /// Membership of a stiffness sweep: the family and the stiffness k.
    pub sweep: Option<(SweepFamily, f64)>,
    /// Record energy over time per integrator (energy-decay section and plots).
    pub energy_series: bool,
    /// Record the phase portrait of particle 0's x coordinate.
    pub phase_portrait: bool,
    /// Sweep the tolerance of the error-controlled schemes ([`super::tolerance_sweep`]).
    pub tolerance_sweep: bool,
}

impl BenchCase {
    /// Where the reference comes from.
    pub fn reference_kind(&self) -> ReferenceKind {
        if self.scene.exact.is_some() {
            ReferenceKind::Exact
        } else {
            ReferenceKind::Dop853Pair
        }
    }

    /// True when the case is part of `suite`.
    pub fn in_suite(&self, suite: Suite) -> bool {
        suite == Suite::Full || self.quick
    }

    fn new(name: String, description: String, scene: CaseScene, horizon: f64, default_h: f64, h_max: f64) -> Self {
        Self {
            name,
            description,
            scene,
            horizon,
            default_h,
            h_max,
            quick: false,
            sweep: None,
            energy_series: false,
            phase_portrait: false,
            tolerance_sweep: false,
        }
    }
}

/// Stiffness values of the sweeps: 10², 10³, …, 10⁸ N/m.
pub const SWEEP_STIFFNESS: [f64; 7] = [1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8];

/// Single-spring damping ratio used for the damped cloth: k_d = 2ζ√(k·m) with ζ = 0.1.
fn spring_damping(stiffness: f64, particle_mass: f64) -> f64 {
    2.0 * 0.1 * (stiffness * particle_mass).sqrt()
}

/// The hanging cloth of the cases: [`hanging_cloth`] n×n with stiffness k (library defaults
/// otherwise: 1 m, 1 kg, drag 0.01 kg/s), with along-spring damping ζ = 0.1 or none.
pub fn cloth_scene(n: usize, stiffness: f64, damped: bool) -> CaseScene {
    let d = ClothOptions::default();
    let damping = if damped { spring_damping(stiffness, d.mass / (n * n) as f64) } else { 0.0 };
    CaseScene::plain(hanging_cloth(&ClothOptions { n, stiffness, damping, ..d }))
}

/// The chain of the cases: [`stiff_chain`] with N = 100 free particles and stiffness k.
pub fn chain_scene(stiffness: f64) -> CaseScene {
    let opts = ChainOptions { n: 101, stiffness, ..ChainOptions::default() };
    CaseScene { chain: Some(opts), ..CaseScene::plain(stiff_chain(&opts)) }
}

/// The chain with along-spring damping ζ = 0.1 per spring (k_d = 2ζ√(k·m), as the cloth).
pub fn damped_chain_scene(stiffness: f64) -> CaseScene {
    let d = ChainOptions::default();
    let damping = spring_damping(stiffness, d.mass / 101.0);
    let opts = ChainOptions { n: 101, stiffness, damping, ..d };
    CaseScene { chain: Some(opts), ..CaseScene::plain(stiff_chain(&opts)) }
}

fn exponent(k: f64) -> i32 {
    k.log10().round() as i32
}

/// Every case, in a fixed order.
pub fn all_cases() -> Vec<BenchCase> {
    let mut cases = Vec::new();
    for (name, drag) in [("oscillator", 0.0), ("damped-oscillator", 0.4)] {
        let description = format!(
            "x'' + {drag}x' + x = 0, x(0) = 1: unit mass, anchor spring{} (exact)",
            if drag > 0.0 { ", drag" } else { "" }
        );
        let mut c = BenchCase::new(name.into(), description, oscillator_scene(1.0, drag, 1.0), 20.0, 0.1, 4.0);
        c.quick = true;
        c.energy_series = true;
        c.phase_portrait = true;
        c.tolerance_sweep = true;
        cases.push(c);
    }
    let bank = OscillatorBank::new(&BankOptions::default());
    let description = format!("{} independent oscillators, ω = 1 … 1000 rad/s log-spaced (exact)", bank.omegas().len());
    let scene = CaseScene { exact: Some(ExactSolution::Bank(bank.clone())), ..CaseScene::plain(bank.scene()) };
    let mut c = BenchCase::new("oscillator-bank".into(), description, scene, 10.0, 0.01, 1.0);
    c.quick = true;
    cases.push(c);

    for k in SWEEP_STIFFNESS {
        let e = exponent(k);
        let description = format!("stiff chain, N = 100 free, 1 m, 1 kg, k = 1e{e} N/m, released horizontally");
        let mut c = BenchCase::new(format!("chain-100-k1e{e}"), description, chain_scene(k), 1.0, 1e-2, 0.1);
        c.quick = matches!(e, 2 | 4 | 6);
        c.sweep = Some((SweepFamily::Chain, k));
        cases.push(c);
    }
    // The undamped chain released horizontally is chaotic (its RK4 reference does not converge
    // to 1e-8 m): tolerance sweeps run on this damped one.
    let description = "stiff chain, N = 100 free, 1 m, 1 kg, k = 1e4 N/m, along-spring damping ζ = 0.1".to_string();
    let mut c = BenchCase::new("chain-100-damped".into(), description, damped_chain_scene(1e4), 1.0, 1e-2, 0.1);
    c.tolerance_sweep = true;
    cases.push(c);
    for n in [16, 32, 64] {
        for damped in [false, true] {
            let suffix = if damped { "-damped" } else { "" };
            let what = if damped { "along-spring damping ζ = 0.1" } else { "no spring damping" };
            let description = format!("hanging cloth {n}×{n}, 1 m, 1 kg, k = 1e4 N/m, {what}");
            let mut c =
                BenchCase::new(format!("cloth-{n}{suffix}"), description, cloth_scene(n, 1e4, damped), 1.0, 1e-2, 0.1);
            // The undamped 16×16 cloth rings for the whole run and costs implicit midpoint ~20 s of
            // bisection: it is in the full suite; the quick one keeps the realistic damped cloth.
            c.quick = n == 16 && damped;
            c.energy_series = n == 16;
            // Quick suite: the damped 16×16 only (the undamped one doubles the sweep's time).
            c.tolerance_sweep = if damped { n <= 32 } else { n == 32 };
            cases.push(c);
        }
    }
    for k in SWEEP_STIFFNESS {
        let e = exponent(k);
        let description = format!("hanging cloth 8×8, 1 m, 1 kg, k = 1e{e} N/m, damped ζ = 0.1");
        let mut c = BenchCase::new(format!("cloth-8-k1e{e}"), description, cloth_scene(8, k, true), 1.0, 1e-2, 0.1);
        c.quick = matches!(e, 2 | 4 | 6);
        c.sweep = Some((SweepFamily::Cloth, k));
        cases.push(c);
    }
    for (m, quick) in [(5, true), (8, false)] {
        let scene = CaseScene::plain(jelly_cube(&JellyOptions { m, ..JellyOptions::default() }));
        let description = scene.file.description.clone().unwrap_or_default();
        let mut c = BenchCase::new(format!("jelly-{m}"), description, scene, 1.0, 1e-2, 0.1);
        c.quick = quick;
        cases.push(c);
    }
    cases
}

/// The cases of a suite.
pub fn suite_cases(suite: Suite) -> Vec<BenchCase> {
    all_cases().into_iter().filter(|c| c.in_suite(suite)).collect()
}

/// A case by name.
pub fn find_case(name: &str) -> Option<BenchCase> {
    all_cases().into_iter().find(|c| c.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_scenes_build() {
        let cases = all_cases();
        let mut names: Vec<_> = cases.iter().map(|c| c.name.clone()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), cases.len());
        for c in cases.iter().filter(|c| c.scene.n_particles() <= 32 * 32) {
            let sys = c.scene.build().unwrap_or_else(|e| panic!("{}: {e}", c.name));
            assert_eq!(sys.len(), c.scene.n_particles(), "{}", c.name);
            assert!(c.h_max >= 0.1 && c.default_h <= c.h_max && c.horizon > c.h_max, "{}", c.name);
        }
        assert!(find_case("chain-100-k1e6").is_some_and(|c| c.quick));
    }
}
