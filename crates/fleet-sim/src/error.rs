use nav_core::{Control, DVec2, Num};

/// Why a trial cannot be run. Every variant is a mistake in the inputs (the
/// configuration, the maps or a planner), reported instead of a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The reservation table refused what the fleet entered: a planner's
    /// trajectory off the lattice or with broken timing.
    #[error("reservations: {0}")]
    Reservation(#[from] nav_core::ReserveError),
    /// The coordinator refused a start, a goal or its roadmap.
    #[error("priority coordination: {0}")]
    Priority(#[from] lifelong::CausalError),
    #[error(
        "priority coordination needs more transport points than AGVs (a goal of its own for each and one to spare), got {points} for {agvs}"
    )]
    NoSparePoint { agvs: usize, points: usize },
    /// The fleet's learner could not update the planners' map
    /// (docs/model.md §1, "The online fleet").
    #[error("learning the radio map: {0}")]
    Learning(#[from] nav_core::LearnError),
    #[error("the fleet needs at least one AGV")]
    NoAgv,
    /// The QoS requirement does not fit the fleet or the rates cannot be
    /// computed (docs/model.md §5, "QoS").
    #[error("qos: {0}")]
    Qos(#[from] qos::QosError),
    #[error("qos: the classes cover {classes} AGVs, the fleet has {agvs}")]
    QosClasses { classes: usize, agvs: usize },
    #[error("{agvs} AGVs do not fit the seed streams (at most {max})", max = u32::MAX)]
    TooManyAgvs { agvs: usize },
    #[error(
        "{agvs} AGVs need {agvs} distinct start points and at least two transport points, got {points}"
    )]
    TooFewTransportPoints { agvs: usize, points: usize },
    #[error("transport point {index} ({}, {}) m is outside the area", Num(.point.x), Num(.point.y))]
    PointOutside { index: usize, point: DVec2 },
    #[error(
        "transport points {first} and {second} are {} m apart, not farther than the arrival radius {} m",
        Num(*.distance_m), Num(*.radius_m)
    )]
    PointsTooClose {
        first: usize,
        second: usize,
        distance_m: f64,
        radius_m: f64,
    },
    #[error("{name} must be {expected}, got {}", Num(*.value))]
    BadParameter {
        name: &'static str,
        expected: &'static str,
        value: f64,
    },
    #[error("the local planner's sampling time must be positive and finite, got {} s", Num(*.0))]
    BadSamplingTime(f64),
    #[error(
        "duration {} s is not a whole number of {} s sampling times",
        Num(*.duration_s), Num(*.dt_s)
    )]
    DurationNotWhole { duration_s: f64, dt_s: f64 },
    /// (K + 1)·AGVs above `limit`, K = round(D / Δt); reported with the
    /// inputs, since the product itself may not fit any integer.
    #[error(
        "duration {} s in {} s sampling times for {agvs} AGVs exceeds the limit of {limit} samples (AGVs x sampling times) per trial",
        Num(*.duration_s), Num(*.dt_s)
    )]
    TooLong {
        duration_s: f64,
        dt_s: f64,
        agvs: usize,
        limit: u128,
    },
    #[error("the planning map and the radio map lie on different grids")]
    GeometryMismatch,
    #[error(
        "the local planner gave AGV {agv} the non-finite control (v {}, omega {}) at {} s",
        Num(.control.v), Num(.control.omega), Num(*.t_s)
    )]
    BadControl {
        agv: usize,
        t_s: f64,
        control: Control,
    },
}
