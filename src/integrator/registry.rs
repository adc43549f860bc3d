use super::explicit::{
    Dop853, Dopri5, ExplicitMidpoint, ForwardEuler, Rk4, SymplecticEuler, SymplecticEulerAdjoint, VelocityVerlet,
};
use super::implicit::{
    BackwardEuler, Bdf2, Esdirk3, ImplicitMidpoint, LinearizedBackwardEuler, NewtonOptions, Rodas5p, Ros34pw2, TrBdf2,
    VariableBdf,
};
use super::Auto;
use super::{Integrator, Scheme, SchemeInfo, SchemeType};

/// Declares [`IntegratorKind`] from `Variant => Type` lines: the variant list, and `info` and
/// the constructors matched onto each type's [`SchemeType`] items. Names, orders and every other
/// fact come from the types.
macro_rules! registry {
    ($($variant:ident => $ty:ty,)*) => {
        /// Every built-in scheme, for scene files, the CLI and the benchmark suite; each variant's
        /// facts are those of its type's [`SchemeType::INFO`], and it (de)serializes as its name.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum IntegratorKind {
            $(
                #[doc = concat!("[`", stringify!($ty), "`].")]
                $variant,
            )*
        }

        impl IntegratorKind {
            /// All schemes, in registry order (explicit first).
            pub const ALL: &'static [IntegratorKind] = &[$(Self::$variant,)*];

            /// The facts about the scheme ([`SchemeType::INFO`] of its type).
            pub fn info(self) -> &'static SchemeInfo {
                match self {
                    $(Self::$variant => &<$ty as SchemeType>::INFO,)*
                }
            }

            /// A fresh scheme of this kind; implicit schemes use `newton` (explicit ones ignore
            /// it).
            pub fn build_scheme<const D: usize>(self, newton: NewtonOptions) -> Box<dyn Scheme<D>> {
                match self {
                    $(Self::$variant => Box::new(<$ty as SchemeType>::with_options(newton)),)*
                }
            }

            /// A fresh fixed-step integrator of this kind; implicit schemes use `newton`.
            pub fn build_with<const D: usize>(self, newton: NewtonOptions) -> Box<dyn Integrator<D>> {
                match self {
                    $(Self::$variant => Box::new(<$ty as SchemeType>::with_options(newton)),)*
                }
            }
        }
    };
}

registry! {
    ForwardEuler => ForwardEuler,
    SymplecticEuler => SymplecticEuler,
    SymplecticEulerAdjoint => SymplecticEulerAdjoint,
    ExplicitMidpoint => ExplicitMidpoint,
    Rk4 => Rk4,
    VelocityVerlet => VelocityVerlet,
    Dopri5 => Dopri5,
    Dop853 => Dop853,
    BackwardEuler => BackwardEuler,
    ImplicitMidpoint => ImplicitMidpoint,
    Bdf2 => Bdf2,
    LinearizedBackwardEuler => LinearizedBackwardEuler,
    TrBdf2 => TrBdf2,
    Esdirk3 => Esdirk3,
    Rodas5p => Rodas5p,
    Ros34pw2 => Ros34pw2,
    Vbdf => VariableBdf,
    Auto => Auto,
}

impl IntegratorKind {
    /// The command-line name (kebab-case).
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }

    /// Global order of accuracy.
    pub fn order(self) -> usize {
        self.info().order
    }

    /// True for schemes with their own local error estimate (an embedded formula or a
    /// multistep predictor); the others get one by step doubling under error control (see
    /// [`crate::integrator::adaptive::embedded_scheme`]).
    pub fn has_embedded_estimate(self) -> bool {
        self.info().estimate_order.is_some()
    }

    /// True for schemes that solve a linear or nonlinear system per step.
    pub fn is_implicit(self) -> bool {
        self.info().is_implicit()
    }

    /// A fresh fixed-step integrator of this kind with default options.
    pub fn build<const D: usize>(self) -> Box<dyn Integrator<D>> {
        self.build_with(NewtonOptions::default())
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

impl serde::Serialize for IntegratorKind {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for IntegratorKind {
    fn deserialize<De: serde::Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
        let name = <std::borrow::Cow<'de, str>>::deserialize(deserializer)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_kebab_case_and_round_trip() {
        for (i, k) in IntegratorKind::ALL.iter().enumerate() {
            let name = k.name();
            assert!(name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'), "{name}");
            assert_eq!(IntegratorKind::from_name(name), Some(*k));
            assert!(IntegratorKind::ALL[..i].iter().all(|o| o.name() != name), "{name} twice");
            // The variant's name in kebab-case, as scene files wrote it before the names came
            // from the types.
            let variant = format!("{k:?}");
            let mut kebab = String::new();
            for (j, c) in variant.chars().enumerate() {
                if c.is_ascii_uppercase() && j > 0 {
                    kebab.push('-');
                }
                kebab.push(c.to_ascii_lowercase());
            }
            assert_eq!(kebab, name);
            let json = serde_json::to_string(k).unwrap();
            assert_eq!(json, format!("\"{name}\""));
            assert_eq!(serde_json::from_str::<IntegratorKind>(&json).unwrap(), *k);
            let scheme = k.build_scheme::<3>(NewtonOptions::default());
            assert_eq!(scheme.info().name, name);
            assert_eq!(k.build::<2>().name(), name);
        }
        assert!(serde_json::from_str::<IntegratorKind>("\"rk5\"").is_err());
    }
}
