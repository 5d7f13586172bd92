//! The DP aimed at QoS as factories state it (docs/model.md §3, "Objectives
//! for QoS"): `dp-outage` plans the fewest slots whose predicted rate is
//! below the AGV's requirement, then the largest Σ SE; `dp-load` the largest
//! Σ log of the predicted rate. The rate of a slot at a cell is what the
//! scheduler would give the AGV there with the other AGVs where they are
//! predicted to be then ([`qos::Station::rate_of`]): at their plans' cells
//! when a coordinator makes them follow plans, where they stand otherwise.

use crate::reward::{fewest_short_cells, max_reward_cells};
use crate::{DpConfig, DpTuning, plan_error, slot_count};
use astar_planner::{Benchmark, check_same_lattice, discretize_request, radio_objective};
use nav_core::{
    Cell, GlobalPlanner, NoReservations, Peer, PlanError, PlanRequest, PlanningMap, RadioMap,
    Reservations, Trajectory, retime,
};
use qos::{Member, QosError, Requirement, Station};

/// What a QoS planner maximises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum QosAim {
    /// Fewest short slots, then the largest Σ SE, as a pair (`dp-outage`).
    Outage,
    /// The largest Σ ln max(r, [`LOAD_RATE_FLOOR_BPS`]) (`dp-load`).
    Load,
}

/// The rate below which `dp-load` counts every rate alike, bit/s: the log of
/// a rate of 0 (no coverage) needs a finite floor, and 1 kbit/s is the
/// resolution of the QoS statistics (docs/model.md §3, "Objectives for QoS").
pub const LOAD_RATE_FLOOR_BPS: f64 = 1e3;

/// The DP aimed at QoS: N from the A* path as for [`crate::DpPlanner`], the
/// objective of its [`QosAim`], the rates of the scenario's requirement.
#[derive(Clone, Debug, PartialEq)]
pub struct QosPlanner {
    config: DpConfig,
    tuning: DpTuning,
    aim: QosAim,
    /// `None` when the scenario states no requirement: every plan is then
    /// refused, as the objective is undefined.
    requirement: Option<Requirement>,
}

impl QosPlanner {
    pub fn new(config: DpConfig, aim: QosAim, requirement: Option<Requirement>) -> Self {
        Self {
            config,
            tuning: DpTuning::default(),
            aim,
            requirement,
        }
    }

    pub fn aim(&self) -> QosAim {
        self.aim
    }
}

impl GlobalPlanner for QosPlanner {
    fn name(&self) -> &str {
        match self.aim {
            QosAim::Outage => "dp-outage",
            QosAim::Load => "dp-load",
        }
    }

    fn reads_peers(&self) -> bool {
        true
    }

    /// As alone in the fleet: every station serves this AGV only.
    fn plan(
        &self,
        request: &PlanRequest,
        map: &dyn PlanningMap,
        radio: &dyn RadioMap,
        reservations: &dyn Reservations,
    ) -> Result<Trajectory, PlanError> {
        self.plan_among(request, map, radio, reservations, &[])
    }

    /// g(start) and g(goal), P from A*, N = ceil(slack · P), then the exact
    /// DP of the aim over the rates predicted from `peers`; speed zones
    /// retime the plan after, as for the Σ SE planner. The objective is the
    /// plan's Σ SE.
    ///
    /// # Errors
    /// Those of [`crate::DpPlanner`], and [`PlanError::Unsupported`] without
    /// a requirement or when another agent holds anything: the aims'
    /// DP cannot keep clear of holds.
    fn plan_among(
        &self,
        request: &PlanRequest,
        map: &dyn PlanningMap,
        radio: &dyn RadioMap,
        reservations: &dyn Reservations,
        peers: &[Peer<'_>],
    ) -> Result<Trajectory, PlanError> {
        let planner = match self.aim {
            QosAim::Outage => "dp-outage",
            QosAim::Load => "dp-load",
        };
        let Some(requirement) = &self.requirement else {
            return Err(PlanError::Unsupported {
                planner,
                reason: "needs a required rate (the scenario's qos section)",
            });
        };
        if !reservations.is_clear_for(request.agent) {
            return Err(PlanError::Unsupported {
                planner,
                reason: "cannot keep clear of other agents' holds",
            });
        }
        check_same_lattice(map, radio)?;
        let (start, goal) = discretize_request(map, request)?;
        let benchmark = Benchmark {
            map,
            request,
            start,
            goal,
            reservations: &NoReservations,
            slot_s: self.config.slot_s,
            horizon: self.config.horizon,
            tuning: self.tuning.astar(),
        };
        let (cells, _) = benchmark.cells()?;
        let slots = slot_count(cells, self.config.slack)?;
        let forecast = Forecast::new(
            requirement,
            map,
            radio,
            request,
            peers,
            slots,
            self.config.slot_s,
        )
        .map_err(|e| PlanError::InvalidMaps(e.to_string()))?;
        let se = radio.se_cells();
        let geometry = *map.geometry();
        let cells = match self.aim {
            QosAim::Outage => {
                let required = forecast.me.required_bps;
                fewest_short_cells(map, start, goal, slots, |n, c| {
                    let se = se[geometry.index(c)];
                    (forecast.rate(n, c, se, radio) < required, se)
                })
                .map(|p| p.cells)
            }
            QosAim::Load => max_reward_cells(map, start, goal, slots, |n, c| {
                let r = forecast.rate(n, c, se[geometry.index(c)], radio);
                r.max(LOAD_RATE_FLOOR_BPS).ln()
            })
            .map(|p| p.cells),
        }
        .map_err(plan_error)?;
        let cells = retime(&cells, map);
        let objective = radio_objective(radio, &cells);
        Ok(Trajectory {
            cells,
            t0_s: request.t0_s,
            slot_s: self.config.slot_s,
            objective,
        })
    }
}

/// The stations as the planning AGV would find them at each slot: the
/// other AGVs at their predicted places, grouped by serving station.
struct Forecast {
    me: Member,
    /// Each epoch's stations by index (a run of slots over which no peer's
    /// predicted place changes shares one).
    epochs: Vec<Vec<Station>>,
    /// The epoch of each slot.
    slot_epoch: Vec<usize>,
    /// The station of an index no peer is served by.
    empty: Station,
}

impl Forecast {
    fn new(
        requirement: &Requirement,
        map: &dyn PlanningMap,
        radio: &dyn RadioMap,
        request: &PlanRequest,
        peers: &[Peer<'_>],
        slots: usize,
        slot_s: f64,
    ) -> Result<Self, QosError> {
        let required = |agv: usize| {
            requirement
                .classes
                .iter()
                .find(|c| c.agvs.contains(&agv))
                .map_or(0.0, |c| c.required_bps)
        };
        let (scheduler, bandwidth) = (requirement.scheduler, requirement.bandwidth_hz);
        let me_index = request.agent.0 as usize;
        let me = Member {
            se: 0.0,
            required_bps: required(me_index),
            agv: me_index,
        };
        let geometry = *map.geometry();
        // Each peer's (station, SE) at slot n: its plan's cell then, or
        // where it stands.
        let place = |peer: &Peer<'_>, n: usize| match peer.plan {
            Some(plan) if !plan.cells.is_empty() => {
                let c = plan.cell_due(request.t0_s + n as f64 * slot_s);
                let p = geometry.centre(c);
                (radio.serving_at(p), radio.se_cell(c))
            }
            _ => (radio.serving_at(peer.position), radio.se_at(peer.position)),
        };
        let stations = |places: &[(u32, f64)]| -> Result<Vec<Station>, QosError> {
            let count = places
                .iter()
                .map(|&(b, _)| b as usize + 1)
                .max()
                .unwrap_or(0);
            (0..count)
                .map(|b| {
                    let members = peers.iter().zip(places).filter(|(_, p)| p.0 as usize == b);
                    Station::new(
                        scheduler,
                        bandwidth,
                        members.map(|(peer, &(_, se))| {
                            let agv = peer.agent.0 as usize;
                            Member {
                                se,
                                required_bps: required(agv),
                                agv,
                            }
                        }),
                    )
                })
                .collect()
        };
        let mut epochs = Vec::new();
        let mut slot_epoch = Vec::with_capacity(slots);
        let mut last: Option<Vec<(u32, f64)>> = None;
        for n in 0..slots {
            let places: Vec<(u32, f64)> = peers.iter().map(|p| place(p, n)).collect();
            if last.as_ref() != Some(&places) {
                epochs.push(stations(&places)?);
                last = Some(places);
            }
            slot_epoch.push(epochs.len() - 1);
        }
        let empty = Station::new(scheduler, bandwidth, [])?;
        Ok(Self {
            me,
            epochs,
            slot_epoch,
            empty,
        })
    }

    /// The rate the planning AGV is predicted at slot n in cell c of SE
    /// `se`; NaN for an SE the scheduler refuses, which the DP then refuses.
    fn rate(&self, n: usize, c: Cell, se: f64, radio: &dyn RadioMap) -> f64 {
        let b = radio.serving_at(radio.geometry().centre(c)) as usize;
        // Slots count 0..N, every one with an epoch.
        let epoch = self.slot_epoch.get(n).and_then(|&e| self.epochs.get(e));
        let station = epoch.and_then(|e| e.get(b)).unwrap_or(&self.empty);
        station
            .rate_of(Member { se, ..self.me })
            .unwrap_or(f64::NAN)
    }
}
