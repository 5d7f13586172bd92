//! Refusals at the top of the file name the field, or say that the file is
//! not one object: found by the scenario fuzz test of qosnav.

use scenario::Scenario;

fn refused(text: &str) -> String {
    let e = Scenario::from_json(text).expect_err("refused");
    let m = e.to_string();
    assert_eq!(m.lines().count(), 1, "{m}");
    m
}

#[test]
fn a_missing_or_duplicate_field_is_named_by_its_path() {
    let m = refused(r#"{"obstacles": []}"#);
    assert!(m.starts_with("transport_points: missing field"), "{m}");
    let m = refused(r#"{"obstacles": [], "transport_points": [], "obstacles": []}"#);
    assert!(m.starts_with("obstacles: duplicate field"), "{m}");
    let m =
        refused(r#"{"obstacles": [{"kind": "circle", "centre_x_m": 1}], "transport_points": []}"#);
    assert!(
        m.starts_with("obstacles[0].centre_y_m: missing field"),
        "{m}"
    );
    let m = refused(
        r#"{"area": {"width_m": 1, "width_m": 2}, "obstacles": [], "transport_points": []}"#,
    );
    assert!(m.starts_with("area.width_m: duplicate field"), "{m}");
}

#[test]
fn a_file_that_is_not_one_object_says_so() {
    for (text, got) in [
        ("true", "boolean `true`"),
        ("\"x\"", "string \"x\""),
        ("null", "null"),
        ("3", "integer `3`"),
    ] {
        let m = refused(text);
        assert!(m.starts_with("malformed JSON at line 1, column "), "{m}");
        assert!(
            m.ends_with(&format!("a scenario is one JSON object, got {got}")),
            "{m}"
        );
    }
    let m = refused("[]");
    assert!(
        m.ends_with("a scenario is one JSON object, got an array"),
        "{m}"
    );
}

#[test]
fn too_many_obstacles_are_refused_before_the_grid_is_built() {
    let circle = r#"{"kind": "circle", "centre_x_m": 10, "centre_y_m": 10, "radius_m": 0.01}"#;
    let many = vec![circle; 10_001].join(",");
    let text = format!(r#"{{"obstacles": [{many}], "transport_points": []}}"#);
    let m = refused(&text);
    assert!(m.starts_with("obstacles: "), "{m}");
    assert!(m.contains("10000"), "{m}");
}
