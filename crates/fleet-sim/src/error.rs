use nav_core::{Control, DVec2};

/// Why a trial cannot be run. Every variant is a mistake in the inputs (the
/// configuration, the maps or a planner), reported instead of a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("the fleet needs at least one AGV")]
    NoAgv,
    #[error("{agvs} AGVs do not fit the seed streams (at most {max})", max = u32::MAX)]
    TooManyAgvs { agvs: usize },
    #[error(
        "{agvs} AGVs need {agvs} distinct start points and at least two transport points, got {points}"
    )]
    TooFewTransportPoints { agvs: usize, points: usize },
    #[error("transport point {index} ({}, {}) m is outside the area", .point.x, .point.y)]
    PointOutside { index: usize, point: DVec2 },
    #[error(
        "transport points {first} and {second} are {distance_m} m apart, closer than the arrival radius {radius_m} m"
    )]
    PointsTooClose {
        first: usize,
        second: usize,
        distance_m: f64,
        radius_m: f64,
    },
    #[error("{name} must be {expected}, got {value}")]
    BadParameter {
        name: &'static str,
        expected: &'static str,
        value: f64,
    },
    #[error("the local planner's sampling time must be positive and finite, got {0} s")]
    BadSamplingTime(f64),
    #[error("duration {duration_s} s is not a whole number of {dt_s} s sampling times")]
    DurationNotWhole { duration_s: f64, dt_s: f64 },
    #[error("{samples} samples (AGVs x sampling times) exceed the limit of {limit}")]
    TooLong { samples: u128, limit: u128 },
    #[error("the planning map and the radio map lie on different grids")]
    GeometryMismatch,
    #[error("the local planner gave AGV {agv} the non-finite control (v {}, omega {}) at {t_s} s", .control.v, .control.omega)]
    BadControl {
        agv: usize,
        t_s: f64,
        control: Control,
    },
}
