//! SVG plots of a suite report (plotters, SVG backend): work-precision per case, largest
//! stable step against stiffness per sweep family, energy against time and phase portraits of
//! the energy cases, stability regions in the complex hλ-plane, and cost growth.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use stiff::analysis::{Complex, StabilityModel};
use stiff::bench::report::{CaseReport, SuiteReport};
use stiff::bench::{BenchError, SweepFamily};
use stiff::integrator::IntegratorKind;

fn plot_err<E: std::fmt::Debug>(path: &Path) -> impl Fn(E) -> BenchError + '_ {
    move |e| BenchError::Plot { path: path.to_path_buf(), message: format!("{e:?}") }
}

/// A color per integrator, stable across plots (index in the registry).
fn color_of(name: &str) -> RGBColor {
    let i = IntegratorKind::ALL.iter().position(|k| k.name() == name).unwrap_or(IntegratorKind::ALL.len());
    let c = Palette99::pick(i).to_rgba();
    RGBColor(c.0, c.1, c.2)
}

/// (lo, hi) of positive finite values, widened to whole decades.
fn log_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    (lo <= hi).then(|| (10f64.powf(lo.log10().floor()), 10f64.powf(hi.log10().ceil().max(lo.log10().floor() + 1.0))))
}

/// Work-precision diagram of one case: max position error at T against median wall time.
fn work_precision(case: &CaseReport, path: &Path) -> Result<bool, BenchError> {
    let pts = |r: &stiff::bench::report::IntegratorReport| -> Vec<(f64, f64, bool)> {
        let mut v: Vec<_> = std::iter::once(&r.default_point)
            .chain(&r.sweep)
            .filter_map(|p| p.error.map(|e| (p.time, e.max, p.pareto)))
            .filter(|(t, e, _)| *t > 0.0 && *e > 0.0 && e.is_finite() && *e < 1e3)
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    let adaptive_pts = |a: &stiff::bench::report::AdaptiveReport| -> Vec<(f64, f64, bool)> {
        let mut v: Vec<_> = a
            .points
            .iter()
            .filter_map(|p| p.error.map(|e| (p.time, e.max, p.pareto)))
            .filter(|(t, e, _)| *t > 0.0 && *e > 0.0 && e.is_finite() && *e < 1e3)
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    let all: Vec<(f64, f64, bool)> =
        case.results.iter().flat_map(pts).chain(case.adaptive.iter().flat_map(adaptive_pts)).collect();
    let (Some(xr), Some(yr)) = (log_range(all.iter().map(|p| p.0)), log_range(all.iter().map(|p| p.1))) else {
        return Ok(false);
    };
    let e = plot_err(path);
    let root = SVGBackend::new(path, (900, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("work-precision: {} (T = {} s)", case.name, case.horizon), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc("median wall time of the run (s)")
        .y_desc("max position error at T (m)")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(&e)?;
    for r in &case.results {
        let p = pts(r);
        if p.is_empty() {
            continue;
        }
        let color = color_of(&r.integrator);
        chart
            .draw_series(LineSeries::new(p.iter().map(|q| (q.0, q.1)), color.stroke_width(2)))
            .map_err(&e)?
            .label(r.integrator.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        chart.draw_series(p.iter().map(|q| Circle::new((q.0, q.1), 3, color.filled()))).map_err(&e)?;
    }
    for a in &case.adaptive {
        let p = adaptive_pts(a);
        if p.is_empty() {
            continue;
        }
        let color = color_of(&a.integrator);
        chart
            .draw_series(LineSeries::new(p.iter().map(|q| (q.0, q.1)), color.stroke_width(1)))
            .map_err(&e)?
            .label(format!("{} (rtol sweep)", a.integrator))
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 5, color.filled()));
        chart.draw_series(p.iter().map(|q| TriangleMarker::new((q.0, q.1), 5, color.filled()))).map_err(&e)?;
    }
    let front: Vec<(f64, f64)> = all.iter().filter(|p| p.2).map(|p| (p.0, p.1)).collect();
    chart
        .draw_series(front.iter().map(|&q| Circle::new(q, 7, BLACK.stroke_width(2))))
        .map_err(&e)?
        .label("Pareto front")
        .legend(|(x, y)| Circle::new((x + 10, y), 6, BLACK.stroke_width(2)));
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(true)
}

/// Largest stable step against stiffness for one sweep family, with 2/ω_max on the chain.
fn stable_vs_stiffness(report: &SuiteReport, family: SweepFamily, path: &Path) -> Result<bool, BenchError> {
    let cases: Vec<&CaseReport> = report.cases.iter().filter(|c| c.sweep.is_some_and(|s| s.0 == family)).collect();
    if cases.len() < 2 {
        return Ok(false);
    }
    let k_of = |c: &CaseReport| c.sweep.map_or(f64::NAN, |s| s.1);
    let ys = cases.iter().flat_map(|c| c.results.iter().map(|r| r.stability.limit.value()).chain(c.two_over_omega_max));
    // A family whose searches were all capped (a spent budget) has nothing to draw.
    let (Some(xr), Some(yr)) = (log_range(cases.iter().map(|c| k_of(c))), log_range(ys)) else {
        return Ok(false);
    };
    let e = plot_err(path);
    let root = SVGBackend::new(path, (900, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("largest stable step vs stiffness: {}", family.name()), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc("spring stiffness k (N/m)")
        .y_desc("largest stable h (s); ▲ = stable at h_max, ▼ = below the smallest h tried")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(&e)?;
    let names: Vec<String> = cases[0].results.iter().map(|r| r.integrator.clone()).collect();
    for name in names {
        let color = color_of(&name);
        let pts: Vec<(f64, f64, &stiff::bench::stability::StableStep)> = cases
            .iter()
            .filter_map(|c| {
                c.results
                    .iter()
                    .find(|r| r.integrator == name)
                    .map(|r| (k_of(c), r.stability.limit.value(), &r.stability.limit))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), color.stroke_width(2)))
            .map_err(&e)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        chart
            .draw_series(pts.iter().map(|p| {
                let style = color.filled();
                match p.2 {
                    stiff::bench::stability::StableStep::AtLeast { .. } => {
                        TriangleMarker::new((p.0, p.1), 7, style).into_dyn()
                    }
                    stiff::bench::stability::StableStep::Below { .. } => {
                        Cross::new((p.0, p.1), 6, color.stroke_width(2)).into_dyn()
                    }
                    _ => Circle::new((p.0, p.1), 3, style).into_dyn(),
                }
            }))
            .map_err(&e)?;
    }
    let analytic: Vec<(f64, f64)> = cases.iter().filter_map(|c| c.two_over_omega_max.map(|b| (k_of(c), b))).collect();
    if !analytic.is_empty() {
        chart
            .draw_series(LineSeries::new(analytic, BLACK.stroke_width(1)))
            .map_err(&e)?
            .label("2/ω_max (chain formula)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(true)
}

/// Mechanical energy against time per integrator; blown-up runs do not set the y-range
/// ([`crate::energy_plot::scale_setting`]).
fn energy_vs_time(case: &CaseReport, path: &Path) -> Result<bool, BenchError> {
    let curves: Vec<crate::energy_plot::Curve> = case
        .results
        .iter()
        .filter_map(|r| r.energy.as_ref())
        .map(|s| crate::energy_plot::Curve {
            label: s.integrator.clone(),
            points: s.times.iter().copied().zip(s.energy.iter().copied()).collect(),
            color: color_of(&s.integrator),
            ended_at: s.failure.as_ref().and_then(|_| s.times.last().copied()),
        })
        .collect();
    if curves.is_empty() {
        return Ok(false);
    }
    let title = format!("energy K + U vs time: {} (h = {} s)", case.name, case.default_h);
    crate::energy_plot::draw(path, &title, "K + U (J)", case.horizon, &curves)
        .map_err(|message| BenchError::Plot { path: path.to_path_buf(), message })?;
    Ok(true)
}

fn panel_grid(n: usize) -> (usize, usize) {
    let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
    (n.div_ceil(cols).max(1), cols)
}

/// Phase portraits (x, v) of particle 0, one panel per integrator, with the exact orbit's range.
fn phase_portraits(case: &CaseReport, path: &Path) -> Result<bool, BenchError> {
    let series: Vec<_> = case
        .results
        .iter()
        .filter_map(|r| r.energy.as_ref().and_then(|e| e.phase.as_ref().map(|p| (&r.integrator, p))))
        .collect();
    if series.is_empty() {
        return Ok(false);
    }
    let e = plot_err(path);
    let root = SVGBackend::new(path, (1100, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let root = root
        .titled(
            &format!("phase portraits: {} (h = {} s, T = {} s)", case.name, case.default_h, case.horizon),
            ("sans-serif", 20),
        )
        .map_err(&e)?;
    let panels = root.split_evenly(panel_grid(series.len()));
    for ((name, pts), area) in series.iter().zip(panels.iter()) {
        let r = 1.6;
        let mut chart = ChartBuilder::on(area)
            .caption(name.as_str(), ("sans-serif", 15))
            .margin(6)
            .x_label_area_size(25)
            .y_label_area_size(35)
            .build_cartesian_2d(-r..r, -r..r)
            .map_err(&e)?;
        chart.configure_mesh().x_labels(5).y_labels(5).draw().map_err(&e)?;
        let color = color_of(name);
        let clipped = pts
            .iter()
            .take_while(|p| p[0].abs() < 10.0 * r && p[1].abs() < 10.0 * r)
            .map(|p| (p[0].clamp(-r, r), p[1].clamp(-r, r)));
        chart.draw_series(LineSeries::new(clipped, color.stroke_width(1))).map_err(&e)?;
        let circle = (0..=200).map(|i| {
            let a = i as f64 / 200.0 * std::f64::consts::TAU;
            (a.cos(), -a.sin())
        });
        chart.draw_series(LineSeries::new(circle, BLACK.mix(0.3))).map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(true)
}

/// Regions ρ(hλ) ≤ 1 in the complex plane, one panel per scheme with a model.
fn stability_regions(path: &Path) -> Result<bool, BenchError> {
    let models: Vec<(IntegratorKind, StabilityModel)> =
        IntegratorKind::ALL.iter().filter_map(|&k| StabilityModel::for_kind(k).map(|m| (k, m))).collect();
    let e = plot_err(path);
    let root = SVGBackend::new(path, (1200, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let root = root
        .titled(
            "stability regions: ρ(z) ≤ 1 (shaded), z = hλ; partitioned schemes on the pair (λ, λ̄)",
            ("sans-serif", 18),
        )
        .map_err(&e)?;
    let panels = root.split_evenly(panel_grid(models.len()));
    let (re, im) = ((-6.0, 3.0), (-4.0, 4.0));
    let (nx, ny) = (180usize, 160usize);
    let (dx, dy) = ((re.1 - re.0) / nx as f64, (im.1 - im.0) / ny as f64);
    for ((kind, model), area) in models.iter().zip(panels.iter()) {
        let mut chart = ChartBuilder::on(area)
            .caption(kind.name(), ("sans-serif", 15))
            .margin(6)
            .x_label_area_size(25)
            .y_label_area_size(30)
            .build_cartesian_2d(re.0..re.1, im.0..im.1)
            .map_err(&e)?;
        chart.configure_mesh().x_labels(7).y_labels(5).disable_mesh().draw().map_err(&e)?;
        let color = color_of(kind.name());
        // Run-length rectangles per row keep the SVG small.
        let mut rects = Vec::new();
        for j in 0..ny {
            let y = im.0 + (j as f64 + 0.5) * dy;
            let mut start: Option<usize> = None;
            for i in 0..=nx {
                let stable =
                    i < nx && model.spectral_radius(Complex::new(re.0 + (i as f64 + 0.5) * dx, y)) <= 1.0 + 1e-9;
                match (stable, start) {
                    (true, None) => start = Some(i),
                    (false, Some(s)) => {
                        rects.push(((re.0 + s as f64 * dx, y - dy / 2.0), (re.0 + i as f64 * dx, y + dy / 2.0)));
                        start = None;
                    }
                    _ => {}
                }
            }
        }
        chart
            .draw_series(rects.into_iter().map(|(a, b)| Rectangle::new([a, b], color.mix(0.45).filled())))
            .map_err(&e)?;
        chart.draw_series(LineSeries::new([(re.0, 0.0), (re.1, 0.0)], BLACK.mix(0.6))).map_err(&e)?;
        chart.draw_series(LineSeries::new([(0.0, im.0), (0.0, im.1)], BLACK.mix(0.6))).map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(true)
}

/// Time per step against particle count, log-log, with the fitted exponents.
fn cost_growth(report: &SuiteReport, path: &Path) -> Result<bool, BenchError> {
    let all: Vec<(f64, f64)> = report
        .cost_growth
        .iter()
        .flat_map(|g| g.points.iter().filter(|p| p.failure.is_none()).map(|p| (p.particles as f64, p.time_per_step)))
        .collect();
    let (Some(xr), Some(yr)) = (log_range(all.iter().map(|p| p.0)), log_range(all.iter().map(|p| p.1))) else {
        return Ok(false);
    };
    let e = plot_err(path);
    let root = SVGBackend::new(path, (900, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("cost growth: time per step vs particles (damped cloth, h = 0.01 s)", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc("particles")
        .y_desc("median time per step (s)")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(&e)?;
    for g in &report.cost_growth {
        let color = color_of(&g.integrator);
        let pts: Vec<(f64, f64)> =
            g.points.iter().filter(|p| p.failure.is_none()).map(|p| (p.particles as f64, p.time_per_step)).collect();
        let label = match g.fit {
            Some(f) => format!("{} (∝ N^{:.2})", g.integrator, f.exponent),
            None => g.integrator.clone(),
        };
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(&e)?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        chart.draw_series(pts.into_iter().map(|q| Circle::new(q, 3, color.filled()))).map_err(&e)?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(true)
}

/// Writes every plot the report has data for into `dir`; returns the files written.
pub fn write_plots(report: &SuiteReport, dir: &Path) -> Result<Vec<PathBuf>, BenchError> {
    let mut files = Vec::new();
    let mut keep = |drawn: bool, path: PathBuf| {
        if drawn {
            files.push(path);
        }
    };
    for c in &report.cases {
        let p = dir.join(format!("work_precision_{}.svg", c.name));
        keep(work_precision(c, &p)?, p);
        if c.results.iter().any(|r| r.energy.is_some()) {
            let p = dir.join(format!("energy_{}.svg", c.name));
            keep(energy_vs_time(c, &p)?, p);
            let p = dir.join(format!("phase_portraits_{}.svg", c.name));
            keep(phase_portraits(c, &p)?, p);
        }
    }
    for family in [SweepFamily::Chain, SweepFamily::Cloth] {
        let p = dir.join(format!("stable_step_vs_stiffness_{}.svg", family.name()));
        keep(stable_vs_stiffness(report, family, &p)?, p);
    }
    let p = dir.join("stability_regions.svg");
    keep(stability_regions(&p)?, p);
    let p = dir.join("cost_growth.svg");
    keep(cost_growth(report, &p)?, p);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stiff::bench::{run_suite, NoProgress, Suite, SuiteOptions};

    /// Regression: the full suite on a loaded machine capped every stability search of the
    /// cloth family, and the stiffness plot panicked on the empty range (exit 101 after 13
    /// minutes, the tables written but not printed).
    #[test]
    fn a_suite_whose_budget_ran_out_still_gets_its_plots() {
        let dir = std::env::temp_dir().join(format!("stiff-plots-spent-{}", std::process::id()));
        let mut opts = SuiteOptions::new(Suite::Full);
        opts.out_dir = dir.clone();
        opts.use_cache = false;
        opts.cost_sizes.clear();
        // Spent before the first reference step: every numerical reference is capped and
        // every case's runs are skipped.
        opts.time_budget = 1e-9;
        let report = run_suite(&opts, &NoProgress).unwrap();
        assert!(report.cases.iter().filter(|c| c.sweep.is_some()).count() >= 4);
        let files = write_plots(&report, &dir).unwrap();
        assert!(files.iter().all(|f| f.exists()), "{files:?}");
        let searched = report.cases.iter().flat_map(|c| &c.results).filter(|r| r.stability.limit.value().is_finite());
        assert_eq!(searched.count(), 0, "the budget was spent: no stability search ran");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
