//! The separation checks of a trial: (4f) and (4g) at sampling times, and the
//! same checks and the minimum distances at S sub-steps of every interval
//! (docs/model.md §5).

use crate::Separation;
use nav_core::{AgvState, Control, DVec2, PlanningMap};

/// The default S of [`crate::FleetConfig::substeps`]. Two AGVs at the paper's
/// 1 m/s close at most 2 m/s, so from one sub-step instant to the next at
/// Δt = 1 s their offset moves by at most 0.2 m; on a straight pass the
/// smallest distance seen then exceeds the true one d by at most
/// sqrt(d² + 0.1²) - d, 5 mm at D_hit = 1 m (docs/model.md §5).
pub const DEFAULT_SUBSTEPS: u32 = 10;

/// Everything the checks keep from one instant to the next.
pub(crate) struct Monitor<'a> {
    map: &'a dyn PlanningMap,
    bound_m: f64,
    hit_m: f64,
    substeps: u32,
    seen: Separation,
    /// The AGVs by x at the last instant. Motion between instants is small, so
    /// the next sort starts nearly sorted and costs about one pass.
    order: Vec<usize>,
    positions: Vec<DVec2>,
    crowded: Vec<bool>,
    /// Per AGV, whether it was nearer than D_hit to an obstacle at the last
    /// sampling time: an AGV with v = 0 does not move over the interval, so
    /// its sub-steps repeat that answer without a query.
    hit_at_sampling: Vec<bool>,
    /// Per AGV, the fast obstacle distance at the last sampling time: how far
    /// it can move before a sub-step's check could count or lower anything.
    fast_at_sampling: Vec<f64>,
}

/// What the skip rules of [`Monitor::interval`] keep in hand for rounding:
/// far above the f64 rounding of positions and distances in any hall the
/// scenarios allow (well under 1e-9 m at 1 km), and far below any distance
/// that matters.
const ROUNDING_M: f64 = 1e-6;

impl<'a> Monitor<'a> {
    pub(crate) fn new(map: &'a dyn PlanningMap, hit_m: f64, substeps: u32, agvs: usize) -> Self {
        Self {
            map,
            bound_m: map.distance_error_bound_m(),
            hit_m,
            substeps,
            seen: Separation::default(),
            order: (0..agvs).collect(),
            positions: vec![DVec2::ZERO; agvs],
            crowded: vec![false; agvs],
            hit_at_sampling: vec![false; agvs],
            fast_at_sampling: vec![f64::NAN; agvs],
        }
    }

    /// The checks at sampling time t_k, which is also sub-step s = 0 of its
    /// interval: returns the (4g) and (4f) counts of t_k, one per AGV too
    /// close to another AGV and to an obstacle.
    pub(crate) fn sampling_time(&mut self, states: &[AgvState]) -> (u64, u64) {
        for (p, state) in self.positions.iter_mut().zip(states) {
            *p = state.pose.position;
        }
        let mut obstacle = 0;
        for agv in 0..states.len() {
            let p = self.positions[agv];
            let fast = self.map.obstacle_distance(p);
            self.fast_at_sampling[agv] = fast;
            let hit = self.hits_obstacle_at(p, fast);
            self.hit_at_sampling[agv] = hit;
            obstacle += u64::from(hit);
        }
        let agv = self.sweep();
        self.seen.agv_violations_substep += agv;
        self.seen.obstacle_violations_substep += obstacle;
        (agv, obstacle)
    }

    /// The checks at sub-steps s = 1..S-1 of the interval from a sampling
    /// time, every AGV moving from its pose in `states` under its control in
    /// `controls` by the simulator's own [`nav_core::Pose::advance`].
    ///
    /// A check that cannot count a violation nor lower a minimum is skipped,
    /// and so is the position nothing else needs, so that the counts and
    /// minima are bit for bit those of checking every sub-step
    /// (docs/model.md §5, "Separation between sampling times"). An AGV has moved at most
    /// |v|·t from where it was at the sampling time (a chord is no longer
    /// than its arc), so its obstacle check is skipped while the fast
    /// distance there, less that and the error bounds, still clears both
    /// D_hit and the minimum so far ([`Monitor::stays_clear`]); the sweep is
    /// skipped until the first sub-step at which some pair, closing at most
    /// at the sum of its speeds, could come within D_hit or the minimum
    /// ([`Monitor::first_sweep`]).
    pub(crate) fn interval(&mut self, states: &[AgvState], controls: &[Control], dt_s: f64) {
        let parts = f64::from(self.substeps);
        let first_sweep = self.first_sweep(controls, dt_s);
        for s in 1..self.substeps {
            let t_s = f64::from(s) * dt_s / parts;
            let sweep = s >= first_sweep;
            let mut obstacle = 0;
            for (agv, (state, control)) in states.iter().zip(controls).enumerate() {
                let hit = if control.v == 0.0 {
                    // `advance` would give this very position (plus ±0).
                    self.positions[agv] = state.pose.position;
                    self.hit_at_sampling[agv]
                } else {
                    let clear = self.stays_clear(agv, control.v.abs() * t_s);
                    if clear && !sweep {
                        continue;
                    }
                    let p = state.pose.advance(*control, t_s).position;
                    self.positions[agv] = p;
                    !clear && self.hits_obstacle(p)
                };
                obstacle += u64::from(hit);
            }
            if sweep {
                self.seen.agv_violations_substep += self.sweep();
            }
            self.seen.obstacle_violations_substep += obstacle;
        }
    }

    /// Whether AGV `agv`, `travelled` m at most from where it was at the
    /// sampling time, is sure to pass [`Monitor::hits_obstacle`] without a
    /// count, an exact query or a new minimum. The exact distance is
    /// 1-Lipschitz in position and each fast distance within the bound of
    /// the exact one: three bounds link the fast distance there to the one
    /// at the sampling time, and a fourth covers the rounding of the two
    /// exact distances (a map's bound covers its own rounding). A NaN
    /// anywhere answers false.
    fn stays_clear(&self, agv: usize, travelled: f64) -> bool {
        let low = self.fast_at_sampling[agv] - 4.0 * self.bound_m - travelled - ROUNDING_M;
        low >= self.hit_m.max(self.seen.min_obstacle_distance_m)
    }

    /// The first sub-step of the interval at which the sweep could mark an
    /// AGV or lower the minimum AGV distance, `self.substeps` when none can.
    ///
    /// `positions` and `order` are those of the sampling time's sweep. Two
    /// AGVs at speeds v_a and v_b are, t into the interval, at least their
    /// distance then less (|v_a| + |v_b|)·t apart; a pair is harmless at
    /// sub-step s while that stays at least max(D_hit, minimum so far). The
    /// minimum only falls through the sweeps that follow, which makes the
    /// answer more cautious, never less.
    fn first_sweep(&self, controls: &[Control], dt_s: f64) -> u32 {
        let parts = f64::from(self.substeps);
        let w = self.hit_m.max(self.seen.min_agv_distance_m);
        let top = controls.iter().fold(0.0f64, |m, c| m.max(c.v.abs()));
        // Pairs this far apart in x stay harmless the whole interval.
        let cut = w + 2.0 * top * dt_s + ROUNDING_M;
        let mut first = self.substeps;
        for (rank, &a) in self.order.iter().enumerate() {
            let p = self.positions[a];
            for &b in &self.order[rank + 1..] {
                let q = self.positions[b];
                if q.x - p.x >= cut {
                    break;
                }
                let slack = p.distance(q) - w - ROUNDING_M;
                let closing = controls[a].v.abs() + controls[b].v.abs();
                // Written so that a NaN makes the pair matter from s = 1.
                let mut s = 1;
                while s < first && closing * (f64::from(s) * dt_s / parts) <= slack {
                    s += 1;
                }
                first = s;
                if first == 1 {
                    return 1;
                }
            }
        }
        first
    }

    pub(crate) fn finish(self) -> Separation {
        self.seen
    }

    /// Whether `p` is nearer than D_hit to an obstacle, taking its distance
    /// into the minimum. The fast field settles both unless its value lies
    /// within its error bound of D_hit or of the minimum so far: only then is
    /// the exact distance asked for, so the count and the minimum are those of
    /// exact distances.
    fn hits_obstacle(&mut self, p: DVec2) -> bool {
        let fast = self.map.obstacle_distance(p);
        self.hits_obstacle_at(p, fast)
    }

    /// [`Monitor::hits_obstacle`] with the fast distance at `p` known.
    fn hits_obstacle_at(&mut self, p: DVec2, fast: f64) -> bool {
        let (low, high) = (fast - self.bound_m, fast + self.bound_m);
        let min = &mut self.seen.min_obstacle_distance_m;
        // Written so that a NaN distance or bound asks for the exact distance.
        if low >= *min && (low >= self.hit_m || high < self.hit_m) {
            return high < self.hit_m;
        }
        let exact = self.map.exact_obstacle_distance(p);
        *min = min.min(exact);
        exact < self.hit_m
    }

    /// Marks in `crowded` every AGV nearer than D_hit to another at the
    /// current `positions`, lowers the minimum AGV distance, and returns how
    /// many are marked.
    ///
    /// Sort and sweep along x: a pair whose x differ by at least
    /// w = max(D_hit, minimum so far) can neither be a violation nor lower the
    /// minimum, because the computed distance is never below the computed
    /// |Δx| (sqrt(fl(Δx²)) = |Δx| in binary floating point unless Δx² underflows,
    /// below 1e-154 m, and adding fl(Δy²) ≥ 0 cannot lower it). The pairs
    /// within w in x are measured with the same `distance` an all-pairs loop
    /// uses, so counts and minimum are bit-identical to that loop's.
    fn sweep(&mut self) -> u64 {
        let (positions, crowded) = (&self.positions, &mut self.crowded);
        self.order
            .sort_by(|&a, &b| positions[a].x.total_cmp(&positions[b].x));
        crowded.fill(false);
        let min = &mut self.seen.min_agv_distance_m;
        for (rank, &a) in self.order.iter().enumerate() {
            let p = positions[a];
            for &b in &self.order[rank + 1..] {
                let q = positions[b];
                if q.x - p.x >= self.hit_m.max(*min) {
                    break;
                }
                let d = p.distance(q);
                if d < self.hit_m {
                    crowded[a] = true;
                    crowded[b] = true;
                }
                *min = min.min(d);
            }
        }
        crowded.iter().map(|&c| u64::from(c)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nav_core::raster::RasterPlanningMap;
    use nav_core::{Cell, GridGeometry, MapError};
    use proptest::prelude::*;
    use qosnav_fixtures::doubles::FieldMap;
    use qosnav_fixtures::pillar::PillarMap;

    /// Position (k, 0) has the fast distance `fast[k]` and the exact one
    /// `exact[k]`; the bound is whatever the test says it is.
    #[derive(Debug)]
    struct Table {
        geometry: GridGeometry,
        fast: Vec<f64>,
        exact: Vec<f64>,
        bound_m: f64,
    }

    impl PlanningMap for Table {
        fn geometry(&self) -> &GridGeometry {
            &self.geometry
        }
        fn free_mask(&self) -> &[bool] {
            &[]
        }
        fn nearest_free(&self, _: DVec2) -> Result<Cell, MapError> {
            Err(MapError::NoFreeCell)
        }
        fn obstacle_distance(&self, p: DVec2) -> f64 {
            self.fast[p.x as usize]
        }
        fn distance_error_bound_m(&self) -> f64 {
            self.bound_m
        }
        fn exact_obstacle_distance(&self, p: DVec2) -> f64 {
            self.exact[p.x as usize]
        }
    }

    /// The interval's checks at every sub-step, every AGV: what
    /// [`Monitor::interval`] must equal bit for bit.
    fn interval_unskipped(
        monitor: &mut Monitor<'_>,
        states: &[AgvState],
        controls: &[Control],
        dt_s: f64,
    ) {
        let parts = f64::from(monitor.substeps);
        for s in 1..monitor.substeps {
            let t_s = f64::from(s) * dt_s / parts;
            let mut obstacle = 0;
            for (agv, (state, control)) in states.iter().zip(controls).enumerate() {
                let p = state.pose.advance(*control, t_s).position;
                monitor.positions[agv] = p;
                obstacle += u64::from(monitor.hits_obstacle(p));
            }
            monitor.seen.agv_violations_substep += monitor.sweep();
            monitor.seen.obstacle_violations_substep += obstacle;
        }
    }

    fn seen_bits(s: &Separation) -> [u64; 4] {
        [
            s.min_agv_distance_m.to_bits(),
            s.min_obstacle_distance_m.to_bits(),
            s.agv_violations_substep,
            s.obstacle_violations_substep,
        ]
    }

    fn open_map() -> RasterPlanningMap {
        let g = GridGeometry::new(10.0, 10.0, 0.5).unwrap();
        RasterPlanningMap::new(g, vec![false; g.len()], 0.0)
    }

    proptest! {
        // On a 0.25 m lattice many pairs lie exactly D_hit = 1 m apart in x,
        // or in all: the sweep's cut-off and the strict < meet there.
        #[test]
        fn the_sweep_finds_what_all_pairs_find(
            cells in prop::collection::vec((0u8..40, 0u8..40), 2..24),
            min_before in prop::sample::select(vec![f64::INFINITY, 0.5, 1.0, 3.0]),
        ) {
            let map = open_map();
            let mut monitor = Monitor::new(&map, 1.0, 1, cells.len());
            monitor.seen.min_agv_distance_m = min_before;
            for (p, &(i, j)) in monitor.positions.iter_mut().zip(&cells) {
                *p = DVec2::new(f64::from(i), f64::from(j)) * 0.25;
            }
            let marked = monitor.sweep();
            let at = &monitor.positions;
            let mut min = min_before;
            for (a, &p) in at.iter().enumerate() {
                let crowded = at
                    .iter()
                    .enumerate()
                    .any(|(b, &q)| a != b && p.distance(q) < 1.0);
                prop_assert_eq!(monitor.crowded[a], crowded, "AGV {}", a);
                for &q in &at[a + 1..] {
                    min = min.min(p.distance(q));
                }
            }
            prop_assert_eq!(marked, monitor.crowded.iter().filter(|&&c| c).count() as u64);
            prop_assert_eq!(monitor.seen.min_agv_distance_m, min);
        }

        // AGVs crowded around a pillar, at speeds that bring pairs and
        // pillar within D_hit and back out within a few intervals, on an
        // exact map and on one whose fast distance has a coarse error bound.
        #[test]
        fn skipped_checks_change_nothing(
            start in prop::collection::vec((0.0..7.0f64, 0.0..7.0f64, -3.2..3.2f64), 2..7),
            controls in prop::collection::vec(
                prop::collection::vec((prop_oneof![Just(0.0), -1.0..1.0f64], -0.7..0.7f64), 7),
                1..6,
            ),
            interpolated in any::<bool>(),
        ) {
            let g = GridGeometry::new(7.0, 7.0, 0.5).unwrap();
            let pillars = PillarMap::new(g, vec![(DVec2::new(3.5, 3.5), 0.6)]);
            let field = FieldMap::new(PillarMap::new(g, vec![(DVec2::new(3.5, 3.5), 0.6)]));
            let map: &dyn PlanningMap = if interpolated { &field } else { &pillars };
            let mut states: Vec<AgvState> = start
                .iter()
                .map(|&(x, y, theta)| AgvState {
                    pose: nav_core::Pose::new(x, y, theta),
                    control: Control::default(),
                })
                .collect();
            let n = states.len();
            let (mut skipping, mut every) = (Monitor::new(map, 1.0, 10, n), Monitor::new(map, 1.0, 10, n));
            for step in &controls {
                let u: Vec<Control> = step[..n].iter().map(|&(v, omega)| Control { v, omega }).collect();
                prop_assert_eq!(skipping.sampling_time(&states), every.sampling_time(&states));
                skipping.interval(&states, &u, 1.0);
                interval_unskipped(&mut every, &states, &u, 1.0);
                prop_assert_eq!(seen_bits(&skipping.seen), seen_bits(&every.seen));
                for (state, &control) in states.iter_mut().zip(&u) {
                    state.pose = state.pose.advance(control, 1.0);
                    state.control = control;
                }
            }
        }

        // Fast distances anywhere within the bound of the exact ones, in any
        // order: the count and the minimum are those of the exact distances.
        #[test]
        fn obstacle_checks_are_those_of_exact_distances(
            samples in prop::collection::vec((0.0..4.0f64, -1.0..=1.0f64), 1..300),
            bound_m in prop::sample::select(vec![0.0, 0.05, 0.7, 2.0]),
            hit_m in prop::sample::select(vec![0.0, 1.0, 2.5]),
        ) {
            let map = Table {
                geometry: GridGeometry::new(1.0, 1.0, 0.5).unwrap(),
                fast: samples.iter().map(|&(e, u)| e + u * bound_m).collect(),
                exact: samples.iter().map(|&(e, _)| e).collect(),
                bound_m,
            };
            let mut monitor = Monitor::new(&map, hit_m, 1, 1);
            for (k, &(exact, _)) in samples.iter().enumerate() {
                let hit = monitor.hits_obstacle(DVec2::new(k as f64, 0.0));
                prop_assert_eq!(hit, exact < hit_m, "sample {}", k);
            }
            let min = samples.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
            prop_assert_eq!(monitor.finish().min_obstacle_distance_m, min);
        }
    }
}
