use super::*;
use std::path::Path;

const PAPER: &str = include_str!("../../../scenarios/paper.json");
const MINIMAL: &str = r#"{
  "obstacles": [],
  "transport_points": [{"x_m": 5, "y_m": 5}, {"x_m": 45, "y_m": 5}, {"x_m": 5, "y_m": 45}]
}"#;

fn err(text: &str) -> String {
    Scenario::from_json(text).unwrap_err().to_string()
}

/// The minimal scenario with one JSON pointer replaced: the way each test
/// below breaks exactly one thing.
fn with(pointer: &str, value: serde_json::Value) -> String {
    let mut v: serde_json::Value = serde_json::from_str(PAPER).unwrap();
    *v.pointer_mut(pointer).unwrap() = value;
    v.to_string()
}

#[test]
fn paper_scenario_is_the_spec_layout() {
    let s = Scenario::from_json(PAPER).unwrap();
    assert_eq!(s.obstacles.len(), 4 + 8 + 4);
    assert_eq!(s.transport_points.len(), 8);
    // Every parameter of the file equals its default: the file spells the defaults out.
    let d = Scenario::from_json(MINIMAL).unwrap();
    assert_eq!(s.area, d.area);
    assert_eq!(s.stations(), d.stations());
    assert_eq!(s.agvs, d.agvs);
    assert_eq!(s.planning, d.planning);
    assert_eq!(s.dwa, d.dwa);
    assert_eq!(s.simulation, d.simulation);
    assert_eq!(s.radio.shadowing.std_db, Some(5.9));
    assert_eq!(
        d.radio.shadowing.std_db, None,
        "the default takes the model's own std"
    );
}

#[test]
fn round_trips_through_json() {
    let s = Scenario::from_json(PAPER).unwrap();
    assert_eq!(Scenario::from_json(&s.to_json_pretty()).unwrap(), s);
}

#[test]
fn unknown_field_is_named_with_its_path() {
    let e = err(&with("/agvs/count", serde_json::json!(3))
        .replace("\"antenna_height_m\"", "\"antenna_hieght_m\""));
    assert!(e.starts_with("agvs.antenna_hieght_m: unknown field"), "{e}");
}

#[test]
fn wrong_unit_is_called_a_wrong_unit() {
    let e = err(&PAPER.replacen("\"height_m\": 15.0", "\"height_ft\": 49.2", 1));
    assert_eq!(
        e,
        "base_station.height_ft: unknown field `height_ft` (wrong unit? this field is `height_m`)"
    );
}

#[test]
fn unknown_obstacle_field_and_kind() {
    let e = err(&PAPER.replacen("\"radius_m\": 0.4", "\"radius_cm\": 40", 1));
    assert!(
        e.starts_with("obstacles[12].radius_cm: unknown field"),
        "{e}"
    );
    let e = err(&PAPER.replacen("\"kind\": \"circle\"", "\"kind\": \"blob\"", 1));
    assert!(
        e.starts_with("obstacles[12].kind: unknown variant `blob`"),
        "{e}"
    );
}

#[test]
fn wrong_type_names_the_field() {
    let e = err(&with(
        "/area/grid_step_m",
        serde_json::json!("half a metre"),
    ));
    assert!(
        e.starts_with("area.grid_step_m: invalid type: string"),
        "{e}"
    );
}

#[test]
fn malformed_json_gives_line_and_column() {
    let e = err("{\n  \"obstacles\": [,]\n}");
    assert_eq!(e, "malformed JSON at line 2, column 17: expected value");
    let e = err(&format!("{PAPER} {{}}"));
    assert_eq!(e, "trailing content after the scenario object");
}

#[test]
fn missing_layout_is_refused() {
    let e = err(r#"{"obstacles": []}"#);
    assert!(e.starts_with("transport_points: missing field"), "{e}");
}

#[test]
fn bad_values_are_refused_with_their_path() {
    let cases = [
        (
            "/area/grid_step_m",
            serde_json::json!(0.0),
            "area.grid_step_m: must be positive, got 0",
        ),
        (
            "/area/grid_step_m",
            serde_json::json!(-0.5),
            "area.grid_step_m: must be positive, got -0.5",
        ),
        (
            "/area/grid_step_m",
            serde_json::json!(0.3),
            "area.grid_step_m: area 50 m x 50 m is not a whole number of 0.3 m cells",
        ),
        (
            "/base_station/x_m",
            serde_json::json!(60.0),
            "base_station: (60, 25) m is outside the area",
        ),
        (
            "/transport_points/3/y_m",
            serde_json::json!(-1.0),
            "transport_points[3]: (45, -1) m is outside the area",
        ),
        (
            "/transport_points/3/x_m",
            serde_json::json!(5.0),
            "transport_points[3]: (5, 45) m duplicates transport_points[1]",
        ),
        (
            "/transport_points",
            serde_json::json!([{"x_m": 5, "y_m": 5}, {"x_m": 6, "y_m": 5}]),
            "transport_points: 2 transport points are too few for 3 AGVs (each AGV starts at its own point, and a task needs another)",
        ),
        (
            "/obstacles/12/radius_m",
            serde_json::json!(-0.4),
            "obstacles[12].radius_m: must be positive, got -0.4",
        ),
        (
            "/obstacles/5/max_x_m",
            serde_json::json!(8.0),
            "obstacles[5]: rectangle must have max_x_m > min_x_m and max_y_m > min_y_m",
        ),
        (
            "/planning/slot_slack",
            serde_json::json!(0.9),
            "planning.slot_slack: must be at least 1, got 0.9",
        ),
        (
            "/agvs/count",
            serde_json::json!(0),
            "agvs.count: must be at least 1, got 0",
        ),
        (
            "/dwa/v_samples",
            serde_json::json!(1),
            "dwa.v_samples: must be at least 2, got 1",
        ),
        (
            "/simulation/duration_s",
            serde_json::json!(10.5),
            "simulation.duration_s: 10.5 s is not a whole number of sampling times of 1 s",
        ),
        (
            "/radio/shadowing/decorrelation_m",
            serde_json::json!(0),
            "radio.shadowing.decorrelation_m: must be positive, got 0",
        ),
    ];
    for (pointer, value, expected) in cases {
        assert_eq!(err(&with(pointer, value)), expected, "{pointer}");
    }
}

#[test]
fn negative_count_is_a_type_error() {
    let e = err(&with("/agvs/count", serde_json::json!(-3)));
    assert!(
        e.starts_with("agvs.count: invalid value: integer `-3`"),
        "{e}"
    );
}

#[test]
fn polygons_must_be_convex() {
    let poly = |v: serde_json::Value| {
        with(
            "/obstacles/0",
            serde_json::json!({"kind": "polygon", "vertices_m": v}),
        )
    };
    assert!(
        Scenario::from_json(&poly(serde_json::json!([[1, 1], [3, 1], [3, 3], [1, 3]]))).is_ok()
    );
    assert!(
        Scenario::from_json(&poly(serde_json::json!([[1, 1], [1, 3], [3, 3], [3, 1]]))).is_ok()
    );
    let e = err(&poly(serde_json::json!([
        [1, 1],
        [3, 1],
        [2, 2],
        [3, 3],
        [1, 3]
    ])));
    assert!(
        e.starts_with("obstacles[0].vertices_m: polygon must be convex"),
        "{e}"
    );
    let e = err(&poly(serde_json::json!([[1, 1], [3, 1]])));
    assert_eq!(
        e,
        "obstacles[0].vertices_m: a polygon needs at least 3 vertices, got 2"
    );
    // A pentagram turns the same way at every vertex but winds twice.
    let star: Vec<[f64; 2]> = (0..5)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k * 2) / 5.0;
            [10.0 + 3.0 * a.cos(), 10.0 + 3.0 * a.sin()]
        })
        .collect();
    let e = err(&poly(serde_json::json!(star)));
    assert!(e.contains("convex"), "{e}");
}

#[test]
fn missing_file_names_the_file() {
    let e = Scenario::load(Path::new("no/such/scenario.json")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "cannot read no/such/scenario.json: no such file"
    );
}

#[test]
fn nesting_beyond_the_limit_is_refused_before_parsing() {
    // In a field that takes an array, where only the depth is wrong, and
    // 100 000 deep: both stop at the 65th bracket, naming the limit.
    let n = 100_000;
    let deep = PAPER.replacen(
        "\"obstacles\": [",
        &format!("\"obstacles\": {}[", "[".repeat(n)),
        1,
    );
    let e = Scenario::from_json(&deep).unwrap_err().to_string();
    assert!(
        e.starts_with("nested deeper than the limit of 64 levels at line "),
        "{e}"
    );
    // At the limit the parser sees it, and refuses it for its type.
    let at_limit = format!("{}{}", "[".repeat(64), "]".repeat(64));
    let e = Scenario::from_json(&at_limit).unwrap_err().to_string();
    assert!(e.contains("a scenario is one JSON object"), "{e}");
}

/// The paper with `base_station` replaced by the list `stations`.
fn with_stations(stations: serde_json::Value) -> String {
    let mut v: serde_json::Value = serde_json::from_str(PAPER).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("base_station");
    o.insert("base_stations".into(), stations);
    v.to_string()
}

#[test]
fn base_stations_as_a_list_or_one() {
    use serde_json::json;
    // The single form is a list of one with the radio's power and channel 0.
    let one = Scenario::from_json(PAPER).unwrap();
    let stations = one.stations();
    assert_eq!(stations.len(), 1);
    assert_eq!((stations[0].tx_power_mw, stations[0].channel), (None, 0));
    assert_eq!(
        one.radio.station_power_dbm(&stations[0]),
        one.radio.tx_power_dbm()
    );
    assert_eq!(one.station_path(0), "base_station");
    // Neither given: the paper's station.
    assert_eq!(Scenario::from_json(MINIMAL).unwrap().stations(), stations);
    let two = Scenario::from_json(&with_stations(json!([
        {"name": "a", "x_m": 10, "y_m": 25},
        {"x_m": 40, "y_m": 25, "tx_power_mw": 100, "channel": 2}
    ])))
    .unwrap();
    let s = two.stations();
    assert_eq!((s.len(), s[0].height_m, s[1].channel), (2, 15.0, 2));
    assert_eq!(two.radio.station_power_dbm(&s[1]), 20.0);
    assert_eq!(two.station_path(1), "base_stations[1]");
    // A round trip keeps the list.
    assert_eq!(Scenario::from_json(&two.to_json_pretty()).unwrap(), two);

    let cases = [
        (json!([]), "base_stations: must be at least 1, got 0"),
        (
            json!([{"x_m": 10, "y_m": 25}, {"x_m": 60, "y_m": 25}]),
            "base_stations[1]: (60, 25) m is outside the area",
        ),
        (
            json!([{"x_m": 10, "y_m": 25, "tx_power_mw": 0}]),
            "base_stations[0].tx_power_mw: must be positive, got 0",
        ),
        (
            json!([{"x_m": 10, "y_m": 25, "tx_power_mw": 1e7}]),
            "base_stations[0].tx_power_mw: 10000000 mW is 70.0 dBm, outside -60 to 60 dBm",
        ),
        (
            json!([{"x_m": 10, "y_m": 25, "height_m": 0}]),
            "base_stations[0].height_m: must be positive, got 0",
        ),
    ];
    for (list, expect) in cases {
        assert_eq!(err(&with_stations(list)), expect);
    }
    let many: Vec<_> = (0..=limits::MAX_BASE_STATIONS)
        .map(|k| json!({"x_m": 1 + k % 40, "y_m": 25}))
        .collect();
    let e = err(&with_stations(json!(many)));
    assert!(e.starts_with("base_stations: "), "{e}");
    // Both forms at once are ambiguous.
    let mut v: serde_json::Value = serde_json::from_str(PAPER).unwrap();
    v["base_stations"] = json!([{"x_m": 10, "y_m": 25}]);
    assert_eq!(
        err(&v.to_string()),
        "base_stations: give either base_station (one) or base_stations (a list), not both"
    );
    let mut v: serde_json::Value = serde_json::from_str(PAPER).unwrap();
    v["radio"]["interference"] = json!("loud");
    let e = err(&v.to_string());
    assert!(e.starts_with("radio.interference: "), "{e}");
}

#[test]
fn the_los_state_and_its_clutter() {
    use serde_json::json;
    let los = |pl: serde_json::Value, clutter: Option<serde_json::Value>| {
        let mut v: serde_json::Value = serde_json::from_str(PAPER).unwrap();
        v["radio"]["path_loss"] = pl;
        if let Some(c) = clutter {
            v["radio"]["clutter"] = c;
        }
        v.to_string()
    };
    let s = Scenario::from_json(&los(
        json!({"model": "inf-dh-nlos", "los": "probabilistic"}),
        Some(json!({"density": 0.4})),
    ))
    .unwrap();
    assert_eq!(s.radio.path_loss.los(), Los::Probabilistic);
    let c = s.radio.resolved_clutter();
    assert_eq!(
        (c.density, c.height_m, c.size_m, c.correlation_m),
        (0.4, 6.0, 2.0, 1.0)
    );
    // The paper's file stays as it was written: `never` is left out.
    let paper = Scenario::from_json(PAPER).unwrap();
    assert_eq!(paper.radio.path_loss, PathLoss::PAPER);
    assert!(!paper.to_json_pretty().contains("\"los\""));
    assert!(!paper.to_json_pretty().contains("clutter"));
    let cases = [
        (
            los(json!({"model": "inf-los", "los": "always"}), None),
            "radio.path_loss.los: unknown field `los`",
        ),
        (
            los(json!({"model": "inf-sh-nlos", "los": "sometimes"}), None),
            // A tagged enum's content is buffered: serde's path stops at it.
            "radio.path_loss: unknown variant `sometimes`, expected one of `never`, `always`, `probabilistic`",
        ),
        (
            los(
                json!({"model": "inf-sh-nlos"}),
                Some(json!({"density": 0.4})),
            ),
            "radio.clutter: only a probabilistic LOS state (radio.path_loss.los) uses the clutter",
        ),
        (
            los(
                json!({"model": "inf-sh-nlos", "los": "probabilistic"}),
                Some(json!({"density": 1.0})),
            ),
            "radio.clutter.density: must be between 1e-6 and 0.999999, got 1",
        ),
        (
            los(
                json!({"model": "inf-sh-nlos", "los": "probabilistic"}),
                Some(json!({"size_m": 400})),
            ),
            "radio.clutter.los_correlation_m: must be at most 25 m, half the area's longer side (beyond it the field is nearly constant over the hall), got 200",
        ),
    ];
    for (text, expect) in cases {
        let e = err(&text);
        assert!(e.starts_with(expect), "{e}");
    }
}

#[test]
fn an_import_is_checked_by_the_file_alone() {
    use serde_json::json;
    let import = |im: serde_json::Value| {
        let mut v: serde_json::Value = serde_json::from_str(PAPER).unwrap();
        v["radio"]["import"] = im;
        v
    };
    let ok = import(json!({"format": "npy", "path": "m.npy",
        "center_m": [25, 25], "size_m": [52, 52], "cell_size_m": [1, 1]}));
    let s = Scenario::from_json(&ok.to_string()).unwrap();
    let im = s.radio.import.as_ref().unwrap();
    assert_eq!(
        (im.quantity(), im.shadowing),
        (ImportQuantity::PathGain, false)
    );
    assert_eq!(Scenario::from_json(&s.to_json_pretty()).unwrap(), s);
    let mut two = ok.clone();
    let o = two.as_object_mut().unwrap();
    o.remove("base_station");
    o.insert(
        "base_stations".into(),
        json!([{"x_m": 10, "y_m": 25}, {"x_m": 40, "y_m": 25}]),
    );
    // Two stations: one file (transmitter k at station k), one file per
    // station, or a transmitter per station are all well formed.
    let with = |v: &serde_json::Value, key: &str, value: serde_json::Value| {
        let mut v = v.clone();
        v["radio"]["import"][key] = value;
        v
    };
    for v in [
        two.clone(),
        with(&two, "tx", json!([1, 0])),
        with(&two, "path", json!(["a.npy", "b.npy"])),
    ] {
        let s = Scenario::from_json(&v.to_string()).unwrap();
        assert_eq!(Scenario::from_json(&s.to_json_pretty()).unwrap(), s);
    }
    let mut los = ok.clone();
    los["radio"]["path_loss"]["los"] = json!("always");
    let cases = [
        (
            import(json!({"format": "csv", "path": "m.csv", "size_m": [50, 50]})),
            "radio.import.size_m: a CSV map carries its own lattice: leave it out",
        ),
        (
            import(json!({"format": "csv", "path": "m.csv", "quantity": "rss_dbm"})),
            "radio.import: a CSV map is read from its snr_db column",
        ),
        (
            import(json!({"format": "npy", "path": "m.npy", "center_m": [25, 25]})),
            "radio.import.size_m: a .npy map needs it",
        ),
        (
            import(
                json!({"format": "npy", "path": "m.npy", "center_m": [25, 25],
                "size_m": [50, -1], "cell_size_m": [1, 1]}),
            ),
            "radio.import.size_m: must be positive, got -1",
        ),
        (
            import(json!({"format": "npy", "path": ""})),
            "radio.import.path: must name a file",
        ),
        (
            import(json!({"format": "hdf5", "path": "m.h5"})),
            "radio.import.format: unknown variant `hdf5`",
        ),
        (
            with(&two, "tx", json!(1)),
            "radio.import.tx: names one transmitter for 2 base stations",
        ),
        (
            with(&two, "tx", json!([0, 1, 2])),
            "radio.import.tx: lists 3 transmitters for 2 base stations",
        ),
        (
            with(&two, "path", json!(["a.npy", "b.npy", "c.npy"])),
            "radio.import.path: lists 3 files for 2 base stations",
        ),
        (
            with(&two, "path", json!(["a.npy", ""])),
            "radio.import.path[1]: must name a file",
        ),
        (with(&two, "path", json!(7)), "radio.import.path: "),
        (
            los,
            "radio.path_loss.los: an imported map is the whole link",
        ),
    ];
    for (v, expect) in cases {
        let e = err(&v.to_string());
        assert!(e.starts_with(expect), "{e}");
    }
}

#[test]
fn a_qos_section_takes_classes_in_agv_order_and_refuses_by_field() {
    use serde_json::json;
    let with = |q: serde_json::Value| {
        let mut v: serde_json::Value = serde_json::from_str(PAPER).unwrap();
        v["agvs"]["count"] = json!(5);
        v["qos"] = q;
        v
    };
    let ok = with(json!({"required_rate_mbps": 60, "survival_time_s": 2,
        "classes": [{"name": "forklifts", "agvs": 2, "required_rate_mbps": 100},
                    {"name": "carts", "agvs": 1, "survival_time_s": 0.5}]}));
    let s = Scenario::from_json(&ok.to_string()).unwrap();
    assert_eq!(Scenario::from_json(&s.to_json_pretty()).unwrap(), s);
    let q = s.qos.as_ref().unwrap();
    assert_eq!(q.scheduler, QosScheduler::EqualShare);
    let classes = q.classes_of(5);
    let got: Vec<(&str, std::ops::Range<usize>, f64, f64)> = classes
        .iter()
        .map(|c| {
            (
                c.name.as_str(),
                c.agvs.clone(),
                c.required_rate_mbps,
                c.survival_time_s,
            )
        })
        .collect();
    assert_eq!(
        got,
        vec![
            ("forklifts", 0..2, 100.0, 2.0),
            ("carts", 2..3, 60.0, 0.5),
            ("default", 3..5, 60.0, 2.0),
        ]
    );
    // Without classes, one class of every AGV; classes that hold every AGV
    // leave no `default`.
    let plain = with(json!({"required_rate_mbps": 60, "scheduler": "guaranteed"}));
    let s = Scenario::from_json(&plain.to_string()).unwrap();
    let q = s.qos.unwrap();
    assert_eq!(q.scheduler, QosScheduler::Guaranteed);
    assert_eq!(q.classes_of(5).len(), 1);
    assert_eq!(q.classes_of(5)[0].agvs, 0..5);
    let full = with(json!({"required_rate_mbps": 60, "classes": [{"name": "a", "agvs": 5}]}));
    let q = Scenario::from_json(&full.to_string()).unwrap().qos.unwrap();
    assert_eq!(q.classes_of(5).len(), 1);
    let cases = [
        (
            json!({}),
            "qos.required_rate_mbps: missing field: it is required",
        ),
        (
            json!({"required_rate_mbps": -1}),
            "qos.required_rate_mbps: must not be negative, got -1",
        ),
        (
            json!({"required_rate_mbps": 1, "survival_time_s": f64::MAX}),
            "qos.survival_time_s: must be",
        ),
        (
            json!({"required_rate_mbps": 1, "scheduler": "fair"}),
            "qos.scheduler: unknown variant `fair`",
        ),
        (
            json!({"required_rate_mbps": 1, "rate": 3}),
            "qos.rate: unknown field `rate`",
        ),
        (
            json!({"required_rate_mbps": 1, "classes": [{"name": "default", "agvs": 1}]}),
            "qos.classes[0].name: must be a name other than \"default\"",
        ),
        (
            json!({"required_rate_mbps": 1, "classes": [{"name": "a", "agvs": 1}, {"name": "a", "agvs": 1}]}),
            "qos.classes[1].name: \"a\" names an earlier class too",
        ),
        (
            json!({"required_rate_mbps": 1, "classes": [{"name": "a", "agvs": 0}]}),
            "qos.classes[0].agvs: ",
        ),
        (
            json!({"required_rate_mbps": 1, "classes": [{"name": "a", "agvs": 4}, {"name": "b", "agvs": 2}]}),
            "qos.classes: hold 6 AGVs between them, more than agvs.count 5",
        ),
        (
            json!({"required_rate_mbps": 1, "classes": [{"name": "a", "agvs": 1, "required_rate_mbps": 1e9}]}),
            "qos.classes[0].required_rate_mbps: must be",
        ),
    ];
    for (q, expect) in cases {
        let e = err(&with(q).to_string());
        assert!(e.starts_with(expect), "{e} (expected {expect})");
    }
}
