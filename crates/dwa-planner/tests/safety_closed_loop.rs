//! AGVs that all run the safety filter, simulated in closed loop: every AGV
//! decides from the same snapshot and none knows the others' new controls.
//! From a brake-safe start no pair comes nearer than D_hit, and no AGV
//! nearer than D_hit to an obstacle, at any of 20 points of any arc; the
//! filter weakened in any one way does not keep that.

mod common;

use std::f64::consts::PI;

use common::reference::Variant;
use common::{Outcome, agv, brake_safe, closed_loop, raster, reference_pick};
use dwa_planner::{Dwa, DwaConfig};
use nav_core::raster::RasterPlanningMap;
use nav_core::{AgvState, DVec2, LocalPlanner, PlanningMap};
use proptest::prelude::*;

const D_HIT: f64 = 1.0;

/// The default planner with the filter on, or the same with β = ε = 0: a
/// DWA that steers for its target alone, so that only the filter keeps it
/// clear of obstacles and of the other AGVs.
fn planner(blind: bool) -> Dwa {
    let (beta, epsilon) = if blind { (0.0, 0.0) } else { (1.0, 0.25) };
    Dwa::new(DwaConfig {
        safety_filter: true,
        beta,
        epsilon,
        ..DwaConfig::default()
    })
    .expect("valid configuration")
}

fn run(dwa: &Dwa, starts: &[AgvState], targets: &[DVec2], map: &dyn PlanningMap) -> Outcome {
    closed_loop(1.0, starts, targets, 90, map, |me, fleet, target| {
        dwa.decide(me, fleet, target, map)
    })
}

/// Two AGVs meeting in one of four ways, with its targets.
#[derive(Clone, Copy, Debug)]
enum Meeting {
    /// Random starts and targets in the hall.
    Random([f64; 6]),
    /// Toward each other on rows `offset` apart, from `gap` apart at `speed`.
    HeadOn { gap: f64, offset: f64, speed: f64 },
    /// Toward a crossing at right angles, from `d` away at speeds `v`.
    Crossing { d: [f64; 2], v: [f64; 2] },
    /// A fast AGV behind a slow one that stops `stop` ahead.
    Overtaking {
        gap: f64,
        offset: f64,
        v: [f64; 2],
        stop: f64,
    },
}

fn meeting() -> impl Strategy<Value = Meeting> {
    prop_oneof![
        prop::array::uniform6(0.0..1.0f64).prop_map(Meeting::Random),
        (7.5..20.0f64, 0.0..2.0f64, 0.0..1.0f64).prop_map(|(gap, offset, speed)| Meeting::HeadOn {
            gap,
            offset,
            speed
        }),
        (
            prop::array::uniform2(2.0..12.0f64),
            prop::array::uniform2(0.0..1.0f64)
        )
            .prop_map(|(d, v)| Meeting::Crossing { d, v }),
        (
            4.0..10.0f64,
            0.0..1.2f64,
            (0.5..1.0f64, 0.0..0.5f64),
            2.0..10.0f64
        )
            .prop_map(|(gap, offset, (fast, slow), stop)| Meeting::Overtaking {
                gap,
                offset,
                v: [fast, slow],
                stop,
            }),
    ]
}

/// The starts and targets of a meeting in a 40 m hall.
fn place(m: Meeting) -> ([AgvState; 2], [DVec2; 2]) {
    let p = |x: f64, y: f64| DVec2::new(x, y);
    match m {
        Meeting::Random(f) => {
            let (a, b) = (
                p(4.0 + 32.0 * f[0], 4.0 + 32.0 * f[1]),
                p(4.0 + 32.0 * f[2], 4.0 + 32.0 * f[3]),
            );
            let heading = |from: DVec2, to: DVec2| (to - from).to_angle();
            let (ta, tb) = (b + p(6.0 * f[4] - 3.0, 0.0), a + p(0.0, 6.0 * f[5] - 3.0));
            (
                [
                    agv(a.x, a.y, heading(a, ta), 0.0, 0.0),
                    agv(b.x, b.y, heading(b, tb), 0.0, 0.0),
                ],
                [ta, tb],
            )
        }
        Meeting::HeadOn { gap, offset, speed } => {
            let (x0, y) = (20.0 - gap / 2.0, 20.0);
            (
                [
                    agv(x0, y, 0.0, speed, 0.0),
                    agv(x0 + gap, y + offset, PI, speed, 0.0),
                ],
                [p(38.0, y), p(2.0, y + offset)],
            )
        }
        Meeting::Crossing { d, v } => (
            [
                agv(20.0 - d[0], 20.0, 0.0, v[0], 0.0),
                agv(20.0, 20.0 - d[1], PI / 2.0, v[1], 0.0),
            ],
            [p(38.0, 20.0), p(20.0, 38.0)],
        ),
        Meeting::Overtaking {
            gap,
            offset,
            v,
            stop,
        } => {
            let front = 6.0 + gap;
            (
                [
                    agv(6.0, 20.0, 0.0, v[0], 0.0),
                    agv(front, 20.0 + offset, 0.0, v[1], 0.0),
                ],
                [p(38.0, 20.0), p(front + stop, 20.0 + offset)],
            )
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn two_filtered_agvs_never_come_within_d_hit(m in meeting(), blind in prop::bool::ANY) {
        let dwa = planner(blind);
        let (starts, targets) = place(m);
        prop_assume!(brake_safe(dwa.config(), &starts, D_HIT + 0.05));
        let map = raster(40.0, 40.0, &[]);
        let seen = run(&dwa, &starts, &targets, &map);
        prop_assert!(seen.min_gap >= D_HIT, "{:?}", seen);
    }

    #[test]
    fn several_filtered_agvs_never_come_within_d_hit(
        spots in prop::collection::vec(prop::array::uniform3(0.0..1.0f64), 3..7),
        shift in 1..6usize,
        blind in prop::bool::ANY,
    ) {
        // At rest in a 12 m square, each bound for the start of another: a
        // crowd in which every path crosses others.
        let dwa = planner(blind);
        let starts: Vec<AgvState> = spots
            .iter()
            .map(|f| agv(14.0 + 12.0 * f[0], 14.0 + 12.0 * f[1], 7.0 * f[2], 0.0, 0.0))
            .collect();
        prop_assume!(brake_safe(dwa.config(), &starts, D_HIT + 0.05));
        let n = starts.len();
        let targets: Vec<DVec2> = (0..n)
            .map(|k| starts[(k + shift % (n - 1) + 1) % n].pose.position)
            .collect();
        let map = raster(40.0, 40.0, &[]);
        let seen = run(&dwa, &starts, &targets, &map);
        prop_assert!(seen.min_gap >= D_HIT, "{:?}", seen);
    }

    #[test]
    fn filtered_agvs_keep_d_hit_from_obstacles(
        blocks in prop::collection::vec((6..24u32, 6..24u32), 4..20),
        spots in prop::collection::vec(prop::array::uniform4(0.0..1.0f64), 1..4),
        blind in prop::bool::ANY,
    ) {
        let dwa = planner(blind);
        let map = raster(30.0, 30.0, &blocks);
        let point = |x: f64, y: f64| DVec2::new(3.0 + 24.0 * x, 3.0 + 24.0 * y);
        let starts: Vec<AgvState> = spots
            .iter()
            .map(|f| {
                let (from, to) = (point(f[0], f[1]), point(f[2], f[3]));
                agv(from.x, from.y, (to - from).to_angle(), 0.0, 0.0)
            })
            .collect();
        let targets: Vec<DVec2> = spots.iter().map(|f| point(f[2], f[3])).collect();
        for s in &starts {
            prop_assume!(map.exact_obstacle_distance(s.pose.position) >= D_HIT);
        }
        prop_assume!(brake_safe(dwa.config(), &starts, D_HIT + 0.05));
        let seen = run(&dwa, &starts, &targets, &map);
        prop_assert!(seen.min_clearance >= D_HIT, "{:?}", seen);
        prop_assert!(seen.min_gap >= D_HIT, "{:?}", seen);
    }
}

/// A stream of scenes for the weakened filters: `crowd` gives five AGVs at
/// rest in a 10 m square bound for each other's starts in an open hall;
/// otherwise one AGV crosses a 30 m hall with 12 blocked cells, toward a
/// target that may lie behind them.
fn scenes(crowd: bool) -> impl Iterator<Item = (RasterPlanningMap, Vec<AgvState>, Vec<DVec2>)> {
    let mut z = 11u64;
    let mut unit = move || {
        z = nav_core::seed::mix64(z);
        (z >> 11) as f64 / (1u64 << 53) as f64
    };
    std::iter::from_fn(move || {
        if crowd {
            let mut starts: Vec<AgvState> = Vec::new();
            while starts.len() < 5 {
                let p = DVec2::new(14.0 + 10.0 * unit(), 14.0 + 10.0 * unit());
                if starts.iter().all(|s| s.pose.position.distance(p) > 1.5) {
                    starts.push(agv(p.x, p.y, 7.0 * unit(), 0.0, 0.0));
                }
            }
            let targets = (0..5).map(|k| starts[(k + 1) % 5].pose.position).collect();
            return Some((raster(40.0, 40.0, &[]), starts, targets));
        }
        let blocks: Vec<(u32, u32)> = (0..12)
            .map(|_| ((8.0 + 14.0 * unit()) as u32, (8.0 + 14.0 * unit()) as u32))
            .collect();
        let map = raster(30.0, 30.0, &blocks);
        loop {
            let from = DVec2::new(3.0 + 24.0 * unit(), 3.0 + 24.0 * unit());
            let to = DVec2::new(3.0 + 24.0 * unit(), 3.0 + 24.0 * unit());
            if map.exact_obstacle_distance(from) > 1.5 && map.exact_obstacle_distance(to) > 1.5 {
                let start = agv(from.x, from.y, (to - from).to_angle(), 0.0, 0.0);
                return Some((map, vec![start], vec![to]));
            }
        }
    })
}

fn violates(o: &Outcome) -> bool {
    o.min_gap < D_HIT || o.min_clearance < D_HIT
}

/// Each way of weakening the filter lets some scene of the stream come
/// within D_hit, where the filter itself keeps clear: the braking
/// extension, the sub-steps and the allowance for the others' choices are
/// each needed. The DWA is blind (β = ε = 0), so that the filter is all
/// that keeps it clear.
#[test]
fn each_weakened_filter_fails_where_the_filter_holds() {
    let dwa = planner(true);
    let off = Dwa::new(DwaConfig {
        safety_filter: false,
        ..*dwa.config()
    })
    .expect("valid");
    let cases = [
        (None, true),
        (None, false),
        (Some(Variant::NoInflation), true),
        (Some(Variant::Literal), true),
        (Some(Variant::SamplingTimes), false),
        (Some(Variant::NoBraking), false),
        (Some(Variant::Literal), false),
    ];
    for (variant, crowd) in cases {
        let found =
            scenes(crowd)
                .take(40)
                .enumerate()
                .find_map(|(k, (map, starts, targets))| {
                    let weak =
                        closed_loop(1.0, &starts, &targets, 60, &map, |me, fleet, target| {
                            match variant {
                                Some(v) => reference_pick(&dwa, me, fleet, target, &map, v),
                                None => off.decide(me, fleet, target, &map),
                            }
                        });
                    violates(&weak).then(|| {
                        let ours =
                            closed_loop(1.0, &starts, &targets, 60, &map, |me, fleet, target| {
                                dwa.decide(me, fleet, target, &map)
                            });
                        (k, weak, ours)
                    })
                });
        let (k, weak, ours) =
            found.unwrap_or_else(|| panic!("{variant:?} (crowd {crowd}) never failed"));
        println!("{variant:?}, crowd {crowd}: scene {k}, {weak:?}; filtered {ours:?}");
        assert!(!violates(&ours), "the filter failed scene {k}: {ours:?}");
    }
}

/// The filter keeps AGVs apart without keeping them from their targets in
/// meetings that often freeze a local planner: head-on on one row, a
/// crossing both reach at almost the same time, four AGVs swapping the
/// corners of a square. It promises no progress: a crossing reached at
/// exactly the same time from exactly the same distance is mirror-symmetric,
/// every decision of one AGV mirrors the other's, and the two end up
/// side by side, each in the other's way, for good.
#[test]
fn filtered_agvs_still_get_through() {
    let dwa = planner(false);
    let map = raster(40.0, 40.0, &[]);
    let p = DVec2::new;
    let meetings: [(Vec<AgvState>, Vec<DVec2>); 3] = [
        (
            vec![agv(8.0, 20.0, 0.0, 1.0, 0.0), agv(32.0, 20.0, PI, 1.0, 0.0)],
            vec![p(34.0, 20.0), p(6.0, 20.0)],
        ),
        (
            vec![
                agv(10.0, 20.0, 0.0, 1.0, 0.0),
                agv(20.0, 9.0, PI / 2.0, 1.0, 0.0),
            ],
            vec![p(34.0, 20.0), p(20.0, 34.0)],
        ),
        (
            vec![
                agv(14.0, 14.0, PI / 4.0, 0.0, 0.0),
                agv(26.0, 14.0, 3.0 * PI / 4.0, 0.0, 0.0),
                agv(26.0, 26.0, -3.0 * PI / 4.0, 0.0, 0.0),
                agv(14.0, 26.0, -PI / 4.0, 0.0, 0.0),
            ],
            vec![p(26.0, 26.0), p(14.0, 26.0), p(14.0, 14.0), p(26.0, 14.0)],
        ),
    ];
    for (starts, targets) in &meetings {
        assert!(brake_safe(dwa.config(), starts, D_HIT + 0.05));
        let seen = run(&dwa, starts, targets, &map);
        assert!(seen.min_gap >= D_HIT, "{seen:?}");
        assert_eq!(seen.arrived, starts.len(), "{starts:?}: {seen:?}");
    }
}
