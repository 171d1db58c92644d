//! Tagged tables with exact error positions, and the key path of an error's position.
//!
//! A camera, filter, material, shape or light is a table with a `type` that selects which
//! other keys it takes. serde's internally tagged enums (`#[serde(tag = "type")]`) read such a
//! table into a buffer first and lose every position inside it (toml-rs/toml#535,
//! serde-rs/serde#1183): a misspelt key would be reported at the table's header, a wrong type
//! with no key at all. So, before serde runs, [`untag_scene`] rewrites each tagged table of
//! toml's spanned document tree into serde's externally tagged form, which toml deserializes
//! without buffering:
//!
//! ```toml
//! { type = "thin_lens", from = [..], fov = 40 }  →  { from = [..], type = { thin_lens = { fov = 40 } } }
//! ```
//!
//! The keys the table's own struct declares (found by asking its `Deserialize` impl, so there
//! is no list to keep in step) stay; every other key moves, with its span, under the variant,
//! whose struct rejects what it does not know. The variant's name carries the span of the
//! `type` string, so an unknown type is reported there.

use std::ops::Range;

use serde::de::{self, Deserialize, Deserializer, Visitor};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::format::{CameraSpec, FilterSpec, LightSpec, MaterialSpec, ShapeSpec};

/// A `type` that is not a string: the one error found here rather than by serde.
#[derive(Debug)]
pub struct TagError {
    pub span: Range<usize>,
    pub message: String,
}

/// Rewrites every tagged table of a scene document (see the module doc). Values of the wrong
/// TOML type are left for serde to report.
pub fn untag_scene(doc: &mut DeTable<'_>) -> Result<(), TagError> {
    if let Some(camera) = doc.get_mut("camera") {
        untag::<CameraSpec>(camera, Some("pinhole"))?;
    }
    if let Some(DeValue::Table(film)) = doc.get_mut("film").map(Spanned::get_mut) {
        if let Some(filter) = film.get_mut("filter") {
            untag::<FilterSpec>(filter, None)?;
        }
    }
    if let Some(DeValue::Table(materials)) = doc.get_mut("materials").map(Spanned::get_mut) {
        for (_, m) in materials.iter_mut() {
            untag::<MaterialSpec>(m, Some("diffuse"))?;
        }
    }
    if let Some(DeValue::Array(shapes)) = doc.get_mut("shapes").map(Spanned::get_mut) {
        for s in shapes.iter_mut() {
            untag::<ShapeSpec>(s, None)?;
        }
    }
    if let Some(DeValue::Array(lights)) = doc.get_mut("lights").map(Spanned::get_mut) {
        for l in lights.iter_mut() {
            untag::<LightSpec>(l, None)?;
        }
    }
    Ok(())
}

/// Rewrites one tagged table whose own struct is `T` (its `type` field is the variant enum);
/// `default` is the variant when `type` is absent.
fn untag<'de, T: Deserialize<'de>>(
    value: &mut Spanned<DeValue<'_>>,
    default: Option<&'static str>,
) -> Result<(), TagError> {
    let span = value.span();
    let DeValue::Table(table) = value.get_mut() else { return Ok(()) };
    let own = fields_of::<T>();
    let (tag_span, tag) = match table.remove("type") {
        Some(t) => match t.get_ref() {
            DeValue::String(s) => (t.span(), s.clone()),
            other => {
                return Err(TagError {
                    span: t.span(),
                    message: format!("`type` must be a string, not {}", other.type_str()),
                })
            }
        },
        None => match default {
            Some(d) => (span.clone(), d.into()),
            // Missing and required: serde reports it, at the table.
            None => return Ok(()),
        },
    };
    let mut variant = DeTable::new();
    for (k, v) in std::mem::take(table) {
        if own.contains(&k.get_ref().as_ref()) {
            table.insert(k, v);
        } else {
            variant.insert(k, v);
        }
    }
    let mut inner = DeTable::new();
    inner.insert(Spanned::new(tag_span.clone(), tag), Spanned::new(span.clone(), DeValue::Table(variant)));
    table
        .insert(Spanned::new(tag_span.clone(), "type".into()), Spanned::new(tag_span, DeValue::Table(inner)));
    Ok(())
}

/// The field names a derived struct `Deserialize` declares (it passes them to
/// `deserialize_struct`; a deserializer that only records them finds them out).
fn fields_of<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Probe<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("fields recorded"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// The key path (`shapes[2].vertices`, `camera.fov`) of the innermost key or value of the
/// document `text` whose span holds all of `span`; `None` when no key does.
pub fn key_at(text: &str, span: Range<usize>) -> Option<String> {
    let doc = DeTable::parse(text).ok()?;
    let mut best: Option<(usize, String)> = None;
    visit_table(doc.get_ref(), "", &span, &mut best);
    best.map(|(_, path)| path)
}

/// Keeps in `best` the narrowest key-or-value span around `target`.
fn consider(span: Range<usize>, path: &str, target: &Range<usize>, best: &mut Option<(usize, String)>) {
    let width = span.end.saturating_sub(span.start);
    let holds = span.start <= target.start && target.end <= span.end;
    if holds && best.as_ref().is_none_or(|(w, _)| width <= *w) {
        *best = Some((width, path.to_string()));
    }
}

fn visit_table(table: &DeTable<'_>, prefix: &str, target: &Range<usize>, best: &mut Option<(usize, String)>) {
    for (k, v) in table.iter() {
        let path =
            if prefix.is_empty() { k.get_ref().to_string() } else { format!("{prefix}.{}", k.get_ref()) };
        consider(k.span(), &path, target, best);
        visit_value(v, &path, target, best);
    }
}

fn visit_value(
    v: &Spanned<DeValue<'_>>,
    path: &str,
    target: &Range<usize>,
    best: &mut Option<(usize, String)>,
) {
    consider(v.span(), path, target, best);
    match v.get_ref() {
        DeValue::Table(t) => visit_table(t, path, target, best),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                visit_value(item, &format!("{path}[{i}]"), target, best);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_read_from_the_derived_impl() {
        assert_eq!(fields_of::<CameraSpec>(), ["type", "from", "to", "up", "keys"]);
        assert_eq!(fields_of::<MaterialSpec>(), ["type", "emission", "two_sided"]);
        assert_eq!(fields_of::<LightSpec>(), ["type"]);
    }

    #[test]
    fn a_tagged_table_moves_its_variant_keys_under_type() {
        let text = "[camera]\ntype = \"thin_lens\"\nfrom = [0, 0, 1]\nfov = 40\n";
        let mut doc = DeTable::parse(text).unwrap();
        untag_scene(doc.get_mut()).unwrap();
        let DeValue::Table(camera) = doc.get_ref()["camera"].get_ref() else { panic!() };
        let keys: Vec<&str> = camera.iter().map(|(k, _)| k.get_ref().as_ref()).collect();
        assert_eq!(keys, ["from", "type"]);
        let DeValue::Table(tag) = camera["type"].get_ref() else { panic!() };
        let (name, variant) = tag.iter().next().unwrap();
        assert_eq!(name.get_ref(), "thin_lens");
        assert_eq!(name.span(), 16..27, "the variant carries the `type` string's span");
        let DeValue::Table(variant) = variant.get_ref() else { panic!() };
        assert_eq!(variant["fov"].span(), 51..53, "moved keys keep their spans");
    }

    #[test]
    fn key_paths_come_from_spans() {
        let text =
            "[camera]\nfov = 40\n[[shapes]]\ntype = \"quad\"\n[[shapes]]\nvertices = [[0, 0, 0], [1, 2]]\n";
        let at = |s: &str| {
            let i = text.find(s).unwrap();
            key_at(text, i..i + s.len())
        };
        assert_eq!(at("40").as_deref(), Some("camera.fov"));
        assert_eq!(at("[1, 2]").as_deref(), Some("shapes[1].vertices[1]"));
        assert_eq!(at("vertices").as_deref(), Some("shapes[1].vertices"));
        assert_eq!(key_at(text, 0..text.len()), None);
    }
}
