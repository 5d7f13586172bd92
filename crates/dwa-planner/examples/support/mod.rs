//! What the examples share: a small map of one's own, hand-written
//! trajectories, and a loop that drives AGVs along them with the planner.
#![allow(dead_code)]

use dwa_planner::{Dwa, target_for};
use nav_core::{
    AgvState, Cell, Control, DVec2, GridGeometry, LocalPlanner, MapError, PlanningMap, Pose,
    Trajectory,
};

/// D_hit + D_safe: a cell is free for global planning this far from obstacles.
pub const CLEARANCE_M: f64 = 3.0;
/// An AGV has arrived within this distance of its destination (SPEC §3).
pub const ARRIVAL_M: f64 = 0.5;

/// A hall with round pillars and no walls: the distance to an obstacle is
/// analytic, so the map needs no geometry library.
#[derive(Debug)]
pub struct PillarMap {
    geometry: GridGeometry,
    pillars: Vec<(DVec2, f64)>,
    free: Vec<bool>,
}

impl PillarMap {
    pub fn new(geometry: GridGeometry, pillars: Vec<(DVec2, f64)>) -> Self {
        let mut map = Self {
            geometry,
            pillars,
            free: Vec::new(),
        };
        map.free = (0..geometry.len())
            .map(|k| map.exact_obstacle_distance(geometry.centre(geometry.cell(k))) >= CLEARANCE_M)
            .collect();
        map
    }
}

impl PlanningMap for PillarMap {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    fn free_mask(&self) -> &[bool] {
        &self.free
    }

    fn nearest_free(&self, p: DVec2) -> Result<Cell, MapError> {
        // Index order is j outer, i inner: the first of equally near cells
        // wins, the SPEC's tie rule.
        (0..self.geometry.len())
            .filter(|&k| self.free[k])
            .map(|k| self.geometry.cell(k))
            .min_by(|a, b| {
                let da = self.geometry.centre(*a).distance_squared(p);
                let db = self.geometry.centre(*b).distance_squared(p);
                da.total_cmp(&db)
            })
            .ok_or(MapError::NoFreeCell)
    }

    fn obstacle_distance(&self, p: DVec2) -> f64 {
        self.exact_obstacle_distance(p)
    }

    fn distance_error_bound_m(&self) -> f64 {
        0.0
    }

    fn exact_obstacle_distance(&self, p: DVec2) -> f64 {
        self.pillars
            .iter()
            .map(|&(c, r)| (p.distance(c) - r).max(0.0))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The cells of a path through `corners`, one slot per cell, each leg a
/// straight or diagonal run of 8-neighbour moves; `waits` repeats the cell of
/// a corner (by index) that many extra slots.
pub fn trajectory(corners: &[(u32, u32)], waits: &[(usize, usize)]) -> Trajectory {
    let mut cells = vec![Cell::new(corners[0].0, corners[0].1)];
    for (n, pair) in corners.windows(2).enumerate() {
        let (mut i, mut j) = pair[0];
        let (ti, tj) = pair[1];
        while (i, j) != (ti, tj) {
            i = step_towards(i, ti);
            j = step_towards(j, tj);
            cells.push(Cell::new(i, j));
        }
        for &(corner, extra) in waits {
            if corner == n + 1 {
                cells.extend(std::iter::repeat_n(Cell::new(ti, tj), extra));
            }
        }
    }
    Trajectory {
        cells,
        t0_s: 0.0,
        slot_s: std::f64::consts::FRAC_1_SQRT_2,
        objective: 0.0,
    }
}

fn step_towards(x: u32, to: u32) -> u32 {
    match x.cmp(&to) {
        std::cmp::Ordering::Less => x + 1,
        std::cmp::Ordering::Greater => x - 1,
        std::cmp::Ordering::Equal => x,
    }
}

/// The example's scene: a 20 m x 12 m hall, one pillar of radius 1.5 m in
/// the middle, and a trajectory over it with a wait of 5 slots at the top.
pub fn pillar_scene() -> (PillarMap, Trajectory) {
    let geometry = GridGeometry::new(20.0, 12.0, 0.5).expect("a whole number of cells");
    let map = PillarMap::new(geometry, vec![(DVec2::new(10.0, 6.0), 1.5)]);
    let path = trajectory(&[(4, 12), (13, 21), (27, 21), (36, 12)], &[(1, 5)]);
    (map, path)
}

/// One AGV's sampled motion: the state at t = 0, Δt, 2Δt, ...
#[derive(Debug, Clone)]
pub struct Run {
    pub states: Vec<AgvState>,
    /// When it came within [`ARRIVAL_M`] of its last cell, if it did.
    pub arrival_s: Option<f64>,
}

/// Drives each AGV along its trajectory from the centre of its first cell,
/// at rest and facing its destination (eqs. 4c-4e), until all have arrived
/// or `limit_s` has passed. Every AGV decides from the same snapshot.
pub fn drive(dwa: &Dwa, map: &dyn PlanningMap, paths: &[Trajectory], limit_s: f64) -> Vec<Run> {
    let g = *map.geometry();
    let dt = dwa.sampling_time_s();
    let goal = |p: &Trajectory| g.centre(*p.cells.last().expect("a trajectory has cells"));
    let mut fleet: Vec<AgvState> = paths
        .iter()
        .map(|p| {
            let start = g.centre(p.cells[0]);
            let heading = goal(p) - start;
            AgvState {
                pose: Pose {
                    position: start,
                    theta: heading.y.atan2(heading.x),
                },
                control: Control::default(),
            }
        })
        .collect();
    let mut runs: Vec<Run> = fleet
        .iter()
        .map(|s| Run {
            states: vec![*s],
            arrival_s: None,
        })
        .collect();
    let mut t = 0.0;
    while t < limit_s && runs.iter().any(|r| r.arrival_s.is_none()) {
        let snapshot = fleet.clone();
        for (me, (state, path)) in fleet.iter_mut().zip(paths).enumerate() {
            let target = target_for(path, t, dt, &g).expect("a trajectory has cells");
            let u = if runs[me].arrival_s.is_some() {
                Control::default()
            } else {
                dwa.decide(me, &snapshot, target, map)
            };
            *state = AgvState {
                pose: state.pose.advance(u, dt),
                control: u,
            };
        }
        t += dt;
        for (run, (state, path)) in runs.iter_mut().zip(fleet.iter().zip(paths)) {
            run.states.push(*state);
            if run.arrival_s.is_none() && state.pose.position.distance(goal(path)) <= ARRIVAL_M {
                run.arrival_s = Some(t);
            }
        }
    }
    runs
}
