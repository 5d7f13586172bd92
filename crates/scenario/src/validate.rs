use crate::limits::{self, LimitError, RunParameter, RunSize};
use crate::{Coordination, Obstacle, Scenario};
use nav_core::{DVec2, GeometryError, GridGeometry, Num, Shape};
use std::fmt;
use std::ops::RangeInclusive;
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

    pub fn io(path: &Path, err: &std::io::Error) -> Self {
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

    /// An input file that could not be read (docs/model.md §8, "Input files").
    pub fn input(e: infile::InputError) -> Self {
        Self::new(
            "",
            ScenarioErrorKind::Io {
                file: e.file.display().to_string(),
                reason: e.problem.to_string(),
            },
        )
    }

    /// The error of the typed parse of `text`, which is well-formed JSON
    /// (`Scenario::from_json` checks that first), at its field path.
    pub(crate) fn from_serde(
        err: serde_path_to_error::Error<serde_json::Error>,
        text: &str,
    ) -> Self {
        let path = err.path().to_string();
        let found = found_at(text, err.path());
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
                None => {
                    let at_root = path.is_empty() || path == ".";
                    if let Some((what, field)) = missing_or_duplicate(&message) {
                        // serde names the field in the message and stops the
                        // path at its parent: the field itself is the place.
                        Self::invalid(
                            join(&path, field),
                            format!("{what} (line {line}, column {column})"),
                        )
                    } else if at_root
                        && (message.starts_with("invalid type: ")
                            || message.starts_with("expected an object"))
                    {
                        // The whole file is something other than an object.
                        let got = if let Some(rest) = message.strip_prefix("invalid type: ") {
                            rest.split_once(", expected").map_or(rest, |(got, _)| got)
                        } else {
                            message
                                .rsplit_once("got ")
                                .map_or(message.as_str(), |(_, g)| g)
                        };
                        Self::new(
                            "",
                            ScenarioErrorKind::Syntax {
                                line,
                                column,
                                reason: format!("a scenario is one JSON object, got {got}"),
                            },
                        )
                    } else {
                        let message = reworded(&message, found.as_deref());
                        Self::invalid(path, format!("{message} (line {line}, column {column})"))
                    }
                }
            },
        }
    }
}

/// The value at `path` of the well-formed JSON `text`, as a message shows
/// it: `null`, `3`, `"x"`, "an array of 3 items", "an object".
fn found_at(text: &str, path: &serde_path_to_error::Path) -> Option<String> {
    use serde_json::Value;
    use serde_path_to_error::Segment;
    let mut v: Value = serde_json::from_str(text).ok()?;
    for segment in path.iter() {
        v = match segment {
            Segment::Seq { index } => v.get_mut(*index)?.take(),
            Segment::Map { key } => v.get_mut(key)?.take(),
            Segment::Enum { variant } => v.get_mut(variant)?.take(),
            Segment::Unknown => return None,
        };
    }
    Some(match v {
        Value::Array(items) => format!("an array of {} items", items.len()),
        Value::Object(_) => "an object".to_string(),
        other => other.to_string(),
    })
}

/// serde's words for a value of the wrong form, in the file's terms: a
/// fixed-size array's length as "expected 2 items, got 3", and an enum given
/// no name with what it was given.
fn reworded(message: &str, found: Option<&str>) -> String {
    // serde's array visitor says "an array of length 2"; inside an
    // internally tagged enum's buffered content, "2 elements in sequence".
    let length = message.strip_prefix("invalid length ").and_then(|rest| {
        rest.split_once(", expected an array of length ")
            .or_else(|| {
                rest.split_once(", expected ")
                    .and_then(|(got, e)| Some((got, e.strip_suffix(" elements in sequence")?)))
            })
    });
    if let Some((got, expected)) = length {
        return format!("expected {expected} items, got {got}");
    }
    match found {
        Some(found) if message.starts_with(crate::objects::NOT_A_NAME) => {
            format!("{message}, got {found}")
        }
        _ => message.to_string(),
    }
}

/// serde's "missing field `x`" and "duplicate field `x`": what happened, and
/// to which field.
fn missing_or_duplicate(message: &str) -> Option<(&'static str, &str)> {
    for (prefix, what) in [
        ("missing field `", "missing field: it is required"),
        ("duplicate field `", "duplicate field: it is given twice"),
    ] {
        if let Some(rest) = message.strip_prefix(prefix) {
            return rest.split_once('`').map(|(field, _)| (what, field));
        }
    }
    None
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

/// The checks of one value, each returning the first problem as a one-line
/// error at the value's field path. Numbers are shown compactly ([`Num`]).
struct Check;

impl Check {
    /// `Ok` if `ok`, else "`path`: must `rule`, got `v`".
    fn rule(path: &str, v: f64, ok: bool, rule: impl fmt::Display) -> Result<(), ScenarioError> {
        if ok {
            Ok(())
        } else {
            Err(ScenarioError::invalid(
                path,
                format!("must {rule}, got {}", Num(v)),
            ))
        }
    }

    fn finite(path: &str, v: f64) -> Result<(), ScenarioError> {
        Self::rule(path, v, v.is_finite(), "be a finite number")
    }

    fn positive(path: &str, v: f64) -> Result<(), ScenarioError> {
        Self::finite(path, v)?;
        Self::rule(path, v, v > 0.0, "be positive")
    }

    fn non_negative(path: &str, v: f64) -> Result<(), ScenarioError> {
        Self::finite(path, v)?;
        Self::rule(path, v, v >= 0.0, "not be negative")
    }

    fn at_least(path: &str, v: f64, min: f64) -> Result<(), ScenarioError> {
        Self::finite(path, v)?;
        Self::rule(path, v, v >= min, format_args!("be at least {}", Num(min)))
    }

    fn at_most(path: &str, v: f64, max: f64) -> Result<(), ScenarioError> {
        Self::finite(path, v)?;
        Self::rule(path, v, v <= max, format_args!("be at most {}", Num(max)))
    }

    /// Positive and at most `max`.
    fn positive_up_to(path: &str, v: f64, max: f64) -> Result<(), ScenarioError> {
        Self::positive(path, v)?;
        Self::at_most(path, v, max)
    }

    /// Not negative and at most `max`.
    fn non_negative_up_to(path: &str, v: f64, max: f64) -> Result<(), ScenarioError> {
        Self::non_negative(path, v)?;
        Self::at_most(path, v, max)
    }

    /// A positive length within [`limits::MAX_COORDINATE_M`].
    fn length(path: &str, v: f64) -> Result<(), ScenarioError> {
        Self::positive_up_to(path, v, limits::MAX_COORDINATE_M)
    }

    /// A coordinate within ±[`limits::MAX_COORDINATE_M`].
    fn coordinate(path: &str, v: f64) -> Result<(), ScenarioError> {
        let max = limits::MAX_COORDINATE_M;
        Self::within(path, v, &(-max..=max))
    }

    fn within(path: &str, v: f64, range: &RangeInclusive<f64>) -> Result<(), ScenarioError> {
        let (lo, hi) = (Num(*range.start()), Num(*range.end()));
        Self::finite(path, v)?;
        Self::rule(
            path,
            v,
            range.contains(&v),
            format_args!("be between {lo} and {hi}"),
        )
    }

    /// A count within `min..=max`.
    fn count(path: &str, v: u64, min: u64, max: u64) -> Result<(), ScenarioError> {
        limits::at_least(v, min)
            .and_then(|()| limits::at_most(v, max))
            .map_err(|e| limit(path, &e))
    }
}

fn limit(path: &str, e: &LimitError) -> ScenarioError {
    ScenarioError::invalid(path, e.to_string())
}

/// "(x, y) m", compactly.
fn point(x: f64, y: f64) -> String {
    format!("({}, {}) m", Num(x), Num(y))
}

impl Scenario {
    /// The checks that need nothing but the file: every value within its
    /// range and every size within its limit ([`limits`]), so that a file
    /// that passes never fails in an engine for a reason the file could
    /// show. The first failure is returned.
    ///
    /// A scenario whose layout is a Nav2 map that has not been read yet
    /// (`area.origin_m` is `None`) has no area: what needs one (points
    /// inside it, the decorrelation distance against its size) is checked
    /// once the façade has read the map and set the area to its extent.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let geometry = if self.awaits_map() {
            self.validate_grid_step()?;
            None
        } else {
            Some(self.validate_area()?)
        };
        self.validate_layout()?;
        self.validate_base_stations(geometry.as_ref())?;
        self.validate_agvs()?;
        self.validate_radio(geometry.is_some())?;
        self.validate_planning()?;
        self.validate_dwa()?;
        self.validate_simulation()?;
        self.validate_fleet()?;
        self.validate_qos()?;
        Check::count(
            "obstacles",
            self.obstacles.len() as u64,
            0,
            limits::MAX_OBSTACLES,
        )?;
        for (k, o) in self.obstacles.iter().enumerate() {
            validate_obstacle(&format!("obstacles[{k}]"), o)?;
        }
        self.validate_transport_points(geometry.as_ref())
    }

    /// `qos` (docs/model.md §5, "QoS"): rates and survival times finite and
    /// not negative within their limits; classes named, distinct, not
    /// `default`, of at least one AGV, no more AGVs between them than the
    /// fleet has.
    fn validate_qos(&self) -> Result<(), ScenarioError> {
        let Some(q) = &self.qos else {
            return Ok(());
        };
        Check::non_negative_up_to(
            "qos.required_rate_mbps",
            q.required_rate_mbps,
            limits::MAX_RATE_MBPS,
        )?;
        Check::non_negative_up_to(
            "qos.survival_time_s",
            q.survival_time_s,
            limits::MAX_SURVIVAL_S,
        )?;
        Check::count(
            "qos.classes",
            q.classes.len() as u64,
            0,
            limits::MAX_QOS_CLASSES,
        )?;
        let mut total = 0u64;
        for (k, c) in q.classes.iter().enumerate() {
            let at = |field: &str| format!("qos.classes[{k}].{field}");
            if c.name.is_empty() || c.name == "default" {
                return Err(ScenarioError::invalid(
                    at("name"),
                    "must be a name other than \"default\" (the AGVs after the classes)",
                ));
            }
            if q.classes[..k].iter().any(|o| o.name == c.name) {
                return Err(ScenarioError::invalid(
                    at("name"),
                    format!("{:?} names an earlier class too", c.name),
                ));
            }
            Check::count(&at("agvs"), c.agvs, 1, limits::MAX_AGVS)?;
            if let Some(r) = c.required_rate_mbps {
                Check::non_negative_up_to(&at("required_rate_mbps"), r, limits::MAX_RATE_MBPS)?;
            }
            if let Some(s) = c.survival_time_s {
                Check::non_negative_up_to(&at("survival_time_s"), s, limits::MAX_SURVIVAL_S)?;
            }
            total += c.agvs;
        }
        if total > self.agvs.count as u64 {
            return Err(ScenarioError::invalid(
                "qos.classes",
                format!(
                    "hold {total} AGVs between them, more than agvs.count {}",
                    self.agvs.count
                ),
            ));
        }
        Ok(())
    }

    fn validate_layout(&self) -> Result<(), ScenarioError> {
        let Some(layout) = &self.layout else {
            return Ok(());
        };
        let files = [
            ("layout.ros_map", Some(&layout.ros_map)),
            ("layout.keepout", layout.keepout.as_ref()),
            ("layout.speed", layout.speed.as_ref()),
        ];
        for (field, file) in files {
            if file.is_some_and(|f| f.is_empty()) {
                return Err(ScenarioError::invalid(field, "must name a map's YAML file"));
            }
        }
        let f = &layout.speed_filter;
        Check::finite("layout.speed_filter.base", f.base)?;
        Check::finite("layout.speed_filter.multiplier", f.multiplier)?;
        if layout.speed.is_some() && self.fleet.coordination == Coordination::Reservations {
            // Speed zones retime a plan once it is found; holds are met at
            // full speed (docs/model.md §3, "Speed zones").
            return Err(ScenarioError::invalid(
                "layout.speed",
                "speed zones cannot be planned against reservations: use fleet.coordination \"none\" or \"priority\"",
            ));
        }
        Ok(())
    }

    /// Whether the layout is a Nav2 map not read yet, so that the area is
    /// not known.
    pub fn awaits_map(&self) -> bool {
        self.layout.is_some() && self.area.origin_m.is_none()
    }

    /// The map frame position of the area's corner (docs/model.md §2).
    pub fn origin(&self) -> DVec2 {
        let [x, y] = self.area.origin_m.unwrap_or([0.0, 0.0]);
        DVec2::new(x, y)
    }

    /// `p` of the map frame in the area's own frame, whose corner is (0, 0).
    fn local(&self, p: DVec2) -> DVec2 {
        p - self.origin()
    }

    /// The size of the run the scenario describes, for `methods` methods per
    /// trial; a front end that overrides trials or duration changes those
    /// fields and checks the result with [`limits::check_run`].
    pub fn run_size(&self, methods: u64) -> RunSize {
        RunSize {
            agvs: self.agvs.count as u64,
            duration_s: self.simulation.duration_s,
            sampling_time_s: self.dwa.sampling_time_s,
            trials: self.simulation.trials,
            methods,
        }
    }

    fn validate_fleet(&self) -> Result<(), ScenarioError> {
        let f = &self.fleet;
        Check::non_negative_up_to("fleet.tracking_margin_m", f.tracking_margin_m, 100.0)?;
        Check::non_negative_up_to("fleet.hold_before_s", f.hold_before_s, 3600.0)?;
        Check::non_negative_up_to("fleet.hold_after_s", f.hold_after_s, 3600.0)?;
        Check::non_negative_up_to("fleet.plan_wait_limit_s", f.plan_wait_limit_s, 1e9)?;
        Check::positive_up_to("fleet.replan_deviation_m", f.replan_deviation_m, 1e6)?;
        Check::non_negative_up_to("fleet.lookahead_m", f.lookahead_m, 1000.0)?;
        Check::at_least("fleet.against_lane_factor", f.against_lane_factor, 1.0)?;
        Check::at_most("fleet.against_lane_factor", f.against_lane_factor, 1000.0)?;
        Check::at_least("fleet.off_route_factor", f.off_route_factor, 1.0)?;
        Check::at_most("fleet.off_route_factor", f.off_route_factor, 1000.0)?;
        Check::non_negative_up_to("fleet.contraflow_factor", f.contraflow_factor, 1000.0)?;
        Check::positive_up_to("fleet.admission_stuck_share", f.admission_stuck_share, 1.0)?;
        if let Some(limit) = f.max_active_agvs {
            Check::at_least("fleet.max_active_agvs", limit as f64, 1.0)?;
        }
        match f.roadmap_pitch_m {
            Some(pitch) => {
                Check::positive_up_to("fleet.roadmap_pitch_m", pitch, 100.0)?;
                Check::at_least("fleet.roadmap_pitch_m", pitch, self.area.grid_step_m)
            }
            None => Ok(()),
        }
    }

    fn validate_grid_step(&self) -> Result<(), ScenarioError> {
        let step = self.area.grid_step_m;
        Check::positive("area.grid_step_m", step)?;
        Check::at_least("area.grid_step_m", step, limits::MIN_GRID_STEP_M)?;
        Check::at_most("area.grid_step_m", step, limits::MAX_COORDINATE_M)
    }

    fn validate_area(&self) -> Result<GridGeometry, ScenarioError> {
        let a = &self.area;
        Check::length("area.width_m", a.width_m)?;
        Check::length("area.height_m", a.height_m)?;
        self.validate_grid_step()?;
        let (w, h, step) = (a.width_m, a.height_m, a.grid_step_m);
        // The cell count first, in f64: nav-core refuses a lattice beyond
        // its own size limit as "not a whole number of cells", which would
        // name the wrong cause.
        let cells = (w / step).round() * (h / step).round();
        if cells > limits::MAX_GRID_CELLS as f64 {
            return Err(ScenarioError::invalid(
                "area",
                format!(
                    "{} m x {} m in {} m cells is {} cells, more than the limit of {}",
                    Num(w),
                    Num(h),
                    Num(step),
                    Num(cells),
                    limits::MAX_GRID_CELLS
                ),
            ));
        }
        let geometry = GridGeometry::new(w, h, step).map_err(|e| match e {
            GeometryError::NotWhole { .. } => ScenarioError::invalid(
                "area.grid_step_m",
                format!(
                    "area {} m x {} m is not a whole number of {} m cells",
                    Num(w),
                    Num(h),
                    Num(step)
                ),
            ),
            other => ScenarioError::invalid("area", other.to_string()),
        })?;
        let nodes = limits::field_nodes(&geometry);
        if nodes > limits::MAX_FIELD_NODES {
            return Err(ScenarioError::invalid(
                "area",
                format!(
                    "{} m x {} m needs an obstacle-distance raster of {nodes} nodes at {} m, more than the limit of {}",
                    Num(w),
                    Num(h),
                    Num(limits::field_step(&geometry)),
                    limits::MAX_FIELD_NODES
                ),
            ));
        }
        Ok(geometry)
    }

    fn validate_base_stations(&self, geometry: Option<&GridGeometry>) -> Result<(), ScenarioError> {
        if self.base_station.is_some() && self.base_stations.is_some() {
            return Err(ScenarioError::invalid(
                "base_stations",
                "give either base_station (one) or base_stations (a list), not both",
            ));
        }
        if let Some(list) = &self.base_stations {
            Check::count(
                "base_stations",
                list.len() as u64,
                1,
                limits::MAX_BASE_STATIONS,
            )?;
        }
        for (k, bs) in self.stations().iter().enumerate() {
            let path = self.station_path(k);
            Check::finite(&format!("{path}.x_m"), bs.x_m)?;
            Check::finite(&format!("{path}.y_m"), bs.y_m)?;
            Check::length(&format!("{path}.height_m"), bs.height_m)?;
            if geometry.is_some_and(|g| !g.contains(self.local(DVec2::new(bs.x_m, bs.y_m)))) {
                return Err(ScenarioError::invalid(
                    path,
                    format!("{} is outside the area", point(bs.x_m, bs.y_m)),
                ));
            }
            if let Some(mw) = bs.tx_power_mw {
                check_tx_power(&format!("{path}.tx_power_mw"), mw)?;
            }
        }
        Ok(())
    }

    fn validate_agvs(&self) -> Result<(), ScenarioError> {
        let g = &self.agvs;
        Check::count("agvs.count", g.count as u64, 1, limits::MAX_AGVS)?;
        Check::length("agvs.antenna_height_m", g.antenna_height_m)?;
        let motion = [
            ("agvs.max_speed_mps", g.max_speed_mps, limits::MAX_SPEED_MPS),
            (
                "agvs.max_yaw_rate_degps",
                g.max_yaw_rate_degps,
                limits::MAX_YAW_RATE_DEGPS,
            ),
            (
                "agvs.max_accel_mps2",
                g.max_accel_mps2,
                limits::MAX_ACCEL_MPS2,
            ),
            (
                "agvs.max_yaw_accel_degps2",
                g.max_yaw_accel_degps2,
                limits::MAX_YAW_ACCEL_DEGPS2,
            ),
        ];
        for (path, v, max) in motion {
            Check::positive_up_to(path, v, max)?;
        }
        Check::length("agvs.arrival_radius_m", g.arrival_radius_m)
    }

    fn validate_radio(&self, has_area: bool) -> Result<(), ScenarioError> {
        let r = &self.radio;
        check_tx_power("radio.tx_power_mw", r.tx_power_mw)?;
        Check::within("radio.carrier_ghz", r.carrier_ghz, &limits::CARRIER_GHZ)?;
        Check::positive("radio.bandwidth_mhz", r.bandwidth_mhz)?;
        Check::within("radio.noise_dbm", r.noise_dbm, &limits::NOISE_DBM)?;
        if let crate::PathLoss::Custom { a, b_db, c } = r.path_loss {
            Check::positive_up_to("radio.path_loss.a", a, limits::MAX_PATH_LOSS_EXPONENT)?;
            Check::within("radio.path_loss.b_db", b_db, &limits::PATH_LOSS_OFFSET_DB)?;
            Check::within("radio.path_loss.c", c, &limits::CARRIER_FACTOR)?;
        }
        match (r.shadowing.std_db, &r.path_loss) {
            (Some(std), _) => Check::non_negative_up_to(
                "radio.shadowing.std_db",
                std,
                limits::MAX_SHADOWING_STD_DB,
            )?,
            (None, crate::PathLoss::Custom { .. }) => {
                return Err(ScenarioError::invalid(
                    "radio.shadowing.std_db",
                    "a custom path-loss model has no standard shadowing std: give one",
                ));
            }
            (None, _) => {}
        }
        self.check_correlation_distance(
            "radio.shadowing.decorrelation_m",
            r.shadowing.decorrelation_m,
            has_area,
        )?;
        self.validate_clutter(has_area)?;
        self.validate_import()?;
        self.validate_estimate()
    }

    /// `radio.estimate` (docs/model.md §1, "Maps learned from
    /// measurements"): one source of measurements, in range, of a field that
    /// is there to learn.
    fn validate_estimate(&self) -> Result<(), ScenarioError> {
        let Some(e) = &self.radio.estimate else {
            return Ok(());
        };
        let refuse = |path: &str, why: String| Err(ScenarioError::invalid(path, why));
        let sources = [
            e.measurements.is_some(),
            e.samples.is_some(),
            e.online.is_some(),
        ];
        if sources.iter().filter(|&&given| given).count() != 1 {
            return refuse(
                "radio.estimate",
                "give one of measurements (a CSV file), samples (a count) and online (the fleet's own)"
                    .into(),
            );
        }
        if let Some(online) = &e.online {
            if !(online.every_s.is_finite() && online.every_s > 0.0) {
                return refuse(
                    "radio.estimate.online.every_s",
                    format!(
                        "must be a finite time above 0 s, got {}",
                        Num(online.every_s)
                    ),
                );
            }
            if e.noise_std_db <= 0.0 {
                return refuse(
                    "radio.estimate.noise_std_db",
                    "must be above 0 with online: reports from neighbouring places without noise make the estimate singular".into(),
                );
            }
        }
        match (&e.measurements, e.samples) {
            (None, Some(n)) if n > limits::MAX_MEASUREMENTS => {
                return refuse(
                    "radio.estimate.samples",
                    format!("must be at most {}, got {n}", limits::MAX_MEASUREMENTS),
                );
            }
            (Some(path), None) if path.is_empty() => {
                return refuse("radio.estimate.measurements", "an empty path".into());
            }
            _ => {}
        }
        if !(e.noise_std_db.is_finite()
            && (0.0..=limits::MAX_NOISE_STD_DB).contains(&e.noise_std_db))
        {
            return refuse(
                "radio.estimate.noise_std_db",
                format!(
                    "must be from 0 to {} dB, got {}",
                    limits::MAX_NOISE_STD_DB,
                    Num(e.noise_std_db)
                ),
            );
        }
        if !(e.confidence_k.is_finite()
            && (0.0..=limits::MAX_CONFIDENCE_K).contains(&e.confidence_k))
        {
            return refuse(
                "radio.estimate.confidence_k",
                format!(
                    "must be from 0 to {}, got {}",
                    limits::MAX_CONFIDENCE_K,
                    Num(e.confidence_k)
                ),
            );
        }
        if !self.radio.shadowing.enabled || self.radio.shadowing.std_db == Some(0.0) {
            return refuse(
                "radio.estimate",
                "needs radio.shadowing enabled with a std_db above 0: without shadowing there is nothing to learn".into(),
            );
        }
        if self.radio.import.as_ref().is_some_and(|im| !im.shadowing) {
            return refuse(
                "radio.estimate",
                "an imported map without radio.import.shadowing has no field to learn: set it true"
                    .into(),
            );
        }
        Ok(())
    }

    /// A correlation distance of a field drawn by circulant embedding: a
    /// length, and short enough for the torus search (docs/model.md §8),
    /// which needs the area (a Nav2 layout has none until its map is read).
    fn check_correlation_distance(
        &self,
        path: &str,
        d: f64,
        has_area: bool,
    ) -> Result<(), ScenarioError> {
        Check::length(path, d)?;
        if !has_area {
            return Ok(());
        }
        let longest = self.area.width_m.max(self.area.height_m);
        let (by_side, by_cells) = (
            limits::MAX_DECORRELATION_PER_SIDE * longest,
            limits::MAX_DECORRELATION_CELLS * self.area.grid_step_m,
        );
        // The message says which bound binds and why (docs/model.md §8).
        let why = if by_cells < by_side {
            format!(
                "be at most {} m, {} cells of {} m (the exact shadowing embedding's torus grows with the distance in cells; a coarser area.grid_step_m allows more)",
                Num(by_cells),
                Num(limits::MAX_DECORRELATION_CELLS),
                Num(self.area.grid_step_m)
            )
        } else {
            format!(
                "be at most {} m, half the area's longer side (beyond it the field is nearly constant over the hall)",
                Num(by_side)
            )
        };
        Check::rule(path, d, d <= by_side.min(by_cells), why)
    }

    fn validate_clutter(&self, has_area: bool) -> Result<(), ScenarioError> {
        let c = &self.radio.clutter;
        if self.radio.path_loss.los() != crate::Los::Probabilistic {
            if c.is_unset() {
                return Ok(());
            }
            return Err(ScenarioError::invalid(
                "radio.clutter",
                "only a probabilistic LOS state (radio.path_loss.los) uses the clutter",
            ));
        }
        if let Some(r) = c.density {
            Check::within("radio.clutter.density", r, &limits::CLUTTER_DENSITY)?;
        }
        if let Some(h) = c.height_m {
            Check::non_negative_up_to("radio.clutter.height_m", h, limits::MAX_COORDINATE_M)?;
        }
        if let Some(d) = c.size_m {
            Check::length("radio.clutter.size_m", d)?;
        }
        // Checked with its default too (half the clutter size): the torus
        // search needs it short against the lattice.
        let resolved = self.radio.resolved_clutter();
        self.check_correlation_distance(
            "radio.clutter.los_correlation_m",
            resolved.correlation_m,
            has_area,
        )
    }

    fn validate_import(&self) -> Result<(), ScenarioError> {
        let Some(im) = &self.radio.import else {
            return Ok(());
        };
        let refuse = |path: &str, why: String| Err(ScenarioError::invalid(path, why));
        let stations = self.stations().len();
        let paths = im.path.as_slice();
        if let crate::OneOrEach::Each(list) = &im.path
            && list.len() != stations
        {
            return refuse(
                "radio.import.path",
                format!(
                    "lists {} files for {stations} base stations: give one file, or one per station",
                    list.len()
                ),
            );
        }
        if let Some(k) = paths.iter().position(String::is_empty) {
            let at = match im.path {
                crate::OneOrEach::One(_) => "radio.import.path".to_string(),
                crate::OneOrEach::Each(_) => format!("radio.import.path[{k}]"),
            };
            return refuse(&at, "must name a file".into());
        }
        match &im.tx {
            Some(crate::OneOrEach::Each(list)) if list.len() != stations => {
                return refuse(
                    "radio.import.tx",
                    format!(
                        "lists {} transmitters for {stations} base stations: one per station",
                        list.len()
                    ),
                );
            }
            Some(crate::OneOrEach::One(_)) if stations > 1 => {
                return refuse(
                    "radio.import.tx",
                    format!(
                        "names one transmitter for {stations} base stations: list one per station, \
                         or leave it out for transmitter k at station k"
                    ),
                );
            }
            _ => {}
        }
        if self.radio.path_loss.los() != crate::Los::Never {
            return refuse(
                "radio.path_loss.los",
                "an imported map is the whole link: it takes no LOS state".into(),
            );
        }
        if im.orientation_deg != [0.0; 3] {
            return refuse(
                "radio.import.orientation_deg",
                format!(
                    "only the horizontal plane [0, 0, 0] is a floor map, got [{}, {}, {}]",
                    Num(im.orientation_deg[0]),
                    Num(im.orientation_deg[1]),
                    Num(im.orientation_deg[2])
                ),
            );
        }
        if !(-400.0..=0.0).contains(&im.floor_db) {
            return refuse(
                "radio.import.floor_db",
                format!(
                    "must be a path gain between -400 and 0 dB, got {}",
                    Num(im.floor_db)
                ),
            );
        }
        let lattice = [
            ("center_m", im.center_m),
            ("size_m", im.size_m),
            ("cell_size_m", im.cell_size_m),
        ];
        match im.format {
            crate::ImportFormat::Csv => {
                if let Some((name, _)) = lattice.iter().find(|(_, v)| v.is_some()) {
                    return refuse(
                        &format!("radio.import.{name}"),
                        "a CSV map carries its own lattice: leave it out".into(),
                    );
                }
                if im.quantity() != crate::ImportQuantity::SnrDb || im.tx.is_some() {
                    return refuse(
                        "radio.import",
                        "a CSV map is read from its snr_db column, with no quantity but snr_db and no tx"
                            .into(),
                    );
                }
            }
            crate::ImportFormat::Npy => {
                for (name, v) in lattice {
                    let path = format!("radio.import.{name}");
                    let Some(v) = v else {
                        return refuse(&path, "a .npy map needs it (Sionna's lattice)".into());
                    };
                    for x in v {
                        if name == "center_m" {
                            Check::coordinate(&path, x)?;
                        } else {
                            Check::length(&path, x)?;
                        }
                    }
                }
                if let (Some(size), Some(cell)) = (im.size_m, im.cell_size_m) {
                    let cells = (size[0] / cell[0]).round() * (size[1] / cell[1]).round();
                    if cells > limits::MAX_GRID_CELLS as f64 {
                        return refuse(
                            "radio.import.cell_size_m",
                            format!(
                                "{} cells, more than the limit of {}",
                                Num(cells),
                                limits::MAX_GRID_CELLS
                            ),
                        );
                    }
                }
            }
        }
        Ok(())
    }

    fn validate_planning(&self) -> Result<(), ScenarioError> {
        let p = &self.planning;
        Check::non_negative_up_to(
            "planning.hit_distance_m",
            p.hit_distance_m,
            limits::MAX_COORDINATE_M,
        )?;
        // D_safe scales the DWA's stob and dyob (docs/model.md §4): it must
        // be positive, not merely non-negative.
        Check::length("planning.safety_margin_m", p.safety_margin_m)?;
        Check::positive_up_to("planning.dp_slot_s", p.dp_slot_s, limits::MAX_TIME_STEP_S)?;
        Check::at_least("planning.slot_slack", p.slot_slack, 1.0)?;
        Check::at_most("planning.slot_slack", p.slot_slack, limits::MAX_SLOT_SLACK)
    }

    fn validate_dwa(&self) -> Result<(), ScenarioError> {
        let d = &self.dwa;
        Check::positive_up_to(
            "dwa.sampling_time_s",
            d.sampling_time_s,
            limits::MAX_TIME_STEP_S,
        )?;
        for (path, v) in [
            ("dwa.alpha", d.alpha),
            ("dwa.beta", d.beta),
            ("dwa.epsilon", d.epsilon),
        ] {
            Check::non_negative_up_to(path, v, limits::MAX_WEIGHT)?;
        }
        let counts = [
            (
                "dwa.horizon_steps",
                d.horizon_steps,
                1u32,
                limits::MAX_DWA_HORIZON_STEPS,
            ),
            ("dwa.v_samples", d.v_samples, 2, limits::MAX_DWA_SAMPLES),
            (
                "dwa.omega_samples",
                d.omega_samples,
                2,
                limits::MAX_DWA_SAMPLES,
            ),
        ];
        for (path, v, min, max) in counts {
            Check::count(path, v.into(), min.into(), max.into())?;
        }
        Ok(())
    }

    fn validate_simulation(&self) -> Result<(), ScenarioError> {
        let s = &self.simulation;
        limits::check_run(&self.run_size(limits::EXPERIMENT_METHODS)).map_err(|e| {
            let path = match e.parameter {
                RunParameter::Duration => "simulation.duration_s",
                RunParameter::Trials => "simulation.trials",
            };
            limit(path, &e.error)
        })?;
        Check::at_least(
            "simulation.abandon_after_planned_times",
            s.abandon_after_planned_times,
            1.0,
        )
    }

    fn validate_transport_points(
        &self,
        geometry: Option<&GridGeometry>,
    ) -> Result<(), ScenarioError> {
        let points = &self.transport_points;
        // Before the pairwise check below, whose cost grows with the square.
        Check::count(
            "transport_points",
            points.len() as u64,
            0,
            limits::MAX_TRANSPORT_POINTS,
        )?;
        let radius = self.agvs.arrival_radius_m;
        for (k, t) in points.iter().enumerate() {
            let path = format!("transport_points[{k}]");
            Check::finite(&format!("{path}.x_m"), t.x_m)?;
            Check::finite(&format!("{path}.y_m"), t.y_m)?;
            let p = DVec2::new(t.x_m, t.y_m);
            if geometry.is_some_and(|g| !g.contains(self.local(p))) {
                return Err(ScenarioError::invalid(
                    path,
                    format!("{} is outside the area", point(t.x_m, t.y_m)),
                ));
            }
            // The fleet refuses points this close (a task there would be
            // finished as it starts); the same distance, computed the same way.
            let near = points[..k].iter().enumerate().find_map(|(j, u)| {
                let d = DVec2::new(u.x_m, u.y_m).distance(p);
                (d <= radius).then_some((j, d, u.x_m == t.x_m && u.y_m == t.y_m))
            });
            if let Some((j, d, same)) = near {
                let reason = if same {
                    format!("{} duplicates transport_points[{j}]", point(t.x_m, t.y_m))
                } else {
                    format!(
                        "{} is {} m from transport_points[{j}], not farther than agvs.arrival_radius_m ({} m)",
                        point(t.x_m, t.y_m),
                        Num(d),
                        Num(radius)
                    )
                };
                return Err(ScenarioError::invalid(path, reason));
            }
        }
        if points.len() < self.agvs.count.max(2) {
            return Err(ScenarioError::invalid(
                "transport_points",
                format!(
                    "{} transport points are too few for {} AGVs (each AGV starts at its own point, and a task needs another)",
                    points.len(),
                    self.agvs.count
                ),
            ));
        }
        Ok(())
    }
}

/// A transmit power in mW, positive and within [`limits::TX_POWER_DBM`].
fn check_tx_power(path: &str, mw: f64) -> Result<(), ScenarioError> {
    Check::positive(path, mw)?;
    let dbm = 10.0 * mw.log10();
    let range = limits::TX_POWER_DBM;
    if !range.contains(&dbm) {
        return Err(ScenarioError::invalid(
            path,
            format!(
                "{} mW is {dbm:.1} dBm, outside {} to {} dBm",
                Num(mw),
                Num(*range.start()),
                Num(*range.end())
            ),
        ));
    }
    Ok(())
}

/// An obstacle's checks, made on its geometry ([`Obstacle::shape`]) and
/// reported under the file's field names.
fn validate_obstacle(path: &str, o: &Obstacle) -> Result<(), ScenarioError> {
    match o.shape() {
        Shape::Rectangle { min, max } => {
            for (f, v) in [
                ("min_x_m", min.x),
                ("min_y_m", min.y),
                ("max_x_m", max.x),
                ("max_y_m", max.y),
            ] {
                Check::coordinate(&format!("{path}.{f}"), v)?;
            }
            if !(max.x > min.x && max.y > min.y) {
                return Err(ScenarioError::invalid(
                    path,
                    "rectangle must have max_x_m > min_x_m and max_y_m > min_y_m",
                ));
            }
        }
        Shape::Circle { centre, radius_m } => {
            Check::coordinate(&format!("{path}.centre_x_m"), centre.x)?;
            Check::coordinate(&format!("{path}.centre_y_m"), centre.y)?;
            Check::length(&format!("{path}.radius_m"), radius_m)?;
        }
        Shape::ConvexPolygon { vertices } => {
            if vertices.len() < 3 {
                return Err(ScenarioError::invalid(
                    format!("{path}.vertices_m"),
                    format!(
                        "a polygon needs at least 3 vertices, got {}",
                        vertices.len()
                    ),
                ));
            }
            for (k, v) in vertices.iter().enumerate() {
                Check::coordinate(&format!("{path}.vertices_m[{k}]"), v.x)?;
                Check::coordinate(&format!("{path}.vertices_m[{k}]"), v.y)?;
            }
            if !is_strictly_convex(&vertices) {
                return Err(ScenarioError::invalid(
                    format!("{path}.vertices_m"),
                    "polygon must be convex with vertices in order and no three collinear",
                ));
            }
            if !is_strictly_convex(&rounded_as_the_grid_queries(&vertices)) {
                return Err(ScenarioError::invalid(
                    format!("{path}.vertices_m"),
                    "polygon is too thin to stay convex in single precision",
                ));
            }
        }
    }
    Ok(())
}

/// The vertices as the grid queries them: parry2d works in f32, in a frame
/// centred on the vertices' mean (docs/model.md §2). A polygon convex in f64
/// may not be after that rounding, and the grid refuses it.
fn rounded_as_the_grid_queries(v: &[DVec2]) -> Vec<DVec2> {
    let centre = v.iter().copied().sum::<DVec2>() / v.len() as f64;
    v.iter()
        .map(|&p| {
            let local = p - centre;
            DVec2::new(f64::from(local.x as f32), f64::from(local.y as f32))
        })
        .collect()
}

/// Every turn has the same sign and the turns add up to one full turn, so the
/// boundary is simple (a star polygon turns the same way but winds twice).
fn is_strictly_convex(v: &[DVec2]) -> bool {
    let n = v.len();
    let mut sign = 0.0f64;
    let mut total = 0.0;
    for k in 0..n {
        let (a, b, c) = (v[k], v[(k + 1) % n], v[(k + 2) % n]);
        let (e1, e2) = (b - a, c - b);
        let cross = e1.perp_dot(e2);
        if cross == 0.0 || (sign != 0.0 && cross.signum() != sign) {
            return false;
        }
        sign = cross.signum();
        total += cross.atan2(e1.dot(e2)).abs();
    }
    (total - std::f64::consts::TAU).abs() < 1e-6
}
