//! `spectrum`: the mass-normalized spectrum of backward Euler's system matrix at each step's
//! root on the damped 32×32 cloth (k = 1e4, h = 1/30, 30 steps), for each Newton mode.
//!
//! After each step, `be.newton().system_matrix()` is A = M − h·D − h²·K over the free DOFs,
//! assembled at the last iterate before the final update (within the Newton tolerance of the
//! root; after a halving, at the last substep's h). Every free particle has the same mass m, so
//! eig(A)/m is the spectrum of A in the mass norm: 1 + h²·(stiffness eigenvalue)/m for an
//! undamped spring network. Below 1 the stiffness is indefinite (compressed springs); below 0 A
//! itself is, and near 0 the root is nearly singular — a buckling (bifurcation) point, near which
//! Newton's quadratic basin is small. A is built dense (n ≈ 3066) and its eigenvalues computed
//! by faer's self-adjoint EVD (the lower triangle; a few seconds each).

use std::time::Instant;

use stiff::linsolve::CscRef;
use stiff::prelude::*;

use crate::{parse_mode, scenes, Mode};

/// One step's figures.
struct Row {
    iterations: usize,
    halvings: usize,
    /// The eigenvalues of A/m, ascending.
    eigenvalues: Vec<f64>,
    /// max |A_ij − A_ji| / max |A_ij|.
    asymmetry: f64,
}

/// The eigenvalues of A/m (ascending) and the relative asymmetry of A.
fn eigenvalues(a: CscRef<'_>, m: f64) -> (Vec<f64>, f64) {
    let n = a.dim();
    let mut dense = faer::Mat::<f64>::zeros(n, n);
    let mut scale = 0.0_f64;
    for j in 0..n {
        for k in a.col_offsets()[j]..a.col_offsets()[j + 1] {
            let v = a.values()[k] / m;
            dense[(a.row_indices()[k], j)] = v;
            scale = scale.max(v.abs());
        }
    }
    let mut asymmetry = 0.0_f64;
    for j in 0..n {
        for i in j + 1..n {
            asymmetry = asymmetry.max((dense[(i, j)] - dense[(j, i)]).abs());
        }
    }
    let eigs = dense.self_adjoint_eigenvalues(faer::Side::Lower).expect("self-adjoint EVD");
    (eigs, asymmetry / scale.max(f64::MIN_POSITIVE))
}

/// Runs the spectrum diagnostic for each comma-separated mode name.
pub fn spectrum(modes: &str) {
    let h = 1.0 / 30.0;
    for name in modes.split(',') {
        let Mode { jacobian, options, predictor } = parse_mode(name);
        let mut sys = scenes::damped_cloth(32, 1e4, jacobian);
        let free: Vec<f64> = sys
            .model()
            .masses()
            .iter()
            .zip(sys.model().kinds())
            .filter(|(_, k)| k.is_free())
            .map(|(&m, _)| m)
            .collect();
        let m = free[0];
        assert!(free.iter().all(|&mi| mi == m), "the free particles' masses differ");
        println!("cloth 32x32 {name}: spectrum of A/m at each step's root (m = {m:.6e} kg, h = 1/30)");
        println!("  step   it  halv        λ1        λ2        λ3   #<0 #<0.1  #<1       λmax  asym    EVD s");
        let mut be = BackwardEuler::new(options).with_predictor(predictor);
        let mut rows = Vec::new();
        for s in 0..30 {
            let st = match sys.step(&mut be, h) {
                Ok(st) => st,
                Err(e) => {
                    println!("  step {s}: failed: {e}");
                    break;
                }
            };
            let Some(a) = be.newton().system_matrix() else {
                println!("  step {s}: no system matrix");
                break;
            };
            let start = Instant::now();
            let (eigs, asymmetry) = eigenvalues(a, m);
            let count = |below: f64| eigs.iter().filter(|&&l| l < below).count();
            println!(
                "  {s:4} {:4} {:5} {:9.3e} {:9.3e} {:9.3e} {:5} {:5} {:4} {:10.4e} {:5.0e} {:8.2}",
                st.newton_iterations,
                st.step_halvings,
                eigs[0],
                eigs[1],
                eigs[2],
                count(0.0),
                count(0.1),
                count(1.0),
                eigs[eigs.len() - 1],
                asymmetry,
                start.elapsed().as_secs_f64(),
            );
            rows.push(Row {
                iterations: st.newton_iterations,
                halvings: st.step_halvings,
                eigenvalues: eigs,
                asymmetry,
            });
        }
        summarize(name, &rows);
    }
}

/// The slow steps (at least twice the median iterations) against the others.
fn summarize(name: &str, rows: &[Row]) {
    if rows.is_empty() {
        return;
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let median_iterations = median(rows.iter().map(|r| r.iterations as f64).collect());
    let slow = |r: &Row| r.iterations as f64 >= 2.0 * median_iterations;
    let others: Vec<f64> = rows.iter().filter(|r| !slow(r)).map(|r| r.eigenvalues[0]).collect();
    let total: usize = rows.iter().map(|r| r.iterations).sum();
    let halvings: usize = rows.iter().map(|r| r.halvings).sum();
    let asymmetry = rows.iter().map(|r| r.asymmetry).fold(0.0, f64::max);
    println!(
        "  {name}: {:.2} it/step, {halvings} halvings, median {median_iterations} it; max asymmetry {asymmetry:.0e}",
        total as f64 / rows.len() as f64
    );
    if !others.is_empty() {
        let min = others.iter().copied().fold(f64::INFINITY, f64::min);
        let max = others.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        println!(
            "  the other {} steps: λ1 of A/m from {min:.3e} to {max:.3e} (median {:.3e})",
            others.len(),
            median(others.clone())
        );
    }
    for (s, r) in rows.iter().enumerate().filter(|(_, r)| slow(r)) {
        let l1 = r.eigenvalues[0];
        let verdict = if l1.abs() < 0.1 {
            "small: nearly singular root (|λ1| < 0.1)"
        } else if l1 < 0.0 {
            "negative but not small: indefinite root"
        } else {
            "not small: the root is not near-singular"
        };
        println!(
            "  slow step {s}: {} it, λ1 of A/m = {l1:.3e}, {} negative, {} below 0.1 — {verdict}",
            r.iterations,
            r.eigenvalues.iter().filter(|&&l| l < 0.0).count(),
            r.eigenvalues.iter().filter(|&&l| l < 0.1).count(),
        );
    }
}
