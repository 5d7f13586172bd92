//! One traced trial as something to look at: the maps, the obstacles, the
//! fleet at every sampling time and its plans, all in the map frame
//! (docs/model.md §2), so that positions read the same as in RViz. The MCAP
//! log ([`crate::mcap_log`]) and the replay page ([`crate::replay`]) are two
//! renderings of the same [`Scene`].

use crate::experiment::RunOptions;
use crate::{Error, Method, World};
use fleet_sim::TrialOutcome;
use nav_core::{DVec2, RadioMap};
use scenario::Obstacle;
use serde::Serialize;

/// A plan an AGV took up, its cell centres in the map frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanPath {
    pub agv: usize,
    pub task: u32,
    pub t_s: f64,
    pub points: Vec<[f64; 2]>,
}

/// One AGV at one sampling time, in the map frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AgvSample {
    pub x_m: f64,
    pub y_m: f64,
    pub theta_rad: f64,
    pub v_mps: f64,
    pub omega_radps: f64,
    pub se_bps_hz: f64,
    pub task: u32,
}

impl AgvSample {
    /// A trace row's AGV, its position in the map frame (docs/model.md §2).
    pub fn of(world: &World, r: &fleet_sim::TraceRow) -> Self {
        let at = world.to_map(r.pose.position);
        AgvSample {
            x_m: at.x,
            y_m: at.y,
            theta_rad: r.pose.theta,
            v_mps: r.control.v,
            omega_radps: r.control.omega,
            se_bps_hz: r.se_bps_hz,
            task: r.task,
        }
    }
}

/// Everything the log and the page show of one trial.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scene {
    pub scenario: String,
    pub method: &'static str,
    pub seed: u64,
    pub trial: u64,
    /// The map-frame position of the grid's corner (cell (0, 0)'s lower left).
    pub origin: [f64; 2],
    pub step_m: f64,
    pub nx: u32,
    pub ny: u32,
    /// SE of every cell, j outer and i inner (docs/model.md §2).
    pub se_bps_hz: Vec<f64>,
    /// Whether the global planner may use each cell, in the same order.
    pub free: Vec<bool>,
    /// The scenario's shapes (in the map frame already, as the file has
    /// them) and a Nav2 map's blocked pixels.
    pub obstacles: Vec<Obstacle>,
    pub transport_points: Vec<[f64; 2]>,
    /// [x, y, height] of each base station.
    pub base_stations: Vec<[f64; 3]>,
    /// D_hit: the AGVs are drawn as discs of this diameter.
    pub hit_distance_m: f64,
    pub sampling_time_s: f64,
    /// The sampling times t_k.
    pub times_s: Vec<f64>,
    /// `agvs[i][k]`: AGV i at t_k.
    pub agvs: Vec<Vec<AgvSample>>,
    /// Every plan taken up, in the order they were made.
    pub plans: Vec<PlanPath>,
}

impl Scene {
    /// The scene of a traced `outcome` of `method` in a run seeded `seed`.
    ///
    /// # Errors
    /// [`Error::Usage`] when the outcome carries no trace (it was run without
    /// one), or the radio map's error.
    pub fn new(
        world: &World,
        method: Method,
        seed: u64,
        outcome: &TrialOutcome,
    ) -> Result<Scene, Error> {
        let n = outcome.distance_m.len();
        if outcome.trace.is_empty() || n == 0 {
            return Err(Error::Usage(format!(
                "trial {} was run without a trace",
                outcome.trial
            )));
        }
        let g = world.geometry();
        let radio = world.radio_map(seed, outcome.trial, true)?;
        let map = |p: DVec2| {
            let q = world.to_map(p);
            [q.x, q.y]
        };
        let s = world.scenario();
        let mut agvs: Vec<Vec<AgvSample>> = vec![Vec::new(); n];
        let mut times_s = Vec::with_capacity(outcome.trace.len() / n);
        for r in &outcome.trace {
            if r.agv == 0 {
                times_s.push(r.t_s);
            }
            agvs[r.agv].push(AgvSample::of(world, r));
        }
        let plans = outcome
            .plans
            .iter()
            .map(|p| PlanPath {
                agv: p.agv,
                task: p.task,
                t_s: p.t_s,
                points: p.cells.iter().map(|&c| map(g.centre(c))).collect(),
            })
            .collect();
        let mut obstacles = s.obstacles.clone();
        obstacles.extend(pixel_runs(world));
        Ok(Scene {
            scenario: s.name.clone(),
            method: method.name,
            seed,
            trial: outcome.trial,
            origin: map(DVec2::ZERO),
            step_m: g.step_m(),
            nx: g.nx(),
            ny: g.ny(),
            se_bps_hz: radio.se_cells().to_vec(),
            free: world.planning_map().free_mask().to_vec(),
            obstacles,
            transport_points: s.transport_points.iter().map(|t| [t.x_m, t.y_m]).collect(),
            base_stations: s
                .stations()
                .iter()
                .map(|bs| [bs.x_m, bs.y_m, bs.height_m])
                .collect(),
            hit_distance_m: s.planning.hit_distance_m,
            sampling_time_s: outcome.sampling_time_s,
            times_s,
            agvs,
            plans,
        })
    }

    /// The scene of trial `trial` of `method` in the run `options` asks for,
    /// run alone with a trace ([`crate::experiment::run_one`]).
    ///
    /// # Errors
    /// Those of the run and of [`Scene::new`].
    pub fn of_trial(
        world: &World,
        method: Method,
        options: &RunOptions,
        trial: u64,
    ) -> Result<Scene, Error> {
        let outcome = crate::experiment::run_one(world, method, options, trial)?;
        Scene::new(world, method, options.seed, &outcome)
    }

    /// The plan `agv` follows at sampling time `k`: the last one it took up
    /// by then for the task it is on, if that task has one.
    /// Its index in [`Scene::plans`].
    pub fn current_plan(&self, agv: usize, k: usize) -> Option<usize> {
        let (t, task) = (self.times_s[k], self.agvs[agv][k].task);
        self.plans
            .iter()
            .rposition(|p| p.agv == agv && p.task == task && p.t_s <= t)
    }
}

/// A Nav2 map's blocked pixels as rectangles, one per run of blocked pixels
/// in a row: the same area as the pixel squares (docs/model.md §2, "Maps
/// from Nav2") in far fewer shapes than pixels.
pub fn pixel_runs(world: &World) -> Vec<Obstacle> {
    let Some(px) = world.planning_map_grid().pixels() else {
        return Vec::new();
    };
    let (nx, ny) = px.size();
    let s = px.pixel_m();
    let o = world.to_map(DVec2::ZERO);
    let mut out = Vec::new();
    for b in 0..ny {
        let mut a = 0;
        while a < nx {
            if !px.is_blocked(a, b) {
                a += 1;
                continue;
            }
            let start = a;
            while a < nx && px.is_blocked(a, b) {
                a += 1;
            }
            out.push(Obstacle::Rectangle {
                name: String::new(),
                min_x_m: o.x + start as f64 * s,
                min_y_m: o.y + b as f64 * s,
                max_x_m: o.x + a as f64 * s,
                max_y_m: o.y + (b + 1) as f64 * s,
            });
        }
    }
    out
}
