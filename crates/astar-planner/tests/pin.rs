//! Regression pin: A*'s outputs on fixed maps, hashed. A change that alters
//! any path, tie-break or error changes the fingerprint.

use astar_planner::{radio_objective, shortest_path};
use nav_core::{Cell, PlanningMap};
use qosnav_fixtures::pin::{self, Fingerprint, PinMap};

/// Every ordered pair of the map's points (each point with itself included),
/// plus one pair off the lattice each way.
fn plan_all(pin: &PinMap, fp: &mut Fingerprint) {
    let radio = pin.radio();
    let outside = Cell::new(pin.map.geometry().nx(), 0);
    let pairs = pin
        .pairs()
        .chain([(outside, pin.points[0]), (pin.points[0], outside)]);
    for (s, t) in pairs {
        match shortest_path(&pin.map, s, t) {
            Ok(path) => {
                fp.cells(&path.cells);
                fp.word(u64::from(path.length.straight) << 32 | u64::from(path.length.diagonal));
                fp.float(radio_objective(&radio, &path.cells));
            }
            Err(e) => fp.error(&e),
        }
    }
}

/// The fingerprint was computed by this test on the A* of commit c49fba1
/// (binary heap open list) before the planner was optimised; it pins that
/// behaviour and is not a result of its own.
#[test]
fn astar_outputs_are_pinned() {
    let value = pin::fingerprint(plan_all);
    assert_eq!(value, 0xeb94_9f67_d9ee_c9b4, "fingerprint {value:#018x}");
}
