use super::ErrorNorm;

/// The starting step of Hairer, Nørsett & Wanner (*Solving ODEs I*, §II.4, "Starting step
/// size"), in the error norm: with d₀ = ‖y₀‖, d₁ = ‖F₀‖, h₀ = 0.01·d₀/d₁ (10⁻⁶ when either is
/// below 10⁻⁵), one explicit Euler step to y₀ + h₀F₀, d₂ = ‖F(y₀ + h₀F₀) − F₀‖/h₀ and
/// h₁ = (0.01/max(d₁, d₂))^(1/k): h = min(100·h₀, h₁). One evaluation of F (F₀ is given).
/// `rhs(t, y, out)` evaluates F; `work` needs two vectors of y's length.
pub fn starting_step(
    norm: &ErrorNorm,
    k: usize,
    t0: f64,
    y0: &[f64],
    f0: &[f64],
    work: (&mut [f64], &mut [f64]),
    mut rhs: impl FnMut(f64, &[f64], &mut [f64]),
) -> f64 {
    let (y1, f1) = work;
    let d0 = norm.rms(y0, y0, y0);
    let d1 = norm.rms(f0, y0, y0);
    // d0/d1 is not finite when both norms overflow (a tolerance near zero, e.g. atol 1e-300).
    let h0 = if d0 < 1e-5 || d1 < 1e-5 || !(d0 / d1).is_finite() { 1e-6 } else { 0.01 * d0 / d1 };
    for i in 0..y0.len() {
        y1[i] = y0[i] + h0 * f0[i];
    }
    rhs(t0 + h0, y1, f1);
    for i in 0..y0.len() {
        f1[i] -= f0[i];
    }
    let d2 = norm.rms(f1, y0, y0) / h0;
    let big = d1.max(d2);
    let h1 = if !big.is_finite() {
        h0 * 1e-3
    } else if big <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / big).powf(1.0 / k.max(1) as f64)
    };
    (100.0 * h0).min(h1)
}
