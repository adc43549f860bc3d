//! `--auto`: the automatic scheme against every error-controlled `stiff` scheme on the quick
//! suite. For each case and rtol, `auto` runs once (error e_a, CPU time t_a); every other
//! scheme's tolerance sweep gives its time to reach e_a ([`crate::time_to_error`]); the
//! figure is t_a over the fastest of those. The target is ≤ 1.3.

use stiff::bench::reference::reference as suite_reference;
use stiff::bench::{suite_cases, Suite};
use stiff::integrator::IntegratorKind;

use crate::runs::stiff_run;
use crate::time_to_error::time_to_error;
use crate::{points, sweep, Scheme};

/// The rtol values of the target.
const RTOLS: [f64; 2] = [1e-3, 1e-6];

/// Every error-controlled scheme of `stiff` but `auto` (step doubling of implicit midpoint
/// excluded: three solves per step, never the fastest), or those whose name contains one of
/// `only` (`--scheme`; a word no name contains leaves only the `auto` runs).
fn rivals(only: &[String]) -> Vec<IntegratorKind> {
    IntegratorKind::ALL
        .iter()
        .copied()
        .filter(|k| k.has_embedded_estimate() && *k != IntegratorKind::Auto)
        .filter(|k| only.is_empty() || only.iter().any(|w| k.name().contains(w.as_str())))
        .collect()
}

/// Runs the check on the quick suite (or on `cases` when given) against the rivals (all, or
/// those named in `only`); prints one table.
pub fn run(cases: &[String], only: &[String], time_limit: f64, verbose: bool) -> Result<(), String> {
    let all = suite_cases(Suite::Quick);
    let selected: Vec<_> = all.iter().filter(|c| cases.is_empty() || cases.contains(&c.name)).collect();
    println!("auto against the fastest stiff scheme to auto's own error (CPU time; target auto/best ≤ 1.3)\n");
    println!("| case | rtol | auto error | auto time | switches | fastest to that error | its time | auto/best |");
    println!("|---|---:|---:|---:|---:|---|---:|---:|");
    let mut worst: f64 = 0.0;
    for case in selected {
        let r = suite_reference(case, Some(std::path::Path::new("bench-out/cache"))).map_err(|e| e.to_string())?;
        for rtol in RTOLS {
            let a = stiff_run(case, IntegratorKind::Auto, rtol, &r.positions, time_limit);
            if verbose {
                eprintln!("{} auto rtol {rtol:.0e}: {}", case.name, a.describe());
            }
            let Some(e_auto) = a.error else {
                println!("| {} | {rtol:.0e} | failed: {} | | | | | |", case.name, a.note);
                continue;
            };
            // Sweeps only need to reach e_auto, and never need runs slower than a few auto runs.
            let limit = (4.0 * a.time).max(0.02).min(time_limit);
            let mut best: Option<(f64, IntegratorKind)> = None;
            for kind in rivals(only) {
                let runs = sweep(case, Scheme::Stiff(kind), &r.positions, e_auto, limit, verbose);
                if let Some(t) = time_to_error(&points(&runs), e_auto) {
                    if best.is_none_or(|(b, _)| t.seconds() < b) {
                        best = Some((t.seconds(), kind));
                    }
                }
            }
            let (cell, its, ratio) = match best {
                Some((t, k)) => {
                    let ratio = a.time / t;
                    worst = worst.max(ratio);
                    (k.name().to_string(), format!("{t:.4} s"), format!("{ratio:.2}"))
                }
                None => ("none reached it".into(), "—".into(), "—".into()),
            };
            println!(
                "| {} | {rtol:.0e} | {e_auto:.2e} | {:.4} s | {} | {cell} | {its} | {ratio} |",
                case.name, a.time, a.switches
            );
        }
    }
    println!("\nworst auto/best: {worst:.2}");
    Ok(())
}
