//! Deserializing objects tagged by a `"type"` field without losing error positions.
//!
//! serde's derived internally tagged enums buffer the fields they have not matched yet, so an
//! error inside them (an unknown field, a bad spring among thousands) is reported at the end
//! of the object. Reading `"type"` first (as files written by this crate have it) and then
//! streaming the rest into the variant's fields keeps serde_json's line and column on the
//! offending value. When `"type"` comes later the object is buffered as a fallback, which
//! rejects a repeated field as the derived structs do.

use std::marker::PhantomData;

use serde::de::{self, MapAccess, Visitor};
use serde::Deserializer;

/// An enum stored as an object with a `"type"` field naming the variant.
pub(crate) trait Tagged: Sized {
    /// What the tag names, for messages ("force type").
    const WHAT: &'static str;
    /// The accepted tags.
    const TYPES: &'static [&'static str];
    /// Reads the variant `tag` from the remaining fields.
    fn from_fields<'de, D: Deserializer<'de>>(tag: &str, fields: D) -> Result<Self, D::Error>;
}

/// The error for a tag that names no variant.
pub(crate) fn unknown_type<T: Tagged, E: de::Error>(tag: &str) -> E {
    E::custom(format_args!("unknown {} `{tag}` (expected one of: {})", T::WHAT, T::TYPES.join(", ")))
}

/// Deserializes a [`Tagged`] enum.
pub(crate) fn deserialize<'de, T: Tagged, D: Deserializer<'de>>(deserializer: D) -> Result<T, D::Error> {
    deserializer.deserialize_map(TaggedVisitor::<T>(PhantomData))
}

struct TaggedVisitor<T>(PhantomData<T>);

impl<'de, T: Tagged> Visitor<'de> for TaggedVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "an object with a \"type\" field naming the {}", T::WHAT)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<T, A::Error> {
        let Some(first) = map.next_key::<String>()? else {
            return Err(de::Error::missing_field("type"));
        };
        if first == "type" {
            let tag: String = map.next_value()?;
            return T::from_fields(&tag, de::value::MapAccessDeserializer::new(map));
        }
        let mut fields = serde_json::Map::new();
        fields.insert(first, map.next_value()?);
        while let Some(k) = map.next_key::<String>()? {
            // Derived structs reject a repeated field; the buffered map would keep the last.
            if fields.contains_key(&k) {
                return Err(de::Error::custom(format_args!("duplicate field `{}`", super::echo::literal(&k))));
            }
            fields.insert(k, map.next_value()?);
        }
        match fields.remove("type") {
            Some(serde_json::Value::String(tag)) => {
                T::from_fields(&tag, serde_json::Value::Object(fields)).map_err(de::Error::custom)
            }
            Some(_) => Err(de::Error::custom(format_args!("the \"type\" of a {} must be a string", T::WHAT))),
            None => Err(de::Error::missing_field("type")),
        }
    }
}
