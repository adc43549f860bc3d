//! Reference positions at T: the suite's (RK4 with a Richardson check, cached under
//! `bench-out/cache/`) when it converged to its 1e-8 m target; otherwise DOP853 at
//! rtol = atol = 1e-13, with its error estimated by the distance to the run at 1e-12 (cached
//! as text under `bench-out/cache/compare-ref-<key>.txt`: it takes minutes on the 32×32 cloth).

use std::path::Path;

use stiff::bench::cache_key::reference_key;
use stiff::bench::reference::{reference as suite_reference, REFERENCE_TOLERANCE};
use stiff::bench::BenchCase;
use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
use stiff::integrator::IntegratorKind;

/// Positions at T and how they were obtained.
pub struct Reference {
    /// Positions of every particle at T.
    pub positions: Vec<[f64; 3]>,
    /// Estimated max position error (m).
    pub error: f64,
    /// Where they come from and their estimated error.
    pub what: String,
}

const METHOD: &str = "dop853-1e-13-vs-1e-12-v1";

/// Reads `error`, `what`, then one `x y z` line per particle.
fn read_cache(path: &Path) -> Option<Reference> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    let error = lines.next()?.parse().ok()?;
    let what = lines.next()?.to_string();
    let positions = lines
        .map(|l| {
            let c: Vec<f64> = l.split(' ').map(str::parse).collect::<Result<_, _>>().ok()?;
            (c.len() == 3).then(|| [c[0], c[1], c[2]])
        })
        .collect::<Option<Vec<_>>>()?;
    Some(Reference { positions, error, what })
}

fn write_cache(path: &Path, r: &Reference) -> std::io::Result<()> {
    // `{:e}` of an f64 is its shortest round-trip form, so the positions read back exactly.
    let mut text = format!("{:e}\n{}\n", r.error, r.what);
    for p in &r.positions {
        text.push_str(&format!("{:e} {:e} {:e}\n", p[0], p[1], p[2]));
    }
    std::fs::write(path, text)
}

fn max_distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>().sqrt()).fold(0.0, f64::max)
}

fn dop853(case: &BenchCase, tol: f64) -> Result<Vec<[f64; 3]>, String> {
    let mut sys = case.scene.build().map_err(|e| e.to_string())?;
    sys.set_energy_tracking(false);
    let o = AdaptiveOptions::with_tolerances(tol, tol);
    let mut s = AdaptiveStepper::new(embedded_scheme::<3>(IntegratorKind::Dop853, &o), o).map_err(|e| e.to_string())?;
    s.run_until(&mut sys, case.horizon, |_, _| {}).map_err(|e| e.to_string())?;
    Ok(sys.positions().to_vec())
}

/// The reference of `case` (see the module doc).
pub fn reference(case: &BenchCase) -> Result<Reference, String> {
    let r = suite_reference(case, Some(Path::new("bench-out/cache"))).map_err(|e| e.to_string())?;
    let rk4 = r.richardson_error.unwrap_or(0.0);
    if r.converged {
        return Ok(Reference {
            positions: r.positions,
            error: rk4,
            what: format!("RK4, Richardson estimate {rk4:.1e} m"),
        });
    }
    let path = Path::new("bench-out/cache")
        .join(format!("compare-ref-{}.txt", reference_key(&case.scene.to_json(), case.horizon, METHOD)));
    if let Some(cached) = read_cache(&path).filter(|c| c.positions.len() == r.positions.len()) {
        return Ok(cached);
    }
    let coarse = dop853(case, 1e-12)?;
    let fine = dop853(case, 1e-13)?;
    let error = max_distance(&fine, &coarse);
    let what = format!(
        "DOP853 at rtol = atol = 1e-13, {error:.1e} m from the run at 1e-12; the suite's RK4 reference did not reach \
         {REFERENCE_TOLERANCE:.0e} m (Richardson estimate {rk4:.1e} m) and is {:.1e} m away",
        max_distance(&fine, &r.positions)
    );
    let r = Reference { positions: fine, error, what };
    // The cache only saves time: a failure to write it is not an error of the comparison.
    if let Err(e) = std::fs::create_dir_all("bench-out/cache").and_then(|()| write_cache(&path, &r)) {
        eprintln!("could not cache the reference at {}: {e}", path.display());
    }
    Ok(r)
}
