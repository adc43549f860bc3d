//! CSV output: one row per measured point (every number of the work-precision sweeps with the
//! stability result of its case and integrator).

use std::fmt::Write;

use super::report::SuiteReport;

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:e}"))
}

/// The header and rows.
pub fn render(report: &SuiteReport) -> String {
    let mut out = String::from(
        "case,integrator,implicit,order,point,h,steps,force_evaluations,newton_iterations,factorizations,time_s,repeats,\
         error_max_m,error_rms_m,pareto,failure,h_stable,h_unstable,stability_kind,ratio_to_fe,ratio_bound,analytic_limit_s,\
         rtol,rejected,capped\n",
    );
    for c in &report.cases {
        for r in &c.results {
            let (stable, unstable, kind) = match r.stability.limit {
                super::stability::StableStep::AtLeast { h } => (Some(h), None, "at-least"),
                super::stability::StableStep::Between { stable, unstable } => (Some(stable), Some(unstable), "between"),
                super::stability::StableStep::Below { h } => (None, Some(h), "below"),
            };
            let analytic = match r.analytic_limit {
                Some(super::report::AnalyticLimit::Step { h, .. }) => Some(h),
                _ => None,
            };
            for (label, p) in std::iter::once(("default", &r.default_point)).chain(r.sweep.iter().map(|p| ("sweep", p)))
            {
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{:e},{},{},{},{},{:e},{},{},{},{},\"{}\",{},{},{},{},{},{},,,{}",
                    c.name,
                    r.integrator,
                    r.implicit,
                    r.order,
                    label,
                    p.h,
                    p.steps,
                    p.force_evaluations,
                    p.newton_iterations,
                    p.factorizations,
                    p.time,
                    p.repeats,
                    opt(p.error.map(|e| e.max)),
                    opt(p.error.map(|e| e.rms)),
                    p.pareto,
                    p.failure.clone().unwrap_or_default().replace('"', "'"),
                    opt(stable),
                    opt(unstable),
                    kind,
                    opt(r.ratio_to_forward_euler.map(|x| x.value)),
                    r.ratio_to_forward_euler.map_or(String::new(), |x| format!("{:?}", x.bound).to_lowercase()),
                    opt(analytic),
                    p.capped,
                );
            }
        }
        for a in &c.adaptive {
            for p in &a.points {
                let _ = writeln!(
                    out,
                    "{},{},{},{},rtol,{:e},{},{},{},{},{:e},{},{},{},{},\"{}\",,,,,,,{},{},{}",
                    c.name,
                    a.integrator,
                    a.implicit,
                    a.order,
                    p.h,
                    p.steps,
                    p.force_evaluations,
                    p.newton_iterations,
                    p.factorizations,
                    p.time,
                    p.repeats,
                    opt(p.error.map(|e| e.max)),
                    opt(p.error.map(|e| e.rms)),
                    p.pareto,
                    p.failure.clone().unwrap_or_default().replace('"', "'"),
                    opt(p.rtol),
                    p.rejected.map_or(String::new(), |r| r.to_string()),
                    p.capped,
                );
            }
        }
    }
    out
}
