//! Tracking a time-indexed trajectory: u_dp is the cell due one sampling
//! time ahead (docs/model.md §4).

mod common;

use common::{agv, open_map};
use dwa_planner::{Dwa, DwaConfig, DwaError, target_for};
use nav_core::{
    AgvState, Cell, DVec2, GridGeometry, LocalPlanner, MotionLimits, PlanningMap, Trajectory,
};

const SLOT_S: f64 = std::f64::consts::FRAC_1_SQRT_2;

fn along_x(cells: &[u32], j: u32, t0_s: f64) -> Trajectory {
    Trajectory {
        cells: cells.iter().map(|&i| Cell::new(i, j)).collect(),
        t0_s,
        slot_s: SLOT_S,
        objective: 0.0,
    }
}

#[test]
fn the_target_is_the_cell_due_one_sampling_time_ahead() {
    let g = GridGeometry::new(10.0, 2.0, 1.0).unwrap();
    let path = along_x(&[0, 1, 2, 3, 3, 3, 4, 5], 0, 10.0);
    let at = |t: f64, dt: f64| target_for(&path, t, dt, &g).unwrap();
    // t = t0, Δt = 1: slot ceil(1/Δdp) + 1 = 3.
    assert_eq!(at(10.0, 1.0), DVec2::new(2.5, 0.5));
    // Δt = 0.5: slot ceil(0.707) + 1 = 2.
    assert_eq!(at(10.0, 0.5), DVec2::new(1.5, 0.5));
    // Before t0 the first cell; (t + Δt - t0)/Δdp = 4/0.7071 = 5.66: slot 7.
    assert_eq!(at(8.0, 1.0), DVec2::new(0.5, 0.5));
    assert_eq!(at(13.0, 1.0), DVec2::new(4.5, 0.5));
    // Long after the end, the last cell.
    assert_eq!(at(1e4, 1.0), DVec2::new(5.5, 0.5));
    let empty = along_x(&[], 0, 0.0);
    assert_eq!(
        target_for(&empty, 0.0, 1.0, &g),
        Err(DwaError::EmptyTrajectory)
    );
}

#[test]
fn tracking_waits_where_the_trajectory_waits() {
    // East along row 5 to cell (10, 5), 30 slots there, then on to (17, 5).
    let map = open_map();
    let g = *map.geometry();
    let mut cells: Vec<u32> = (2..=10).collect();
    cells.extend([10; 29]);
    cells.extend(11..=17);
    let path = along_x(&cells, 5, 0.0);
    let wait = g.centre(Cell::new(10, 5));
    let goal = g.centre(Cell::new(17, 5));
    let dwa = Dwa::new(DwaConfig::default()).unwrap();
    let start = g.centre(path.cells[0]);
    let mut me = agv(start.x, start.y, 0.0, 0.0, 0.0);
    // An AGV that brakes from V at A^v covers V²/(2A^v) = 2.5 m: once at the
    // waiting cell, a target that stands still keeps it within that.
    let l = MotionLimits::PAPER;
    let reach = l.max_speed_mps.powi(2) / (2.0 * l.max_accel_mps2);
    let (mut waiting, mut there, mut arrived) = (0, 0, None);
    for n in 0..200 {
        let t = f64::from(n);
        let target = target_for(&path, t, 1.0, &g).unwrap();
        let off = me.pose.position.distance(wait);
        if target == wait {
            waiting += 1;
            if there > 0 || off <= 0.5 {
                there += 1;
                assert!(off <= reach, "t = {t}: {me:?}");
            }
        }
        if me.pose.position.distance(goal) <= 0.5 {
            arrived = Some(t);
            break;
        }
        let u = dwa.decide(0, &[me], target, &map);
        me = AgvState {
            pose: me.pose.advance(u, 1.0),
            control: u,
        };
    }
    // Slots 9..=38 are the waiting cell; due one Δt ahead for t = 4..=25 s.
    assert_eq!(waiting, 22);
    // It gets there within the first half of the wait and stays to its end.
    assert!(2 * there >= waiting, "at the waiting cell for {there} s");
    let arrived = arrived.expect("the AGV reaches the end of the trajectory");
    assert!(arrived > 25.0 && arrived <= 5.0 * path.travel_time_s());
}
