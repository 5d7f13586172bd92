//! The Dynamic Window Approach local planner of eqs. (9)-(12), reusable with
//! any [`PlanningMap`](nav_core::PlanningMap) and any fleet.
//!
//! At each sampling time Δt an AGV picks the control (v, ω) of its dynamic
//! window that maximises
//! G = α·prog + β·stob + ε·dyob (eq. 10), with
//!
//! * prog = -‖u(t+Δt) - u_dp‖ / max over the window's samples of the same
//!   distance (0 for every sample when that maximum is 0), eq. (11a);
//! * stob = min(1, d_obs(u(t+Δt)) / D_safe), the planning map's obstacle
//!   distance at the predicted position, eq. (11b);
//! * dyob = min(1, min over the other AGVs j and k = 1..K of
//!   ‖u_j(t+kΔt) - u(t+kΔt)‖ / D_safe), every AGV predicted at constant
//!   control from the shared snapshot (1 when the AGV is alone), eq. (11c).
//!
//! Positions follow eq. (9) through [`nav_core::Pose::advance`], which has
//! the exact straight-line limit at ω = 0.
//!
//! # Choices the paper leaves open
//!
//! * The window is relative to the control applied over the previous sampling
//!   time; a control outside the limits is clamped into them first, so the
//!   window is never empty. It is sampled on a regular grid with both ends
//!   ([`Window`]).
//! * Ties of G are broken by a documented total order:
//!   [`Candidate::preference`].
//! * Other AGVs are predicted at their current control for k·Δt, k = 1..K
//!   (eq. 9 applied k times), from the same snapshot as this AGV.
//! * A NaN obstacle distance counts as stob = 0; input the planner cannot
//!   plan from makes [`LocalPlanner::decide`](nav_core::LocalPlanner::decide)
//!   brake ([`Window::brake`]) instead of panicking, while [`Dwa::best`]
//!   reports it as a [`DwaError`].
//! * The target of a time-indexed trajectory is the cell due one sampling
//!   time ahead ([`target_for`]); where the trajectory repeats a cell the
//!   target stands still, so the AGV waits there.
//!
//! # Cost
//!
//! A decision does not allocate (up to 21 other AGVs at K = 3). Eq. (9) is
//! linear in v at fixed ω, so the trigonometry runs per ω sample, not per
//! candidate: one [`Pose::advance`](nav_core::Pose::advance) for the first
//! step and one sin_cos for the K - 1 later ones, which repeat the first arc
//! turned by ω·Δt. The other AGVs are predicted once per decision.
//! [`Dwa::best`] skips dyob and the map query of every candidate that cannot
//! win even with those terms at their cap 1, with a result identical to the
//! maximum over [`Dwa::evaluate`]. In the measurements below that left about
//! 1.1 map queries per decision of 81 candidates at 9 x 9.
//!
//! # Default sample counts
//!
//! Measured with `examples/sample_counts.rs`: 222 scenes (the pillar
//! example, a zig-zag, 200 random polylines of straight and diagonal legs, 20
//! head-on passes on rows 0.5 to 1.5 m apart), each AGV driven until it
//! arrives. Against 3 x 3 ... 31 x 31 grids, the mean lag behind the cell due
//! (1.10 m at 3 x 3, 1.03 at 5 x 5) levels off from 7 x 7 at 0.96 to 0.99 m,
//! the mean largest deviation from the path at 0.86 to 0.90 m and the
//! arrival time at 0.98 τ; finer grids only add cost, which grows with the
//! number of candidates. 9 x 9 (steps of 0.05 m/s and 10 °/s) is the knee
//! with a margin of one step beyond 7 x 7, where the curves flatten. Whether
//! two AGVs passing on rows 0.5 m apart come nearer than 1 m depends on the
//! grid erratically (not monotonically): their mirror-image manoeuvres
//! amplify small differences.
//!
//! ```
//! use dwa_planner::{Dwa, DwaConfig};
//! use nav_core::{AgvState, Control, DVec2, LocalPlanner, Pose};
//! # use nav_core::{raster::RasterPlanningMap, GridGeometry};
//! # let geometry = GridGeometry::new(10.0, 10.0, 0.5).unwrap();
//! # let map = RasterPlanningMap::new(geometry, vec![false; geometry.len()], 3.0);
//! let dwa = Dwa::new(DwaConfig::default())?;
//! let fleet = [AgvState { pose: Pose::new(1.0, 1.0, 0.0), control: Control::default() }];
//! let control = dwa.decide(0, &fleet, DVec2::new(9.0, 1.0), &map);
//! // From rest, straight at the target: full acceleration, no turn.
//! assert_eq!(control, Control { v: 0.2, omega: 0.0 });
//! # Ok::<(), dwa_planner::DwaError>(())
//! ```

mod config;
mod planner;
mod safety;
mod window;

pub use config::{
    DwaConfig, DwaError, MAX_HORIZON_STEPS, MAX_SAFETY_SUBSTEPS, MAX_SAMPLES, MAX_STOP_STEPS,
};
pub use planner::{Candidate, Dwa};
pub use window::Window;

use nav_core::{DVec2, GridGeometry, Trajectory};

/// u_dp of SPEC §3 for a decision at `t_s`: the centre of the trajectory cell
/// due one sampling time `dt_s` ahead, slot ceil((t + Δt - t0)/Δdp) + 1,
/// clamped to the last.
pub fn target_for(
    trajectory: &Trajectory,
    t_s: f64,
    dt_s: f64,
    geometry: &GridGeometry,
) -> Result<DVec2, DwaError> {
    if trajectory.cells.is_empty() {
        return Err(DwaError::EmptyTrajectory);
    }
    Ok(geometry.centre(trajectory.cell_due(t_s + dt_s)))
}
