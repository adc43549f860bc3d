//! The initial guess of an implicit step's Newton solve.

/// Where Newton starts an implicit step's end-of-step velocities v₁.
///
/// Newton converges quadratically only near the root; at animation step sizes (h²k/m ≫ 1)
/// a guess far from it costs iterations of global phase. Backward Euler's root is the
/// minimizer of the incremental potential, which moves smoothly with t when the motion is
/// smooth, so extrapolating the last steps predicts it better than v₀ does — and worse
/// when the velocity change alternates from step to step (undamped stiff modes that BE
/// resolves poorly). Measured in `examples/newton_counts` (docs/newton-counts.txt).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Predictor {
    /// v⁽⁰⁾ = v₀, the velocity at the start of the step (the default).
    #[default]
    Start,
    /// v⁽⁰⁾ = v₀ + θ·h·ā with ā = (v₀ − v₋₁)/h₋₁ the mean acceleration of the last accepted
    /// step (linear extrapolation of v(t) for θ = 1; the start guess when there is no such
    /// step, e.g. after a reset, a failed step or an edited state).
    Extrapolate {
        /// The fraction θ ∈ [0, 1] of the extrapolated velocity change.
        theta: f64,
    },
}

impl Predictor {
    /// Linear extrapolation of v(t) from the last step (θ = 1).
    pub const LINEAR: Predictor = Predictor::Extrapolate { theta: 1.0 };
}
