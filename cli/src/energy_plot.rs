//! Energy against time as SVG (plotters): the curves of `stiff run --plot`, of
//! `stiff render --compare` and of the suite's energy cases, with a y-range that blown-up
//! runs do not set.

use std::path::Path;

use plotters::prelude::*;

/// One curve of an energy plot.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// (t, value) points.
    pub points: Vec<(f64, f64)>,
    /// Line colour.
    pub color: RGBColor,
    /// When the run stopped early (a failed step), its time: marked with a cross.
    pub ended_at: Option<f64>,
}

/// Largest |value| of a curve's finite points.
fn magnitude(c: &Curve) -> f64 {
    c.points.iter().map(|p| p.1).filter(|v| v.is_finite()).fold(0.0, |m, v| m.max(v.abs()))
}

/// Factor by which a curve's largest |value| may exceed the smallest curve's before it counts
/// as blown up and is left out of the y-range.
pub const BLOWN_UP_FACTOR: f64 = 100.0;

/// Which curves set the y-range: those whose largest |value| stays within
/// [`BLOWN_UP_FACTOR`] × the smallest such magnitude over curves that have points (the best
/// behaved run sets the scale), and that have only finite values. When every curve qualifies
/// or none does, all finite points count.
pub fn scale_setting(curves: &[Curve]) -> Vec<bool> {
    let reference = curves.iter().filter(|c| !c.points.is_empty()).map(magnitude).fold(f64::INFINITY, f64::min);
    let floor = curves.iter().map(magnitude).fold(0.0, f64::max) * 1e-12;
    let reference = reference.max(floor);
    let keep: Vec<bool> = curves
        .iter()
        .map(|c| c.points.iter().all(|p| p.1.is_finite()) && magnitude(c) <= BLOWN_UP_FACTOR * reference.max(1e-300))
        .collect();
    if keep.iter().any(|&k| k) {
        keep
    } else {
        vec![true; curves.len()]
    }
}

/// The y-range of the curves that set the scale, padded by 5 % (or ±1 around a constant).
pub fn y_range(curves: &[Curve]) -> (f64, f64) {
    let keep = scale_setting(curves);
    let (lo, hi) = curves
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .flat_map(|(c, _)| c.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
    (lo - pad, hi + pad)
}

/// Tick labels with at most four significant digits, so they fit the label area.
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        format!("{}", (v * 1e4).round() / 1e4)
    } else {
        format!("{v:.2e}")
    }
}

/// Draws `curves` against t on [0, t_end]. Curves that blew up (see [`scale_setting`]) are
/// drawn clipped to the range, and their legend says so; a run that ended early gets a cross
/// at its last point.
pub fn draw(path: &Path, title: &str, y_desc: &str, t_end: f64, curves: &[Curve]) -> Result<(), String> {
    let e = |err: &dyn std::fmt::Debug| format!("{}: {err:?}", path.display());
    let (lo, hi) = y_range(curves);
    let keep = scale_setting(curves);
    let t_end = if t_end > 0.0 && t_end.is_finite() { t_end } else { 1.0 };
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..t_end, lo..hi)
        .map_err(|x| e(&x))?;
    chart.configure_mesh().x_desc("t (s)").y_desc(y_desc).y_label_formatter(&tick).draw().map_err(|x| e(&x))?;
    for (c, &sets_scale) in curves.iter().zip(&keep) {
        let color = c.color;
        // Split at points outside the range, so a clipped curve does not draw a vertical wall.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &(t, v) in &c.points {
            if v.is_finite() && v >= lo && v <= hi {
                runs.last_mut().expect("one run").push((t, v));
            } else if !runs.last().expect("one run").is_empty() {
                runs.push(Vec::new());
            }
        }
        let mut label = c.label.clone();
        if !sets_scale {
            let leaves = c.points.iter().find(|p| !(p.1.is_finite() && p.1 >= lo && p.1 <= hi)).map(|p| p.0);
            label += &match leaves {
                Some(t) => format!(" (blew up: leaves the plot at t = {t:.3} s)"),
                None => " (blew up)".into(),
            };
        } else if let Some(t) = c.ended_at {
            label += &format!(" (stopped at t = {t:.3} s)");
        }
        let mut first = true;
        for run in runs.into_iter().filter(|r| !r.is_empty()) {
            let series = chart.draw_series(LineSeries::new(run, color.stroke_width(2))).map_err(|x| e(&x))?;
            if first {
                series
                    .label(label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                first = false;
            }
        }
        if c.ended_at.is_some() {
            if let Some(&(t, v)) = c.points.iter().rev().find(|p| p.1.is_finite() && p.1 >= lo && p.1 <= hi) {
                chart.draw_series(std::iter::once(Cross::new((t, v), 6, color.stroke_width(2)))).map_err(|x| e(&x))?;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(values: &[f64]) -> Curve {
        Curve {
            label: String::new(),
            points: values.iter().enumerate().map(|(i, &v)| (i as f64, v)).collect(),
            color: BLACK,
            ended_at: None,
        }
    }

    #[test]
    fn blown_up_curves_do_not_set_the_range() {
        let curves = [curve(&[0.0, -1.0, -2.0]), curve(&[0.0, -1.5, -2.5]), curve(&[0.0, 1e6, 1e15])];
        assert_eq!(scale_setting(&curves), vec![true, true, false]);
        let (lo, hi) = y_range(&curves);
        assert!(lo > -3.0 && hi < 1.0, "({lo}, {hi})");
        // A curve that went non-finite is left out too.
        let curves = [curve(&[1.0, 0.5]), curve(&[1.0, f64::NAN])];
        assert_eq!(scale_setting(&curves), vec![true, false]);
    }
}
