//! A scenario made concrete ([`World`]): the one place that turns a
//! [`Scenario`] into the grid, the radio model and the engines, and checks
//! it whole (docs/model.md §7). Its parts live in the submodules: the floor
//! and the frame shift in [`layout`], the radio model in [`radio`], the
//! engines and their configurations in [`engines`], and the mapping of every engine's
//! refusal to the scenario field behind it in [`errors`].

mod engines;
mod errors;
mod estimate;
mod layout;
mod online;
mod radio;

pub use errors::WorldError;
pub use estimate::{Estimated, Knowing, Measurements};
pub use online::Online;

use crate::method::{Coordination, GlobalKind, LocalKind, Method};
use ::radio::{Network, RadioConfig, RadioGrid};
use engines::{Engines, fleet_config};
use errors::fleet_error;
use fleet_sim::{FleetConfig, Roadmap};
use grid::OccupancyGrid;
use layout::{floor, grid_of, same_map};
use nav_core::{DVec2, GlobalPlanner, GridGeometry, HoldRule, LocalPlanner, PlanningMap};
use radio::RadioModel;
use scenario::Scenario;
use std::sync::{Arc, OnceLock};

/// The pitches a roadmap is tried at when `fleet.roadmap_pitch_m` is unset,
/// coarsest first (docs/model.md §5, "Priority coordination"): a coarser
/// roadmap lets an AGV hold more road ahead, a finer one reaches into
/// narrower aisles.
pub const ROADMAP_PITCHES_M: [f64; 7] =
    [fleet_sim::DEFAULT_PITCH_M, 1.75, 1.5, 1.25, 1.0, 0.75, 0.5];

/// Coarser pitches than the ladder's first, tried above the ladder's choice
/// when `fleet.roadmap_pitch_m` is unset (docs/model.md §5, "Priority
/// coordination"): where few AGVs meet, a coarser lattice's longer edges
/// and corners let them drive faster.
pub const COARSE_ROADMAP_PITCHES_M: [f64; 2] = [3.0, 2.5];

/// A coarse pitch is taken only with at least this many roadmap vertices per
/// AGV (unless it has fewer cut vertices): a fleet that fills a coarse
/// lattice has too few places to pass.
pub const ROADMAP_VERTICES_PER_AGV: usize = 20;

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
    /// Shared with the variants of [`World::variant`].
    grid: Arc<OccupancyGrid>,
    radio: RadioModel,
    engines: Engines,
    /// The roadmap of priority coordination, built when first asked for.
    roadmap: OnceLock<Roadmap>,
    /// The bytes of the `.npy` file `radio.import` names, when the caller
    /// holds them in memory ([`World::with_radio_array`]); variants keep them.
    radio_array: Option<Arc<[u8]>>,
    /// The measurements of `radio.estimate.measurements`, read once.
    measurements: Option<Arc<Measurements>>,
}

impl World {
    /// Builds and checks everything a run of `scenario` needs: the grid, free
    /// and mutually reachable transport points, the radio model (torus
    /// included) and trial 0's radio map, every planner, the DWA and the fleet.
    pub fn new(scenario: Scenario) -> Result<World, WorldError> {
        Self::build(scenario, None, None)
    }

    /// [`World::new`] with the `.npy` file of the scenario's `radio.import`
    /// given as its bytes instead of read from `path` (which then only names
    /// it in messages): the same world as from a file of those bytes, bit
    /// for bit (docs/model.md §1, "Imported maps"). For callers that hold
    /// the array already, as the Python package does.
    ///
    /// # Errors
    /// Those of [`World::new`], and `radio.import` refused when it is not
    /// one `npy` file.
    pub fn with_radio_array(scenario: Scenario, npy: Arc<[u8]>) -> Result<World, WorldError> {
        Self::build(scenario, None, Some(npy))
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
        Self::build(scenario, Some(self), self.radio_array.clone())
            .map_err(|e| WorldError::parameter(flag, e))
    }

    fn build(
        mut scenario: Scenario,
        base: Option<&World>,
        radio_array: Option<Arc<[u8]>>,
    ) -> Result<World, WorldError> {
        scenario
            .validate()
            .map_err(|e| WorldError::parameter("", e))?;
        let floor = floor(&mut scenario, base.map(|b| (&b.scenario, b.grid.as_ref())))?;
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
            || grid_of(&scenario, geometry, clearance, floor, grid_base),
            || {
                let array = radio_array.as_deref();
                RadioModel::build(&scenario, geometry, base.map(|b| &b.radio), array)
            },
        );
        let grid = grid?;
        let (radio, trial_0) = radio?;

        let engines = Engines::new(&scenario)?;
        let measurements = match scenario
            .radio
            .estimate
            .as_ref()
            .and_then(|e| e.measurements.as_ref())
        {
            Some(path) => {
                let file = scenario
                    .base_dir
                    .as_deref()
                    .unwrap_or(std::path::Path::new(""))
                    .join(path);
                Some(Arc::new(estimate::read_measurements(
                    &file,
                    scenario.origin(),
                    &geometry,
                    scenario.stations().len(),
                )?))
            }
            None => None,
        };
        // Trial 0's map: a link budget that gives a non-finite SE anywhere is
        // found here rather than in the middle of a run.
        trial_0?;
        let world = World {
            scenario,
            geometry,
            grid,
            radio,
            engines,
            roadmap: OnceLock::new(),
            radio_array,
            measurements,
        };
        world
            .fleet_config(false)
            .check(
                world.planning_map().geometry(),
                world.engines.dwa.sampling_time_s(),
            )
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

    /// How many cells of the imported radio map had no coverage and got
    /// the floor (docs/model.md §1, "Imported maps"); 0 without an import.
    pub fn floored_import_cells(&self) -> usize {
        self.radio.floored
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
            GlobalKind::Dp => &self.engines.dp,
            GlobalKind::Astar => &self.engines.astar,
            GlobalKind::DpOutage => &self.engines.dp_outage,
            GlobalKind::DpLoad => &self.engines.dp_load,
        }
    }

    /// The local planner of a method: the one it names, configured for its
    /// coordination.
    pub fn local_planner(&self, method: Method) -> &dyn LocalPlanner {
        match (method.local, method.coordination) {
            (LocalKind::Dwa, Coordination::None) => &self.engines.dwa,
            (LocalKind::Dwa, Coordination::Reservations) => &self.engines.dwa_coordinated,
            // Under priority coordination the roadmap drives the AGVs; the
            // DWA only gives the sampling time.
            (LocalKind::Dwa, Coordination::Priority) => &self.engines.dwa_coordinated,
        }
    }

    /// How priority coordination runs in this world: the defaults with the
    /// AGVs' motion limits (docs/model.md §5, "Driving the roadmap").
    pub fn priority_config(&self) -> fleet_sim::PriorityConfig {
        self.engines.priority
    }

    /// The roadmap a fleet under priority coordination moves on, built on
    /// first use (docs/model.md §5, "Priority coordination"): at
    /// `fleet.roadmap_pitch_m`, or unset at the first pitch of
    /// [`ROADMAP_PITCHES_M`] not below the grid step whose roadmap connects
    /// every transport point and is spaced, else at the first of them; then
    /// at a pitch of [`COARSE_ROADMAP_PITCHES_M`] instead if its roadmap
    /// connects and is spaced too and has fewer cut vertices, or as few and
    /// [`ROADMAP_VERTICES_PER_AGV`] vertices per AGV (the coarsest such).
    pub fn roadmap(&self) -> Result<&Roadmap, WorldError> {
        if let Some(roadmap) = self.roadmap.get() {
            return Ok(roadmap);
        }
        let build = |pitch_m: f64| {
            Roadmap::build(
                self.planning_map(),
                &self.transport_points(),
                pitch_m,
                // The AGVs drive its edges: each keeps D_hit from obstacles.
                self.scenario.planning.hit_distance_m,
            )
            .map_err(|e| WorldError::parameter("fleet.roadmap_pitch_m", e))
        };
        let roadmap = match self.scenario.fleet.roadmap_pitch_m {
            Some(pitch_m) => build(pitch_m)?,
            None => {
                let step = self.scenario.area.grid_step_m;
                let mut first = None;
                let mut chosen = None;
                for &pitch_m in ROADMAP_PITCHES_M.iter().filter(|&&p| p >= step) {
                    let roadmap = build(pitch_m)?;
                    let c = roadmap.conditions();
                    if c.points_connected && c.spaced() {
                        chosen = Some(roadmap);
                        break;
                    }
                    first.get_or_insert(roadmap);
                }
                match chosen {
                    Some(ladder) => self.coarser(ladder, &build)?,
                    None => match first {
                        Some(roadmap) => roadmap,
                        // A grid step above every pitch of the ladder: the
                        // pitch of the grid itself.
                        None => build(step)?,
                    },
                }
            }
        };
        // Two threads may both build it; the maps are the same either way.
        Ok(self.roadmap.get_or_init(|| roadmap))
    }

    /// `ladder`, the ladder's choice, or a coarser roadmap that serves the
    /// fleet better: of `ladder` and the roadmaps at
    /// [`COARSE_ROADMAP_PITCHES_M`] that connect every transport point and
    /// are spaced, the one with the fewest cut vertices (the guarantee's
    /// condition); among those, a coarse one with room for the fleet
    /// ([`ROADMAP_VERTICES_PER_AGV`] vertices per AGV), the coarsest first,
    /// then `ladder`, then a coarse one without room. The coarse ones are
    /// weighed by their conditions alone; only the one taken is built.
    fn coarser(
        &self,
        ladder: Roadmap,
        build: &dyn Fn(f64) -> Result<Roadmap, WorldError>,
    ) -> Result<Roadmap, WorldError> {
        let agvs = self.scenario.agvs.count;
        let rank = |c: &fleet_sim::Conditions, coarse: bool| {
            let room = c.vertices >= ROADMAP_VERTICES_PER_AGV.saturating_mul(agvs);
            let tier = match (coarse, room) {
                (true, true) => 0,
                (false, _) => 1,
                (true, false) => 2,
            };
            (c.cut_vertices.len(), tier)
        };
        let (mut best, mut best_rank) = (None, rank(&ladder.conditions(), false));
        // Coarsest first: a later one replaces an earlier only if it ranks
        // strictly better.
        for &pitch_m in COARSE_ROADMAP_PITCHES_M
            .iter()
            .filter(|&&p| p > ladder.pitch_m())
        {
            let c = Roadmap::conditions_at(
                self.planning_map(),
                &self.transport_points(),
                pitch_m,
                self.scenario.planning.hit_distance_m,
            )
            .map_err(|e| WorldError::parameter("fleet.roadmap_pitch_m", e))?;
            if !(c.points_connected && c.spaced()) {
                continue;
            }
            let r = rank(&c, true);
            if r < best_rank {
                best_rank = r;
                best = Some(pitch_m);
            }
        }
        match best {
            Some(pitch_m) => build(pitch_m),
            None => Ok(ladder),
        }
    }

    /// The rule by which a coordinated fleet's plans are held (the scenario's
    /// `fleet` section).
    pub fn hold_rule(&self) -> HoldRule {
        self.engines.hold_rule
    }

    /// The coordination the scenario asks for (`fleet.coordination`).
    pub fn coordination(&self) -> Coordination {
        self.scenario.fleet.coordination.into()
    }

    /// The fleet of the scenario.
    pub fn fleet_config(&self, record_trace: bool) -> FleetConfig {
        fleet_config(&self.scenario, self.transport_points(), record_trace)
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

#[cfg(test)]
mod tests {
    use super::*;
    use nav_core::RadioMap;

    fn paper() -> World {
        let text = include_str!("../../../../scenarios/paper.json");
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
        assert_eq!(slack.engines.dp.config().slack(), 1.1);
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
            include_str!("../../../../scenarios/four-bs.json"),
            include_str!("../../../../scenarios/paper-los.json"),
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
        let text = include_str!("../../../../scenarios/paper-los.json");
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
        let text = include_str!("../../../../scenarios/paper.json");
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
        let text = include_str!("../../../../scenarios/paper.json");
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
