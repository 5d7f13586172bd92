//! Regression pin: the DP planner's outputs on fixed maps, hashed. A change
//! that alters any trajectory, tie-break, objective bit or error changes the
//! fingerprint.

use astar_planner::shortest_path;
use dp_planner::{DpPlanner, optimal_cells, slot_count};
use nav_core::{GlobalPlanner, PlanRequest, PlanningMap};
use qosnav_fixtures::pin::{self, Fingerprint, PinMap};

/// Every ordered pair of the map's points, with N one short of the A* path
/// (an error), N = P, N = ceil(1.3 P) and N = 2 P + 3; plus the planner
/// itself from cell centres.
fn plan_all(pin: &PinMap, fp: &mut Fingerprint) {
    let g = *pin.map.geometry();
    let radio = pin.radio();
    let planner = DpPlanner::default();
    for (s, t) in pin.pairs() {
        let p = match shortest_path(&pin.map, s, t) {
            Ok(path) => path.cells.len(),
            Err(e) => {
                fp.error(&e);
                // The DP must fail the same way with any N.
                3
            }
        };
        let slots = [
            p - 1,
            p,
            slot_count(p, 1.3).expect("a valid slack"),
            2 * p + 3,
        ];
        for n in slots {
            match optimal_cells(&pin.map, &pin.se, s, t, n) {
                Ok(plan) => {
                    fp.cells(&plan.cells);
                    fp.float(plan.objective);
                    fp.word(plan.slot_cells as u64);
                }
                Err(e) => fp.error(&e),
            }
        }
        let request = PlanRequest {
            start: g.centre(s),
            goal: g.centre(t),
            t0_s: 0.0,
            agent: nav_core::AgentId(0),
        };
        match planner.plan(&request, &pin.map, &radio, &nav_core::NoReservations) {
            Ok(t) => {
                fp.cells(&t.cells);
                fp.float(t.objective);
            }
            Err(e) => fp.error(&e),
        }
    }
}

/// The fingerprint was computed by this test on the DP planner of commit
/// c49fba1 before it was optimised; it pins that behaviour and is not a
/// result of its own.
#[test]
fn dp_outputs_are_pinned() {
    let value = pin::fingerprint(plan_all);
    assert_eq!(value, 0xa2da_76a5_dde3_0d01, "fingerprint {value:#018x}");
}
