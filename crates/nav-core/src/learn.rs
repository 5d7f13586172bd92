use crate::RadioMap;
use glam::DVec2;

/// What the planners know of the radio map when the fleet learns it during
/// a trial (docs/model.md §1, "The online fleet"): the simulation reports
/// where every AGV is at each sampling time, and plans are made on
/// [`Learner::known`] as it stands then.
///
/// An implementation is driven by one trial from one thread, in the order
/// of the trial's sampling times; it must be a function of what it was told,
/// and of its own seed, so that the trial stays deterministic.
pub trait Learner: Send {
    /// Every AGV measures at `t_s`, in AGV order, at `positions`. Returns
    /// whether the map the planners see changed: plans made before are
    /// then stale, and no memo of them may be reused.
    ///
    /// # Errors
    /// The estimate could not be formed.
    fn observe(&mut self, t_s: f64, positions: &[DVec2]) -> Result<bool, LearnError>;

    /// The map the planners plan on now.
    fn known(&self) -> &dyn RadioMap;
}

/// Why a [`Learner`] could not update its map: its own message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct LearnError(pub String);
