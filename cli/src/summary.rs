//! The run summary printed to stdout.

use std::io::{self, Write};

use stiff::scene::Num;

use crate::output::{Energy, RunReport};

fn energy_row(w: &mut impl Write, label: &str, e: &Energy) -> io::Result<()> {
    writeln!(w, "  {label:<12}{:>14.6e}{:>14.6e}{:>14.6e}{:>14.6e}", e.kinetic, e.potential, e.dissipated, e.balance)
}

/// Names what the balance change is: energy the scheme removed (numerical dissipation) or
/// added, beyond what the forces dissipated, in J and as a fraction of the energy scale and
/// of the mechanical energy lost.
fn numerical_dissipation(w: &mut impl Write, r: &RunReport, change: f64, scale: f64) -> io::Result<()> {
    let (start, end) = (&r.energy_start, &r.energy);
    let by_forces = end.dissipated - start.dissipated;
    let mechanical_loss = (start.kinetic + start.potential) - (end.kinetic + end.potential);
    let percent = |x: f64, of: f64| if of > 0.0 { format!("{:.1} %", 100.0 * x / of) } else { "-".into() };
    let verb = if change <= 0.0 { "removed" } else { "added" };
    write!(
        w,
        "  numerical    the scheme {verb} {:.3e} J ({} of |kinetic| + |potential|); the forces dissipated {by_forces:.3e} J",
        change.abs(),
        percent(change.abs(), scale)
    )?;
    if change < 0.0 && mechanical_loss > 0.0 {
        write!(w, "; the scheme's share of the mechanical energy lost: {}", percent(-change, mechanical_loss))?;
    }
    writeln!(w)
}

/// Prints scene, integrator, work done, energy at start and end, extent and solver counters.
pub fn print(r: &RunReport, w: &mut impl Write) -> io::Result<()> {
    let c = &r.counts;
    let s = &r.stats;
    writeln!(
        w,
        "scene        {}: {}D, {} particles ({} free, {} pinned, {} kinematic), {} forces",
        r.scene, r.dimension, c.particles, c.free, c.pinned, c.kinematic, c.forces
    )?;
    match (&r.adaptive, r.dt) {
        (None, dt) => {
            let dt = Num(dt.unwrap_or(f64::NAN));
            writeln!(w, "integrator   {}, dt = {dt} s, t_end = {} s", r.integrator, Num(r.t_end))?
        }
        (Some(a), _) => {
            writeln!(
                w,
                "integrator   {}, adaptive: rtol = {:e}, atol = {:e}, t_end = {} s",
                r.integrator,
                a.rtol,
                a.atol,
                Num(r.t_end)
            )?;
            // Without an accepted step the range is empty (it printed "h from inf to 0").
            let range = if a.accepted > 0 {
                format!("h from {:.3e} to {:.3e} s", a.smallest_step, a.largest_step)
            } else {
                "no step accepted".to_string()
            };
            writeln!(
                w,
                "adaptive     {} accepted, {} rejected, {} Newton failures, {} non-finite; {range}",
                a.accepted, a.rejected, a.newton_failures, a.non_finite_failures
            )?;
        }
    }
    let per_step = if s.steps > 0 { s.wall_time_s / s.steps as f64 } else { 0.0 };
    writeln!(
        w,
        "run          {} steps in {:.3} s ({:.2} µs per step), {} force evaluations",
        s.steps,
        s.wall_time_s,
        per_step * 1e6,
        s.force_evaluations
    )?;
    let jacobian = s.newton_jacobian.as_ref().map_or(String::new(), |j| format!(", {j} Jacobian"));
    writeln!(
        w,
        "newton       {} iterations ({:.2} per step{jacobian}), {} factorizations, {} factorization reuses",
        s.newton_iterations, s.newton_iterations_per_step, s.factorizations, s.factorization_reuses
    )?;
    if s.step_halvings > 0 {
        writeln!(
            w,
            "  halvings   {} step halvings (a step Newton, the step check or the energy guard refused, retried in halves)",
            s.step_halvings
        )?;
    }
    if s.unconverged_solves > 0 {
        writeln!(
            w,
            "  budget     {} solves stopped at their iteration budget (last residual {:.3e} m/s, tolerance {:.3e})",
            s.unconverged_solves, s.last_residual, s.last_residual_tolerance
        )?;
    }
    if s.budget_extensions > 0 {
        writeln!(
            w,
            "  budget     {} steps refused by the energy guard continued for another budget",
            s.budget_extensions
        )?;
    }
    if s.budget_restarts > 0 {
        writeln!(
            w,
            "  budget     {} BDF2 steps refused by the energy guard retried as backward Euler",
            s.budget_restarts
        )?;
    }
    writeln!(w, "energy [J]    {:>14}{:>14}{:>14}{:>14}", "kinetic", "potential", "dissipated", "balance")?;
    energy_row(w, "t = 0", &r.energy_start)?;
    energy_row(w, &format!("t = {}", Num(r.t)), &r.energy)?;
    let change = r.energy.balance - r.energy_start.balance;
    let scale = [r.energy_start, r.energy].iter().map(|e| e.kinetic.abs() + e.potential.abs()).fold(0.0, f64::max);
    let relative = if scale > 0.0 { change / scale } else { 0.0 };
    writeln!(w, "  balance change {change:+.3e} J ({relative:+.2e} of |kinetic| + |potential|)")?;
    numerical_dissipation(w, r, change, scale)?;
    if r.energy.external_work != 0.0 || r.energy_start.external_work != 0.0 {
        writeln!(w, "  external work {:.6e} J", r.energy.external_work)?;
    }
    if r.max_abs_x < 1e9 {
        writeln!(w, "max |x|      {:.6} m", r.max_abs_x)?;
    } else {
        writeln!(w, "max |x|      {:.6e} m", r.max_abs_x)?;
    }
    if let Some(error) = &r.error {
        writeln!(
            w,
            "status       failed at t = {} s (the state above is the last one that passed the checks)",
            Num(r.t)
        )?;
        writeln!(w, "             {error}")?;
    }
    if !r.history.is_empty() {
        writeln!(
            w,
            "history {:>12}{:>14}{:>14}{:>14}{:>14}{:>12}",
            "t", "kinetic", "potential", "dissipated", "balance", "max |x|"
        )?;
        for h in &r.history {
            let e = &h.energy;
            writeln!(
                w,
                "        {:>12.6}{:>14.6e}{:>14.6e}{:>14.6e}{:>14.6e}{:>12.6}",
                h.t, e.kinetic, e.potential, e.dissipated, e.balance, h.max_abs_x
            )?;
        }
    }
    Ok(())
}
