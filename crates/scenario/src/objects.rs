//! Structs of a scenario come from JSON objects only.
//!
//! serde's derived `Deserialize` of a struct also accepts a sequence of its
//! fields in declaration order, and serde_json hands it one whenever the input
//! is an array: `"area": [60, 60, 0.5]` would be read positionally, bypassing
//! the unit-named fields, and `"area": []` would silently give the defaults.
//! That is a property of the format as much as of the type, so the fix sits
//! in the format: [`ObjectsOnly`] wraps the JSON deserializer and refuses a
//! sequence wherever a struct, a map or an internally tagged enum is asked
//! for, at every depth, while passing everything else through. One mechanism
//! serves every struct, derives stay derives, and serde_path_to_error (which
//! wraps this deserializer in turn) still names the field.
//!
//! An internally tagged enum (`kind`, `model`) asks for "any" value and
//! buffers its content before picking the variant; the adapter refuses an
//! array at that level and leaves the buffered content alone. The scenario
//! has no other free-form value, so "any" means a tagged enum here; a field
//! typed as a free-form JSON value would need its own rule.

use serde::de::{self, DeserializeSeed, Deserializer, EnumAccess, MapAccess, SeqAccess, Visitor};
use std::cell::Cell;
use std::fmt;

/// The one message of a refused array; the field path is added by
/// serde_path_to_error.
pub(crate) const NOT_AN_OBJECT: &str = "expected an object with named fields, got an array";

/// The name [`crate::OneOrEach`] deserializes under: one value or an array
/// of them, the one free-form value a scenario has besides tagged enums.
pub(crate) const ONE_OR_EACH: &str = "OneOrEach";

/// The start of the message of an enum given something other than a name
/// (`null`, a number); the names follow. serde_json would call it a syntax
/// error ("expected value") though the JSON is well formed.
pub(crate) const NOT_A_NAME: &str = "expected one of ";

/// A deserializer that yields structs only from maps (see the module
/// documentation).
#[derive(Debug)]
pub(crate) struct ObjectsOnly<D>(pub(crate) D);

/// What a wrapped visitor was asked for, and so what it may receive.
#[derive(Clone, Copy, Debug)]
enum Want {
    /// A struct or a map: an array is refused; values of an object are
    /// checked in turn.
    Object,
    /// Any value, which in a scenario is an internally tagged enum: an array
    /// is refused, an object's buffered content passes unchecked.
    Tagged,
    /// A fixed-size array (`[f64; 2]`) of this length: more items are refused
    /// by length, where serde_json would call them a syntax error ("trailing
    /// characters") without naming the field.
    Tuple(usize),
    /// Anything else: elements and values are checked in turn.
    Other,
}

#[derive(Debug)]
struct Guard<V> {
    visitor: V,
    want: Want,
}

impl<V> Guard<V> {
    fn new(visitor: V, want: Want) -> Self {
        Self { visitor, want }
    }
}

/// Elements, values, variants and optional contents, deserialized through
/// [`ObjectsOnly`] again.
#[derive(Debug)]
struct Checked<A>(A);

macro_rules! forward_deserialize {
    ($($method:ident)*) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
            self.0.$method(visitor)
        }
    )*};
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for ObjectsOnly<D> {
    type Error = D::Error;

    // Scalars cannot hold a struct: the visitor goes through as it is.
    forward_deserialize! {
        deserialize_bool deserialize_i8 deserialize_i16 deserialize_i32 deserialize_i64
        deserialize_i128 deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64
        deserialize_u128 deserialize_f32 deserialize_f64 deserialize_char deserialize_str
        deserialize_string deserialize_bytes deserialize_byte_buf deserialize_unit
        deserialize_identifier deserialize_ignored_any
    }

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
        self.0.deserialize_any(Guard::new(visitor, Want::Tagged))
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
        self.0.deserialize_option(Guard::new(visitor, Want::Other))
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_unit_struct(name, visitor)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        // One value or a list of them (`crate::OneOrEach`): an array is
        // welcome here, its elements checked in turn.
        if name == ONE_OR_EACH {
            return self.0.deserialize_any(Guard::new(visitor, Want::Other));
        }
        self.0
            .deserialize_newtype_struct(name, Guard::new(visitor, Want::Other))
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
        self.0.deserialize_seq(Guard::new(visitor, Want::Other))
    }

    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0
            .deserialize_tuple(len, Guard::new(visitor, Want::Tuple(len)))
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0
            .deserialize_tuple_struct(name, len, Guard::new(visitor, Want::Other))
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
        self.0.deserialize_map(Guard::new(visitor, Want::Object))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0
            .deserialize_struct(name, fields, Guard::new(visitor, Want::Object))
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        // serde_json fails before the visitor when the value is no string
        // or object (`null`, `3`): that failure is the field's, by its names.
        let reached = Cell::new(false);
        let visitor = Reached {
            guard: Guard::new(visitor, Want::Other),
            reached: &reached,
        };
        self.0
            .deserialize_enum(name, variants, visitor)
            .map_err(|e| {
                if reached.get() {
                    e
                } else {
                    let names: Vec<String> = variants.iter().map(|v| format!("`{v}`")).collect();
                    de::Error::custom(format!("{NOT_A_NAME}{}", names.join(", ")))
                }
            })
    }

    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

macro_rules! forward_visit {
    ($($method:ident: $ty:ty)*) => {$(
        fn $method<E: de::Error>(self, v: $ty) -> Result<V::Value, E> {
            self.visitor.$method(v)
        }
    )*};
}

impl<'de, V: Visitor<'de>> Visitor<'de> for Guard<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.visitor.expecting(f)
    }

    forward_visit! {
        visit_bool: bool visit_i8: i8 visit_i16: i16 visit_i32: i32 visit_i64: i64
        visit_i128: i128 visit_u8: u8 visit_u16: u16 visit_u32: u32 visit_u64: u64
        visit_u128: u128 visit_f32: f32 visit_f64: f64 visit_char: char visit_str: &str
        visit_borrowed_str: &'de str visit_string: String visit_bytes: &[u8]
        visit_borrowed_bytes: &'de [u8] visit_byte_buf: Vec<u8>
    }

    fn visit_none<E: de::Error>(self) -> Result<V::Value, E> {
        self.visitor.visit_none()
    }

    fn visit_unit<E: de::Error>(self) -> Result<V::Value, E> {
        self.visitor.visit_unit()
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<V::Value, D::Error> {
        self.visitor.visit_some(ObjectsOnly(d))
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<V::Value, D::Error> {
        self.visitor.visit_newtype_struct(ObjectsOnly(d))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
        match self.want {
            Want::Object | Want::Tagged => Err(de::Error::custom(NOT_AN_OBJECT)),
            Want::Other => self.visitor.visit_seq(Checked(seq)),
            Want::Tuple(len) => {
                let mut seq = Checked(seq);
                let value = self.visitor.visit_seq(&mut seq)?;
                let mut extra = 0;
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    // The words of serde's own message for too few items.
                    let expected = format!("an array of length {len}");
                    return Err(de::Error::invalid_length(len + extra, &expected.as_str()));
                }
                Ok(value)
            }
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
        match self.want {
            Want::Tagged => self.visitor.visit_map(map),
            Want::Object | Want::Other | Want::Tuple(_) => self.visitor.visit_map(Checked(map)),
        }
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
        self.visitor.visit_enum(Checked(data))
    }
}

/// An enum's visitor that records whether the deserializer reached it.
struct Reached<'a, V> {
    guard: Guard<V>,
    reached: &'a Cell<bool>,
}

impl<'de, V: Visitor<'de>> Visitor<'de> for Reached<'_, V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.guard.expecting(f)
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
        self.reached.set(true);
        self.guard.visit_enum(data)
    }
}

impl<'de, S: DeserializeSeed<'de>> DeserializeSeed<'de> for Checked<S> {
    type Value = S::Value;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<S::Value, D::Error> {
        self.0.deserialize(ObjectsOnly(d))
    }
}

impl<'de, A: SeqAccess<'de>> SeqAccess<'de> for Checked<A> {
    type Error = A::Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, A::Error> {
        self.0.next_element_seed(Checked(seed))
    }

    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for Checked<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        self.0.next_key_seed(seed)
    }

    fn next_value_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, A::Error> {
        self.0.next_value_seed(Checked(seed))
    }

    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

impl<'de, A: EnumAccess<'de>> EnumAccess<'de> for Checked<A> {
    type Error = A::Error;
    type Variant = Checked<A::Variant>;

    fn variant_seed<T: DeserializeSeed<'de>>(
        self,
        seed: T,
    ) -> Result<(T::Value, Self::Variant), A::Error> {
        let (value, variant) = self.0.variant_seed(seed)?;
        Ok((value, Checked(variant)))
    }
}

impl<'de, A: de::VariantAccess<'de>> de::VariantAccess<'de> for Checked<A> {
    type Error = A::Error;

    fn unit_variant(self) -> Result<(), A::Error> {
        self.0.unit_variant()
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, A::Error> {
        self.0.newtype_variant_seed(Checked(seed))
    }

    fn tuple_variant<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, A::Error> {
        self.0.tuple_variant(len, Guard::new(visitor, Want::Other))
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, A::Error> {
        self.0
            .struct_variant(fields, Guard::new(visitor, Want::Object))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Deserialize)]
    struct Inner {
        x: f64,
    }

    /// Every way a struct can be nested: a field, an option, a list, a
    /// tuple, a newtype, externally and internally tagged enums.
    #[derive(Debug, PartialEq, Deserialize)]
    #[serde(rename_all = "snake_case")]
    enum External {
        Unit,
        Wrapped(Inner),
        Pair(Inner, Inner),
        Named { inner: Inner },
    }

    #[derive(Debug, PartialEq, Deserialize)]
    #[serde(tag = "kind", rename_all = "snake_case")]
    enum Tagged {
        Point { x: f64, list: Vec<f64> },
    }

    #[derive(Debug, PartialEq, Deserialize)]
    struct Newtype(Inner);

    #[derive(Debug, PartialEq, Deserialize)]
    struct Outer {
        inner: Option<Inner>,
        list: Vec<Inner>,
        tuple: (Inner, [f64; 2]),
        newtype: Newtype,
        external: Vec<External>,
        tagged: Tagged,
        map: std::collections::BTreeMap<String, Inner>,
    }

    const GOOD: &str = r#"{
        "inner": {"x": 1},
        "list": [{"x": 2}],
        "tuple": [{"x": 3}, [4, 5]],
        "newtype": {"x": 6},
        "external": ["unit", {"wrapped": {"x": 7}}, {"pair": [{"x": 8}, {"x": 9}]},
                     {"named": {"inner": {"x": 10}}}],
        "tagged": {"kind": "point", "x": 11, "list": [12, 13]},
        "map": {"k": {"x": 14}}
    }"#;

    fn parse(text: &str) -> Result<Outer, String> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(ObjectsOnly(de)).map_err(|e| {
            let path = e.path().to_string();
            let message = e.into_inner().to_string();
            format!("{path}: {message}")
        })
    }

    #[test]
    fn objects_pass_and_arrays_keep_their_other_uses() {
        let o = parse(GOOD).unwrap();
        assert_eq!(o.tuple.1, [4.0, 5.0]);
        assert_eq!(
            o.external[2],
            External::Pair(Inner { x: 8.0 }, Inner { x: 9.0 })
        );
        assert_eq!(
            o.tagged,
            Tagged::Point {
                x: 11.0,
                list: vec![12.0, 13.0]
            }
        );
        // The same text through plain serde_json gives the same value.
        let plain: Outer = serde_json::from_str(GOOD).unwrap();
        assert_eq!(o, plain);
    }

    #[test]
    fn an_array_for_a_struct_is_refused_at_every_depth_with_its_path() {
        use serde_json::json;
        let cases = [
            ("/inner", json!([1]), "inner"),
            ("/list/0", json!([2]), "list[0]"),
            ("/tuple/0", json!([3]), "tuple[0]"),
            ("/newtype", json!([6]), "newtype"),
            ("/external/1/wrapped", json!([7]), "external[1].wrapped"),
            ("/external/2/pair/1", json!([9]), "external[2].pair[1]"),
            ("/external/3/named", json!([{"x": 10}]), "external[3].named"),
            (
                "/external/3/named/inner",
                json!([10]),
                "external[3].named.inner",
            ),
            ("/tagged", json!(["point", 11, [12, 13]]), "tagged"),
            ("/map/k", json!([14]), "map.k"),
        ];
        for (pointer, value, path) in cases {
            let mut v: serde_json::Value = serde_json::from_str(GOOD).unwrap();
            *v.pointer_mut(pointer).unwrap() = value;
            let text = v.to_string();
            // Without the adapter each of these is read positionally.
            assert!(serde_json::from_str::<Outer>(&text).is_ok(), "{pointer}");
            let e = parse(&text).unwrap_err();
            assert!(
                e.starts_with(&format!("{path}: {NOT_AN_OBJECT}")),
                "{pointer}: {e}"
            );
        }
    }

    #[test]
    fn the_whole_value_as_an_array_is_refused() {
        let e = parse("[]").unwrap_err();
        assert!(e.contains(NOT_AN_OBJECT), "{e}");
    }
}
