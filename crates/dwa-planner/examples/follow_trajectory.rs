//! Drives one AGV along a hand-written trajectory around a pillar, on a map
//! of its own, and prints its pose at every sampling time.
//!
//! Run with `cargo run -p dwa-planner --example follow_trajectory`.

mod support;

use dwa_planner::{Dwa, DwaConfig, DwaError};
use nav_core::PlanningMap;
use qosnav_fixtures::pillar::pillar_scene;
use support::drive;

fn main() -> Result<(), DwaError> {
    let dwa = Dwa::new(DwaConfig::default())?;
    let (map, path) = pillar_scene();
    let g = *map.geometry();
    let limit_s = 5.0 * path.travel_time_s();
    let run = &drive(&dwa, &map, std::slice::from_ref(&path), limit_s)[0];

    println!("t_s,x_m,y_m,theta_rad,v_mps,omega_radps,due_x_m,due_y_m,clearance_m");
    for (n, s) in run.states.iter().enumerate() {
        let t = n as f64 * dwa.config().sampling_time_s;
        let due = g.centre(path.cell_due(t));
        println!(
            "{t:.0},{:.3},{:.3},{:.3},{:.3},{:.3},{:.2},{:.2},{:.3}",
            s.pose.position.x,
            s.pose.position.y,
            s.pose.theta,
            s.control.v,
            s.control.omega,
            due.x,
            due.y,
            map.obstacle_distance(s.pose.position),
        );
    }
    match run.arrival_s {
        Some(t) => println!(
            "# arrived after {t:.0} s; planned travel time {:.1} s",
            path.travel_time_s()
        ),
        None => println!("# did not arrive within {limit_s:.0} s"),
    }
    Ok(())
}
