//! Chainable setters for options structs that are `#[non_exhaustive]`.
//!
//! An options struct keeps its fields public (read them, assign them) but is marked
//! `#[non_exhaustive]` so that a new field is not a breaking change; code outside the crate then
//! cannot write a struct literal, so each field also gets a by-value setter of the same name:
//! `ClusterOptions::default().n(40).seed(4)`. Fields and methods live in different namespaces,
//! so `options.n` and `options.n(40)` coexist.

/// `chainable_setters!(Type { field: FieldType, … })` writes `pub fn field(self, value) -> Self`
/// for every listed field.
macro_rules! chainable_setters {
    ($ty:ty { $($field:ident : $t:ty),* $(,)? }) => {
        impl $ty {
            $(
                #[doc = concat!("Returns the options with `", stringify!($field), "` set (see the field).")]
                #[must_use]
                pub fn $field(mut self, value: $t) -> Self {
                    self.$field = value;
                    self
                }
            )*
        }
    };
}

pub(crate) use chainable_setters;
