//! One task planned as `qosnav plan` plans it (docs/model.md §7): the
//! checks of its points, the plan as AGV 0 alone at t = 0, and the JSON
//! object it prints. The binary and the Python package share it, naming the
//! arguments as their users spell them ([`Names`]).

use crate::{Error, GlobalKind, World};
use nav_core::{AgentId, DVec2, NoReservations, Num, PlanRequest, RadioMap};
use serde::Serialize;

/// How the caller's user names the planner, the start and the goal, for
/// messages: `--planner`, `--from`, `--to` on the command line.
#[derive(Clone, Copy, Debug)]
pub struct Names {
    pub planner: &'static str,
    pub from: &'static str,
    pub to: &'static str,
}

impl Names {
    pub const CLI: Names = Names {
        planner: "--planner",
        from: "--from",
        to: "--to",
    };
}

/// The plan output of docs/model.md §7, fields in its order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanJson {
    pub planner: &'static str,
    pub slots: usize,
    pub slot_s: f64,
    pub objective: f64,
    /// The cells' centres in the map frame, one per slot.
    pub cells: Vec<[f64; 2]>,
}

/// Plans from `from` to `to` (map frame) with `kind` on `radio`.
///
/// # Errors
/// A point outside the area or inside an obstacle, a planner aimed at QoS
/// without a `qos` section (each naming its argument), the planner's own
/// refusal.
pub fn plan(
    world: &World,
    radio: &dyn RadioMap,
    kind: GlobalKind,
    (from, to): (DVec2, DVec2),
    names: Names,
) -> Result<PlanJson, Error> {
    // A planner aimed at QoS plans as AGV 0 alone in the hall, against the
    // scenario's requirement (docs/model.md §3, "The QoS planners").
    if kind.aims_at_qos() && world.scenario().qos.is_none() {
        return Err(Error::Usage(format!(
            "{}: {} aims at a required rate, and the scenario has no qos section",
            names.planner,
            kind.name()
        )));
    }
    let planner = world.global_planner(kind);
    let map = world.planning_map();
    // The points are in the map frame, the engines' frame has the area's
    // corner at (0, 0) (docs/model.md §2).
    let (start, goal) = (world.from_map(from), world.from_map(to));
    // g(u) moves a point that is merely too near an obstacle to the nearest
    // free cell (docs/model.md §2); a point inside an obstacle is a mistake,
    // and so is one outside the area, said in the map frame the user wrote.
    let g = world.geometry();
    for (flag, p, given) in [(names.from, start, from), (names.to, goal, to)] {
        if !g.contains(p) {
            let (lo, hi) = (
                world.to_map(DVec2::ZERO),
                world.to_map(DVec2::new(g.width_m(), g.height_m())),
            );
            return Err(Error::Usage(format!(
                "{flag} ({}, {}) m is outside the area [{}, {}] x [{}, {}] m",
                Num(given.x),
                Num(given.y),
                Num(lo.x),
                Num(hi.x),
                Num(lo.y),
                Num(hi.y)
            )));
        }
        if map.exact_obstacle_distance(p) <= 0.0 {
            return Err(Error::Usage(format!(
                "{flag} ({}, {}) m is inside an obstacle",
                given.x, given.y
            )));
        }
    }
    let request = PlanRequest {
        start,
        goal,
        t0_s: 0.0,
        agent: AgentId(0),
    };
    let plan = planner.plan(&request, map, radio, &NoReservations)?;
    Ok(PlanJson {
        planner: kind.name(),
        slots: plan.slots(),
        slot_s: plan.slot_s,
        objective: plan.objective,
        cells: plan
            .points(&world.geometry())
            .map(|p| world.to_map(p))
            .map(|p| [p.x, p.y])
            .collect(),
    })
}
