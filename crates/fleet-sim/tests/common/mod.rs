//! Test doubles: small maps and planners with known behaviour, so that the
//! fleet loop is tested on its own.
#![allow(dead_code)] // Each test target uses a different subset.

use nav_core::raster::{RasterPlanningMap, RasterRadioMap, bilinear};
use nav_core::{
    AgvState, Cell, Control, DVec2, GlobalPlanner, GridGeometry, LocalPlanner, MapError,
    MotionLimits, PlanError, PlanRequest, PlanningMap, RadioMap, Trajectory,
};
use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI, TAU};
use std::sync::atomic::{AtomicU64, Ordering};

/// A hall whose border cells are walls, with optional extra blocked cells.
pub fn hall(size_m: f64, extra_blocked: impl Fn(Cell) -> bool) -> RasterPlanningMap {
    let g = GridGeometry::new(size_m, size_m, 0.5).expect("valid hall");
    let blocked = (0..g.len())
        .map(|k| {
            let c = g.cell(k);
            c.i == 0 || c.j == 0 || c.i == g.nx() - 1 || c.j == g.ny() - 1 || extra_blocked(c)
        })
        .collect();
    RasterPlanningMap::new(g, blocked, 1.0)
}

/// SE falling off linearly from the middle of the area.
pub fn smooth_radio(g: GridGeometry) -> RasterRadioMap {
    let mid = DVec2::new(g.width_m(), g.height_m()) / 2.0;
    let se = (0..g.len())
        .map(|k| 10.0 - 0.08 * g.centre(g.cell(k)).distance(mid))
        .collect();
    RasterRadioMap::new(g, se)
}

/// The transport points of the 20 m test hall.
pub fn hall_points() -> Vec<DVec2> {
    [
        (3.0, 3.0),
        (17.0, 3.0),
        (3.0, 17.0),
        (17.0, 17.0),
        (10.0, 10.0),
    ]
    .into_iter()
    .map(|(x, y)| DVec2::new(x, y))
    .collect()
}

/// A global planner that walks diagonally first from g(start) to g(goal),
/// failing if the walk meets a cell that is not free, and pads the plan with
/// the goal cell to ceil(slack·P) slots, as DP's N does. It is a pure
/// function of g(start), g(goal) and the maps, so it may be memoized.
#[derive(Debug)]
pub struct StraightPlanner {
    pub slack: f64,
    pub calls: AtomicU64,
}

impl StraightPlanner {
    pub fn new(slack: f64) -> Self {
        Self {
            slack,
            calls: AtomicU64::new(0),
        }
    }
    pub fn calls(&self) -> u64 {
        self.calls.load(Ordering::Relaxed)
    }
}

fn toward(from: u32, to: u32) -> u32 {
    match from.cmp(&to) {
        std::cmp::Ordering::Less => from + 1,
        std::cmp::Ordering::Equal => from,
        std::cmp::Ordering::Greater => from - 1,
    }
}

impl GlobalPlanner for StraightPlanner {
    fn name(&self) -> &str {
        "straight"
    }

    fn plan(
        &self,
        request: &PlanRequest,
        map: &dyn PlanningMap,
        radio: &dyn RadioMap,
    ) -> Result<Trajectory, PlanError> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let from = map
            .discretize(request.start)
            .map_err(|e| PlanError::from_map(e, true))?;
        let to = map
            .discretize(request.goal)
            .map_err(|e| PlanError::from_map(e, false))?;
        let mut cells = vec![from];
        let mut c = from;
        while c != to {
            c = Cell::new(toward(c.i, to.i), toward(c.j, to.j));
            if !map.is_free(c) {
                return Err(PlanError::Unreachable { from, to });
            }
            cells.push(c);
        }
        let slots = (cells.len() as f64 * self.slack).ceil() as usize;
        cells.resize(slots, to);
        let objective = cells.iter().map(|&c| radio.se_cell(c)).sum();
        Ok(Trajectory {
            cells,
            t0_s: request.t0_s,
            slot_s: FRAC_1_SQRT_2,
            objective,
        })
    }
}

/// A pursuit controller inside the dynamic window: turn toward the target as
/// fast as the window allows, and drive at a speed from which it can still
/// stop at the target; no obstacle avoidance.
#[derive(Debug)]
pub struct Pursuit {
    pub limits: MotionLimits,
    pub dt: f64,
}

impl Pursuit {
    pub fn paper() -> Self {
        Self {
            limits: MotionLimits::PAPER,
            dt: 1.0,
        }
    }
}

impl LocalPlanner for Pursuit {
    fn sampling_time_s(&self) -> f64 {
        self.dt
    }

    fn decide(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        _map: &dyn PlanningMap,
    ) -> Control {
        let (l, dt) = (self.limits, self.dt);
        let s = fleet[me];
        let to = target - s.pose.position;
        let error = (to.y.atan2(to.x) - s.pose.theta + PI).rem_euclid(TAU) - PI;
        let w_lo = (s.control.omega - l.max_yaw_accel_radps2 * dt).max(-l.max_yaw_rate_radps);
        let w_hi = (s.control.omega + l.max_yaw_accel_radps2 * dt).min(l.max_yaw_rate_radps);
        let omega = (error / dt).clamp(w_lo, w_hi);
        let wanted = if error.abs() > FRAC_PI_2 {
            0.0
        } else {
            let d = to.length();
            (2.0 * l.max_accel_mps2 * d)
                .sqrt()
                .min(d / dt)
                .min(l.max_speed_mps)
                * error.cos()
        };
        let v_lo = (s.control.v - l.max_accel_mps2 * dt).max(-l.max_speed_mps);
        let v_hi = (s.control.v + l.max_accel_mps2 * dt).min(l.max_speed_mps);
        Control {
            v: wanted.clamp(v_lo, v_hi),
            omega,
        }
    }
}

/// A local planner that never moves.
#[derive(Debug)]
pub struct Still;

impl LocalPlanner for Still {
    fn sampling_time_s(&self) -> f64 {
        1.0
    }
    fn decide(&self, _: usize, _: &[AgvState], _: DVec2, _: &dyn PlanningMap) -> Control {
        Control::default()
    }
}

/// A planning map whose fast distance is interpolated between exact values at
/// the cell centres, so it has a real error bound, and which counts its exact
/// queries.
#[derive(Debug)]
pub struct FieldMap<M> {
    pub inner: M,
    field: Vec<f64>,
    pub exact_calls: AtomicU64,
}

impl<M: PlanningMap> FieldMap<M> {
    pub fn new(inner: M) -> Self {
        let g = *inner.geometry();
        let field = (0..g.len())
            .map(|k| inner.exact_obstacle_distance(g.centre(g.cell(k))))
            .collect();
        Self {
            inner,
            field,
            exact_calls: AtomicU64::new(0),
        }
    }
    pub fn exact_calls(&self) -> u64 {
        self.exact_calls.load(Ordering::Relaxed)
    }
}

impl<M: PlanningMap> PlanningMap for FieldMap<M> {
    fn geometry(&self) -> &GridGeometry {
        self.inner.geometry()
    }
    fn free_mask(&self) -> &[bool] {
        self.inner.free_mask()
    }
    fn discretize(&self, p: DVec2) -> Result<Cell, MapError> {
        self.inner.discretize(p)
    }
    fn obstacle_distance(&self, p: DVec2) -> f64 {
        bilinear(self.inner.geometry(), &self.field, p)
    }
    fn distance_error_bound_m(&self) -> f64 {
        // The distance is 1-Lipschitz and every corner of the interpolation
        // lies within a cell diagonal of p.
        self.inner.geometry().step_m() * std::f64::consts::SQRT_2
    }
    fn exact_obstacle_distance(&self, p: DVec2) -> f64 {
        self.exact_calls.fetch_add(1, Ordering::Relaxed);
        self.inner.exact_obstacle_distance(p)
    }
}
