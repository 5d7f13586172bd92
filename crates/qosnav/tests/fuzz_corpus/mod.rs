//! The corpus: structured mutations of the shipped scenarios.
//!
//! Case k of seed S is a pure function of (S, k) and the shipped files: a
//! counter-based SplitMix64 stream (`nav_core::seed::mix64`) picks the
//! scenario, one to three mutations at random JSON paths and maybe a
//! truncation. Text that `serde_json::Value` cannot hold (`NaN`, `-0`,
//! duplicate keys) is marked in the value and written by [`write_json`].

use nav_core::seed::mix64;
use serde_json::{Number, Value, json};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Long arrays have this many elements.
const LONG: usize = 100_000;

// ---------------------------------------------------------------------------
// The generator.

/// SplitMix64: `mix64` of a counter stepped by the golden ratio.
struct Rng(u64);

impl Rng {
    fn for_case(seed: u64, case: usize) -> Rng {
        Rng(mix64(mix64(seed) ^ case as u64))
    }
    fn next(&mut self) -> u64 {
        let out = mix64(self.0);
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        out
    }
    /// Uniform in 0..n (n > 0), by the multiply-shift map.
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next()) * n as u128) >> 64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
    /// An index drawn with probability proportional to its weight.
    fn weighted(&mut self, weights: &[u32]) -> usize {
        let total: u32 = weights.iter().sum();
        let mut r = self.below(total as usize) as u32;
        for (k, w) in weights.iter().enumerate() {
            if r < *w {
                return k;
            }
            r -= w;
        }
        unreachable!("r < total")
    }
}

// ---------------------------------------------------------------------------
// JSON text beyond what `Value` holds: raw tokens (`NaN`, `-0`, `1e400`) and
// duplicate keys, marked in strings and keys and written by hand.

const RAW: &str = "\u{1}raw:";
const DUP: &str = "\u{1}dup:";

fn raw(token: &str) -> Value {
    Value::String(format!("{RAW}{token}"))
}

/// Writes `v` as indented JSON, with the marked raw tokens and duplicate
/// keys as they are meant.
fn write_json(v: &Value, depth: usize, out: &mut String) {
    let indent = |out: &mut String, d: usize| {
        out.push('\n');
        out.extend(std::iter::repeat_n("  ", d));
    };
    match v {
        Value::String(s) => match s.strip_prefix(RAW) {
            Some(token) => out.push_str(token),
            None => out.push_str(&serde_json::to_string(s).unwrap()),
        },
        Value::Array(items) if !items.is_empty() => {
            out.push('[');
            for (k, item) in items.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                indent(out, depth + 1);
                write_json(item, depth + 1, out);
            }
            indent(out, depth);
            out.push(']');
        }
        Value::Object(members) if !members.is_empty() => {
            out.push('{');
            for (k, (key, value)) in members.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                indent(out, depth + 1);
                // A duplicate is stored as "\u{1}dup:<n>:<key>".
                let key = key
                    .strip_prefix(DUP)
                    .and_then(|rest| rest.split_once(':'))
                    .map_or(key.as_str(), |(_, key)| key);
                out.push_str(&serde_json::to_string(key).unwrap());
                out.push_str(": ");
                write_json(value, depth + 1, out);
            }
            indent(out, depth);
            out.push('}');
        }
        other => out.push_str(&other.to_string()),
    }
}

// ---------------------------------------------------------------------------
// Paths into a document.

#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// The JSON pointer of a path ("" for the root).
fn pointer(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => write!(s, "/{k}").unwrap(),
            Seg::Index(i) => write!(s, "/{i}").unwrap(),
        }
    }
    s
}

/// A path for people.
fn at(path: &[Seg]) -> String {
    if path.is_empty() {
        "the root".into()
    } else {
        pointer(path)
    }
}

fn all_paths(v: &Value, path: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    out.push(path.clone());
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                path.push(Seg::Key(k.clone()));
                all_paths(child, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                path.push(Seg::Index(i));
                all_paths(child, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    path.iter().try_fold(v, |v, seg| match seg {
        Seg::Key(k) => v.get_mut(k.as_str()),
        Seg::Index(i) => v.get_mut(*i),
    })
}

/// A path of `doc` whose value satisfies `want`: half of the time among the
/// parameters only, since the layout's many leaves would crowd them out.
fn pick_path(doc: &Value, rng: &mut Rng, want: impl Fn(&Value) -> bool) -> Option<Vec<Seg>> {
    let mut paths = Vec::new();
    all_paths(doc, &mut Vec::new(), &mut paths);
    let lookup = |p: &[Seg]| {
        p.iter().try_fold(doc, |v, seg| match seg {
            Seg::Key(k) => v.get(k.as_str()),
            Seg::Index(i) => v.get(*i),
        })
    };
    paths.retain(|p| lookup(p).is_some_and(&want));
    let layout = |p: &Vec<Seg>| matches!(p.first(), Some(Seg::Key(k)) if k == "obstacles" || k == "transport_points");
    if rng.chance(0.5) {
        let params: Vec<Vec<Seg>> = paths.iter().filter(|p| !layout(p)).cloned().collect();
        if !params.is_empty() {
            return Some(rng.pick(&params).clone());
        }
    }
    (!paths.is_empty()).then(|| rng.pick(&paths).clone())
}

// ---------------------------------------------------------------------------
// Mutations.

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// A member of an object or an element of an array removed.
    Delete,
    /// A value replaced by a string, bool, null, array or object.
    WrongType,
    /// A number replaced by an extreme, a near miss, or the other kind.
    Number,
    /// An object replaced by the array of its values, or by `[]`.
    ObjectToArray,
    UnknownKey,
    /// A key's unit suffix swapped for another unit (`height_ft`).
    WrongUnit,
    DuplicateKey,
    /// `NaN`, `Infinity` and other numbers JSON does not have, as text.
    NonFiniteText,
    /// 10^5 transport points, obstacles or vertices, or 10^6 characters.
    LongArray,
    /// A name with multi-byte characters, for truncation inside them.
    NonAsciiName,
    /// The time line: sampling times that do or do not divide 60 s and the
    /// scenario's duration, and durations near the limits.
    Timing,
    Truncate,
}

/// The mutations and their weights; truncation is drawn apart, after them.
const KINDS: [(Kind, u32); 11] = [
    (Kind::Delete, 15),
    (Kind::WrongType, 14),
    (Kind::Number, 28),
    (Kind::ObjectToArray, 7),
    (Kind::UnknownKey, 6),
    (Kind::WrongUnit, 6),
    (Kind::DuplicateKey, 7),
    (Kind::NonFiniteText, 7),
    (Kind::LongArray, 2),
    (Kind::NonAsciiName, 4),
    (Kind::Timing, 4),
];

fn number(x: f64) -> Value {
    Number::from_f64(x).map_or_else(
        || raw(if x > 0.0 { "1e400" } else { "-1e400" }),
        Value::Number,
    )
}

/// A number near or far from `v`, or of the other kind (integer for float).
fn mutated_number(v: &Value, rng: &mut Rng) -> Value {
    let x = v.as_f64().unwrap_or(1.0);
    match rng.below(30) {
        0 => json!(0),
        1 => raw("-0"),
        2 => raw("-0.0"),
        3 => number(-x),
        4 => json!(-1),
        5 => json!(1e-308),
        6 => raw("5e-324"),
        7 => json!(1e308),
        8 => json!(-1e308),
        9 => json!(u64::MAX),
        10 => json!(i64::MIN),
        11 => raw("18446744073709551616"),
        12 => json!((1u64 << 53) + 1),
        13 => number(x * (1.0 + 1e-9)),
        14 => number(x * (1.0 - 1e-9)),
        15 => number(x * 10.0),
        16 => number(x / 10.0),
        17 => number(x * 1e3),
        18 => number(x * 1e6),
        19 => number(x + 0.5),
        20 => number(x - 0.5),
        21 => number(x * 0.9),
        22 => number(x * 1.6),
        23 => number(x * 0.5),
        24 => number(x * 2.0),
        25 => raw("1e400"),
        26 => json!(1e-6),
        27 => json!(rng.below(100)),
        // An integer where a float is, and the other way round.
        _ => match v.as_u64() {
            Some(n) => number(n as f64),
            None => json!(x.trunc() as i64),
        },
    }
}

const UNITS: &[(&str, &[&str])] = &[
    ("m", &["ft", "cm", "mm", "in"]),
    ("s", &["ms", "min"]),
    ("mps", &["kmh", "mph"]),
    ("mps2", &["g"]),
    ("degps", &["radps"]),
    ("degps2", &["radps2"]),
    ("mw", &["dbm", "w"]),
    ("ghz", &["mhz", "hz"]),
    ("mhz", &["ghz", "khz"]),
    ("dbm", &["mw", "db"]),
    ("db", &["dbm"]),
];

/// The other units a key's unit suffix could be confused with.
fn other_units(key: &str) -> Option<(&str, &'static [&'static str])> {
    let (stem, unit) = key.rsplit_once('_')?;
    let (_, others) = UNITS.iter().find(|(u, _)| *u == unit)?;
    Some((stem, others))
}

/// Replaces `target`, at `path`, by `new`; the note for it.
fn set(target: &mut Value, path: &[Seg], new: Value) -> String {
    let note = format!("set {} = {}", at(path), short(&new));
    *target = new;
    note
}

/// Applies one mutation of `kind` to `doc`, or returns `None` when the
/// document has nothing it applies to. The note says what was done.
fn mutate(doc: &mut Value, kind: Kind, rng: &mut Rng, dup: &mut usize) -> Option<String> {
    match kind {
        Kind::Delete => {
            let path = pick_path(doc, rng, |_| true).filter(|p| !p.is_empty())?;
            let (last, parent) = path.split_last()?;
            let note = format!("delete {}", at(&path));
            match (get_mut(doc, parent)?, last) {
                (Value::Object(m), Seg::Key(k)) => {
                    m.remove(k);
                }
                (Value::Array(a), Seg::Index(i)) => {
                    a.remove(*i);
                }
                _ => return None,
            }
            Some(note)
        }
        Kind::WrongType => {
            let path = pick_path(doc, rng, |_| true)?;
            let target = get_mut(doc, &path)?;
            let new = match rng.below(10) {
                0 => json!("x"),
                1 => json!(""),
                2 => Value::String(match &*target {
                    Value::String(s) => s.clone(),
                    other => other.to_string(),
                }),
                3 => json!(true),
                4 => json!(false),
                5 => Value::Null,
                6 => json!([]),
                7 => json!({}),
                8 => json!([target.clone(), target.clone()]),
                _ => json!({ "value": target.clone() }),
            };
            Some(set(target, &path, new))
        }
        Kind::Number => {
            let path = pick_path(doc, rng, Value::is_number)?;
            let target = get_mut(doc, &path)?;
            let new = mutated_number(target, rng);
            Some(set(target, &path, new))
        }
        Kind::ObjectToArray => {
            let path = pick_path(doc, rng, Value::is_object)?;
            let target = get_mut(doc, &path)?;
            let new = if rng.chance(0.7) {
                Value::Array(target.as_object()?.values().cloned().collect())
            } else {
                json!([])
            };
            Some(set(target, &path, new))
        }
        Kind::UnknownKey => {
            let path = pick_path(doc, rng, Value::is_object)?;
            let key = *rng.pick(&[
                "colour",
                "comment",
                "speed",
                "Width_m",
                "z_m",
                "extra_field",
            ]);
            let value = rng
                .pick(&[json!(1), json!("red"), Value::Null, json!({})])
                .clone();
            let note = format!("add {}/{key} = {value}", pointer(&path));
            get_mut(doc, &path)?
                .as_object_mut()?
                .insert(key.into(), value);
            Some(note)
        }
        Kind::WrongUnit => {
            let has_unit =
                |m: &serde_json::Map<String, Value>| m.keys().any(|k| other_units(k).is_some());
            let path = pick_path(doc, rng, |v| v.as_object().is_some_and(has_unit))?;
            let m = get_mut(doc, &path)?.as_object_mut()?;
            let keys: Vec<String> = m
                .keys()
                .filter(|k| other_units(k).is_some())
                .cloned()
                .collect();
            let key = rng.pick(&keys).clone();
            let (stem, others) = other_units(&key)?;
            let renamed = format!("{stem}_{}", rng.pick(others));
            let value = m.remove(&key)?;
            m.insert(renamed.clone(), value);
            Some(format!("rename {}/{key} to {renamed}", pointer(&path)))
        }
        Kind::DuplicateKey => {
            let path = pick_path(doc, rng, |v| v.as_object().is_some_and(|m| !m.is_empty()))?;
            let m = get_mut(doc, &path)?.as_object_mut()?;
            let keys: Vec<String> = m.keys().filter(|k| !k.starts_with(DUP)).cloned().collect();
            let key = rng.pick(&keys).clone();
            let original = m.get(&key)?.clone();
            let value = match (&original, rng.chance(0.5)) {
                (Value::Number(_), true) => mutated_number(&original, rng),
                _ => original,
            };
            *dup += 1;
            let note = format!("duplicate {}/{key} = {}", pointer(&path), short(&value));
            m.insert(format!("{DUP}{dup}:{key}"), value);
            Some(note)
        }
        Kind::NonFiniteText => {
            let path = pick_path(doc, rng, Value::is_number)?;
            let token = *rng.pick(&[
                "NaN",
                "Infinity",
                "-Infinity",
                "nan",
                "inf",
                "1e400",
                "-1e400",
                "+1",
                "01",
                ".5",
                "1.",
            ]);
            *get_mut(doc, &path)? = raw(token);
            Some(format!("set {} = {token} (text)", at(&path)))
        }
        Kind::LongArray => long_array(doc, rng),
        Kind::Timing => {
            let (section, field, value) = if rng.chance(0.7) {
                let dt = [
                    0.9, 1.6, 0.7, 7.2, 8.0, 0.3, 2.4, 0.125, 0.01, 1e-3, 1e-5, 3600.0,
                ];
                ("dwa", "sampling_time_s", *rng.pick(&dt))
            } else {
                let d = [60.0, 61.0, 59.5, 7200.0, 1e9, 1e-3, 0.5, 1.0];
                ("simulation", "duration_s", *rng.pick(&d))
            };
            let top = doc.as_object_mut()?;
            let section_value = top.entry(section).or_insert_with(|| json!({}));
            section_value
                .as_object_mut()?
                .insert(field.into(), json!(value));
            Some(format!("set /{section}/{field} = {value}"))
        }
        Kind::NonAsciiName => {
            let path = pick_path(doc, rng, |v| {
                v.as_object().is_some_and(|m| m.contains_key("name"))
            })
            .unwrap_or_default();
            let name = "Halle Süd – 東京 🚚 ñ";
            get_mut(doc, &path)?
                .as_object_mut()?
                .insert("name".into(), json!(name));
            Some(format!("set {}/name = {name:?}", pointer(&path)))
        }
        Kind::Truncate => None,
    }
}

/// 10^5 of something: transport points (random, on a fine lattice, or all
/// equal), tiny obstacles, polygon vertices, or characters of a name.
fn long_array(doc: &mut Value, rng: &mut Rng) -> Option<String> {
    let area = |k: &str| {
        doc.pointer(&format!("/area/{k}"))
            .and_then(Value::as_f64)
            .unwrap_or(50.0)
    };
    let (w, h) = (area("width_m"), area("height_m"));
    let top = doc.as_object_mut()?;
    let (field, value, what) = match rng.below(6) {
        0 => (
            "transport_points",
            (0..LONG)
                .map(|_| json!({"x_m": rng.unit() * w, "y_m": rng.unit() * h}))
                .collect(),
            "random transport points",
        ),
        1 => {
            // Distinct points 0.13 m apart, in the hall's interior.
            let side = (LONG as f64).sqrt().ceil() as usize;
            (
                "transport_points",
                (0..LONG)
                    .map(|k| {
                        json!({"x_m": 3.5 + 0.13 * (k % side) as f64, "y_m": 3.5 + 0.13 * (k / side) as f64})
                    })
                    .collect(),
                "transport points on a 0.13 m lattice",
            )
        }
        2 => (
            "transport_points",
            vec![json!({"x_m": 5, "y_m": 5}); LONG],
            "equal transport points",
        ),
        3 => (
            "obstacles",
            (0..LONG)
                .map(|_| {
                    json!({"kind": "circle", "centre_x_m": rng.unit() * w, "centre_y_m": rng.unit() * h, "radius_m": 0.01})
                })
                .collect(),
            "tiny circles",
        ),
        4 => {
            let vertices: Vec<Value> = (0..LONG)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / LONG as f64;
                    json!([25.0 + 3.0 * a.cos(), 25.0 + 3.0 * a.sin()])
                })
                .collect();
            let obstacles = top.entry("obstacles").or_insert_with(|| json!([]));
            obstacles
                .as_array_mut()?
                .push(json!({"kind": "polygon", "vertices_m": vertices}));
            return Some(format!("add a polygon of {LONG} vertices"));
        }
        _ => {
            top.insert("name".into(), json!("n".repeat(10 * LONG)));
            return Some(format!("set /name = {} characters", 10 * LONG));
        }
    };
    top.insert(field.into(), Value::Array(value));
    Some(format!("set /{field} = {LONG} {what}"))
}

/// The first `n` bytes of `s`, cut back to a character boundary.
pub fn head(s: &str, n: usize) -> &str {
    let mut end = n.min(s.len());
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    &s[..end]
}

fn short(v: &Value) -> String {
    let mut s = String::new();
    write_json(v, 0, &mut s);
    let s = s.split_whitespace().collect::<Vec<_>>().join(" ");
    if s.len() > 60 {
        format!("{}...", head(&s, 60))
    } else {
        s
    }
}

/// Every kind a case can carry.
pub fn all_kinds() -> impl Iterator<Item = Kind> {
    KINDS.iter().map(|(k, _)| *k).chain([Kind::Truncate])
}

// ---------------------------------------------------------------------------
// Cases.

/// Every key of a document, for the unknown fields a message may name.
pub fn keys_of(v: &Value, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                let k = k
                    .strip_prefix(DUP)
                    .and_then(|r| r.split_once(':'))
                    .map_or(k.as_str(), |(_, k)| k);
                out.insert(k.to_string());
                keys_of(child, out);
            }
        }
        Value::Array(a) => a.iter().for_each(|c| keys_of(c, out)),
        _ => {}
    }
}

/// A shipped scenario.
pub struct Source {
    name: String,
    pub doc: Value,
}

/// The shipped scenarios of `dir`, in name order.
pub fn sources(dir: &Path) -> Vec<Source> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no shipped scenarios");
    files
        .into_iter()
        .map(|p| Source {
            name: p.file_name().unwrap().to_string_lossy().into_owned(),
            doc: serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap(),
        })
        .collect()
}

/// One case of the corpus.
pub struct Case {
    pub index: usize,
    pub source: String,
    pub kinds: Vec<Kind>,
    pub notes: Vec<String>,
    pub bytes: Vec<u8>,
    /// The document as written before any truncation: the keys a message
    /// may name.
    pub doc: Value,
}

/// Case `index` of the corpus of `seed`.
pub fn make_case(seed: u64, index: usize, sources: &[Source]) -> Case {
    let mut rng = Rng::for_case(seed, index);
    let source = &sources[index % sources.len()];
    let mut doc = source.doc.clone();
    let (mut kinds, mut notes, mut dup) = (Vec::new(), Vec::new(), 0);
    let count = 1 + rng.below(3);
    let weights: Vec<u32> = KINDS.iter().map(|(_, w)| *w).collect();
    // Ends: a wrong type applies to any document, the root at least.
    while kinds.len() < count {
        let kind = KINDS[rng.weighted(&weights)].0;
        if let Some(note) = mutate(&mut doc, kind, &mut rng, &mut dup) {
            kinds.push(kind);
            notes.push(note);
        }
    }
    let mut text = String::new();
    write_json(&doc, 0, &mut text);
    text.push('\n');
    let mut bytes = text.into_bytes();
    if rng.chance(0.1) {
        // Inside a UTF-8 sequence when there is one, half of the time.
        let inner: Vec<usize> = (0..bytes.len())
            .filter(|&k| bytes[k] & 0xC0 == 0x80)
            .collect();
        let cut = if !inner.is_empty() && rng.chance(0.5) {
            *rng.pick(&inner)
        } else {
            rng.below(bytes.len())
        };
        bytes.truncate(cut);
        kinds.push(Kind::Truncate);
        notes.push(format!("truncate at byte {cut}"));
    }
    Case {
        index,
        source: source.name.clone(),
        kinds,
        notes,
        bytes,
        doc,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text_of(v: &Value) -> String {
        let mut s = String::new();
        write_json(v, 0, &mut s);
        s
    }

    #[test]
    fn unmarked_values_are_written_as_json() {
        let v = json!({"a": [1, 2.5, -0.0, {"b": null}], "c": "t\"x", "d": [], "e": {}});
        assert_eq!(serde_json::from_str::<Value>(&text_of(&v)).unwrap(), v);
    }

    #[test]
    fn raw_tokens_and_duplicate_keys_are_written_as_marked() {
        let mut m = serde_json::Map::new();
        m.insert("a".into(), raw("NaN"));
        m.insert(format!("{DUP}1:a"), json!(2));
        let text = text_of(&Value::Object(m))
            .split_whitespace()
            .collect::<String>();
        assert_eq!(text, r#"{"a":2,"a":NaN}"#);
    }

    #[test]
    fn a_case_is_a_function_of_seed_and_index() {
        let sources = sources(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios"));
        for k in [0, 7, 1999] {
            assert_eq!(
                make_case(3, k, &sources).bytes,
                make_case(3, k, &sources).bytes
            );
        }
        assert_ne!(
            make_case(3, 7, &sources).bytes,
            make_case(4, 7, &sources).bytes
        );
    }
}
