//! Test doubles: small maps and planners with known behaviour, so that the
//! fleet loop is tested on its own.
#![allow(dead_code)] // Each test target uses a different subset.

use fleet_sim::{FleetConfig, TaskRecord, TaskStatus, TrialOutcome};
use nav_core::raster::{RasterPlanningMap, RasterRadioMap, bilinear};
use nav_core::{
    AgvState, Cell, Control, DVec2, GlobalPlanner, GridGeometry, LocalPlanner, MapError,
    MotionLimits, PlanError, PlanRequest, PlanningMap, RadioMap, Reservations, Trajectory,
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
        _: &dyn Reservations,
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
    fn nearest_free(&self, p: DVec2) -> Result<Cell, MapError> {
        self.inner.nearest_free(p)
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

/// SPEC §5's layout on the 0.5 m raster: walls, shelves and pillars as the
/// cells they touch, with the free-cell clearance D_hit + D_safe = 3 m.
pub fn paper_layout() -> RasterPlanningMap {
    let shelves_x = [8.0, 16.0, 33.0, 41.0];
    let shelves_y = [10.0, 30.0];
    let pillars = [(25.0, 12.0), (25.0, 38.0), (12.5, 25.0), (37.5, 25.0)];
    paper_hall(|lo, hi| {
        let shelf = shelves_x.iter().any(|&x| lo.x < x + 1.0 && hi.x > x)
            && shelves_y.iter().any(|&y| lo.y < y + 10.0 && hi.y > y);
        let pillar = pillars.iter().any(|&(x, y)| {
            let c = DVec2::new(x, y);
            c.clamp(lo, hi).distance(c) < 0.4
        });
        shelf || pillar
    })
}

/// The 50 m hall with walls only.
pub fn paper_open_hall() -> RasterPlanningMap {
    paper_hall(|_, _| false)
}

fn paper_hall(inner: impl Fn(DVec2, DVec2) -> bool) -> RasterPlanningMap {
    let g = GridGeometry::new(50.0, 50.0, 0.5).expect("valid hall");
    let blocked = (0..g.len())
        .map(|k| {
            let c = g.cell(k);
            let lo = DVec2::new(f64::from(c.i), f64::from(c.j)) * 0.5;
            let border = c.i == 0 || c.j == 0 || c.i == g.nx() - 1 || c.j == g.ny() - 1;
            border || inner(lo, lo + DVec2::splat(0.5))
        })
        .collect();
    RasterPlanningMap::new(g, blocked, 3.0)
}

/// SPEC §5's transport points.
pub fn paper_points() -> Vec<DVec2> {
    [
        (5.0, 5.0),
        (5.0, 45.0),
        (45.0, 5.0),
        (45.0, 45.0),
        (12.5, 15.0),
        (12.5, 35.0),
        (37.5, 15.0),
        (37.5, 35.0),
    ]
    .into_iter()
    .map(|(x, y)| DVec2::new(x, y))
    .collect()
}

/// SE of SPEC §1's link budget without shadowing (BS 15 m high at (25, 25),
/// antennas 1 m high): smooth, from about 10.9 under the BS down to 5.4.
pub fn paper_radio(g: GridGeometry) -> RasterRadioMap {
    let bs = DVec2::new(25.0, 25.0);
    let se = (0..g.len())
        .map(|k| {
            let d = (g.centre(g.cell(k)).distance_squared(bs) + 14.0 * 14.0).sqrt();
            let gain_db = -23.0 * d.log10() - 32.4 - 20.0 * 6f64.log10();
            nav_core::se_from_snr_db(13.0103 + gain_db + 94.0)
        })
        .collect();
    RasterRadioMap::new(g, se)
}

pub fn tasks_of(out: &TrialOutcome, agv: usize) -> Vec<&TaskRecord> {
    out.tasks.iter().filter(|t| t.agv == agv).collect()
}

pub fn point_index(cfg: &FleetConfig, p: DVec2) -> usize {
    cfg.transport_points
        .iter()
        .position(|&q| q == p)
        .expect("a transport point")
}

/// Checks the trace and the task records of `out` against each other and
/// against the time line; `limits` are those the local planner respects.
pub fn check_trace(
    cfg: &FleetConfig,
    out: &TrialOutcome,
    radio: &dyn RadioMap,
    limits: Option<MotionLimits>,
) {
    let (n, dt) = (cfg.agv_count, out.sampling_time_s);
    let steps = out.se[0].len();
    assert_eq!(steps as f64, cfg.duration_s / dt + 1.0);
    assert_eq!(out.trace.len(), n * steps);
    let tasks: Vec<Vec<&TaskRecord>> = (0..n).map(|a| tasks_of(out, a)).collect();
    let mut distance = vec![0.0; n];
    for (idx, row) in out.trace.iter().enumerate() {
        let (k, agv) = (idx / n, idx % n);
        assert_eq!((row.agv, row.t_s), (agv, k as f64 * dt));
        assert_eq!(row.se_bps_hz, radio.se_at(row.pose.position));
        assert_eq!(row.se_bps_hz, out.se[agv][k]);
        let rec = tasks[agv][row.task as usize];
        assert_eq!(rec.index, row.task);
        assert!(rec.t0_s <= row.t_s && row.t_s <= rec.end_s.max(rec.t0_s + dt));
        if let TaskStatus::PlanFailed(_) = rec.status {
            assert_eq!((row.t_s, row.control), (rec.t0_s, Control::default()));
        }
        if let Some(l) = limits {
            assert!(row.control.v.abs() <= l.max_speed_mps + 1e-12);
            assert!(row.control.omega.abs() <= l.max_yaw_rate_radps + 1e-12);
        }
        if k + 1 < steps {
            distance[agv] += row.control.v.abs() * dt;
        }
        if k == 0 {
            assert_eq!(row.task, 0);
            assert_eq!(row.pose.position, rec.start);
            continue;
        }
        let prev = out.trace[idx - n];
        let moved = prev.pose.advance(prev.control, dt);
        let prev_control = if row.task == prev.task {
            assert_eq!(row.pose, moved);
            prev.control
        } else {
            // A new task: only the position carries over; (4c)-(4e) reset the rest.
            assert_eq!(row.task, prev.task + 1);
            assert_eq!(row.pose.position, moved.position);
            let to = cfg.transport_points[rec.destination] - row.pose.position;
            assert_eq!(row.pose.theta, to.y.atan2(to.x));
            assert_eq!(rec.t0_s, row.t_s);
            let before = tasks[agv][prev.task as usize];
            match before.status {
                TaskStatus::PlanFailed(_) => assert_eq!(before.t0_s + dt, row.t_s),
                _ => assert_eq!(before.end_s, row.t_s),
            }
            Control::default()
        };
        if let Some(l) = limits {
            assert!((row.control.v - prev_control.v).abs() <= l.max_accel_mps2 * dt + 1e-12);
            assert!(
                (row.control.omega - prev_control.omega).abs()
                    <= l.max_yaw_accel_radps2 * dt + 1e-12
            );
        }
    }
    assert_eq!(distance, out.distance_m);

    let last_rows = &out.trace[out.trace.len() - n..];
    let mut starts = Vec::new();
    for (agv, recs) in tasks.iter().enumerate() {
        assert_eq!(recs.len(), last_rows[agv].task as usize + 1);
        let start = point_index(cfg, recs[0].start);
        starts.push(start);
        assert_ne!(recs[0].destination, start);
        for (m, rec) in recs.iter().enumerate() {
            assert_eq!(rec.index as usize, m);
            if m > 0 {
                assert_ne!(rec.destination, recs[m - 1].destination);
            }
            let open = m + 1 == recs.len();
            match rec.status {
                TaskStatus::Unfinished => assert!(open && rec.end_s == cfg.duration_s),
                TaskStatus::Finished => {
                    let k = (rec.end_s / dt) as usize;
                    let at = out.trace[k * n + agv].pose.position;
                    assert!(at.distance(cfg.transport_points[rec.destination]) <= 0.5);
                }
                TaskStatus::Abandoned => {
                    let limit = cfg.abandon_factor * rec.planned_travel_s;
                    assert!(rec.end_s - rec.t0_s > limit && rec.end_s - dt - rec.t0_s <= limit);
                }
                TaskStatus::PlanFailed(_) => assert_eq!(rec.end_s, rec.t0_s),
            }
            if !open {
                assert_ne!(rec.status, TaskStatus::Unfinished);
            }
        }
    }
    starts.sort_unstable();
    starts.dedup();
    assert_eq!(starts.len(), n, "start points are distinct");
}
