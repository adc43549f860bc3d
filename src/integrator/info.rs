//! What a scheme is, as data on its type: name, order, error estimate, implicitness, stability
//! class and its step map on the linear test problem. The registry
//! ([`super::IntegratorKind`]), the benchmark suite and [`crate::analysis`] read these facts
//! instead of matching scheme names.

/// A 2×2 step matrix in the coordinates (x, h·v), given q = h²ω² and s = h·c, of a partitioned
/// scheme on x'' + c·x' + ω²x = 0.
pub type StepMatrixFn = fn(q: f64, s: f64) -> [[f64; 2]; 2];

/// How a scheme's step map acts on the linear test problem y' = λy (or its real 2-D form
/// x'' + c·x' + ω²x = 0 with eigenvalues λ, λ̄). Plain data: [`crate::analysis`] evaluates
/// spectral radii, energy factors and stability limits from it.
#[derive(Clone, Copy, Debug)]
pub enum StabilityModel {
    /// One-step scheme with R(z) = P(z)/Q(z); coefficients lowest degree first.
    Rational {
        /// P.
        numerator: &'static [f64],
        /// Q.
        denominator: &'static [f64],
    },
    /// Two-step linear multistep scheme Σ αⱼ ξʲ = z Σ βⱼ ξʲ (j = 0, 1, 2).
    TwoStep {
        /// α₀, α₁, α₂.
        alpha: [f64; 3],
        /// β₀, β₁, β₂.
        beta: [f64; 3],
    },
    /// Partitioned second-order scheme given by its step matrix.
    Partitioned(StepMatrixFn),
}

/// How much of a step is solved implicitly.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Implicitness {
    /// Forces are evaluated at known states only.
    Explicit,
    /// One linear solve with the Jacobian per stage, no iteration (linearized backward Euler,
    /// Rosenbrock methods): the stability class holds for linear forces; on nonlinear ones it
    /// is that of the linearization.
    LinearlyImplicit,
    /// A nonlinear system per step (or stage), solved by Newton to a tolerance.
    Implicit,
}

impl Implicitness {
    /// True unless explicit (a linear system is solved every step).
    pub fn is_implicit(self) -> bool {
        self != Self::Explicit
    }
}

/// Stability class on y' = λy, Re λ ≤ 0 (Hairer & Wanner, *Solving ODEs II*, §IV.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stability {
    /// Stable only for h·|λ| below a bound (every explicit scheme); the bound follows from the
    /// [`StabilityModel`] where the scheme has one.
    Conditional,
    /// A-stable: bounded for every h > 0, but stiff modes are not damped (|R(−∞)| = 1).
    AStable,
    /// L-stable: A-stable with R(z) → 0 as z → −∞, so stiff modes are damped out in one step.
    LStable,
    /// A(α)-stable: |R(z)| ≤ 1 on the sector |arg(−z)| ≤ α of the left half-plane, but not on
    /// all of it — modes near the imaginary axis at moderate |z| can grow (the BDF/NDF of orders
    /// 3–5: Hairer & Wanner II, §V.2; Shampine & Reichelt 1997, Table 1). `degrees` is α rounded
    /// down, for the highest order the scheme may use.
    AAlpha {
        /// α in whole degrees, rounded down (0 < α < 90).
        degrees: u8,
    },
}

/// The facts about a scheme that tools need without running it.
#[derive(Clone, Copy, Debug)]
pub struct SchemeInfo {
    /// Name on the command line and in scene files (kebab-case, unique in the registry).
    pub name: &'static str,
    /// Global order of accuracy p of the solution it propagates. A scheme that chooses its
    /// order during a run states on its type the highest it uses (`vbdf`: 5) and its current
    /// one through [`super::Scheme::info`]; a composite ([`super::Auto`]) states the least
    /// of its partners' highest orders.
    pub order: usize,
    /// Order k of its own local error estimate (err ∝ h^k, the controller's exponent 1/k), or
    /// `None`: error control then estimates by step doubling
    /// ([`crate::integrator::adaptive::StepDoubling`]).
    pub estimate_order: Option<usize>,
    /// Explicit, linearly implicit or implicit.
    pub implicitness: Implicitness,
    /// Stability class (a composite's: the weakest its stiff partners have).
    pub stability: Stability,
    /// Step map on the linear test problem, where it has a closed form here.
    pub linear_model: Option<StabilityModel>,
    /// Made for error control (embedded pairs, ESDIRK): the quick benchmark suite runs it only
    /// error-controlled, not in its fixed-step phases.
    pub made_for_error_control: bool,
}

impl SchemeInfo {
    /// An explicit scheme of order `order` without error estimate.
    pub const fn explicit(name: &'static str, order: usize, linear_model: Option<StabilityModel>) -> Self {
        Self {
            name,
            order,
            estimate_order: None,
            implicitness: Implicitness::Explicit,
            stability: Stability::Conditional,
            linear_model,
            made_for_error_control: false,
        }
    }

    /// True when a linear system is solved every step.
    pub fn is_implicit(&self) -> bool {
        self.implicitness.is_implicit()
    }
}
