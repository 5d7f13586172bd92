//! A small test hall and the checks of a trial's trace against its task
//! records. The planners and maps with known behaviour are
//! `qosnav_fixtures::doubles`, the paper layout `qosnav_fixtures::paper`.
#![allow(dead_code)] // Each test target uses a different subset.

use fleet_sim::{FleetConfig, TaskRecord, TaskStatus, TrialOutcome};
use nav_core::raster::{RasterPlanningMap, RasterRadioMap};
use nav_core::{Cell, Control, DVec2, GridGeometry, MotionLimits, RadioMap};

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
