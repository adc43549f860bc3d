//! The suite's "must hold" properties, evaluated on a finished report.

use super::report::{AnalyticLimit, Bound, CaseReport, Check};
use super::stability::StableStep;
use crate::integrator::{Implicitness, IntegratorKind, Stability};

/// Every L-stable scheme that solves its nonlinear system to convergence
/// ([`Implicitness::Implicit`], [`Stability::LStable`] on its type: backward Euler, BDF2, TR-BDF2,
/// ESDIRK3) and ran is stable at the largest step tried on every case. Linearly implicit
/// schemes are left out: their L-stability holds for linear forces only.
fn l_stable_at_h_max(cases: &[CaseReport]) -> Vec<Check> {
    let claimed = |k: &IntegratorKind| {
        let info = k.info();
        info.implicitness == Implicitness::Implicit && info.stability == Stability::LStable
    };
    let ran = |name: &str| cases.iter().any(|c| c.results.iter().any(|r| r.integrator == name));
    let names: Vec<&str> =
        IntegratorKind::ALL.iter().filter(|k| claimed(k)).map(|k| k.name()).filter(|n| ran(n)).collect();
    if names.is_empty() {
        let claim = "every L-stable implicit scheme is stable at the largest h tried (≥ 0.1 s) on every case".into();
        return vec![Check { claim, passed: None, detail: "no L-stable implicit scheme was selected".into() }];
    }
    names
        .into_iter()
        .map(|name| {
            let mut failed = Vec::new();
            let mut seen = 0;
            for c in cases {
                if let Some(r) = c.results.iter().find(|r| r.integrator == name) {
                    seen += 1;
                    if !matches!(r.stability.limit, StableStep::AtLeast { .. }) {
                        failed.push(format!("{} ({})", c.name, r.stability.limit.display()));
                    }
                }
            }
            let claim = format!("{name} is stable at the largest h tried (≥ 0.1 s) on every case");
            if failed.is_empty() {
                Check { claim, passed: Some(true), detail: format!("{seen} cases") }
            } else {
                Check { claim, passed: Some(false), detail: format!("unstable on: {}", failed.join(", ")) }
            }
        })
        .collect()
}

/// Explicit schemes with a finite imaginary-axis limit match θ*/ω_max on the chain within 5%.
fn chain_limits_match_theory(cases: &[CaseReport]) -> Check {
    let claim = "explicit limits on the chain match θ*/ω_max (chain formula of docs/oracles.md) within 5%".to_string();
    let mut worst: Option<(f64, String)> = None;
    let mut count = 0;
    let mut unresolved = Vec::new();
    for c in cases.iter().filter(|c| c.two_over_omega_max.is_some()) {
        for r in &c.results {
            if let Some(AnalyticLimit::Step { h, .. }) = r.analytic_limit {
                match r.stability.limit {
                    StableStep::Between { stable, .. } => {
                        count += 1;
                        let dev = (stable / h - 1.0).abs();
                        if worst.as_ref().is_none_or(|(w, _)| dev > *w) {
                            worst = Some((dev, format!("{} on {}: {:.4e} vs {:.4e}", r.integrator, c.name, stable, h)));
                        }
                    }
                    other => unresolved.push(format!("{} on {}: {}", r.integrator, c.name, other.display())),
                }
            }
        }
    }
    match worst {
        None => Check { claim, passed: None, detail: "no chain case with an explicit scheme ran".into() },
        Some((dev, what)) => {
            let mut detail = format!("{count} comparisons, worst {:.2}% ({what})", 100.0 * dev);
            if !unresolved.is_empty() {
                detail += &format!("; not bracketed: {}", unresolved.join(", "));
            }
            Check { claim, passed: Some(dev <= 0.05 && unresolved.is_empty()), detail }
        }
    }
}

/// On the chain at k = 10⁶ every implicit scheme's limit is ≥ 1000× forward Euler's.
fn implicit_beats_forward_euler(cases: &[CaseReport]) -> Check {
    let claim = "on chain-100-k1e6 every implicit scheme's largest stable h is ≥ 1000× forward Euler's".to_string();
    let Some(case) = cases.iter().find(|c| c.name == "chain-100-k1e6") else {
        return Check { claim, passed: None, detail: "chain-100-k1e6 was not run".into() };
    };
    let implicit: Vec<_> = case.results.iter().filter(|r| r.implicit).collect();
    if implicit.is_empty() {
        return Check { claim, passed: None, detail: "no implicit scheme is registered or selected".into() };
    }
    let mut ok = true;
    let mut parts = Vec::new();
    for r in implicit {
        match r.ratio_to_forward_euler {
            Some(ratio) => {
                ok &= ratio.value >= 1000.0 && matches!(ratio.bound, Bound::Measured | Bound::AtLeast);
                parts.push(format!("{} {}×", r.integrator, ratio.display()));
            }
            None => {
                ok = false;
                parts.push(format!("{}: forward Euler not run", r.integrator));
            }
        }
    }
    Check { claim, passed: Some(ok), detail: parts.join(", ") }
}

/// All checks.
pub fn evaluate(cases: &[CaseReport]) -> Vec<Check> {
    let mut checks = l_stable_at_h_max(cases);
    checks.push(chain_limits_match_theory(cases));
    checks.push(implicit_beats_forward_euler(cases));
    checks
}
