use super::adaptive::explicit::{Dop853, Dopri5};
use super::adaptive::implicit::{Esdirk, Rosenbrock, VariableBdf};
use super::adaptive::{AdaptiveOptions, Auto};
use super::explicit::{ExplicitMidpoint, ForwardEuler, Rk4, SymplecticEuler, SymplecticEulerAdjoint, VelocityVerlet};
use super::implicit::{BackwardEuler, Bdf2, ImplicitMidpoint, LinearizedBackwardEuler, NewtonOptions};
use super::Integrator;

/// Every built-in scheme by name, for scene files, the CLI and the benchmark suite.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// [`ForwardEuler`].
    ForwardEuler,
    /// [`SymplecticEuler`] (velocity first).
    SymplecticEuler,
    /// [`SymplecticEulerAdjoint`] (position first).
    SymplecticEulerAdjoint,
    /// [`ExplicitMidpoint`].
    ExplicitMidpoint,
    /// [`Rk4`].
    Rk4,
    /// [`VelocityVerlet`].
    VelocityVerlet,
    /// [`Dopri5`] (Dormand–Prince 5(4); as a fixed step, its fifth-order formula).
    Dopri5,
    /// [`Dop853`] (Dormand–Prince 8(5,3); as a fixed step, its eighth-order formula).
    Dop853,
    /// [`BackwardEuler`].
    BackwardEuler,
    /// [`ImplicitMidpoint`].
    ImplicitMidpoint,
    /// [`Bdf2`].
    Bdf2,
    /// [`LinearizedBackwardEuler`].
    LinearizedBackwardEuler,
    /// TR-BDF2 ([`Esdirk::tr_bdf2`]).
    TrBdf2,
    /// ESDIRK3(2)4L\[2\]SA ([`Esdirk::esdirk3`]).
    Esdirk3,
    /// Rodas5P ([`Rosenbrock::rodas5p`]): Rosenbrock, order 5, no Newton iteration.
    Rodas5p,
    /// ROS34PW2 ([`Rosenbrock::ros34pw2`]): Rosenbrock W-method, order 3, no Newton iteration.
    Ros34pw2,
    /// Variable-order NDF/BDF 1–5 ([`VariableBdf::ndf`]).
    Vbdf,
    /// The automatic choice between an explicit pair and [`VariableBdf`] ([`Auto`]).
    Auto,
}

impl IntegratorKind {
    /// All schemes, explicit first.
    pub const ALL: &'static [IntegratorKind] = &[
        Self::ForwardEuler,
        Self::SymplecticEuler,
        Self::SymplecticEulerAdjoint,
        Self::ExplicitMidpoint,
        Self::Rk4,
        Self::VelocityVerlet,
        Self::Dopri5,
        Self::Dop853,
        Self::BackwardEuler,
        Self::ImplicitMidpoint,
        Self::Bdf2,
        Self::LinearizedBackwardEuler,
        Self::TrBdf2,
        Self::Esdirk3,
        Self::Rodas5p,
        Self::Ros34pw2,
        Self::Vbdf,
        Self::Auto,
    ];

    /// The command-line name (kebab-case).
    pub fn name(self) -> &'static str {
        match self {
            Self::ForwardEuler => "forward-euler",
            Self::SymplecticEuler => "symplectic-euler",
            Self::SymplecticEulerAdjoint => "symplectic-euler-adjoint",
            Self::ExplicitMidpoint => "explicit-midpoint",
            Self::Rk4 => "rk4",
            Self::VelocityVerlet => "velocity-verlet",
            Self::Dopri5 => "dopri5",
            Self::Dop853 => "dop853",
            Self::BackwardEuler => "backward-euler",
            Self::ImplicitMidpoint => "implicit-midpoint",
            Self::Bdf2 => "bdf2",
            Self::LinearizedBackwardEuler => "linearized-backward-euler",
            Self::TrBdf2 => "tr-bdf2",
            Self::Esdirk3 => "esdirk3",
            Self::Rodas5p => "rodas5p",
            Self::Ros34pw2 => "ros34pw2",
            Self::Vbdf => "vbdf",
            Self::Auto => "auto",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }

    /// Global order of accuracy.
    pub fn order(self) -> usize {
        match self {
            Self::ForwardEuler | Self::SymplecticEuler | Self::SymplecticEulerAdjoint => 1,
            Self::BackwardEuler | Self::LinearizedBackwardEuler => 1,
            Self::ExplicitMidpoint | Self::VelocityVerlet => 2,
            Self::ImplicitMidpoint | Self::Bdf2 | Self::TrBdf2 => 2,
            Self::Esdirk3 | Self::Ros34pw2 => 3,
            Self::Rodas5p | Self::Vbdf | Self::Auto => 5,
            Self::Rk4 => 4,
            Self::Dopri5 => 5,
            Self::Dop853 => 8,
        }
    }

    /// True for schemes with their own local error estimate (an embedded formula or a
    /// multistep predictor); the others get one by step doubling under error control (see
    /// [`crate::integrator::adaptive::embedded_scheme`]).
    pub fn has_embedded_estimate(self) -> bool {
        matches!(
            self,
            Self::Dopri5
                | Self::Dop853
                | Self::BackwardEuler
                | Self::Bdf2
                | Self::TrBdf2
                | Self::Esdirk3
                | Self::Rodas5p
                | Self::Ros34pw2
                | Self::Vbdf
                | Self::Auto
        )
    }

    /// True for schemes that solve a nonlinear system per step.
    pub fn is_implicit(self) -> bool {
        matches!(
            self,
            Self::BackwardEuler
                | Self::ImplicitMidpoint
                | Self::Bdf2
                | Self::LinearizedBackwardEuler
                | Self::TrBdf2
                | Self::Esdirk3
                | Self::Rodas5p
                | Self::Ros34pw2
                | Self::Vbdf
        )
    }

    /// A fresh integrator of this kind with default options.
    pub fn build<const D: usize>(self) -> Box<dyn Integrator<D>> {
        self.build_with(NewtonOptions::default())
    }

    /// A fresh integrator of this kind; implicit schemes use `newton` (explicit ones ignore it).
    pub fn build_with<const D: usize>(self, newton: NewtonOptions) -> Box<dyn Integrator<D>> {
        match self {
            Self::BackwardEuler => Box::new(BackwardEuler::new(newton)),
            Self::ImplicitMidpoint => Box::new(ImplicitMidpoint::new(newton)),
            Self::Bdf2 => Box::new(Bdf2::new(newton)),
            Self::LinearizedBackwardEuler => Box::new(LinearizedBackwardEuler::new(newton)),
            Self::TrBdf2 => Box::new(Esdirk::tr_bdf2(newton)),
            Self::Esdirk3 => Box::new(Esdirk::esdirk3(newton)),
            Self::Rodas5p => Box::new(Rosenbrock::rodas5p()),
            Self::Ros34pw2 => Box::new(Rosenbrock::ros34pw2()),
            Self::Vbdf => Box::new(VariableBdf::new(super::adaptive::implicit::BdfFamily::Ndf, newton)),
            Self::Auto => Box::new(Auto::new(&AdaptiveOptions::default(), newton)),
            Self::ForwardEuler => Box::new(ForwardEuler::default()),
            Self::SymplecticEuler => Box::new(SymplecticEuler::default()),
            Self::SymplecticEulerAdjoint => Box::new(SymplecticEulerAdjoint::default()),
            Self::ExplicitMidpoint => Box::new(ExplicitMidpoint::default()),
            Self::Rk4 => Box::new(Rk4::default()),
            Self::VelocityVerlet => Box::new(VelocityVerlet::default()),
            Self::Dopri5 => Box::new(Dopri5::default()),
            Self::Dop853 => Box::new(Dop853::default()),
        }
    }
}

impl std::fmt::Display for IntegratorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for IntegratorKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s).ok_or_else(|| {
            let names: Vec<_> = Self::ALL.iter().map(|k| k.name()).collect();
            format!("unknown integrator '{s}' (expected one of: {})", names.join(", "))
        })
    }
}
