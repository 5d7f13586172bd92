use crate::{Obstacle, Scenario};
use std::fmt;
use std::path::Path;

/// What is wrong with a scenario, and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ScenarioError {
    /// The field path, e.g. `obstacles[3].radius_m`; empty for the whole file.
    pub path: String,
    pub kind: ScenarioErrorKind,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioErrorKind {
    #[error("cannot read {file}: {reason}")]
    Io { file: String, reason: String },
    #[error("malformed JSON at line {line}, column {column}: {reason}")]
    Syntax {
        line: usize,
        column: usize,
        reason: String,
    },
    #[error("unknown field `{field}`{hint}")]
    UnknownField { field: String, hint: String },
    #[error("{0}")]
    Invalid(String),
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() || self.path == "." {
            write!(f, "{}", self.kind)
        } else {
            write!(f, "{}: {}", self.path, self.kind)
        }
    }
}

impl ScenarioError {
    pub fn new(path: impl Into<String>, kind: ScenarioErrorKind) -> Self {
        Self {
            path: path.into(),
            kind,
        }
    }

    /// A validation failure at `path`.
    pub fn invalid(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::new(path, ScenarioErrorKind::Invalid(reason.into()))
    }

    pub(crate) fn io(path: &Path, err: &std::io::Error) -> Self {
        let reason = match err.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            _ => err.to_string(),
        };
        Self::new(
            "",
            ScenarioErrorKind::Io {
                file: path.display().to_string(),
                reason,
            },
        )
    }

    pub(crate) fn from_serde(err: serde_path_to_error::Error<serde_json::Error>) -> Self {
        let path = err.path().to_string();
        let inner = err.into_inner();
        let (line, column) = (inner.line(), inner.column());
        // serde_json appends " at line L column C"; we say where ourselves.
        let message = inner.to_string();
        let message = message
            .rsplit_once(" at line ")
            .map_or(message.as_str(), |(m, _)| m)
            .to_string();
        match inner.classify() {
            serde_json::error::Category::Syntax | serde_json::error::Category::Eof => Self::new(
                "",
                ScenarioErrorKind::Syntax {
                    line,
                    column,
                    reason: message,
                },
            ),
            _ => match parse_unknown_field(&message) {
                Some((field, expected)) => {
                    let field_path = join(&path, &field);
                    let hint = unit_hint(&field, &expected);
                    Self::new(field_path, ScenarioErrorKind::UnknownField { field, hint })
                }
                None => Self::invalid(path, format!("{message} (line {line}, column {column})")),
            },
        }
    }
}

/// serde_path_to_error's path already ends at the unknown field of a struct,
/// but stops at the enum for an internally tagged one.
fn join(path: &str, field: &str) -> String {
    if path == field || path.ends_with(&format!(".{field}")) {
        path.to_string()
    } else if path.is_empty() || path == "." {
        field.to_string()
    } else {
        format!("{path}.{field}")
    }
}

/// Picks `field` and the expected names out of serde's
/// "unknown field `x`, expected one of `a`, `b`" (or "expected `a`").
fn parse_unknown_field(message: &str) -> Option<(String, Vec<String>)> {
    let rest = message.strip_prefix("unknown field `")?;
    let (field, rest) = rest.split_once('`')?;
    let expected = rest
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    Some((field.to_string(), expected))
}

/// A field with a known stem but another unit suffix (`height_ft` for
/// `height_m`) is almost always a unit mistake: say so, and what is expected.
fn unit_hint(field: &str, expected: &[String]) -> String {
    let stem = |s: &str| {
        s.rsplit_once('_')
            .map_or(s.to_string(), |(a, _)| a.to_string())
    };
    if let Some(known) = expected
        .iter()
        .find(|e| stem(e) == stem(field) && *e != field)
    {
        return format!(" (wrong unit? this field is `{known}`)");
    }
    if expected.is_empty() {
        String::new()
    } else {
        format!(" (expected one of: {})", expected.join(", "))
    }
}

/// Accumulates nothing: the first problem is returned, so messages stay one line.
struct Check;

impl Check {
    fn finite(path: &str, v: f64) -> Result<(), ScenarioError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(ScenarioError::invalid(
                path,
                format!("must be a finite number, got {v}"),
            ))
        }
    }
    fn positive(path: &str, v: f64) -> Result<(), ScenarioError> {
        Self::finite(path, v)?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(ScenarioError::invalid(
                path,
                format!("must be positive, got {v}"),
            ))
        }
    }
    fn non_negative(path: &str, v: f64) -> Result<(), ScenarioError> {
        Self::finite(path, v)?;
        if v >= 0.0 {
            Ok(())
        } else {
            Err(ScenarioError::invalid(
                path,
                format!("must not be negative, got {v}"),
            ))
        }
    }
    fn at_least(path: &str, v: f64, min: f64) -> Result<(), ScenarioError> {
        Self::finite(path, v)?;
        if v >= min {
            Ok(())
        } else {
            Err(ScenarioError::invalid(
                path,
                format!("must be at least {min}, got {v}"),
            ))
        }
    }
    fn at_least_u(path: &str, v: u64, min: u64) -> Result<(), ScenarioError> {
        if v >= min {
            Ok(())
        } else {
            Err(ScenarioError::invalid(
                path,
                format!("must be at least {min}, got {v}"),
            ))
        }
    }
}

impl Scenario {
    /// The checks that need nothing but the file. The first failure is returned.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let a = &self.area;
        Check::positive("area.width_m", a.width_m)?;
        Check::positive("area.height_m", a.height_m)?;
        Check::positive("area.grid_step_m", a.grid_step_m)?;
        nav_core::GridGeometry::new(a.width_m, a.height_m, a.grid_step_m)
            .map_err(|e| ScenarioError::invalid("area.grid_step_m", e.to_string()))?;
        let inside = |x: f64, y: f64| x >= 0.0 && y >= 0.0 && x <= a.width_m && y <= a.height_m;

        let bs = &self.base_station;
        Check::finite("base_station.x_m", bs.x_m)?;
        Check::finite("base_station.y_m", bs.y_m)?;
        Check::positive("base_station.height_m", bs.height_m)?;
        if !inside(bs.x_m, bs.y_m) {
            return Err(ScenarioError::invalid(
                "base_station",
                format!("({}, {}) m is outside the area", bs.x_m, bs.y_m),
            ));
        }

        let g = &self.agvs;
        Check::at_least_u("agvs.count", g.count as u64, 1)?;
        Check::positive("agvs.antenna_height_m", g.antenna_height_m)?;
        Check::positive("agvs.max_speed_mps", g.max_speed_mps)?;
        Check::positive("agvs.max_yaw_rate_degps", g.max_yaw_rate_degps)?;
        Check::positive("agvs.max_accel_mps2", g.max_accel_mps2)?;
        Check::positive("agvs.max_yaw_accel_degps2", g.max_yaw_accel_degps2)?;
        Check::positive("agvs.arrival_radius_m", g.arrival_radius_m)?;

        let r = &self.radio;
        Check::positive("radio.tx_power_mw", r.tx_power_mw)?;
        Check::positive("radio.carrier_ghz", r.carrier_ghz)?;
        Check::positive("radio.bandwidth_mhz", r.bandwidth_mhz)?;
        Check::finite("radio.noise_dbm", r.noise_dbm)?;
        if let crate::PathLoss::Custom { a, b_db, c } = r.path_loss {
            Check::finite("radio.path_loss.a", a)?;
            Check::finite("radio.path_loss.b_db", b_db)?;
            Check::finite("radio.path_loss.c", c)?;
        }
        match (r.shadowing.std_db, &r.path_loss) {
            (Some(std), _) => Check::non_negative("radio.shadowing.std_db", std)?,
            (None, crate::PathLoss::Custom { .. }) => {
                return Err(ScenarioError::invalid(
                    "radio.shadowing.std_db",
                    "a custom path-loss model has no standard shadowing std: give one",
                ));
            }
            (None, _) => {}
        }
        Check::positive(
            "radio.shadowing.decorrelation_m",
            r.shadowing.decorrelation_m,
        )?;

        let p = &self.planning;
        Check::non_negative("planning.hit_distance_m", p.hit_distance_m)?;
        Check::non_negative("planning.safety_margin_m", p.safety_margin_m)?;
        Check::positive("planning.dp_slot_s", p.dp_slot_s)?;
        Check::at_least("planning.slot_slack", p.slot_slack, 1.0)?;

        let d = &self.dwa;
        Check::positive("dwa.sampling_time_s", d.sampling_time_s)?;
        Check::non_negative("dwa.alpha", d.alpha)?;
        Check::non_negative("dwa.beta", d.beta)?;
        Check::non_negative("dwa.epsilon", d.epsilon)?;
        Check::at_least_u("dwa.horizon_steps", d.horizon_steps.into(), 1)?;
        Check::at_least_u("dwa.v_samples", d.v_samples.into(), 2)?;
        Check::at_least_u("dwa.omega_samples", d.omega_samples.into(), 2)?;

        let s = &self.simulation;
        Check::positive("simulation.duration_s", s.duration_s)?;
        let steps = s.duration_s / d.sampling_time_s;
        if (steps - steps.round()).abs() > 1e-9 * steps.max(1.0) {
            return Err(ScenarioError::invalid(
                "simulation.duration_s",
                format!(
                    "{} s is not a whole number of sampling times of {} s",
                    s.duration_s, d.sampling_time_s
                ),
            ));
        }
        Check::at_least_u("simulation.trials", s.trials, 1)?;
        Check::at_least(
            "simulation.abandon_after_planned_times",
            s.abandon_after_planned_times,
            1.0,
        )?;

        for (k, o) in self.obstacles.iter().enumerate() {
            validate_obstacle(&format!("obstacles[{k}]"), o)?;
        }

        for (k, t) in self.transport_points.iter().enumerate() {
            let path = format!("transport_points[{k}]");
            Check::finite(&format!("{path}.x_m"), t.x_m)?;
            Check::finite(&format!("{path}.y_m"), t.y_m)?;
            if !inside(t.x_m, t.y_m) {
                return Err(ScenarioError::invalid(
                    path,
                    format!("({}, {}) m is outside the area", t.x_m, t.y_m),
                ));
            }
            if let Some(j) = self.transport_points[..k]
                .iter()
                .position(|u| u.x_m == t.x_m && u.y_m == t.y_m)
            {
                return Err(ScenarioError::invalid(
                    path,
                    format!("({}, {}) m duplicates transport_points[{j}]", t.x_m, t.y_m),
                ));
            }
        }
        if self.transport_points.len() < g.count.max(2) {
            return Err(ScenarioError::invalid(
                "transport_points",
                format!(
                    "{} transport points are too few for {} AGVs (each AGV starts at its own point, and a task needs another)",
                    self.transport_points.len(),
                    g.count
                ),
            ));
        }
        Ok(())
    }
}

fn validate_obstacle(path: &str, o: &Obstacle) -> Result<(), ScenarioError> {
    match o {
        Obstacle::Rectangle {
            min_x_m,
            min_y_m,
            max_x_m,
            max_y_m,
            ..
        } => {
            for (f, v) in [
                ("min_x_m", min_x_m),
                ("min_y_m", min_y_m),
                ("max_x_m", max_x_m),
                ("max_y_m", max_y_m),
            ] {
                Check::finite(&format!("{path}.{f}"), *v)?;
            }
            if !(max_x_m > min_x_m && max_y_m > min_y_m) {
                return Err(ScenarioError::invalid(
                    path,
                    "rectangle must have max_x_m > min_x_m and max_y_m > min_y_m",
                ));
            }
        }
        Obstacle::Circle {
            centre_x_m,
            centre_y_m,
            radius_m,
            ..
        } => {
            Check::finite(&format!("{path}.centre_x_m"), *centre_x_m)?;
            Check::finite(&format!("{path}.centre_y_m"), *centre_y_m)?;
            Check::positive(&format!("{path}.radius_m"), *radius_m)?;
        }
        Obstacle::Polygon { vertices_m, .. } => {
            if vertices_m.len() < 3 {
                return Err(ScenarioError::invalid(
                    format!("{path}.vertices_m"),
                    format!(
                        "a polygon needs at least 3 vertices, got {}",
                        vertices_m.len()
                    ),
                ));
            }
            for (k, v) in vertices_m.iter().enumerate() {
                Check::finite(&format!("{path}.vertices_m[{k}]"), v[0])?;
                Check::finite(&format!("{path}.vertices_m[{k}]"), v[1])?;
            }
            if !is_strictly_convex(vertices_m) {
                return Err(ScenarioError::invalid(
                    format!("{path}.vertices_m"),
                    "polygon must be convex with vertices in order and no three collinear",
                ));
            }
        }
    }
    Ok(())
}

/// Every turn has the same sign and the turns add up to one full turn, so the
/// boundary is simple (a star polygon turns the same way but winds twice).
fn is_strictly_convex(v: &[[f64; 2]]) -> bool {
    let n = v.len();
    let mut sign = 0.0f64;
    let mut total = 0.0;
    for k in 0..n {
        let (a, b, c) = (v[k], v[(k + 1) % n], v[(k + 2) % n]);
        let (e1, e2) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        let cross = e1[0] * e2[1] - e1[1] * e2[0];
        if cross == 0.0 || (sign != 0.0 && cross.signum() != sign) {
            return false;
        }
        sign = cross.signum();
        total += cross.atan2(e1[0] * e2[0] + e1[1] * e2[1]).abs();
    }
    (total - std::f64::consts::TAU).abs() < 1e-6
}
