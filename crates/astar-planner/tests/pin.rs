//! Regression pin: A*'s outputs on fixed maps, hashed. A change that alters
//! any path, tie-break or error changes the fingerprint.

#[path = "support/pin.rs"]
mod pin;

use astar_planner::{radio_objective, shortest_path};
use nav_core::raster::RasterRadioMap;
use nav_core::{Cell, PlanningMap};
use pin::{Fingerprint, PinMap, paper_pin_map, random_pin_maps};

/// Every ordered pair of the map's points (each point with itself included),
/// plus one pair off the lattice each way.
fn plan_all(pin: &PinMap, fp: &mut Fingerprint) {
    let radio = RasterRadioMap::new(*pin.map.geometry(), pin.se.clone());
    let g = pin.map.geometry();
    let outside = Cell::new(g.nx(), 0);
    let pairs = pin
        .points
        .iter()
        .flat_map(|&s| pin.points.iter().map(move |&t| (s, t)))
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
/// behaviour and is not a result of its own. The maps are planned in turn on
/// one thread, so buffer reuse across lattices of different sizes is covered.
#[test]
fn astar_outputs_are_pinned() {
    let mut fp = Fingerprint::default();
    plan_all(&paper_pin_map(), &mut fp);
    for pin in random_pin_maps() {
        plan_all(&pin, &mut fp);
    }
    // And the paper map once more, after the others have used the buffers.
    plan_all(&paper_pin_map(), &mut fp);
    assert_eq!(
        fp.value(),
        0xeb94_9f67_d9ee_c9b4,
        "fingerprint {:#018x}",
        fp.value()
    );
}
