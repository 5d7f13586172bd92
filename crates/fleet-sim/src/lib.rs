//! The factory of docs/model.md §5: a fleet of AGVs on tasks between transport points,
//! steered by any [`GlobalPlanner`] and [`LocalPlanner`] over any
//! [`PlanningMap`] and [`RadioMap`], with the metrics of the paper's figures.
//!
//! [`run_trial`] simulates one trial; [`run_trials`] runs many on rayon with
//! results in trial order; [`TrialOutcome`] and [`RunSummary`] hold the
//! metrics (SE per AGV per sampling time, task times normalised by τ_t0,
//! violations of (4f) and (4g), distance travelled) and [`Separation`] the
//! separation between sampling times. [`with_trial_metrics!`] lists the
//! per-trial totals once; [`TrialMetrics`], the digests, the summaries and
//! the shard records are made from that list.
//!
//! # Time line
//!
//! Δt is the local planner's [`LocalPlanner::sampling_time_s`]; the duration D
//! must be a whole number K of Δt. At t = 0 every AGV stands at its start
//! point with its first task already assigned (see step 1). Then at every
//! sampling time t_k = k·Δt, k = 0..=K:
//!
//! 1. (k > 0) An AGV within `arrival_radius_m` of its destination has its task
//!    [`TaskStatus::Finished`] at t_k; otherwise a task with
//!    t_k - t0 > `abandon_factor`·τ_t0 is [`TaskStatus::Abandoned`] at t_k.
//!    Either way the next task starts at t_k: a destination is drawn,
//!    v = ω = 0, θ = atan2 toward the destination (eqs. 4c-4e), and the
//!    global planner plans from the current position with t0 = t_k. (Under
//!    priority coordination admission may hold the AGV instead, and start
//!    its next task at a later step 1: docs/model.md §5, "Admission".)
//! 2. The SE of every AGV at its continuous position is recorded
//!    ([`RadioMap::se_at`]), and violations are counted: an AGV whose exact
//!    obstacle distance is below D_hit counts one (4f) violation at t_k, and
//!    an AGV nearer than D_hit to at least one other AGV counts one (4g)
//!    violation (so a close pair counts two, one per AGV). The fast distance
//!    field settles (4f) unless it is within its error bound of D_hit.
//! 3. Every AGV decides from the same snapshot (poses and the controls of the
//!    previous interval): its target is the centre of
//!    [`Trajectory::cell_due`]`(t_k + Δt)` of its plan.
//! 4. With `record_trace`, one [`TraceRow`] per AGV: the pose at t_k after
//!    any task change of step 1, and the control decided in step 3.
//! 5. (k < K) The separation checks look at the sub-step instants
//!    t_k + s·Δt/S, s = 1..S-1 (see below). Every pose advances by
//!    [`Pose::advance`] (eq. 9) over Δt; the distance travelled grows by
//!    |v|·Δt, the arc length of that motion.
//!
//! The last sampling time t_K runs steps 1 to 4 like any other, so a task
//! started at t_K appears (as [`TaskStatus::Unfinished`], t0 = D) and its row
//! shows a decided control that is never applied. Tasks still open at the end
//! are Unfinished, censored at D.
//!
//! # Separation between sampling times
//!
//! The counts of step 2 look at sampling times only, and a head-on pass can
//! come far nearer than D_hit between two of them. [`Separation`] looks at
//! S = [`FleetConfig::substeps`] instants per interval: t_k + s·Δt/S for
//! k = 0..K-1, s = 0..S-1, and t_K, every AGV at
//! `pose(t_k).advance(control(t_k), s·Δt/S)`, the pose after step 1 and the
//! control of step 3, on the very arc step 5 then moves it along. s = 0 is the
//! sampling time itself, so every AGV-instant the sampling-time counts see is
//! counted at sub-steps too (the counts are equal at S = 1). At each instant an AGV nearer than D_hit
//! to an obstacle (exact distance) counts one, and one nearer than D_hit to at
//! least one other AGV counts one; the minimum AGV-AGV and AGV-obstacle
//! distances are taken over the same instants. Obstacle distances are exact
//! wherever they decide anything: the fast field answers unless its value is
//! within its error bound of D_hit or of the minimum so far. AGV pairs are
//! found by sorting the AGVs by x and sweeping, so an instant costs about
//! n log n plus the pairs nearer than max(D_hit, minimum) in x, not n².
//!
//! # Choices the paper leaves open (docs/model.md §5)
//!
//! * Randomness: the distinct start points come from
//!   `stream_seed(run_seed, trial, Stream::Starts)` (the first steps of a
//!   Fisher-Yates shuffle); AGV i's destinations from its own
//!   `Stream::Destinations(i)`, one draw per task, so they depend neither on
//!   the method nor on the other AGVs. Draws are exact (Lemire's rejection).
//! * A destination is uniform among the transport points other than the
//!   AGV's previous destination (its start point for the first task). An
//!   abandoned or unplannable task's destination counts as previous too,
//!   although the AGV may be far from it: the draw stays one per task and
//!   independent of where the AGV stopped. One consequence: an AGV abandoned
//!   while standing on another transport point may draw that point, and the
//!   task then finishes at the next sampling time (normalised time Δt/τ_t0).
//! * A global plan that fails (e.g. from a free pocket cut off from the goal,
//!   or an empty trajectory) does not stop the trial: the task is recorded as
//!   [`TaskStatus::PlanFailed`] at t0 (counted apart from abandonment), the
//!   AGV holds v = ω = 0 without asking the local planner, and gets its next
//!   task at the next sampling time. A planner that always fails thus costs
//!   one plan per AGV per sampling time, never a loop.
//! * Arrival is "distance <= radius" to the transport point itself, not to the
//!   cell centre of g(goal).
//! * A control with a non-finite component is an error ([`SimError::BadControl`]);
//!   controls are applied as given, never clamped: the limits are the local
//!   planner's contract.
//!
//! # Memoized plans
//!
//! With [`FleetConfig::memoize_plans`], a plan (or plan error) for a pair
//! (g(start), g(goal)) already planned in the trial is reused with t0
//! replaced. This is valid only when the global planner is a pure function of
//! g(start), g(goal) and the maps (true of the team's A* and DP planners);
//! for a planner that looks at the continuous start or at t0 it changes the
//! results. A start outside the area is a plan failure without a call.
//!
//! # Cost
//!
//! The loop allocates only per task (a plan, a record) and once per trial
//! (the SE series, the trace); per sampling time it makes one SE query, one
//! local decision and S fast distance queries (rarely an exact one) per AGV,
//! and S sweeps over the fleet.

mod admission;
mod config;
mod digest;
mod draw;
mod error;
mod gridlock;
mod metrics;
mod outcome;
mod parallel;
mod priority;
mod rails;
mod roadmap;
mod separation;
mod sim;

pub use admission::{ADMISSION_TIME_CONSTANT_S, STUCK_AFTER_S};
pub use config::{DEFAULT_PLAN_WAIT_LIMIT_S, DEFAULT_REPLAN_DEVIATION_M, FleetConfig, MAX_SAMPLES};
pub use digest::{RunSummary, TrialDigest};
pub use error::SimError;
pub use gridlock::{Gridlock, GridlockRule, gridlocks};
pub use metrics::{MetricValue, TrialMetrics};
pub use outcome::{PlanRecord, QosRow, Separation, TaskRecord, TaskStatus, TraceRow, TrialOutcome};
pub use parallel::{current_threads, run_trials};
pub use priority::{
    DEFAULT_CONTRAFLOW_FACTOR, DEFAULT_LOOKAHEAD_M, DEFAULT_STUCK_SHARE, PriorityConfig,
};
pub use roadmap::{Conditions, DEFAULT_PITCH_M, Roadmap, RoadmapError};
pub use separation::DEFAULT_SUBSTEPS;
pub use sim::{Mode, run_coordinated_trial, run_priority_trial, run_trial, run_trial_with};

#[cfg(doc)]
use nav_core::{GlobalPlanner, LocalPlanner, PlanningMap, Pose, RadioMap, Trajectory};
