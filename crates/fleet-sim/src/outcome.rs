use nav_core::{Cell, Control, DVec2, PlanError, Pose};

/// How a task ended.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskStatus {
    /// The AGV came within the arrival radius of its destination at `end_s`.
    Finished,
    /// The task was older than `abandon_factor`·τ_t0 at `end_s`.
    Abandoned,
    /// The trial ended first (censored at `end_s` = D).
    Unfinished,
    /// The global planner refused the task at t0 (`end_s` = t0); the AGV stood
    /// still for one sampling time and then got its next task.
    PlanFailed(PlanError),
}

/// One task of one AGV.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskRecord {
    /// The AGV, an index into the fleet.
    pub agv: usize,
    /// Counts the AGV's tasks from 0, as the trace's `task` column does.
    pub index: u32,
    /// Where the AGV was at t0.
    pub start: DVec2,
    /// Index of the destination in the configuration's transport points.
    pub destination: usize,
    /// t0, when the task was assigned.
    pub t0_s: f64,
    /// N, the slots of the global plan (0 when planning failed).
    pub slots: usize,
    /// τ_t0 = N·Δdp (0 when planning failed).
    pub planned_travel_s: f64,
    /// When the task ended (see [`TaskStatus`]).
    pub end_s: f64,
    pub status: TaskStatus,
}

impl TaskRecord {
    /// (arrival - t0)/τ_t0 for a finished task, the quantity of Fig. 3.
    pub fn normalised_time(&self) -> Option<f64> {
        (self.status == TaskStatus::Finished)
            .then(|| (self.end_s - self.t0_s) / self.planned_travel_s)
    }
}

/// One AGV at one sampling time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRow {
    /// The sampling time t_k = k·Δt.
    pub t_s: f64,
    pub agv: usize,
    /// The pose at `t_s`, after any task change at `t_s`.
    pub pose: Pose,
    /// The control decided at `t_s`, applied over [t_s, t_s + Δt).
    pub control: Control,
    /// SE at the pose's position, bit/s/Hz.
    pub se_bps_hz: f64,
    /// The AGV's task, counted from 0.
    pub task: u32,
}

/// An AGV's link at a sampling time as QoS sees it (docs/model.md §5,
/// "QoS").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QosRow {
    /// The station serving the cell it is in.
    pub serving_bs: u32,
    /// r_i, Mbit/s.
    pub rate_mbps: f64,
    /// r_i < R_i.
    pub outage: bool,
}

/// A global plan an AGV took up: its task's first plan or a later replan.
/// Kept only when the trace is asked for, so that an AGV's current plan can
/// be drawn at any sampling time (docs/model.md §7, the MCAP log and the
/// replay page).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanRecord {
    pub agv: usize,
    /// The task it serves, as the trace's `task` column counts.
    pub task: u32,
    /// When the AGV took it up: the plan is its current one from this
    /// sampling time until a later record of the same AGV or the end of the
    /// task.
    pub t_s: f64,
    /// The plan's cells, one per slot.
    pub cells: Vec<Cell>,
}

/// Everything one trial measured.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialOutcome {
    /// The trial number k of the run.
    pub trial: u64,
    /// Δt of the trial: step k of `se` is at t = k·Δt.
    pub sampling_time_s: f64,
    /// SE in bit/s/Hz, `se[agv][k]` at t_k = k·Δt for k = 0..=K.
    pub se: Vec<Vec<f64>>,
    /// Every task, ordered by AGV and then by index.
    pub tasks: Vec<TaskRecord>,
    /// (4f): AGV-sampling times nearer than D_hit to an obstacle.
    pub obstacle_violations: u64,
    /// (4g): AGV-sampling times nearer than D_hit to some other AGV; a pair
    /// too close counts once for each of its two AGVs.
    pub agv_violations: u64,
    /// Path length per AGV: Σ |v|·Δt, the exact arc length of eq. (9).
    pub distance_m: Vec<f64>,
    /// What the sub-step check between sampling times saw.
    pub separation: Separation,
    /// AGV-sampling times a coordinated AGV spent without a plan, waiting for
    /// a conflict-free one (0 without coordination).
    pub plan_waits: u64,
    /// Plans made again because a coordinated AGV was further than
    /// [`crate::FleetConfig::replan_deviation_m`] from where its plan had it
    /// (0 without coordination).
    pub replans: u64,
    /// AGV-seconds spent held back by admission before a task (0 without
    /// priority coordination; docs/model.md §5, "Admission").
    pub held_s: f64,
    /// One row per AGV per sampling time, time outer and AGV inner; empty
    /// unless the trace was asked for.
    pub trace: Vec<TraceRow>,
    /// Every plan taken up, in the order they were made; empty unless the
    /// trace was asked for.
    pub plans: Vec<PlanRecord>,
    /// Beside each row of `trace`, its AGV's link as QoS sees it; empty
    /// unless the trace was asked for with [`crate::FleetConfig::qos`]
    /// (apart from `trace`, so that a trace without QoS keeps its size).
    pub trace_qos: Vec<QosRow>,
    /// The trial's QoS tally against [`crate::FleetConfig::qos`]; `None`
    /// without a requirement.
    pub qos: Option<qos::Tally>,
}

impl TrialOutcome {
    fn count(&self, keep: impl Fn(&TaskStatus) -> bool) -> u64 {
        self.tasks.iter().filter(|t| keep(&t.status)).count() as u64
    }

    /// Tasks that arrived.
    pub fn tasks_finished(&self) -> u64 {
        self.count(|s| *s == TaskStatus::Finished)
    }

    /// Tasks abandoned after `abandon_factor`·τ_t0.
    pub fn tasks_abandoned(&self) -> u64 {
        self.count(|s| *s == TaskStatus::Abandoned)
    }

    /// Tasks still open at the end of the trial.
    pub fn tasks_unfinished(&self) -> u64 {
        self.count(|s| *s == TaskStatus::Unfinished)
    }

    /// Tasks the global planner refused.
    pub fn plan_failures(&self) -> u64 {
        self.count(|s| matches!(s, TaskStatus::PlanFailed(_)))
    }

    /// Mean SE over every AGV and sampling time.
    pub fn mean_se(&self) -> f64 {
        let samples: usize = self.se.iter().map(Vec::len).sum();
        let total: f64 = self.se.iter().flatten().sum();
        total / samples as f64
    }

    /// The normalised times of the finished tasks, in task order.
    pub fn normalised_times(&self) -> impl Iterator<Item = f64> + '_ {
        self.tasks.iter().filter_map(TaskRecord::normalised_time)
    }

    /// Fig. 4 for this trial: at step k (t = k·Δt, so per second at Δt = 1 s),
    /// the mean over AGVs of (1/(k+1))·Σ_{s=0..k} SE_i(s).
    pub fn running_average_se(&self) -> Vec<f64> {
        let steps = self.se.first().map_or(0, Vec::len);
        let agvs = self.se.len() as f64;
        let mut cumulative = vec![0.0; self.se.len()];
        (0..steps)
            .map(|k| {
                let mut total = 0.0;
                for (sum, series) in cumulative.iter_mut().zip(&self.se) {
                    *sum += series[k];
                    total += *sum;
                }
                total / (agvs * (k + 1) as f64)
            })
            .collect()
    }
}

/// The separation of the fleet at the sub-step instants of a trial
/// (docs/model.md §5); a run combines its fields over trials as the metric
/// list says ([`crate::with_trial_metrics!`]: counts summed, minima the
/// smallest).
///
/// The sub-step instants of a trial are t_k + s·Δt/S for k = 0..K-1 and
/// s = 0..S-1, and t_K (S = [`crate::FleetConfig::substeps`]), with every
/// AGV at `Pose::advance(control, s·Δt/S)` of its pose and control at t_k.
/// They include every sampling time (s = 0), so the sub-step counts are at
/// least the sampling-time counts of [`TrialOutcome`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Separation {
    /// The smallest distance between two AGVs; +∞ with a single AGV.
    pub min_agv_distance_m: f64,
    /// The smallest exact distance from an AGV to an obstacle (0 inside
    /// one); +∞ on a map without obstacles.
    pub min_obstacle_distance_m: f64,
    /// AGV-instants nearer than D_hit to some other AGV; a pair too close
    /// counts once for each of its two AGVs.
    pub agv_violations_substep: u64,
    /// AGV-instants nearer than D_hit to an obstacle.
    pub obstacle_violations_substep: u64,
}

impl Default for Separation {
    /// Nothing seen yet: no violation, and minima over an empty set.
    fn default() -> Self {
        Self {
            min_agv_distance_m: f64::INFINITY,
            min_obstacle_distance_m: f64::INFINITY,
            agv_violations_substep: 0,
            obstacle_violations_substep: 0,
        }
    }
}
