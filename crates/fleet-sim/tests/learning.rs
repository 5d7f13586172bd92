//! A fleet that learns its radio map as it drives (docs/model.md §1, "The
//! online fleet"), with a test-double learner: it is told every AGV's
//! position at every sampling time, before anyone plans; every plan is made
//! on its map as it stands then; and plans remembered on an old map are not
//! reused after it changes.

mod common;

use common::{hall, hall_points, smooth_radio};
use fleet_sim::{FleetConfig, Mode, run_trial, run_trial_with};
use nav_core::raster::RasterRadioMap;
use nav_core::{
    DVec2, GlobalPlanner, LearnError, Learner, PlanError, PlanRequest, PlanningMap, RadioMap,
    Reservations, Trajectory,
};
use qosnav_fixtures::doubles::{Pursuit, StraightPlanner};
use std::sync::Mutex;

/// A map of one SE everywhere until `switch_s`, another after.
struct Switching {
    switch_s: f64,
    before: RasterRadioMap,
    after: RasterRadioMap,
    switched: bool,
    /// (t, AGVs told) at every call.
    calls: Vec<(f64, usize)>,
}

impl Learner for Switching {
    fn observe(&mut self, t_s: f64, positions: &[DVec2]) -> Result<bool, LearnError> {
        self.calls.push((t_s, positions.len()));
        let change = !self.switched && t_s >= self.switch_s;
        self.switched |= change;
        Ok(change)
    }

    fn known(&self) -> &dyn RadioMap {
        if self.switched {
            &self.after
        } else {
            &self.before
        }
    }
}

/// One call of the probe: its t0, its start cell, its goal's bits, and the
/// SE of the map it was handed.
type Call = (f64, usize, (u64, u64), f64);

/// The straight planner, noting every call.
struct Probe {
    inner: StraightPlanner,
    seen: Mutex<Vec<Call>>,
}

impl GlobalPlanner for Probe {
    fn name(&self) -> &str {
        "probe"
    }

    fn plan(
        &self,
        request: &PlanRequest,
        map: &dyn PlanningMap,
        radio: &dyn RadioMap,
        reservations: &dyn Reservations,
    ) -> Result<Trajectory, PlanError> {
        let g = map.geometry();
        let from = map
            .discretize(request.start)
            .map(|c| g.index(c))
            .unwrap_or(0);
        let goal = (request.goal.x.to_bits(), request.goal.y.to_bits());
        if let Ok(mut seen) = self.seen.lock() {
            seen.push((request.t0_s, from, goal, radio.se_cells()[0]));
        }
        self.inner.plan(request, map, radio, reservations)
    }
}

#[test]
fn plans_are_made_on_the_learned_map_as_it_stands() {
    let map = hall(20.0, |_| false);
    let g = *map.geometry();
    let truth = smooth_radio(g);
    let flat = |se: f64| RasterRadioMap::new(g, vec![se; g.len()]);
    let cfg = FleetConfig {
        agv_count: 3,
        duration_s: 900.0,
        memoize_plans: true,
        ..FleetConfig::paper(hall_points())
    };
    let mut learner = Switching {
        switch_s: 300.0,
        before: flat(1.0),
        after: flat(2.0),
        switched: false,
        calls: Vec::new(),
    };
    let probe = Probe {
        inner: StraightPlanner::new(1.3),
        seen: Mutex::new(Vec::new()),
    };
    let local = Pursuit::paper();
    let out = run_trial_with(
        &cfg,
        &map,
        &truth,
        &probe,
        &local,
        Mode::Alone,
        Some(&mut learner),
        7,
        0,
    )
    .expect("a valid trial");
    // Told at every sampling time, in order, about every AGV.
    let dt = out.sampling_time_s;
    let steps = (900.0 / dt).round() as usize;
    assert_eq!(learner.calls.len(), steps + 1);
    for (k, &(t, agvs)) in learner.calls.iter().enumerate() {
        assert_eq!(t, k as f64 * dt);
        assert_eq!(agvs, 3);
    }
    // Every plan saw the map as it stood at its t0.
    let seen = probe.seen.into_inner().expect("no poisoned lock");
    assert!(seen.iter().any(|s| s.0 < 300.0) && seen.iter().any(|s| s.0 >= 300.0));
    for &(t0, _, _, se) in &seen {
        assert_eq!(se, if t0 < 300.0 { 1.0 } else { 2.0 }, "a plan at {t0} s");
    }
    // The first request of a pair after the change was planned anew, not
    // taken from the memo of the old map.
    let after: Vec<_> = seen.iter().filter(|s| s.0 >= 300.0).collect();
    let before: Vec<_> = seen.iter().filter(|s| s.0 < 300.0).collect();
    assert!(
        after
            .iter()
            .any(|a| before.iter().any(|b| (b.1, b.2) == (a.1, a.2))),
        "some pair planned on both maps"
    );
    // The simulation scores the true map, whatever the planners know.
    let plain = run_trial(&cfg, &map, &truth, &StraightPlanner::new(1.3), &local, 7, 0)
        .expect("a valid trial");
    assert_eq!(plain.se, out.se);
}
