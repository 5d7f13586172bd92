//! Well-formed JSON with a value of the wrong form is the field's error,
//! never "malformed JSON": an array of the wrong length, an enum given no
//! name, a base station without its position (docs/model.md §1, "Several
//! base stations"; §8).

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.

use scenario::Scenario;
use serde_json::{Value, json};

const PAPER: &str = include_str!("../../../scenarios/paper.json");
const IMPORTED: &str = include_str!("../../../scenarios/imported.json");

/// `text` with the field at `pointer` set to `value` (added if absent).
fn with(text: &str, pointer: &str, value: Value) -> String {
    let mut v: Value = serde_json::from_str(text).unwrap();
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    let parent = v.pointer_mut(parent).unwrap_or_else(|| panic!("{pointer}"));
    match parent {
        Value::Array(items) => items[key.parse::<usize>().unwrap()] = value,
        other => {
            other.as_object_mut().unwrap().insert(key.into(), value);
        }
    }
    serde_json::to_string_pretty(&v).unwrap()
}

/// The one-line refusal of `text`, checked to be at `path`.
fn refused(text: &str, path: &str) -> String {
    let e = Scenario::from_json(text).expect_err(path);
    let message = e.to_string();
    assert_eq!(e.path, path, "{message}");
    assert!(!message.contains('\n'), "{message}");
    assert!(!message.contains("malformed JSON"), "{message}");
    message
}

#[test]
fn a_fixed_array_of_the_wrong_length_names_the_field_and_both_lengths() {
    let text = with(IMPORTED, "/radio/import/size_m", json!([52.0, 52.0, 1.0]));
    let m = refused(&text, "radio.import.size_m");
    assert!(
        m.starts_with("radio.import.size_m: expected 2 items, got 3 (line "),
        "{m}"
    );
    // Too few reads the same way.
    let text = with(IMPORTED, "/radio/import/center_m", json!([25.0]));
    let m = refused(&text, "radio.import.center_m");
    assert!(
        m.starts_with("radio.import.center_m: expected 2 items, got 1 (line "),
        "{m}"
    );
    // Another input path: a polygon's vertex, read by serde from the
    // obstacle's buffered content (its path stops at the obstacle).
    let polygon = json!({"kind": "polygon", "vertices_m": [[1, 1], [2, 1, 0], [2, 2]]});
    let m = refused(&with(PAPER, "/obstacles/0", polygon), "obstacles[0]");
    assert!(m.contains(": expected 2 items, got 3 (line "), "{m}");
    // The right length still reads.
    assert!(Scenario::from_json(IMPORTED).is_ok());
}

#[test]
fn an_enum_given_no_name_lists_the_names_and_what_it_got() {
    let m = refused(
        &with(IMPORTED, "/radio/import/format", Value::Null),
        "radio.import.format",
    );
    assert!(
        m.starts_with("radio.import.format: expected one of `npy`, `csv`, got null (line "),
        "{m}"
    );
    // Another field and another wrong value.
    let m = refused(
        &with(PAPER, "/radio/interference", json!(3)),
        "radio.interference",
    );
    assert!(
        m.contains("expected one of `none`, `co-channel`, got 3"),
        "{m}"
    );
    // A name that is not among them stays serde's own message.
    let m = refused(
        &with(PAPER, "/radio/interference", json!("loud")),
        "radio.interference",
    );
    assert!(m.contains("unknown variant `loud`"), "{m}");
}

#[test]
fn malformed_json_is_still_called_that() {
    let e = Scenario::from_json("{\n  \"radio\": {\"interference\": }\n}").unwrap_err();
    assert!(e.to_string().starts_with("malformed JSON at line 2"), "{e}");
    let e = Scenario::from_json("{\"area\": {\"width_m\": [1, 2,]}}").unwrap_err();
    assert!(e.to_string().starts_with("malformed JSON at line 1"), "{e}");
}

#[test]
fn a_station_without_its_position_is_refused_by_the_missing_field() {
    let stations = json!([
        {"x_m": 10.0, "y_m": 25.0},
        {"y_m": 25.0, "height_m": 10.0}
    ]);
    let mut v: Value = serde_json::from_str(PAPER).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("base_station");
    o.insert("base_stations".into(), stations);
    let m = refused(&v.to_string(), "base_stations[1].x_m");
    assert!(m.contains("missing field: it is required"), "{m}");
    // The single station's form, and the other coordinate.
    let m = refused(
        &with(PAPER, "/base_station", json!({"x_m": 25.0})),
        "base_station.y_m",
    );
    assert!(m.contains("missing field"), "{m}");
    // The other fields keep their defaults (15 m high, the radio's power,
    // channel 0), and no station at all is still the paper's.
    let s = Scenario::from_json(&with(
        PAPER,
        "/base_station",
        json!({"x_m": 20.0, "y_m": 30.0}),
    ))
    .unwrap();
    let bs = &s.stations()[0];
    assert_eq!((bs.x_m, bs.y_m, bs.height_m), (20.0, 30.0, 15.0));
    assert_eq!((bs.tx_power_mw, bs.channel), (None, 0));
    let mut v: Value = serde_json::from_str(PAPER).unwrap();
    v.as_object_mut().unwrap().remove("base_station");
    let s = Scenario::from_json(&v.to_string()).unwrap();
    assert_eq!((s.stations()[0].x_m, s.stations()[0].y_m), (25.0, 25.0));
}
