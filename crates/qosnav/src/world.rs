use astar_planner::{AStar, AStarConfig};
use dp_planner::{DpConfig, DpPlanner};
use dwa_planner::{Dwa, DwaConfig};
use fleet_sim::FleetConfig;
use grid::{OccupancyGrid, Shape};
use nav_core::{DVec2, GlobalPlanner, GridGeometry, MotionLimits, PlanningMap};
use radio::{PathLossModel, RadioConfig, RadioGrid, ShadowingField, ShadowingGenerator};
use scenario::{Obstacle, PathLoss, Scenario};
use std::sync::OnceLock;

/// A scenario made concrete: the occupancy grid and everything derived from
/// the file that does not change between trials.
#[derive(Debug)]
pub struct World {
    pub scenario: Scenario,
    pub geometry: GridGeometry,
    pub grid: OccupancyGrid,
    radio: RadioConfig,
    /// The circulant embedding costs a few FFTs; it is built on first use and
    /// then serves every trial.
    shadowing: OnceLock<Result<ShadowingGenerator, radio::RadioError>>,
    astar: AStar,
    dp: DpPlanner,
    dwa: Dwa,
}

/// Which pair of planners drives the fleet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// DP global planner + DWA (the paper's proposal).
    Proposed,
    /// A* global planner + DWA (the paper's benchmark).
    Astar,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::Proposed, Method::Astar];

    pub fn name(self) -> &'static str {
        match self {
            Method::Proposed => "proposed",
            Method::Astar => "astar",
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("obstacles[{index}]: {reason}")]
    Obstacle { index: usize, reason: String },
    #[error("{0}")]
    Grid(String),
    #[error("radio: {0}")]
    Radio(String),
    #[error("{field}: {reason}")]
    Parameter { field: &'static str, reason: String },
    #[error(
        "transport_points[{index}]: ({x}, {y}) m is not free: the nearest obstacle is {distance:.3} m away, planning needs {clearance} m"
    )]
    TransportPointNotFree {
        index: usize,
        x: f64,
        y: f64,
        distance: f64,
        clearance: f64,
    },
}

/// Scenario obstacles as the grid crate's shapes.
fn shape_of(o: &Obstacle) -> Shape {
    match o {
        Obstacle::Rectangle {
            min_x_m,
            min_y_m,
            max_x_m,
            max_y_m,
            ..
        } => Shape::Rectangle {
            min: DVec2::new(*min_x_m, *min_y_m),
            max: DVec2::new(*max_x_m, *max_y_m),
        },
        Obstacle::Circle {
            centre_x_m,
            centre_y_m,
            radius_m,
            ..
        } => Shape::Circle {
            centre: DVec2::new(*centre_x_m, *centre_y_m),
            radius_m: *radius_m,
        },
        Obstacle::Polygon { vertices_m, .. } => Shape::ConvexPolygon {
            vertices: vertices_m.iter().map(|v| DVec2::new(v[0], v[1])).collect(),
        },
    }
}

impl World {
    /// Builds the occupancy grid and checks what needs it: every transport
    /// point must be free for global planning (eq. 5f), or no task could end
    /// there.
    pub fn new(scenario: Scenario) -> Result<World, WorldError> {
        let a = &scenario.area;
        let geometry = GridGeometry::new(a.width_m, a.height_m, a.grid_step_m)
            .map_err(|e| WorldError::Grid(format!("area: {e}")))?;
        let shapes: Vec<Shape> = scenario.obstacles.iter().map(shape_of).collect();
        let clearance = scenario.planning.hit_distance_m + scenario.planning.safety_margin_m;
        let grid = OccupancyGrid::new(geometry, &shapes, clearance).map_err(grid_error)?;
        for (index, t) in scenario.transport_points.iter().enumerate() {
            let p = DVec2::new(t.x_m, t.y_m);
            let distance = grid.exact_obstacle_distance(p);
            let free = grid
                .geometry()
                .cell_containing(p)
                .is_some_and(|c| grid.is_free(c));
            if distance < clearance || !free {
                return Err(WorldError::TransportPointNotFree {
                    index,
                    x: t.x_m,
                    y: t.y_m,
                    distance,
                    clearance,
                });
            }
        }
        let radio = radio_config(&scenario);
        radio
            .validate()
            .map_err(|e| WorldError::Radio(e.to_string()))?;
        let p = &scenario.planning;
        let astar =
            AStar::new(
                AStarConfig::new(p.dp_slot_s).map_err(|e| WorldError::Parameter {
                    field: "planning.dp_slot_s",
                    reason: e.to_string(),
                })?,
            );
        let dp = DpPlanner::new(DpConfig::new(p.dp_slot_s, p.slot_slack).map_err(|e| {
            WorldError::Parameter {
                field: "planning.slot_slack",
                reason: e.to_string(),
            }
        })?);
        let dwa = Dwa::new(dwa_config(&scenario)).map_err(|e| WorldError::Parameter {
            field: "dwa",
            reason: e.to_string(),
        })?;
        Ok(World {
            scenario,
            geometry,
            grid,
            radio,
            shadowing: OnceLock::new(),
            astar,
            dp,
            dwa,
        })
    }

    /// The radio map of trial `trial` of a run seeded `run_seed`: the same
    /// field the simulation of that trial uses. Without shadowing (or with it
    /// disabled in the scenario) only path loss is left.
    pub fn radio_map(
        &self,
        run_seed: u64,
        trial: u64,
        shadowing: bool,
    ) -> Result<RadioGrid, WorldError> {
        let field = if shadowing
            && self.scenario.radio.shadowing.enabled
            && self.radio.shadowing_std_db > 0.0
        {
            self.shadowing_generator()?.field(run_seed, trial)
        } else {
            ShadowingField::zero(self.geometry)
        };
        RadioGrid::new(&self.radio, self.geometry, &field)
            .map_err(|e| WorldError::Radio(e.to_string()))
    }

    /// The shadowing fields of trials 2·pair and 2·pair + 1, from one complex
    /// FFT: what [`World::radio_map`] gives for each, at half the cost.
    pub fn radio_map_pair(&self, run_seed: u64, pair: u64) -> Result<[RadioGrid; 2], WorldError> {
        if !(self.scenario.radio.shadowing.enabled && self.radio.shadowing_std_db > 0.0) {
            let map = self.radio_map(run_seed, 0, false)?;
            return Ok([map.clone(), map]);
        }
        let [a, b] = self.shadowing_generator()?.field_pair(run_seed, pair);
        let build = |f: &ShadowingField| {
            RadioGrid::new(&self.radio, self.geometry, f)
                .map_err(|e| WorldError::Radio(e.to_string()))
        };
        Ok([build(&a)?, build(&b)?])
    }

    fn shadowing_generator(&self) -> Result<&ShadowingGenerator, WorldError> {
        self.shadowing
            .get_or_init(|| ShadowingGenerator::for_config(&self.radio, self.geometry))
            .as_ref()
            .map_err(|e| WorldError::Radio(e.to_string()))
    }

    pub fn radio_config(&self) -> &RadioConfig {
        &self.radio
    }

    /// The global planner of a method.
    pub fn global_planner(&self, method: Method) -> &dyn GlobalPlanner {
        match method {
            Method::Proposed => &self.dp,
            Method::Astar => &self.astar,
        }
    }

    /// A global planner by its `qosnav plan --planner` name, with `slack`
    /// overriding the scenario's for DP.
    pub fn planner_by_name(
        &self,
        name: &str,
        slack: Option<f64>,
    ) -> Result<Box<dyn GlobalPlanner>, WorldError> {
        let p = &self.scenario.planning;
        match name {
            "astar" => Ok(Box::new(self.astar)),
            "dp" => {
                let slack = slack.unwrap_or(p.slot_slack);
                let config =
                    DpConfig::new(p.dp_slot_s, slack).map_err(|e| WorldError::Parameter {
                        field: "--slack",
                        reason: e.to_string(),
                    })?;
                Ok(Box::new(DpPlanner::new(config)))
            }
            other => Err(WorldError::Parameter {
                field: "--planner",
                reason: format!("unknown planner `{other}`, expected dp or astar"),
            }),
        }
    }

    /// The local planner every method uses.
    pub fn local_planner(&self) -> &Dwa {
        &self.dwa
    }

    /// The fleet of the scenario.
    pub fn fleet_config(&self, record_trace: bool) -> FleetConfig {
        let s = &self.scenario;
        FleetConfig {
            agv_count: s.agvs.count,
            duration_s: s.simulation.duration_s,
            arrival_radius_m: s.agvs.arrival_radius_m,
            abandon_factor: s.simulation.abandon_after_planned_times,
            hit_distance_m: s.planning.hit_distance_m,
            transport_points: self.transport_points(),
            record_trace,
            // Both of our global planners are pure functions of (g(start),
            // g(goal), maps), the condition under which memoising is exact.
            memoize_plans: true,
        }
    }

    /// The transport points as positions.
    pub fn transport_points(&self) -> Vec<DVec2> {
        self.scenario
            .transport_points
            .iter()
            .map(|t| DVec2::new(t.x_m, t.y_m))
            .collect()
    }
}

fn radio_config(s: &Scenario) -> RadioConfig {
    let r = &s.radio;
    let path_loss = match r.path_loss {
        PathLoss::InfShNlos => PathLossModel::InfShNlos,
        PathLoss::InfSlNlos => PathLossModel::InfSlNlos,
        PathLoss::InfDlNlos => PathLossModel::InfDlNlos,
        PathLoss::InfDhNlos => PathLossModel::InfDhNlos,
        PathLoss::InfLos => PathLossModel::InfLos,
        PathLoss::Custom { a, b_db, c } => PathLossModel::Custom { a, b_db, c },
    };
    RadioConfig {
        bs_position: DVec2::new(s.base_station.x_m, s.base_station.y_m),
        bs_height_m: s.base_station.height_m,
        agv_height_m: s.agvs.antenna_height_m,
        tx_power_dbm: 10.0 * r.tx_power_mw.log10(),
        carrier_ghz: r.carrier_ghz,
        noise_dbm: r.noise_dbm,
        path_loss,
        // The scenario's validation insists on an explicit std for a custom model.
        shadowing_std_db: r
            .shadowing
            .std_db
            .or(path_loss.shadowing_std_db())
            .unwrap_or(0.0),
        decorrelation_m: r.shadowing.decorrelation_m,
    }
}

fn dwa_config(s: &Scenario) -> DwaConfig {
    let (a, d) = (&s.agvs, &s.dwa);
    DwaConfig {
        limits: MotionLimits {
            max_speed_mps: a.max_speed_mps,
            max_yaw_rate_radps: a.max_yaw_rate_degps.to_radians(),
            max_accel_mps2: a.max_accel_mps2,
            max_yaw_accel_radps2: a.max_yaw_accel_degps2.to_radians(),
        },
        sampling_time_s: d.sampling_time_s,
        alpha: d.alpha,
        beta: d.beta,
        epsilon: d.epsilon,
        safe_distance_m: s.planning.safety_margin_m,
        horizon_steps: d.horizon_steps as usize,
        v_samples: d.v_samples as usize,
        omega_samples: d.omega_samples as usize,
        ..DwaConfig::default()
    }
}

fn grid_error(e: grid::GridError) -> WorldError {
    match e {
        grid::GridError::Obstacle { index, reason } => WorldError::Obstacle {
            index,
            reason: reason.to_string(),
        },
        other => WorldError::Grid(other.to_string()),
    }
}
