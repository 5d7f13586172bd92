//! Building a big hall's world through the façade: the generated halls of
//! `qosnav_fixtures::halls` (0.5 m cells, 1 m x 10 m shelves every 8 m)
//! with the paper's radio and fleet settings, as `qosnav validate` and
//! every run build them (the grid with its distance raster and free mask,
//! the shadowing generator, trial 0's radio map, the planners); and one
//! trial's radio maps once the world stands.

use criterion::{Criterion, criterion_group, criterion_main};
use qosnav::{Scenario, World};
use qosnav_fixtures::halls::Hall;
use serde_json::{Value, json};
use std::path::Path;
use std::time::Duration;

/// paper.json with the hall's area, shelves and walls, the base station at
/// the centre and transport points near the four corners.
fn hall_scenario(side: u32) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.json");
    let text = std::fs::read_to_string(&path).expect("paper.json reads");
    let mut s: Value = serde_json::from_str(&text).expect("paper.json parses");
    let hall = Hall::new(side);
    let l = hall.side_m();
    let rect = |name: String, [x0, y0, x1, y1]: [f64; 4]| {
        json!({"kind": "rectangle", "name": name,
               "min_x_m": x0, "min_y_m": y0, "max_x_m": x1, "max_y_m": y1})
    };
    let walls = [
        [0.0, 0.0, l, 0.5],
        [0.0, l - 0.5, l, l],
        [0.0, 0.0, 0.5, l],
        [l - 0.5, 0.0, l, l],
    ];
    let obstacles: Vec<Value> = walls
        .into_iter()
        .chain(hall.shelf_rectangles())
        .enumerate()
        .map(|(k, r)| rect(format!("o{k}"), r))
        .collect();
    s["name"] = json!(format!("generated hall, {side} m"));
    s["area"]["width_m"] = json!(l);
    s["area"]["height_m"] = json!(l);
    s["base_station"]["x_m"] = json!(l / 2.0);
    s["base_station"]["y_m"] = json!(l / 2.0);
    s["obstacles"] = Value::Array(obstacles);
    s["transport_points"] = json!([
        {"name": "a", "x_m": 5.0, "y_m": 5.0},
        {"name": "b", "x_m": l - 5.0, "y_m": l - 5.0},
        {"name": "c", "x_m": 5.0, "y_m": l - 5.0},
        {"name": "d", "x_m": l - 5.0, "y_m": 5.0},
    ]);
    Scenario::from_json(&s.to_string()).expect("the hall scenario parses")
}

fn big_hall(c: &mut Criterion) {
    let mut group = c.benchmark_group("big_hall");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    for side in [100, 200, 400] {
        let scenario = hall_scenario(side);
        group.bench_function(format!("world/{side}m"), |b| {
            b.iter(|| World::new(scenario.clone()).expect("the hall builds"))
        });
        let world = World::new(scenario).expect("the hall builds");
        let mut pair = 0;
        group.bench_function(format!("radio_maps_of_a_trial_pair/{side}m"), |b| {
            b.iter(|| {
                pair += 1;
                world.radio_map_pair(0, pair)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, big_hall);
criterion_main!(benches);
