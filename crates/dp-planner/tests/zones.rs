#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Speed zones in the planners' time model (docs/model.md §3, "Speed
//! zones"): both planners find the plan they find without zones, and the
//! zones set its pace; against other agents' holds they refuse.

use astar_planner::{AStar, path_objective};
use dp_planner::DpPlanner;
use nav_core::raster::{RasterPlanningMap, RasterRadioMap};
use nav_core::{
    AgentId, Cell, DVec2, GlobalPlanner, GridGeometry, HoldRule, NoReservations, PlanError,
    PlanRequest, PlanningMap, retime, zone_slots,
};
use proptest::prelude::*;
use reservations::ReservationTable;

/// A hall of `nx` x `ny` cells of 1 m with some cells blocked, an SE per
/// cell and a speed factor per cell (1 or a zone's).
fn hall() -> impl Strategy<Value = (GridGeometry, Vec<bool>, Vec<f64>, Vec<f64>)> {
    (3u32..8, 3u32..8).prop_flat_map(|(nx, ny)| {
        let n = (nx * ny) as usize;
        let g = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).unwrap();
        (
            Just(g),
            prop::collection::vec(prop::bool::weighted(0.15), n),
            prop::collection::vec(0.0f64..10.0, n),
            prop::collection::vec(
                prop_oneof![3 => Just(1.0), 1 => Just(0.5), 1 => Just(0.8), 1 => Just(0.25)],
                n,
            ),
        )
    })
}

fn request(g: &GridGeometry) -> PlanRequest {
    PlanRequest {
        start: DVec2::new(0.5, 0.5),
        goal: DVec2::new(g.width_m() - 0.5, g.height_m() - 0.5),
        t0_s: 0.0,
        agent: AgentId(0),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn zones_set_the_pace_of_the_plan_found_without_them(
        (g, mut blocked, se, factors) in hall()
    ) {
        blocked[0] = false;
        *blocked.last_mut().unwrap() = false;
        let plain = RasterPlanningMap::new(g, blocked, 0.0);
        let zoned = plain.clone().with_speed_factors(factors);
        let radio = RasterRadioMap::new(g, se.clone());
        let planners: [&dyn GlobalPlanner; 2] = [&AStar::default(), &DpPlanner::default()];
        for planner in planners {
            let without = planner.plan(&request(&g), &plain, &radio, &NoReservations);
            let with = planner.plan(&request(&g), &zoned, &radio, &NoReservations);
            match (without, with) {
                (Ok(a), Ok(b)) => {
                    prop_assert_eq!(&b.cells, &retime(&a.cells, &zoned));
                    let sum = path_objective(b.cells.iter().map(|&c| se[g.index(c)]));
                    prop_assert_eq!(b.objective.to_bits(), sum.to_bits());
                    // Every cell entered by a move is held as long as the
                    // step's slower end needs.
                    let mut n = 1;
                    while n < b.cells.len() {
                        let run = b.cells[n..].iter().take_while(|&&c| c == b.cells[n]).count();
                        if b.cells[n] != b.cells[n - 1] {
                            let f = zoned.cell_speed_factor(b.cells[n - 1])
                                .min(zoned.cell_speed_factor(b.cells[n]));
                            prop_assert!(run >= zone_slots(f));
                        }
                        n += run;
                    }
                }
                (Err(a), Err(b)) => prop_assert_eq!(a, b),
                (a, b) => prop_assert!(false, "{:?} vs {:?}", a, b),
            }
        }
    }
}

#[test]
fn a_plan_against_holds_on_a_map_with_zones_is_refused() {
    let g = GridGeometry::new(4.0, 4.0, 1.0).unwrap();
    let map = RasterPlanningMap::new(g, vec![false; 16], 0.0).with_speed_factors(vec![0.5; 16]);
    let radio = RasterRadioMap::new(g, vec![1.0; 16]);
    let mut table = ReservationTable::new(g, HoldRule::NONE);
    table
        .reserve_stay(AgentId(1), Cell::new(3, 0), 0.0)
        .unwrap();
    let planners: [&dyn GlobalPlanner; 2] = [&AStar::default(), &DpPlanner::default()];
    for planner in planners {
        assert_eq!(
            planner.plan(&request(&g), &map, &radio, &table),
            Err(PlanError::SpeedZonesAgainstHolds)
        );
    }
}
