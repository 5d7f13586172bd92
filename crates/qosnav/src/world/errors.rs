//! [`WorldError`] and the mapping of every engine's refusal to the scenario
//! field (or flag) the user wrote, so that an error names what to change in
//! the file (docs/model.md §7).

use dwa_planner::DwaError;
use nav_core::Num;
use radio::{ImportError, RadioError};
use scenario::Scenario;

#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("obstacles[{index}]: {reason}")]
    Obstacle { index: usize, reason: String },
    /// A parameter an engine refused, named by the scenario field (or flag)
    /// the user wrote.
    #[error("{}", WorldParameter(field, reason))]
    Parameter { field: String, reason: String },
    #[error(
        "transport_points[{index}]: ({}, {}) m is not free: the nearest obstacle is {distance:.3} m away, planning needs {} m",
        Num(*.x), Num(*.y), Num(*.clearance)
    )]
    TransportPointNotFree {
        index: usize,
        x: f64,
        y: f64,
        distance: f64,
        clearance: f64,
    },
    /// The point keeps the clearance but the centre of its cell does not: a
    /// free cell is judged at its centre (docs/model.md §2), so the distance
    /// named is the centre's.
    #[error(
        "transport_points[{index}]: ({}, {}) m is not free: the centre ({}, {}) m of its cell is {distance:.3} m from the nearest obstacle, planning needs {}",
        Num(*.x), Num(*.y), Num(*.centre_x), Num(*.centre_y), needs(*.clearance)
    )]
    TransportPointCellNotFree {
        index: usize,
        x: f64,
        y: f64,
        centre_x: f64,
        centre_y: f64,
        distance: f64,
        clearance: f64,
    },
    #[error(
        "transport_points[{index}]: ({}, {}) m cannot be reached from transport_points[0] through free cells (walled in?)",
        Num(*.x), Num(*.y)
    )]
    TransportPointUnreachable { index: usize, x: f64, y: f64 },
}

/// What a free cell's centre must keep from the obstacles: with no clearance,
/// still to be off every obstacle (docs/model.md §2).
fn needs(clearance: f64) -> String {
    if clearance > 0.0 {
        format!("{} m", Num(clearance))
    } else {
        "it off every obstacle".into()
    }
}

impl WorldError {
    pub(super) fn parameter(field: impl Into<String>, reason: impl ToString) -> Self {
        WorldError::Parameter {
            field: field.into(),
            reason: reason.to_string(),
        }
    }
}

impl std::fmt::Display for WorldParameter<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_empty() {
            write!(f, "{}", self.1)
        } else {
            write!(f, "{}: {}", self.0, self.1)
        }
    }
}

/// A field (or flag) and its reason, printed as "field: reason", or the
/// reason alone when the reason names its field itself.
struct WorldParameter<'a>(&'a str, &'a str);

/// A radio error under the scenario field it comes from: a station's own
/// parameter under the station's path, anything else under `radio`.
pub(super) fn radio_error(s: &Scenario, e: RadioError) -> WorldError {
    match e {
        RadioError::Station { station, source } => {
            WorldError::parameter(s.station_path(station), source)
        }
        other => WorldError::parameter("radio", other),
    }
}

/// An import's refusal under its field: the lattice, the extent, or the
/// file's content (under `path_field`, the file's own entry).
pub(super) fn import_error(path_field: &str, file: &str, e: ImportError) -> WorldError {
    match e {
        ImportError::Geometry(_) => WorldError::parameter("radio.import.size_m", e),
        ImportError::Extent { .. } => WorldError::parameter("radio.import", format!("{file}: {e}")),
        _ => WorldError::parameter(path_field, format!("{file}: {e}")),
    }
}

/// The scenario field behind each parameter name of
/// [`DwaConfig::validate`](dwa_planner::DwaConfig::validate), so that an
/// engine's refusal names what the user wrote.
fn dwa_field(engine_name: &str) -> String {
    let field = match engine_name {
        "limits.max_speed_mps" => "agvs.max_speed_mps",
        "limits.max_yaw_rate_radps" => "agvs.max_yaw_rate_degps",
        "limits.max_accel_mps2" => "agvs.max_accel_mps2",
        "limits.max_yaw_accel_radps2" => "agvs.max_yaw_accel_degps2",
        "safe_distance_m" => "planning.safety_margin_m",
        "hit_distance_m" => "planning.hit_distance_m",
        other => return format!("dwa.{other}"),
    };
    field.to_string()
}

pub(super) fn dwa_error(e: DwaError) -> WorldError {
    match &e {
        DwaError::InvalidParameter { name, .. } | DwaError::InvalidCount { name, .. } => {
            // The engine's message starts with its own name; the field
            // replaces it.
            let text = e.to_string();
            let reason = text
                .strip_prefix(name)
                .map_or(text.as_str(), str::trim_start);
            WorldError::parameter(dwa_field(name), reason)
        }
        DwaError::NoStop { .. } => WorldError::parameter("dwa.safety_filter", e),
        _ => WorldError::parameter("dwa", e),
    }
}

/// The scenario field behind each parameter a fleet configuration checks.
pub(super) fn fleet_error(e: fleet_sim::SimError) -> WorldError {
    use fleet_sim::SimError as S;
    let field = match &e {
        S::DurationNotWhole { .. } | S::TooLong { .. } => "simulation.duration_s",
        S::TooFewTransportPoints { .. } | S::PointsTooClose { .. } | S::PointOutside { .. } => {
            "transport_points"
        }
        S::NoAgv | S::TooManyAgvs { .. } => "agvs.count",
        S::BadParameter { name, .. } => match *name {
            "arrival_radius_m" => "agvs.arrival_radius_m",
            "abandon_factor" => "simulation.abandon_after_planned_times",
            "hit_distance_m" => "planning.hit_distance_m",
            "duration_s" => "simulation.duration_s",
            _ => "simulation",
        },
        S::BadSamplingTime(_) => "dwa.sampling_time_s",
        _ => "simulation",
    };
    WorldError::parameter(field, e)
}

pub(super) fn grid_error(e: grid::GridError) -> WorldError {
    match e {
        grid::GridError::Obstacle { index, reason } => WorldError::Obstacle {
            index,
            reason: reason.to_string(),
        },
        other => WorldError::parameter("area", other),
    }
}
