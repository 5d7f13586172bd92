//! The engines of a world, configured as the scenario sets them: the global
//! planners (docs/model.md §3), the DWA with and without the safety filter
//! (docs/model.md §4), the hold rule and the fleet (docs/model.md §5).

use super::WorldError;
use super::errors::dwa_error;
use astar_planner::{AStar, AStarConfig};
use dp_planner::{DpConfig, DpPlanner, QosAim, QosPlanner};
use dwa_planner::{Dwa, DwaConfig};
use fleet_sim::{FleetConfig, PriorityConfig};
use nav_core::{DVec2, HoldRule, MotionLimits};
use scenario::Scenario;

/// Every engine a method can name.
#[derive(Debug)]
pub(super) struct Engines {
    pub(super) astar: AStar,
    pub(super) dp: DpPlanner,
    /// The DP aimed at QoS, with the scenario's requirement (none without a
    /// `qos` section: every plan is then refused).
    pub(super) dp_outage: QosPlanner,
    pub(super) dp_load: QosPlanner,
    pub(super) dwa: Dwa,
    /// The DWA of coordinated methods: the safety filter on unless the
    /// scenario turns it off (docs/model.md §4, "Safety filter").
    pub(super) dwa_coordinated: Dwa,
    /// What priority coordination drives the AGVs with (docs/model.md §5,
    /// "Driving the roadmap"): the AGVs' own limits.
    pub(super) priority: PriorityConfig,
    pub(super) hold_rule: HoldRule,
}

impl Engines {
    /// The engines of `scenario`, each refusal under the scenario field
    /// behind it: the planners' slots first, then the DWA, then the hold
    /// rule.
    pub(super) fn new(scenario: &Scenario) -> Result<Engines, WorldError> {
        let p = &scenario.planning;
        let astar = AStar::new(
            AStarConfig::new(p.dp_slot_s)
                .map_err(|e| WorldError::parameter("planning.dp_slot_s", e))?,
        );
        let dp_config = DpConfig::new(p.dp_slot_s, p.slot_slack)
            .map_err(|e| WorldError::parameter("planning.slot_slack", e))?;
        let dp = DpPlanner::new(dp_config);
        let requirement = scenario.qos.as_ref().map(|q| requirement(scenario, q));
        let dp_outage = QosPlanner::new(dp_config, QosAim::Outage, requirement.clone());
        let dp_load = QosPlanner::new(dp_config, QosAim::Load, requirement);
        let dwa = Dwa::new(dwa_config(scenario, false)).map_err(dwa_error)?;
        let dwa_coordinated = Dwa::new(dwa_config(scenario, true)).map_err(dwa_error)?;
        let priority = PriorityConfig {
            limits: dwa_coordinated.config().limits,
            lookahead_m: scenario.fleet.lookahead_m,
            round_corners: scenario.fleet.round_corners,
            contraflow_factor: scenario.fleet.contraflow_factor,
            against_lane_factor: scenario.fleet.against_lane_factor,
            off_route_factor: scenario.fleet.off_route_factor,
            max_active: scenario.fleet.max_active_agvs,
            stuck_share: scenario.fleet.admission_stuck_share,
            ..PriorityConfig::default()
        };
        let f = &scenario.fleet;
        let hold_rule = HoldRule::new(
            f.hold_before_s,
            f.hold_after_s,
            scenario.planning.hit_distance_m + f.tracking_margin_m,
        )
        .map_err(|e| WorldError::parameter("fleet", e))?;
        Ok(Engines {
            astar,
            dp,
            dp_outage,
            dp_load,
            dwa,
            dwa_coordinated,
            priority,
            hold_rule,
        })
    }
}

/// The fleet of `s` between `transport_points` (in the engines' frame).
pub(super) fn fleet_config(
    s: &Scenario,
    transport_points: Vec<DVec2>,
    record_trace: bool,
) -> FleetConfig {
    FleetConfig {
        agv_count: s.agvs.count,
        duration_s: s.simulation.duration_s,
        arrival_radius_m: s.agvs.arrival_radius_m,
        abandon_factor: s.simulation.abandon_after_planned_times,
        hit_distance_m: s.planning.hit_distance_m,
        transport_points,
        record_trace,
        // Both of our global planners are pure functions of (g(start),
        // g(goal), maps), the condition under which memoising is exact.
        memoize_plans: true,
        substeps: fleet_sim::DEFAULT_SUBSTEPS,
        plan_wait_limit_s: s.fleet.plan_wait_limit_s,
        replan_deviation_m: s.fleet.replan_deviation_m,
        qos: s.qos.as_ref().map(|q| requirement(s, q)),
    }
}

/// The scenario's `qos` as the fleet applies it (docs/model.md §5, "QoS"):
/// its classes over the scenario's AGVs, rates in bit/s, the radio's
/// bandwidth for every station.
fn requirement(s: &Scenario, q: &scenario::Qos) -> qos::Requirement {
    qos::Requirement {
        scheduler: match q.scheduler {
            scenario::QosScheduler::EqualShare => qos::Scheduler::EqualShare,
            scenario::QosScheduler::Guaranteed => qos::Scheduler::Guaranteed,
        },
        bandwidth_hz: s.radio.bandwidth_mhz * 1e6,
        classes: q
            .classes_of(s.agvs.count)
            .into_iter()
            .map(|c| qos::Class {
                agvs: c.agvs,
                required_bps: c.required_rate_mbps * 1e6,
                survival_s: c.survival_time_s,
            })
            .collect(),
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

#[cfg(test)]
mod tests {
    /// The scenario's default lookahead and lane factor are the
    /// coordinator's.
    #[test]
    fn the_default_lookahead_and_lanes_are_the_coordinators() {
        let (fleet, config) = (
            scenario::Fleet::default(),
            fleet_sim::PriorityConfig::default(),
        );
        assert_eq!(fleet.lookahead_m, fleet_sim::DEFAULT_LOOKAHEAD_M);
        assert_eq!(fleet.lookahead_m, config.lookahead_m);
        assert_eq!(fleet.against_lane_factor, config.against_lane_factor);
        assert_eq!(fleet.off_route_factor, config.off_route_factor);
        assert_eq!(fleet.contraflow_factor, config.contraflow_factor);
        assert_eq!(fleet.admission_stuck_share, config.stuck_share);
        assert_eq!(fleet.max_active_agvs, config.max_active);
    }
}
