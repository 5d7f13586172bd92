use crate::method::{Coordination, GlobalKind, LocalKind, Method};
use astar_planner::{AStar, AStarConfig};
use dp_planner::{DpConfig, DpPlanner};
use dwa_planner::{Dwa, DwaConfig, DwaError};
use fleet_sim::FleetConfig;
use grid::{OccupancyGrid, PixelObstacles, Shape};
use nav_core::{
    Cell, DVec2, GlobalPlanner, GridGeometry, HoldRule, LocalPlanner, MotionLimits, Num,
    PlanningMap,
};
use radio::{
    Clutter, ImportError, ImportedGrid, Interference, Link, LosModel, Network, PathLossModel,
    Quantity, RadioConfig, RadioError, RadioGrid, ShadowingField, ShadowingGenerator,
};
use scenario::{Los, Obstacle, PathLoss, Scenario, UnknownPixels, limits};
use std::collections::VecDeque;
use std::sync::Arc;

/// A scenario made concrete: the occupancy grid, the radio model with its
/// shadowing generator, and every engine a method can name.
///
/// [`World::new`] is the one validation layer (docs/model.md §7): it builds
/// everything a run would build, so a scenario it accepts never fails later
/// for a reason the file could show. `qosnav validate` is exactly this call.
#[derive(Debug)]
pub struct World {
    scenario: Scenario,
    geometry: GridGeometry,
    /// Shared with the variants of [`World::with_slot_slack`].
    grid: Arc<OccupancyGrid>,
    radio: RadioModel,
    astar: AStar,
    dp: DpPlanner,
    dwa: Dwa,
    /// The DWA of coordinated methods: the safety filter on unless the
    /// scenario turns it off (docs/model.md §4, "Safety filter").
    dwa_coordinated: Dwa,
    hold_rule: HoldRule,
}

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
    fn parameter(field: impl Into<String>, reason: impl ToString) -> Self {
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

/// Scenario obstacles as the grid crate's shapes, in the area's own frame
/// (corner at (0, 0)): `origin` is the map frame position of that corner
/// (docs/model.md §2). Subtracting (0, 0) changes no bit.
fn shape_of(o: &Obstacle, origin: DVec2) -> Shape {
    let at = |x: f64, y: f64| DVec2::new(x, y) - origin;
    match o {
        Obstacle::Rectangle {
            min_x_m,
            min_y_m,
            max_x_m,
            max_y_m,
            ..
        } => Shape::Rectangle {
            min: at(*min_x_m, *min_y_m),
            max: at(*max_x_m, *max_y_m),
        },
        Obstacle::Circle {
            centre_x_m,
            centre_y_m,
            radius_m,
            ..
        } => Shape::Circle {
            centre: at(*centre_x_m, *centre_y_m),
            radius_m: *radius_m,
        },
        Obstacle::Polygon { vertices_m, .. } => Shape::ConvexPolygon {
            vertices: vertices_m.iter().map(|v| at(v[0], v[1])).collect(),
        },
    }
}

/// What every trial's radio map is made from.
#[derive(Debug)]
struct RadioModel {
    geometry: GridGeometry,
    /// The first base station's link (every station shares its shadowing
    /// parameters).
    config: RadioConfig,
    /// Every base station, in the scenario's order.
    network: Network,
    /// `None` when the scenario has no shadowing; built eagerly, since the
    /// torus search is where a lattice too fine for the decorrelation distance
    /// is found.
    shadowing: Option<Arc<ShadowingGenerator>>,
    /// The unit-variance fields behind a probabilistic LOS state
    /// (docs/model.md §1, "LOS probability"); `None` without one.
    los: Option<Arc<ShadowingGenerator>>,
    /// An imported map's SNR without shadowing per cell (docs/model.md §1,
    /// "Imported maps"); `None` when path loss makes the map.
    imported: Option<Arc<Vec<f64>>>,
}

impl RadioModel {
    /// The model of `scenario` on `geometry`, its generators taken from
    /// `base` where they would be the same, and the result of building trial
    /// 0's map (kept apart, so that the caller reports it after the
    /// planners' settings, as a run would meet them).
    fn build(
        scenario: &Scenario,
        geometry: GridGeometry,
        base: Option<&RadioModel>,
    ) -> Result<(RadioModel, Result<(), WorldError>), WorldError> {
        let network = network(scenario)?;
        let config = network.links()[0].config;
        let imported = match &scenario.radio.import {
            Some(im) => Some(Arc::new(import(scenario, im, &geometry, &config)?)),
            None => None,
        };
        // An imported map has its own shadowing: the scenario's goes on top
        // only when asked.
        let shadowing_asked = scenario.radio.import.as_ref().is_none_or(|im| im.shadowing);
        let shadowing =
            if shadowing_asked && scenario.radio.shadowing.enabled && config.shadowing_std_db > 0.0
            {
                // The torus search fails only for a decorrelation distance long
                // against the lattice, so that is the field to name.
                let reusable = base.and_then(|b| {
                    b.shadowing.as_ref().filter(|g| {
                        *g.geometry() == geometry
                            && g.std_db() == config.shadowing_std_db
                            && g.decorrelation_m() == config.decorrelation_m
                    })
                });
                Some(match reusable {
                    Some(g) => Arc::clone(g),
                    None => Arc::new(ShadowingGenerator::for_config(&config, geometry).map_err(
                        |e| WorldError::parameter("radio.shadowing.decorrelation_m", e),
                    )?),
                })
            } else {
                None
            };
        let los = match config.los {
            LosModel::Probabilistic(c) => {
                let reusable = base.and_then(|b| {
                    b.los.as_ref().filter(|g| {
                        *g.geometry() == geometry && g.decorrelation_m() == c.correlation_m
                    })
                });
                Some(match reusable {
                    Some(g) => Arc::clone(g),
                    None => Arc::new(
                        ShadowingGenerator::new(geometry, 1.0, c.correlation_m).map_err(|e| {
                            WorldError::parameter("radio.clutter.los_correlation_m", e)
                        })?,
                    ),
                })
            }
            LosModel::Never | LosModel::Always => None,
        };
        let model = RadioModel {
            geometry,
            config,
            network,
            shadowing,
            los,
            imported,
        };
        let trial_0 = model.radio_map(scenario, 0, 0, true).map(drop);
        Ok((model, trial_0))
    }

    /// See [`World::radio_map`].
    fn radio_map(
        &self,
        scenario: &Scenario,
        run_seed: u64,
        trial: u64,
        shadowing: bool,
    ) -> Result<RadioGrid, WorldError> {
        let stations = 0..self.station_count();
        let fields: Vec<ShadowingField> = match (&self.shadowing, shadowing) {
            (Some(generator), true) => stations
                .clone()
                .map(|b| generator.station_field(run_seed, trial, b))
                .collect(),
            _ => stations
                .clone()
                .map(|_| ShadowingField::zero(self.geometry))
                .collect(),
        };
        // The LOS state is part of the path loss: drawn with or without
        // shadowing.
        let los: Vec<ShadowingField> = match &self.los {
            Some(generator) => stations
                .map(|b| generator.los_field(run_seed, trial, b))
                .collect(),
            None => Vec::new(),
        };
        self.map_of(scenario, &fields, &los)
    }

    /// The number of base stations (at most `radio::MAX_STATIONS`, checked
    /// by the scenario).
    fn station_count(&self) -> u32 {
        self.network.links().len() as u32
    }

    /// See [`World::radio_map_pair`].
    fn radio_map_pair(
        &self,
        scenario: &Scenario,
        run_seed: u64,
        pair: u64,
    ) -> Result<[RadioGrid; 2], WorldError> {
        if self.shadowing.is_none() && self.los.is_none() {
            let map = self.radio_map(scenario, run_seed, 0, false)?;
            return Ok([map.clone(), map]);
        }
        let mut fields = [Vec::new(), Vec::new()];
        let mut los = [Vec::new(), Vec::new()];
        for b in 0..self.station_count() {
            let zero = || ShadowingField::zero(self.geometry);
            let pair_fields = match &self.shadowing {
                Some(g) => g.station_field_pair(run_seed, pair, b),
                None => [zero(), zero()],
            };
            for (half, f) in fields.iter_mut().zip(pair_fields) {
                half.push(f);
            }
            if let Some(g) = &self.los {
                for (half, f) in los.iter_mut().zip(g.los_field_pair(run_seed, pair, b)) {
                    half.push(f);
                }
            }
        }
        // The two maps are independent: built at once.
        let (first, second) = rayon::join(
            || self.map_of(scenario, &fields[0], &los[0]),
            || self.map_of(scenario, &fields[1], &los[1]),
        );
        Ok([first?, second?])
    }

    fn map_of(
        &self,
        scenario: &Scenario,
        fields: &[ShadowingField],
        los: &[ShadowingField],
    ) -> Result<RadioGrid, WorldError> {
        match (&self.imported, fields) {
            (Some(snr), [field]) => {
                RadioGrid::imported(&self.config, self.geometry, snr.to_vec(), field)
            }
            _ => RadioGrid::with_network_los(&self.network, self.geometry, fields, los),
        }
        .map_err(|e| radio_error(scenario, e))
    }
}

impl World {
    /// Builds and checks everything a run of `scenario` needs: the grid, free
    /// and mutually reachable transport points, the radio model (torus
    /// included) and trial 0's radio map, every planner, the DWA and the fleet.
    pub fn new(scenario: Scenario) -> Result<World, WorldError> {
        Self::build(scenario, None)
    }

    /// The world of this one's scenario changed by `edit`, checked exactly as
    /// [`World::new`] checks a file; `flag` names what the user set in an
    /// error. The grid and the shadowing generator are shared with `self`
    /// when the edit leaves what they are built from unchanged, which is what
    /// makes a sweep over planner or fleet parameters cheap.
    pub fn variant(
        &self,
        flag: &str,
        edit: impl FnOnce(&mut Scenario),
    ) -> Result<World, WorldError> {
        let mut scenario = self.scenario.clone();
        edit(&mut scenario);
        Self::build(scenario, Some(self)).map_err(|e| WorldError::parameter(flag, e))
    }

    fn build(mut scenario: Scenario, base: Option<&World>) -> Result<World, WorldError> {
        scenario
            .validate()
            .map_err(|e| WorldError::parameter("", e))?;
        let same_map =
            |a: &Scenario, b: &Scenario| a.layout == b.layout && a.base_dir == b.base_dir;
        let map_base = base.filter(|b| same_map(&b.scenario, &scenario));
        // The floor of a Nav2 map: read once, shared with the variants.
        let layout = scenario.layout.clone();
        let pixels = match (layout, map_base) {
            (None, _) => None,
            (Some(_), Some(b)) => {
                let a = &b.scenario.area;
                (scenario.area.width_m, scenario.area.height_m) = (a.width_m, a.height_m);
                scenario.area.origin_m = a.origin_m;
                b.grid.pixels().cloned()
            }
            (Some(layout), None) => read_map(&mut scenario, layout)?,
        };
        if scenario.area.origin_m.is_none() {
            scenario.area.origin_m = Some([0.0, 0.0]);
        }
        if scenario.layout.is_some() {
            // Now with the map's extent: the points inside it, the
            // decorrelation distance against its size.
            scenario
                .validate()
                .map_err(|e| WorldError::parameter("", e))?;
        }
        let a = &scenario.area;
        let geometry = GridGeometry::new(a.width_m, a.height_m, a.grid_step_m)
            .map_err(|e| WorldError::parameter("area", e))?;
        let clearance = scenario.planning.hit_distance_m + scenario.planning.safety_margin_m;
        let same_grid = |b: &&World| {
            b.geometry == geometry
                && b.scenario.obstacles == scenario.obstacles
                && same_map(&b.scenario, &scenario)
                && b.scenario.planning.hit_distance_m + b.scenario.planning.safety_margin_m
                    == clearance
        };
        let grid_base = base.filter(same_grid).map(|b| Arc::clone(&b.grid));
        // The grid and the radio model (with trial 0's map) need nothing of
        // each other: built at once, each as it would be alone. Errors are
        // reported in the order of before: the grid's first.
        let (grid, radio) = rayon::join(
            || grid_of(&scenario, geometry, clearance, pixels, grid_base),
            || RadioModel::build(&scenario, geometry, base.map(|b| &b.radio)),
        );
        let grid = grid?;
        let (radio, trial_0) = radio?;

        let p = &scenario.planning;
        let astar = AStar::new(
            AStarConfig::new(p.dp_slot_s)
                .map_err(|e| WorldError::parameter("planning.dp_slot_s", e))?,
        );
        let dp = DpPlanner::new(
            DpConfig::new(p.dp_slot_s, p.slot_slack)
                .map_err(|e| WorldError::parameter("planning.slot_slack", e))?,
        );
        let dwa = Dwa::new(dwa_config(&scenario, false)).map_err(dwa_error)?;
        let dwa_coordinated = Dwa::new(dwa_config(&scenario, true)).map_err(dwa_error)?;
        let f = &scenario.fleet;
        let hold_rule = HoldRule::new(
            f.hold_before_s,
            f.hold_after_s,
            scenario.planning.hit_distance_m + f.tracking_margin_m,
        )
        .map_err(|e| WorldError::parameter("fleet", e))?;
        // Trial 0's map: a link budget that gives a non-finite SE anywhere is
        // found here rather than in the middle of a run.
        trial_0?;
        let world = World {
            scenario,
            geometry,
            grid,
            radio,
            astar,
            dp,
            dwa,
            dwa_coordinated,
            hold_rule,
        };
        world
            .fleet_config(false)
            .check(world.planning_map().geometry(), world.dwa.sampling_time_s())
            .map_err(fleet_error)?;
        Ok(world)
    }

    /// The validated scenario, for what only describes it (names, pictures).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The map frame position of the area's corner, which is (0, 0) in the
    /// frame every engine works in (docs/model.md §2): (0, 0) without a Nav2
    /// map. Outputs add it back; [`World::to_map`] and [`World::from_map`]
    /// convert.
    pub fn origin(&self) -> DVec2 {
        self.scenario.origin()
    }

    /// A position of the engines' frame in the map frame. Unchanged, bit for
    /// bit, at a zero origin (where adding 0 would turn −0 into 0).
    pub fn to_map(&self, p: DVec2) -> DVec2 {
        let origin = self.origin();
        if origin == DVec2::ZERO { p } else { p + origin }
    }

    /// A position of the map frame in the engines' frame.
    pub fn from_map(&self, p: DVec2) -> DVec2 {
        p - self.origin()
    }

    /// The lattice shared by every map of the world.
    pub fn geometry(&self) -> GridGeometry {
        self.geometry
    }

    /// What the planners may know of the space.
    pub fn planning_map(&self) -> &dyn PlanningMap {
        self.grid.as_ref()
    }

    /// The occupancy grid itself, for what describes it (pixel obstacles).
    pub fn planning_map_grid(&self) -> &OccupancyGrid {
        &self.grid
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
        self.radio
            .radio_map(&self.scenario, run_seed, trial, shadowing)
    }

    /// The radio maps of trials 2·pair and 2·pair + 1, from one complex FFT
    /// per station and field: what [`World::radio_map`] gives for each, at
    /// half the cost.
    pub fn radio_map_pair(&self, run_seed: u64, pair: u64) -> Result<[RadioGrid; 2], WorldError> {
        self.radio.radio_map_pair(&self.scenario, run_seed, pair)
    }

    /// The first base station's link.
    pub fn radio_config(&self) -> &RadioConfig {
        &self.radio.config
    }

    /// Every base station's link and their interference.
    pub fn network(&self) -> &Network {
        &self.radio.network
    }

    /// The global planner a method names.
    pub fn global_planner(&self, kind: GlobalKind) -> &dyn GlobalPlanner {
        match kind {
            GlobalKind::Dp => &self.dp,
            GlobalKind::Astar => &self.astar,
        }
    }

    /// The local planner of a method: the one it names, configured for its
    /// coordination.
    pub fn local_planner(&self, method: Method) -> &dyn LocalPlanner {
        match (method.local, method.coordination) {
            (LocalKind::Dwa, Coordination::None) => &self.dwa,
            (LocalKind::Dwa, Coordination::Reservations) => &self.dwa_coordinated,
        }
    }

    /// The rule by which a coordinated fleet's plans are held (the scenario's
    /// `fleet` section).
    pub fn hold_rule(&self) -> HoldRule {
        self.hold_rule
    }

    /// The coordination the scenario asks for (`fleet.coordination`).
    pub fn coordination(&self) -> Coordination {
        self.scenario.fleet.coordination.into()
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
            substeps: fleet_sim::DEFAULT_SUBSTEPS,
            plan_wait_limit_s: s.fleet.plan_wait_limit_s,
            replan_deviation_m: s.fleet.replan_deviation_m,
        }
    }

    /// The transport points as positions, in the engines' frame.
    pub fn transport_points(&self) -> Vec<DVec2> {
        self.scenario
            .transport_points
            .iter()
            .map(|t| self.from_map(DVec2::new(t.x_m, t.y_m)))
            .collect()
    }
}

/// Every transport point must be free for global planning (eq. 5f), or no
/// task could end there, and reachable from every other, or some task could
/// never be planned (docs/model.md §2).
/// The grid of `scenario` (or `shared`, a variant's base grid that is the
/// same), with its transport points checked.
fn grid_of(
    scenario: &Scenario,
    geometry: GridGeometry,
    clearance: f64,
    pixels: Option<PixelObstacles>,
    shared: Option<Arc<OccupancyGrid>>,
) -> Result<Arc<OccupancyGrid>, WorldError> {
    let grid = match shared {
        Some(grid) => grid,
        None => {
            let origin = scenario.origin();
            let shapes: Vec<Shape> = scenario
                .obstacles
                .iter()
                .map(|o| shape_of(o, origin))
                .collect();
            Arc::new(
                match pixels {
                    Some(pixels) => {
                        OccupancyGrid::with_pixels(geometry, &shapes, pixels, clearance)
                    }
                    None => OccupancyGrid::new(geometry, &shapes, clearance),
                }
                .map_err(grid_error)?,
            )
        }
    };
    check_transport_points(scenario, &grid, clearance)?;
    Ok(grid)
}

fn check_transport_points(
    scenario: &Scenario,
    grid: &OccupancyGrid,
    clearance: f64,
) -> Result<(), WorldError> {
    let g = *grid.geometry();
    let origin = scenario.origin();
    let mut cells = Vec::with_capacity(scenario.transport_points.len());
    for (index, t) in scenario.transport_points.iter().enumerate() {
        let p = DVec2::new(t.x_m, t.y_m) - origin;
        let distance = grid.exact_obstacle_distance(p);
        let not_free = WorldError::TransportPointNotFree {
            index,
            x: t.x_m,
            y: t.y_m,
            distance,
            clearance,
        };
        if distance.is_nan() || distance < clearance {
            return Err(not_free);
        }
        match g.cell_containing(p) {
            Some(c) if grid.is_free(c) => cells.push(c),
            Some(c) => {
                let centre = g.centre(c);
                let shown = if origin == DVec2::ZERO {
                    centre
                } else {
                    centre + origin
                };
                return Err(WorldError::TransportPointCellNotFree {
                    index,
                    x: t.x_m,
                    y: t.y_m,
                    centre_x: shown.x,
                    centre_y: shown.y,
                    distance: grid.exact_obstacle_distance(centre),
                    clearance,
                });
            }
            None => return Err(not_free),
        }
    }
    let Some(&first) = cells.first() else {
        return Ok(());
    };
    let reached = free_component(grid, first);
    for (index, (c, t)) in cells.iter().zip(&scenario.transport_points).enumerate() {
        if !reached[g.index(*c)] {
            return Err(WorldError::TransportPointUnreachable {
                index,
                x: t.x_m,
                y: t.y_m,
            });
        }
    }
    Ok(())
}

/// The free cells reachable from `from` by the planners' moves (the eight
/// neighbours, through free cells only; docs/model.md §3).
fn free_component(map: &dyn PlanningMap, from: Cell) -> Vec<bool> {
    let g = *map.geometry();
    let free = map.free_mask();
    let mut seen = vec![false; g.len()];
    let mut queue = VecDeque::from([from]);
    seen[g.index(from)] = true;
    while let Some(c) = queue.pop_front() {
        for dj in -1i64..=1 {
            for di in -1i64..=1 {
                let (i, j) = (i64::from(c.i) + di, i64::from(c.j) + dj);
                if i < 0 || j < 0 || i >= i64::from(g.nx()) || j >= i64::from(g.ny()) {
                    continue;
                }
                // In range of the lattice's u32 sizes by the check above.
                let n = Cell::new(i as u32, j as u32);
                let k = g.index(n);
                if free[k] && !seen[k] {
                    seen[k] = true;
                    queue.push_back(n);
                }
            }
        }
    }
    seen
}

/// Reads the Nav2 map of `layout` (docs/model.md §2, "Maps from Nav2"),
/// sets the scenario's area to its extent and origin, and gives its
/// obstacle pixels: occupied ones, and unknown ones unless `layout.unknown`
/// is `free`.
fn read_map(
    scenario: &mut Scenario,
    layout: scenario::Layout,
) -> Result<Option<PixelObstacles>, WorldError> {
    let folder = scenario.base_dir.clone().unwrap_or_default();
    let path = folder.join(&layout.ros_map);
    let map = ros_map::load(&path, limits::MAX_MAP_PIXELS)
        .map_err(|e| WorldError::parameter("layout.ros_map", e))?;
    let [w, h] = map.extent_m();
    let step = scenario.area.grid_step_m;
    if GridGeometry::new(w, h, step).is_err() {
        return Err(WorldError::parameter(
            "area.grid_step_m",
            format!(
                "the map is {} m x {} m ({} x {} pixels of {} m), not a whole number of {} m cells",
                Num(w),
                Num(h),
                map.width,
                map.height,
                Num(map.resolution_m),
                Num(step)
            ),
        ));
    }
    let unknown_blocks = layout.unknown == UnknownPixels::Obstacle;
    let blocked: Vec<bool> = map
        .values
        .iter()
        .map(|&v| v == ros_map::OCCUPIED || (v == ros_map::UNKNOWN && unknown_blocks))
        .collect();
    let pixels = PixelObstacles::new(
        map.width as usize,
        map.height as usize,
        map.resolution_m,
        &blocked,
    )
    .map_err(|e| WorldError::parameter("layout.ros_map", e))?;
    scenario.area.width_m = w;
    scenario.area.height_m = h;
    scenario.area.origin_m = Some(map.origin_m);
    Ok(Some(pixels))
}

/// Reads and resamples `radio.import` onto the lattice: SNR without
/// shadowing per cell. Every refusal names the field and, for the file's
/// content, the file.
fn import(
    s: &Scenario,
    im: &scenario::Import,
    geometry: &GridGeometry,
    radio: &RadioConfig,
) -> Result<Vec<f64>, WorldError> {
    let file = s
        .base_dir
        .as_deref()
        .unwrap_or(std::path::Path::new(""))
        .join(&im.path);
    let shown = file.display().to_string();
    let at_path = |e: &dyn std::fmt::Display| {
        WorldError::parameter("radio.import.path", format!("{shown}: {e}"))
    };
    let size = std::fs::metadata(&file)
        .map_err(|e| at_path(&io_reason(&e)))?
        .len();
    if size > limits::MAX_IMPORT_BYTES {
        return Err(at_path(&format!(
            "{size} bytes, more than the limit of {}",
            limits::MAX_IMPORT_BYTES
        )));
    }
    let bytes = std::fs::read(&file).map_err(|e| at_path(&io_reason(&e)))?;
    let v = |a: Option<[f64; 2]>| a.map_or(DVec2::ZERO, |[x, y]| DVec2::new(x, y));
    let grid = match im.format {
        scenario::ImportFormat::Npy => ImportedGrid::from_npy(
            &bytes,
            im.tx,
            v(im.center_m),
            v(im.size_m),
            v(im.cell_size_m),
        ),
        scenario::ImportFormat::Csv => match std::str::from_utf8(&bytes) {
            Ok(text) => ImportedGrid::from_csv(text),
            Err(_) => return Err(at_path(&"not UTF-8 text")),
        },
    }
    .map_err(|e| import_error(&shown, e))?
    // The file's positions are in the scenario's (the map's) frame.
    .shifted(s.origin());
    let quantity = match im.quantity() {
        scenario::ImportQuantity::PathGain => Quantity::PathGain,
        scenario::ImportQuantity::RssDbm => Quantity::RssDbm,
        scenario::ImportQuantity::SnrDb => Quantity::SnrDb,
    };
    grid.snr_db_on(geometry, quantity, radio.tx_power_dbm, radio.noise_dbm)
        .map_err(|e| import_error(&shown, e))
}

/// An import's refusal under its field: the lattice, the extent, or the
/// file's content.
fn import_error(file: &str, e: ImportError) -> WorldError {
    match e {
        ImportError::Geometry(_) => WorldError::parameter("radio.import.size_m", e),
        ImportError::Extent { .. } => WorldError::parameter("radio.import", format!("{file}: {e}")),
        _ => WorldError::parameter("radio.import.path", format!("{file}: {e}")),
    }
}

/// An I/O error in the words of the scenario's own (`no such file`).
fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        _ => e.to_string(),
    }
}

/// The base stations of the scenario as the radio crate's network; a
/// station's refusal names its field.
fn network(s: &Scenario) -> Result<Network, WorldError> {
    // The shared parameters first, so that their refusal names `radio`; then
    // each station's own.
    radio_config(s)
        .validate()
        .map_err(|e| WorldError::parameter("radio", e))?;
    let links = s
        .stations()
        .iter()
        .map(|bs| Link {
            config: RadioConfig {
                // The engines' frame has its corner at (0, 0) (docs/model.md §2).
                bs_position: DVec2::new(bs.x_m, bs.y_m) - s.origin(),
                bs_height_m: bs.height_m,
                tx_power_dbm: s.radio.station_power_dbm(bs),
                ..radio_config(s)
            },
            channel: bs.channel,
        })
        .collect();
    let interference = match s.radio.interference {
        scenario::Interference::None => Interference::None,
        scenario::Interference::CoChannel => Interference::CoChannel,
    };
    Network::new(links, interference).map_err(|e| radio_error(s, e))
}

/// A radio error under the scenario field it comes from: a station's own
/// parameter under the station's path, anything else under `radio`.
fn radio_error(s: &Scenario, e: RadioError) -> WorldError {
    match e {
        RadioError::Station { station, source } => {
            WorldError::parameter(s.station_path(station), source)
        }
        other => WorldError::parameter("radio", other),
    }
}

/// The link budget shared by every station, with the paper's station.
fn radio_config(s: &Scenario) -> RadioConfig {
    let r = &s.radio;
    let path_loss = match r.path_loss {
        PathLoss::InfShNlos { .. } => PathLossModel::InfShNlos,
        PathLoss::InfSlNlos { .. } => PathLossModel::InfSlNlos,
        PathLoss::InfDlNlos { .. } => PathLossModel::InfDlNlos,
        PathLoss::InfDhNlos { .. } => PathLossModel::InfDhNlos,
        PathLoss::InfLos => PathLossModel::InfLos,
        PathLoss::Custom { a, b_db, c } => PathLossModel::Custom { a, b_db, c },
    };
    RadioConfig {
        agv_height_m: s.agvs.antenna_height_m,
        tx_power_dbm: r.tx_power_dbm(),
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
        los: match r.path_loss.los() {
            Los::Never => LosModel::Never,
            Los::Always => LosModel::Always,
            Los::Probabilistic => {
                let c = r.resolved_clutter();
                LosModel::Probabilistic(Clutter {
                    density: c.density,
                    height_m: c.height_m,
                    size_m: c.size_m,
                    correlation_m: c.correlation_m,
                })
            }
        },
        ..RadioConfig::default()
    }
}

/// The DWA of the scenario, for a coordinated method or not: the safety
/// filter follows `dwa.safety_filter`, and where that is `null`, the
/// coordination.
fn dwa_config(s: &Scenario, coordinated: bool) -> DwaConfig {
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
        // Without coordination the paper's DWA admits every control; the
        // filter is there on request (docs/model.md §4, "Safety filter").
        safety_filter: d.safety_filter.unwrap_or(coordinated),
        hit_distance_m: s.planning.hit_distance_m,
        ..DwaConfig::default()
    }
}

/// The scenario field behind each parameter name of [`DwaConfig::validate`],
/// so that an engine's refusal names what the user wrote.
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

fn dwa_error(e: DwaError) -> WorldError {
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
fn fleet_error(e: fleet_sim::SimError) -> WorldError {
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

fn grid_error(e: grid::GridError) -> WorldError {
    match e {
        grid::GridError::Obstacle { index, reason } => WorldError::Obstacle {
            index,
            reason: reason.to_string(),
        },
        other => WorldError::parameter("area", other),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nav_core::RadioMap;

    fn paper() -> World {
        let text = include_str!("../../../scenarios/paper.json");
        World::new(Scenario::from_json(text).expect("paper.json parses")).expect("paper builds")
    }

    #[test]
    fn a_variant_shares_what_its_edit_leaves_alone() {
        let base = paper();
        let slack = base
            .variant("--slack", |s| s.planning.slot_slack = 1.1)
            .expect("slack 1.1 is valid");
        assert!(Arc::ptr_eq(&base.grid, &slack.grid));
        let (a, b) = (
            base.radio.shadowing.as_ref(),
            slack.radio.shadowing.as_ref(),
        );
        assert!(Arc::ptr_eq(a.expect("shadowing"), b.expect("shadowing")));
        assert_eq!(slack.dp.config().slack(), 1.1);
        // The same maps, trial by trial.
        assert_eq!(
            base.radio_map(3, 1, true).expect("map").se_cells(),
            slack.radio_map(3, 1, true).expect("map").se_cells()
        );

        let margin = base
            .variant("--margin", |s| s.planning.safety_margin_m = 1.5)
            .expect("a smaller margin is valid");
        assert!(!Arc::ptr_eq(&base.grid, &margin.grid));
        let decorrelation = base
            .variant("--d", |s| s.radio.shadowing.decorrelation_m = 10.0)
            .expect("10 m is valid");
        assert!(Arc::ptr_eq(&base.grid, &decorrelation.grid));
        assert!(!Arc::ptr_eq(
            base.radio.shadowing.as_ref().expect("shadowing"),
            decorrelation.radio.shadowing.as_ref().expect("shadowing")
        ));
    }

    #[test]
    fn pairs_are_the_trials_maps_with_several_stations_and_los() {
        for text in [
            include_str!("../../../scenarios/four-bs.json"),
            include_str!("../../../scenarios/paper-los.json"),
        ] {
            let world = World::new(Scenario::from_json(text).expect("parses")).expect("builds");
            let [a, b] = world.radio_map_pair(7, 3).expect("pair");
            for (map, trial) in [(a, 6), (b, 7)] {
                let alone = world.radio_map(7, trial, true).expect("map");
                assert_eq!(map.se_cells(), alone.se_cells());
                assert_eq!(map.serving_cells(), alone.serving_cells());
            }
        }
        // The LOS state is drawn without shadowing too: it is path loss.
        let text = include_str!("../../../scenarios/paper-los.json");
        let world = World::new(Scenario::from_json(text).expect("parses")).expect("builds");
        let los = |trial| world.radio_map(1, trial, false).expect("map").los_cells(0);
        assert_ne!(los(0), los(1));
        assert!(los(0).iter().any(|&l| l));
    }

    #[test]
    fn a_variant_is_checked_like_a_file() {
        let base = paper();
        let e = base
            .variant("--slacks", |s| s.planning.slot_slack = 0.5)
            .expect_err("slack below 1");
        assert_eq!(
            e.to_string(),
            "--slacks: planning.slot_slack: must be at least 1, got 0.5"
        );
        let e = base
            .variant("--agvs", |s| s.agvs.count = 9)
            .expect_err("more AGVs than transport points");
        assert!(
            e.to_string().starts_with("--agvs: transport_points: "),
            "{e}"
        );
    }

    fn paper_with_point(x: f64, y: f64) -> Scenario {
        let text = include_str!("../../../scenarios/paper.json");
        let mut scenario = Scenario::from_json(text).expect("paper.json parses");
        scenario.transport_points[4].x_m = x;
        scenario.transport_points[4].y_m = y;
        scenario
    }

    #[test]
    fn a_clear_point_in_a_blocked_cell_names_the_cell_centres_distance() {
        // (7.01, 7.01) m is 3.15 m from the corner (8, 10) of a shelf, more
        // than the 3 m clearance, but the centre (7.25, 7.25) m of its cell is
        // 2.85 m from it, so the cell is not free.
        let err = World::new(paper_with_point(7.01, 7.01)).expect_err("the cell is not free");
        match err {
            WorldError::TransportPointCellNotFree {
                index,
                centre_x,
                centre_y,
                distance,
                clearance,
                ..
            } => {
                assert_eq!((index, centre_x, centre_y), (4, 7.25, 7.25));
                assert!(distance < clearance, "{distance} m >= {clearance} m");
                assert!((distance - 2.75f64.hypot(0.75)).abs() < 1e-3, "{distance}");
            }
            other => panic!("expected the cell's refusal, got {other}"),
        }
    }

    /// The grid and the radio model are built at once, but a scenario wrong
    /// in both is refused for the grid, as before they were.
    #[test]
    fn the_grids_error_comes_before_the_radio_models() {
        let text = include_str!("../../../scenarios/paper.json");
        let mut doc: serde_json::Value = serde_json::from_str(text).expect("paper.json parses");
        doc["radio"]["import"] = serde_json::json!({"format": "csv", "path": "no-such-map.csv"});
        let radio_only = Scenario::from_json(&doc.to_string()).expect("the scenario parses");
        let err = World::new(radio_only).expect_err("the map file is missing");
        assert!(err.to_string().starts_with("radio.import"), "{err}");
        doc["transport_points"][4]["x_m"] = 7.0.into();
        doc["transport_points"][4]["y_m"] = 15.0.into();
        let both = Scenario::from_json(&doc.to_string()).expect("the scenario parses");
        match World::new(both).expect_err("two errors") {
            WorldError::TransportPointNotFree { index, .. } => assert_eq!(index, 4),
            other => panic!("expected the point's refusal, got {other}"),
        }
    }

    #[test]
    fn a_point_too_near_an_obstacle_names_its_own_distance() {
        // 1 m from the shelf at x = 8..9 m.
        match World::new(paper_with_point(7.0, 15.0)).expect_err("too near") {
            WorldError::TransportPointNotFree {
                distance,
                clearance,
                ..
            } => assert!(distance < clearance && (distance - 1.0).abs() < 1e-6),
            other => panic!("expected the point's refusal, got {other}"),
        }
    }
}
