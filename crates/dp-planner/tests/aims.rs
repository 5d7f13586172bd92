#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The planners aimed at QoS (`dp-outage`, `dp-load`) against brute force
//! over every trajectory, with the rates computed by the fleet's own
//! scheduler (`qos::rates`) for the whole fleet at its predicted places
//! (docs/model.md §3, "Objectives for QoS").

use dp_planner::{DpConfig, LOAD_RATE_FLOOR_BPS, QosAim, QosPlanner};
use nav_core::raster::RasterRadioMap;
use nav_core::{
    AgentId, Cell, DVec2, GlobalPlanner, GridGeometry, NoReservations, Peer, PlanError,
    PlanRequest, PlanningMap, RadioMap, Trajectory,
};
use proptest::prelude::*;
use qos::{Class, Requirement, Scheduler, rates};
use qosnav_fixtures::cases::{Case, cases, check_feasible};

const B: f64 = 100e6;
const SLOT_S: f64 = 0.5;

/// A radio map of two stations: the west half of the area is served by
/// station 0, the east half by station 1.
struct TwoStations {
    inner: RasterRadioMap,
    split_x: f64,
}

impl RadioMap for TwoStations {
    fn geometry(&self) -> &GridGeometry {
        self.inner.geometry()
    }
    fn se_cells(&self) -> &[f64] {
        self.inner.se_cells()
    }
    fn snr_db_cells(&self) -> &[f64] {
        self.inner.snr_db_cells()
    }
    fn snr_db_at(&self, p: DVec2) -> f64 {
        self.inner.snr_db_at(p)
    }
    fn serving_at(&self, p: DVec2) -> u32 {
        u32::from(p.x >= self.split_x)
    }
}

/// Calls `visit` with every feasible N-slot trajectory (stays and the 8
/// moves through free cells), cutting branches that cannot reach the goal.
fn each_trajectory(case: &Case, slots: usize, visit: &mut dyn FnMut(&[Cell])) {
    fn walk(case: &Case, path: &mut Vec<Cell>, slots: usize, visit: &mut dyn FnMut(&[Cell])) {
        let here = *path.last().unwrap();
        let left = slots - path.len();
        if here.chebyshev(case.goal) as usize > left {
            return;
        }
        if left == 0 {
            visit(path);
            return;
        }
        let g = case.geometry();
        for dj in -1..=1 {
            for di in -1..=1 {
                let (Some(i), Some(j)) =
                    (here.i.checked_add_signed(di), here.j.checked_add_signed(dj))
                else {
                    continue;
                };
                let next = Cell::new(i, j);
                if i < g.nx() && j < g.ny() && case.map.is_free(next) {
                    path.push(next);
                    walk(case, path, slots, visit);
                    path.pop();
                }
            }
        }
    }
    walk(case, &mut vec![case.start], slots, visit);
}

/// A fleet around the planning AGV: its index, the others' places (a cell
/// to stand on, and maybe a plan of random steps), two classes' rates.
#[derive(Clone, Debug)]
struct Fleet {
    me: u32,
    /// Per peer: the cell it stands on and the cells of its plan, if any.
    peers: Vec<(Cell, Option<Vec<Cell>>)>,
    required_bps: [f64; 2],
    guaranteed: bool,
}

fn fleets(case: &Case) -> impl Strategy<Value = Fleet> + use<> {
    let g = case.geometry();
    let free: Vec<Cell> = (0..g.len())
        .map(|k| g.cell(k))
        .filter(|&c| case.map.is_free(c))
        .collect();
    let peer = (
        prop::sample::select(free.clone()),
        prop::option::of(prop::collection::vec(prop::sample::select(free), 1..8)),
    );
    (
        prop::collection::vec(peer, 0..5),
        any::<prop::sample::Index>(),
        [1e6f64..6e8, 1e6f64..6e8],
        any::<bool>(),
    )
        .prop_map(|(peers, me, required_bps, guaranteed)| Fleet {
            me: me.index(peers.len() + 1) as u32,
            peers,
            required_bps,
            guaranteed,
        })
}

impl Fleet {
    fn agvs(&self) -> usize {
        self.peers.len() + 1
    }

    /// AGVs 0..k require the first rate, the others the second.
    fn requirement(&self) -> Requirement {
        let k = self.agvs() / 2;
        let scheduler = if self.guaranteed {
            Scheduler::Guaranteed
        } else {
            Scheduler::EqualShare
        };
        Requirement {
            scheduler,
            bandwidth_hz: B,
            classes: vec![
                Class {
                    agvs: 0..k,
                    required_bps: self.required_bps[0],
                    survival_s: 1.0,
                },
                Class {
                    agvs: k..self.agvs(),
                    required_bps: self.required_bps[1],
                    survival_s: 1.0,
                },
            ],
        }
    }

    fn required(&self, agv: usize) -> f64 {
        self.required_bps[usize::from(agv >= self.agvs() / 2)]
    }

    /// The peers' AGV indices: every index but the planner's.
    fn peer_index(&self, k: usize) -> u32 {
        if (k as u32) < self.me {
            k as u32
        } else {
            k as u32 + 1
        }
    }

    fn plans(&self) -> Vec<Option<Trajectory>> {
        self.peers
            .iter()
            .map(|(_, plan)| {
                plan.as_ref().map(|cells| Trajectory {
                    cells: cells.clone(),
                    t0_s: 0.25,
                    slot_s: SLOT_S,
                    objective: 0.0,
                })
            })
            .collect()
    }
}

/// The planning AGV's rate at slot n in cell c: `qos::rates` over the whole
/// fleet, each peer at its plan's cell due then or where it stands.
fn rate(
    radio: &TwoStations,
    fleet: &Fleet,
    plans: &[Option<Trajectory>],
    (n, c): (usize, Cell),
    t0_s: f64,
) -> f64 {
    let g = *radio.geometry();
    let (mut se, mut serving, mut required) = (Vec::new(), Vec::new(), Vec::new());
    for agv in 0..fleet.agvs() {
        let (s, b) = if agv == fleet.me as usize {
            (radio.se_cell(c), radio.serving_at(g.centre(c)))
        } else {
            let k = (0..fleet.peers.len())
                .find(|&k| fleet.peer_index(k) as usize == agv)
                .unwrap();
            match &plans[k] {
                Some(p) => {
                    let cell = p.cell_due(t0_s + n as f64 * SLOT_S);
                    (radio.se_cell(cell), radio.serving_at(g.centre(cell)))
                }
                None => {
                    let at = g.centre(fleet.peers[k].0);
                    (radio.se_at(at), radio.serving_at(at))
                }
            }
        };
        se.push(s);
        serving.push(b);
        required.push(fleet.required(agv));
    }
    let mut out = vec![0.0; se.len()];
    let scheduler = fleet.requirement().scheduler;
    rates(
        scheduler,
        B,
        &se,
        &serving,
        &required,
        &mut Vec::new(),
        &mut out,
    )
    .unwrap();
    out[fleet.me as usize]
}

fn right_sum(values: impl DoubleEndedIterator<Item = f64>) -> f64 {
    values.rev().fold(0.0, |rest, v| v + rest)
}

fn cases_and_fleets() -> impl Strategy<Value = (Case, Fleet)> {
    cases(3).prop_flat_map(|case| {
        let f = fleets(&case);
        (Just(case), f)
    })
}

fn plan(
    case: &Case,
    radio: &TwoStations,
    fleet: &Fleet,
    aim: QosAim,
    plans: &[Option<Trajectory>],
) -> Result<Trajectory, PlanError> {
    let planner = QosPlanner::new(
        DpConfig::new(SLOT_S, 2.0).unwrap(),
        aim,
        Some(fleet.requirement()),
    );
    let g = case.geometry();
    let peers: Vec<Peer<'_>> = fleet
        .peers
        .iter()
        .zip(plans)
        .enumerate()
        .map(|(k, ((cell, _), plan))| Peer {
            agent: AgentId(fleet.peer_index(k)),
            position: g.centre(*cell),
            plan: plan.as_ref(),
        })
        .collect();
    let request = PlanRequest {
        start: g.centre(case.start),
        goal: g.centre(case.goal),
        t0_s: 0.25,
        agent: AgentId(fleet.me),
    };
    planner.plan_among(&request, &case.map, radio, &NoReservations, &peers)
}

fn radio_of(case: &Case) -> TwoStations {
    let g = case.geometry();
    TwoStations {
        inner: RasterRadioMap::new(g, case.se.clone()),
        split_x: g.width_m() / 2.0,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// `dp-outage`: no trajectory of the plan's N slots has fewer slots
    /// whose scheduled rate is below the requirement, nor as few with a
    /// larger Σ SE; the plan's own pair is the best one, bit for bit.
    #[test]
    fn dp_outage_equals_brute_force((case, fleet) in cases_and_fleets()) {
        let radio = radio_of(&case);
        let plans = fleet.plans();
        let Ok(planned) = plan(&case, &radio, &fleet, QosAim::Outage, &plans) else {
            // Unreachable goals are the DP's errors, tested with it.
            return Ok(());
        };
        let required = fleet.required(fleet.me as usize);
        let value = |cells: &[Cell]| {
            let short = cells.iter().enumerate()
                .filter(|&(n, &c)| rate(&radio, &fleet, &plans, (n, c), 0.25) < required)
                .count();
            (short, right_sum(cells.iter().map(|&c| radio.se_cell(c))))
        };
        let mut best: Option<(usize, f64)> = None;
        each_trajectory(&case, planned.cells.len(), &mut |cells| {
            let v = value(cells);
            if best.is_none_or(|b| v.0 < b.0 || (v.0 == b.0 && v.1 > b.1)) {
                best = Some(v);
            }
        });
        check_feasible(&case.map, &planned.cells, case.start, case.goal).unwrap();
        let got = value(&planned.cells);
        prop_assert_eq!(Some((got.0, got.1.to_bits())), best.map(|b| (b.0, b.1.to_bits())));
        prop_assert_eq!(planned.objective, got.1);
    }

    /// `dp-load`: the plan's Σ ln max(rate, floor) is the enumerated
    /// maximum, bit for bit.
    #[test]
    fn dp_load_equals_brute_force((case, fleet) in cases_and_fleets()) {
        let radio = radio_of(&case);
        let plans = fleet.plans();
        let Ok(planned) = plan(&case, &radio, &fleet, QosAim::Load, &plans) else {
            return Ok(());
        };
        let value = |cells: &[Cell]| {
            right_sum(cells.iter().enumerate().map(|(n, &c)| {
                rate(&radio, &fleet, &plans, (n, c), 0.25).max(LOAD_RATE_FLOOR_BPS).ln()
            }))
        };
        let mut best: Option<f64> = None;
        each_trajectory(&case, planned.cells.len(), &mut |cells| {
            let v = value(cells);
            if best.is_none_or(|b| v > b) {
                best = Some(v);
            }
        });
        check_feasible(&case.map, &planned.cells, case.start, case.goal).unwrap();
        prop_assert_eq!(Some(value(&planned.cells).to_bits()), best.map(f64::to_bits));
    }
}

/// A crowded station is left: two peers stand in the west half (station 0),
/// where SE is 6 and the planning AGV would get 6 · B / 3 = 200 Mbit/s, short
/// of 250; in the east half (station 1, SE 4) it is alone at 400 Mbit/s.
/// Between two west cells with two spare slots, the Σ SE DP waits in the
/// west; `dp-outage` spends the spare slots in the east.
#[test]
fn dp_outage_leaves_the_crowded_station() {
    let g = GridGeometry::new(4.0, 2.0, 1.0).unwrap();
    let map = nav_core::raster::RasterPlanningMap::new(g, vec![false; 8], 0.0);
    let se = vec![6.0, 6.0, 4.0, 4.0, 6.0, 6.0, 4.0, 4.0];
    let radio = TwoStations {
        inner: RasterRadioMap::new(g, se.clone()),
        split_x: 2.0,
    };
    let requirement = Requirement {
        scheduler: Scheduler::EqualShare,
        bandwidth_hz: B,
        classes: vec![Class {
            agvs: 0..3,
            required_bps: 250e6,
            survival_s: 1.0,
        }],
    };
    // P = 2 cells, N = ceil(2 · 2) = 4 slots.
    let config = DpConfig::new(SLOT_S, 2.0).unwrap();
    let planner = QosPlanner::new(config, QosAim::Outage, Some(requirement));
    let request = PlanRequest {
        start: DVec2::new(1.5, 0.5),
        goal: DVec2::new(1.5, 1.5),
        t0_s: 0.0,
        agent: AgentId(0),
    };
    let peers = [1, 2].map(|k| Peer {
        agent: AgentId(k),
        position: DVec2::new(0.5, 1.5),
        plan: None,
    });
    let planned = planner
        .plan_among(&request, &map, &radio, &NoReservations, &peers)
        .unwrap();
    assert_eq!(planned.cells.len(), 4);
    assert!(
        planned.cells[1..3].iter().all(|c| c.i >= 2),
        "{:?}",
        planned.cells
    );
    let greedy = dp_planner::optimal_cells(&map, &se, Cell::new(1, 0), Cell::new(1, 1), 4).unwrap();
    assert!(greedy.cells.iter().all(|c| c.i < 2), "{:?}", greedy.cells);
    // Alone in the hall the west is not short (6 · B = 600 Mbit/s): the
    // plan is the Σ SE one.
    let alone = planner
        .plan_among(&request, &map, &radio, &NoReservations, &[])
        .unwrap();
    assert_eq!(alone.cells, greedy.cells);
}

#[test]
fn no_requirement_and_holds_are_refused() {
    let g = GridGeometry::new(2.0, 1.0, 1.0).unwrap();
    let map = nav_core::raster::RasterPlanningMap::new(g, vec![false; 2], 0.0);
    let radio = RasterRadioMap::new(g, vec![1.0, 1.0]);
    let request = PlanRequest {
        start: DVec2::new(0.5, 0.5),
        goal: DVec2::new(1.5, 0.5),
        t0_s: 0.0,
        agent: AgentId(0),
    };
    let planner = QosPlanner::new(DpConfig::default(), QosAim::Load, None);
    let e = planner
        .plan(&request, &map, &radio, &NoReservations)
        .unwrap_err();
    assert!(
        matches!(
            e,
            PlanError::Unsupported {
                planner: "dp-load",
                ..
            }
        ),
        "{e}"
    );
    assert!(planner.reads_peers());
}
