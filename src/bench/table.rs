//! The human-readable report printed on stdout.

use std::fmt::Write;

use super::report::{AnalyticLimit, CaseReport, SuiteReport};
use super::work_precision::WorkPoint;

fn sci(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else {
        format!("{v:.2e}")
    }
}

fn error_cell(p: &WorkPoint) -> (String, String) {
    match (&p.error, &p.failure) {
        (Some(e), _) => (sci(e.max), sci(e.rms)),
        _ if p.capped => ("capped".into(), "-".into()),
        (None, Some(_)) => ("failed".into(), "-".into()),
        _ => ("-".into(), "-".into()),
    }
}

fn time_cell(t: f64) -> String {
    if t < 1e-3 {
        format!("{:.1}µs", t * 1e6)
    } else if t < 1.0 {
        format!("{:.2}ms", t * 1e3)
    } else {
        format!("{t:.2}s")
    }
}

fn case_header(c: &CaseReport) -> String {
    let mut s = format!(
        "── {} ── {} · {} particles · T = {} s · default h = {} s",
        c.name, c.description, c.particles, c.horizon, c.default_h
    );
    let r = &c.reference;
    match (r.rk4_h, r.richardson_error) {
        (Some(h), Some(e)) => {
            let _ = write!(
                s,
                "\n   reference: RK4 h = {h:.2e} s, Richardson error ≈ {e:.1e} m{}{}",
                if r.converged { "" } else { " (NOT CONVERGED)" },
                if r.from_cache { " [cached]" } else { "" }
            );
        }
        _ => s.push_str("\n   reference: exact solution"),
    }
    if let Some(b) = c.two_over_omega_max {
        let _ = write!(s, " · 2/ω_max = {b:.4e} s (chain, one end fixed)");
    }
    s
}

/// The main table: one block per case, one row per integrator.
pub fn render(report: &SuiteReport) -> String {
    let mut out = String::new();
    let _ =
        writeln!(out, "stiff bench --suite {:?} (stiff {}) — {:.1} s", report.suite, report.version, report.wall_time);
    for d in &report.definitions {
        let _ = writeln!(out, "  * {d}");
    }
    for c in &report.cases {
        let _ = writeln!(out, "\n{}", case_header(c));
        let chain = c.two_over_omega_max.is_some();
        let _ = writeln!(
            out,
            "   {:<26} {:>10} {:>8} {:>10} {:>9} {:>9} {:>9} {:>7} {:>7} {:>6}",
            "integrator",
            "h_stable",
            "×FE",
            if chain { "θ*/ω_max" } else { "" },
            "err max",
            "err rms",
            "time",
            "steps",
            "newton",
            "pareto"
        );
        for r in &c.results {
            let analytic = match r.analytic_limit {
                Some(AnalyticLimit::Step { h, .. }) => format!("{h:.3e}"),
                Some(AnalyticLimit::Unbounded) => "∞".into(),
                Some(AnalyticLimit::None) => "none".into(),
                None => String::new(),
            };
            let (emax, erms) = error_cell(&r.default_point);
            let pareto = r.sweep.iter().filter(|p| p.pareto && p.h != r.default_point.h).count()
                + usize::from(r.default_point.pareto);
            let _ = writeln!(
                out,
                "   {:<26} {:>10} {:>8} {:>10} {:>9} {:>9} {:>9} {:>7} {:>7} {:>6}",
                r.integrator,
                r.stability.limit.display() + if r.stability.capped { "ᶜ" } else { "" },
                r.ratio_to_forward_euler.map(|x| x.display()).unwrap_or_default(),
                analytic,
                emax,
                erms,
                time_cell(r.default_point.time),
                r.default_point.steps,
                r.default_point.newton_iterations,
                if pareto > 0 { pareto.to_string() } else { String::new() },
            );
        }
        if !c.adaptive.is_empty() {
            let _ = writeln!(
                out,
                "   {:<26} {:>7} {:>9} {:>9} {:>9} {:>7} {:>7} {:>7} {:>7} {:>6}",
                "error-controlled",
                "rtol",
                "err max",
                "err rms",
                "time",
                "steps",
                "rejects",
                "newton",
                "factor",
                "pareto"
            );
            for a in &c.adaptive {
                for p in &a.points {
                    let (emax, erms) = error_cell(p);
                    let _ = writeln!(
                        out,
                        "   {:<26} {:>7} {:>9} {:>9} {:>9} {:>7} {:>7} {:>7} {:>7} {:>6}",
                        a.integrator,
                        p.rtol.map_or("-".into(), |r| format!("{r:.0e}")),
                        emax,
                        erms,
                        time_cell(p.time),
                        p.steps,
                        p.rejected.unwrap_or(0),
                        p.newton_iterations,
                        p.factorizations,
                        if p.pareto { "*" } else { "" },
                    );
                }
            }
        }
        let energy: Vec<_> = c.results.iter().filter_map(|r| r.energy.as_ref()).collect();
        if energy.iter().any(|e| e.exact_factor.is_some()) {
            let _ = writeln!(
                out,
                "   energy factor per step at h = {}: measured (last step | mean) vs exact ρ(hλ)²",
                c.default_h
            );
            for e in &energy {
                let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.12}"));
                let _ = writeln!(
                    out,
                    "     {:<26} {} | {}  exact {}{}",
                    e.integrator,
                    f(e.measured_last_factor),
                    f(e.measured_mean_factor),
                    f(e.exact_factor),
                    if e.exact_per_step {
                        " (per step)"
                    } else if e.exact_factor.is_some() {
                        " (asymptotic)"
                    } else {
                        ""
                    }
                );
            }
        }
    }
    let _ = writeln!(out, "\n   columns: h_stable = largest stable step (s), ᶜ = search stopped by its time cap (the bracket found by then) · ×FE = over forward Euler's · θ*/ω_max = linear-theory limit · err/time/steps/newton at the default h · capped = stopped by a wall-time cap, not measured (not a failure) · pareto = points on the case's work-precision front");
    if !report.cost_growth.is_empty() {
        let _ = writeln!(out, "\n── cost growth: time per step vs particles, damped cloth, h = 0.01 s ──");
        for g in &report.cost_growth {
            let pts: Vec<String> = g
                .points
                .iter()
                .map(|p| match &p.failure {
                    None if p.capped => format!("{}: capped", p.particles),
                    None => {
                        format!("{}: {} ({:.1} newton)", p.particles, time_cell(p.time_per_step), p.newton_per_step)
                    }
                    Some(_) => format!("{}: failed", p.particles),
                })
                .collect();
            let fit = g.fit.map_or("-".into(), |f| format!("∝ N^{:.2} (R² {:.3})", f.exponent, f.r_squared));
            let _ = writeln!(out, "   {:<26} {fit:<22} {}", g.integrator, pts.join(" · "));
        }
    }
    let _ = writeln!(out, "\n── checks ──");
    for ch in &report.checks {
        let mark = match ch.passed {
            Some(true) => "PASS",
            Some(false) => "FAIL",
            None => "SKIP",
        };
        let _ = writeln!(out, "   [{mark}] {} — {}", ch.claim, ch.detail);
    }
    out
}
