use crate::{AgvState, Control, PlanningMap};
use glam::DVec2;

/// A local planner (Nav2's controller plugin): one control per sampling time.
///
/// Every AGV decides from the same snapshot `fleet`, so the outcome does not
/// depend on the order in which AGVs are asked.
pub trait LocalPlanner: Send + Sync {
    /// Δt, the sampling time the controls are held for.
    fn sampling_time_s(&self) -> f64;

    /// The control for AGV `me` of `fleet`, heading for `target`.
    fn decide(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
    ) -> Control;
}
