use std::cmp::Ordering;

use nav_core::{AgvState, Control, DVec2, LocalPlanner, MotionLimits, PlanningMap, Pose};

use crate::config::{DwaConfig, DwaError};
use crate::limits::{MAX_HORIZON_STEPS, MAX_SAMPLES};
use crate::safety::Rule;
use crate::window::Window;

/// Predictions of the other AGVs kept on the stack: 21 other AGVs at K = 3.
/// A larger fleet still works, with one allocation per decision.
const OTHERS_ON_STACK: usize = 64;

/// One control of the window with the terms of eqs. (10)-(11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub control: Control,
    /// u(t + Δt): the position after holding `control` for one sampling time.
    pub position: DVec2,
    /// Eq. (11a), in [-1, 0].
    pub prog: f64,
    /// Eq. (11b), in [0, 1].
    pub stob: f64,
    /// Eq. (11c), in [0, 1]; 1 when the AGV is alone.
    pub dyob: f64,
    /// G = α·prog + β·stob + ε·dyob, eq. (10).
    pub score: f64,
}

impl Candidate {
    /// The planner's total order on candidates; `Greater` means `self` is
    /// preferred. Higher score first; among equal scores the larger v (make
    /// progress rather than wait or reverse), then the smaller |ω| (turn
    /// least), then the smaller ω, so that equal scores never leave the choice
    /// to the order of evaluation.
    pub fn preference(&self, other: &Candidate) -> Ordering {
        let (a, b) = (self.control, other.control);
        self.score
            .total_cmp(&other.score)
            .then(a.v.total_cmp(&b.v))
            .then(b.omega.abs().total_cmp(&a.omega.abs()))
            .then(b.omega.total_cmp(&a.omega))
    }
}

/// The Dynamic Window Approach of eqs. (9)-(12).
///
/// Immutable once built: one planner serves every AGV and every thread.
#[derive(Clone, Debug)]
pub struct Dwa {
    config: DwaConfig,
    /// The safety filter's rule, or why the limits allow none.
    rule: Result<Rule, DwaError>,
}

impl Dwa {
    /// A planner with a validated configuration.
    pub fn new(config: DwaConfig) -> Result<Self, DwaError> {
        config.validate()?;
        Ok(Self {
            config,
            rule: Rule::new(&config),
        })
    }

    pub fn config(&self) -> &DwaConfig {
        &self.config
    }

    /// The dynamic window reachable from `current`, the control applied over
    /// the previous sampling time.
    pub fn window(&self, current: Control) -> Window {
        let c = &self.config;
        Window::new(
            &c.limits,
            c.sampling_time_s,
            current,
            c.v_samples,
            c.omega_samples,
        )
    }

    /// The window of an AGV in `state` on `map`: [`Dwa::window`], within
    /// the limits of the speed zone it is in or will reach braking
    /// (docs/model.md §4, "Speed zones").
    pub fn window_on(&self, state: &AgvState, map: &dyn PlanningMap) -> Window {
        let c = &self.config;
        let factor = if map.has_speed_zones() {
            zone_factor(state, &c.limits, c.sampling_time_s, map)
        } else {
            1.0
        };
        if factor < 1.0 {
            Window::capped(
                &c.limits,
                c.sampling_time_s,
                state.control,
                factor,
                c.v_samples,
                c.omega_samples,
            )
        } else {
            self.window(state.control)
        }
    }

    /// Every candidate of AGV `me`'s window, scored, in the order of
    /// [`Window::controls`] (ω outer, v inner).
    pub fn evaluate(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
    ) -> Result<Vec<Candidate>, DwaError> {
        let mut out = Vec::with_capacity(self.config.v_samples * self.config.omega_samples);
        self.for_each_candidate(me, fleet, target, map, |c| out.push(*c))?;
        Ok(out)
    }

    /// [`Dwa::evaluate`] without the allocation: `visit` sees every candidate.
    pub fn for_each_candidate(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
        visit: impl FnMut(&Candidate),
    ) -> Result<(), DwaError> {
        check_query(me, fleet, target)?;
        self.scan(me, fleet, target, map, false, |_| true, visit);
        Ok(())
    }

    /// The candidate of eq. (12): the maximum of [`Candidate::preference`]
    /// over the window; with [`DwaConfig::safety_filter`], over the
    /// candidates the filter admits ([`Dwa::best_admissible`]), or the
    /// window's brake ([`Window::brake`], scored like any control) when it
    /// admits none.
    ///
    /// It equals the maximum over [`Dwa::evaluate`] (filtered), but skips the
    /// obstacle-distance query of every candidate that would lose even with
    /// stob = 1, which is most of them.
    pub fn best(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
    ) -> Result<Candidate, DwaError> {
        if self.config.safety_filter {
            return self.filtered(me, fleet, target, map).map(|(c, _)| c);
        }
        check_query(me, fleet, target)?;
        Ok(self.scan(me, fleet, target, map, true, |_| true, |_| {}).0)
    }

    /// The best candidate the safety filter admits, None when it admits
    /// none: what [`Dwa::best`] returns with the filter on, but found
    /// whatever [`DwaConfig::safety_filter`] says.
    pub fn best_admissible(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
    ) -> Result<Option<Candidate>, DwaError> {
        let (c, admitted) = self.filtered(me, fleet, target, map)?;
        Ok(admitted.then_some(c))
    }

    /// Whether the safety filter admits `control` for AGV `me` of `fleet`:
    /// held for one sampling time and then braked as hard as the window
    /// allows, it keeps D_hit + margin from obstacles and from where every
    /// other AGV can be (the rule of "Safety filter" in the crate
    /// documentation). Any control can be asked about, in the window or not;
    /// a NaN one is not admitted.
    pub fn admissible(
        &self,
        me: usize,
        fleet: &[AgvState],
        control: Control,
        map: &dyn PlanningMap,
    ) -> Result<bool, DwaError> {
        check_query(me, fleet, DVec2::ZERO)?;
        let rule = self.rule.as_ref().map_err(Clone::clone)?;
        Ok(rule.with(me, fleet, map, Some(control), |s| s.admits(control)))
    }

    /// The best admitted candidate and true, or the brake and false.
    fn filtered(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
    ) -> Result<(Candidate, bool), DwaError> {
        check_query(me, fleet, target)?;
        let rule = self.rule.as_ref().map_err(Clone::clone)?;
        Ok(rule.with(me, fleet, map, None, |safety| {
            let admit = |c: &Candidate| safety.admits(c.control);
            self.scan(me, fleet, target, map, true, admit, |_| {})
        }))
    }

    /// The shared engine of [`Dwa::best`] and [`Dwa::for_each_candidate`]:
    /// every candidate with `prune` false, else only those that might win,
    /// of a query [`check_query`] has passed. The result is the best
    /// candidate `admit` accepts and true, or the brake and false when it
    /// accepts none.
    ///
    /// `admit` is asked only about a candidate that would otherwise become
    /// the best so far: pruning against an admitted best stays sound, since
    /// whatever cannot beat it cannot be the best admitted either.
    #[allow(clippy::too_many_arguments)]
    fn scan(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
        prune: bool,
        mut admit: impl FnMut(&Candidate) -> bool,
        mut visit: impl FnMut(&Candidate),
    ) -> (Candidate, bool) {
        let needed = (fleet.len() - 1) * self.config.horizon_steps;
        let mut on_stack = [DVec2::ZERO; OTHERS_ON_STACK];
        let mut on_heap = Vec::new();
        let relative: &mut [DVec2] = if needed <= OTHERS_ON_STACK {
            &mut on_stack[..needed]
        } else {
            on_heap.resize(needed, DVec2::ZERO);
            &mut on_heap
        };
        let scene = Scene::new(self, me, fleet, target, map, relative);

        let mut best: Option<Candidate> = None;
        let mut row = Row::default();
        if prune {
            let (a, b) = scene.nearest;
            best = scene
                .candidate(a, b, &mut row, None)
                .scored()
                .filter(&mut admit);
        }
        for a in 0..scene.n_omega {
            if prune && best.as_ref().is_some_and(|c| scene.row_loses(a, c.score)) {
                continue;
            }
            // Whether the run of candidate `b` is done: it and the rest of
            // its run lose, whatever is found later.
            let mut take = |b: usize| {
                if prune && (a, b) == scene.nearest {
                    return false;
                }
                let beat = if prune {
                    best.as_ref().map(|c| c.score)
                } else {
                    None
                };
                match scene.candidate(a, b, &mut row, beat) {
                    Assessed::Scored(c) => {
                        visit(&c);
                        if best
                            .as_ref()
                            .is_none_or(|b| c.preference(b) == Ordering::Greater)
                            && admit(&c)
                        {
                            best = Some(c);
                        }
                        false
                    }
                    Assessed::Loses => false,
                    Assessed::Hopeless => true,
                }
            };
            if prune {
                // Along a row the distance to the target is convex in v, least
                // at `nearest_v`: going outwards from there on either side it
                // only grows, so once a candidate is hopeless (its prog bound
                // loses by more than rounding) so is the rest of its side.
                let split = (0..scene.n_v)
                    .find(|&b| scene.v_of[b] > scene.nearest_v[a])
                    .unwrap_or(scene.n_v);
                for b in (0..split).rev() {
                    if take(b) {
                        break;
                    }
                }
                for b in split..scene.n_v {
                    if take(b) {
                        break;
                    }
                }
            } else {
                for b in 0..scene.n_v {
                    take(b);
                }
            }
        }
        match best {
            Some(c) => (c, true),
            None => (scene.brake_candidate(), false),
        }
    }
}

/// Spacing of the probes of [`zone_factor`] along the heading, m: finer
/// than any zone a costmap draws at Nav2's usual 0.05 m resolution matters
/// for.
const ZONE_PROBE_M: f64 = 0.05;

/// The smallest speed factor at the AGV's position and along its heading
/// up to the distance it covers holding its speed for a sampling time and
/// then braking fully: Nav2's speed filter with its path lookahead, the
/// heading standing for the path (docs/model.md §4, "Speed zones").
fn zone_factor(state: &AgvState, limits: &MotionLimits, dt_s: f64, map: &dyn PlanningMap) -> f64 {
    let p = state.pose.position;
    let v = state.control.v;
    let reach = v.abs() * dt_s + v * v / (2.0 * limits.max_accel_mps2);
    let ahead = DVec2::from_angle(state.pose.theta) * v.signum();
    // A probe per ZONE_PROBE_M, at most 256 (12.8 m, beyond any braking
    // distance of a scenario's limits).
    let probes = ((reach / ZONE_PROBE_M).ceil() as usize).min(256);
    (1..=probes)
        .map(|k| map.speed_factor(p + ahead * (reach * k as f64 / probes as f64)))
        .fold(map.speed_factor(p), f64::min)
}

/// The checks every query passes before a decision: `me` in the fleet, every
/// state and the target finite.
fn check_query(me: usize, fleet: &[AgvState], target: DVec2) -> Result<(), DwaError> {
    if me >= fleet.len() {
        return Err(DwaError::NoSuchAgv {
            me,
            len: fleet.len(),
        });
    }
    if let Some(agv) = fleet.iter().position(|s| !is_finite(s)) {
        return Err(DwaError::NonFiniteState { agv });
    }
    if !target.is_finite() {
        return Err(DwaError::NonFiniteTarget(target));
    }
    Ok(())
}

/// What one decision computes once, before the candidate loop.
///
/// Eq. (9) is linear in v at a fixed ω: the displacement after k·Δt is v
/// times that at unit speed. So [`Pose::advance`] runs once per ω sample (not
/// per candidate), later steps follow by [`chain`], the other AGVs are
/// predicted once per decision, and a candidate costs plain arithmetic plus,
/// if it might win, one map query.
struct Scene<'a> {
    config: &'a DwaConfig,
    map: &'a dyn PlanningMap,
    here: DVec2,
    /// This AGV's heading, placed at the origin: advancing it at unit speed
    /// gives the displacement per m/s.
    heading: Pose,
    to_target: DVec2,
    /// The denominator of eq. (11a).
    d_max: f64,
    n_v: usize,
    n_omega: usize,
    v_of: [f64; MAX_SAMPLES],
    omega_of: [f64; MAX_SAMPLES],
    /// Displacement per m/s after one sampling time, per ω sample.
    first_step: [DVec2; MAX_SAMPLES],
    /// Per ω sample, the speed in the window whose position is nearest the
    /// target (the row's vertex, clamped): where its best prog is.
    nearest_v: [f64; MAX_SAMPLES],
    /// u_i(t) - u_j(t + kΔt) for the other AGVs j, k-major, so that the
    /// separation at step k is this plus v times the unit-speed step.
    relative: &'a [DVec2],
    others: usize,
    /// The sample nearest the target: a strong first candidate to prune with.
    nearest: (usize, usize),
    /// The window's brake, the control of last resort.
    brake: Control,
}

/// The unit-speed steps k = 1..K of one ω sample, computed on first use:
/// only dyob needs k > 1, and pruning often settles a whole row without it.
struct Row {
    filled: Option<usize>,
    steps: [DVec2; MAX_HORIZON_STEPS],
}

impl Default for Row {
    fn default() -> Self {
        Self {
            filled: None,
            steps: [DVec2::ZERO; MAX_HORIZON_STEPS],
        }
    }
}

impl<'a> Scene<'a> {
    fn new(
        dwa: &'a Dwa,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &'a dyn PlanningMap,
        relative: &'a mut [DVec2],
    ) -> Self {
        let config = &dwa.config;
        let state = fleet[me];
        let window = dwa.window_on(&state, map);
        let here = state.pose.position;
        let mut scene = Scene {
            config,
            map,
            here,
            heading: Pose {
                position: DVec2::ZERO,
                theta: state.pose.theta,
            },
            to_target: here - target,
            d_max: 0.0,
            n_v: window.v_samples(),
            n_omega: window.omega_samples(),
            v_of: [0.0; MAX_SAMPLES],
            omega_of: [0.0; MAX_SAMPLES],
            first_step: [DVec2::ZERO; MAX_SAMPLES],
            nearest_v: [0.0; MAX_SAMPLES],
            relative: &[],
            others: fleet.len() - 1,
            nearest: (0, 0),
            brake: window.brake(),
        };
        for b in 0..scene.n_v {
            scene.v_of[b] = window.v(b);
        }
        // Eq. (11a) normalises by the farthest sample, so it comes before any
        // prog. Along a row (fixed ω) the squared distance is a convex
        // quadratic in v: the farthest sample is an end of the row, and the
        // nearest, which only seeds the pruning, is the one nearest the vertex.
        let (mut d2_max, mut d2_min) = (0.0f64, f64::INFINITY);
        let (v_lo, v_hi) = window.v_range();
        let last = scene.n_v - 1;
        for a in 0..scene.n_omega {
            scene.omega_of[a] = window.omega(a);
            let step = scene.unit_step(a);
            scene.first_step[a] = step;
            let d2 = |b: usize| (scene.to_target + scene.v_of[b] * step).length_squared();
            d2_max = d2_max.max(d2(0)).max(d2(last));
            let ee = step.length_squared();
            let vertex = if ee > 0.0 {
                -scene.to_target.dot(step) / ee
            } else {
                v_lo
            };
            // max/min rather than clamp: no panic path, whatever the input.
            scene.nearest_v[a] = vertex.max(v_lo).min(v_hi);
            let b = if ee > 0.0 && v_hi > v_lo {
                let f = (vertex - v_lo) / (v_hi - v_lo) * last as f64;
                // Rounded by truncating f + 1/2 (`round` is a library call
                // on baseline x86-64, a twentieth of a decision): halves and
                // rounding at the edges may land a sample off, which only
                // changes the seed of the pruning, never the choice.
                (((f + 0.5).max(0.0)) as usize).min(last)
            } else {
                0
            };
            if d2(b) < d2_min {
                (d2_min, scene.nearest) = (d2(b), (a, b));
            }
        }
        scene.d_max = d2_max.sqrt();

        let (dt, horizon, others) = (config.sampling_time_s, config.horizon_steps, scene.others);
        for (slot, other) in fleet
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != me)
            .map(|(_, s)| s)
            .enumerate()
        {
            let first = other.pose.advance(other.control, dt).position - other.pose.position;
            let mut moved = [DVec2::ZERO; MAX_HORIZON_STEPS];
            chain(first, other.control.omega * dt, &mut moved[..horizon]);
            for (k, m) in moved[..horizon].iter().enumerate() {
                relative[k * others + slot] = here - (other.pose.position + *m);
            }
        }
        scene.relative = relative;
        scene
    }

    /// Displacement per m/s after one sampling time at ω sample `a`.
    fn unit_step(&self, a: usize) -> DVec2 {
        self.unit_step_at(self.omega_of[a])
    }

    /// Displacement per m/s after one sampling time at yaw rate `omega`.
    fn unit_step_at(&self, omega: f64) -> DVec2 {
        let control = Control { v: 1.0, omega };
        self.heading
            .advance(control, self.config.sampling_time_s)
            .position
    }

    /// The unit-speed displacements after 1..=K sampling times at ω sample `a`.
    fn steps<'r>(&self, a: usize, row: &'r mut Row) -> &'r [DVec2] {
        let horizon = self.config.horizon_steps;
        if row.filled != Some(a) {
            let turn = self.omega_of[a] * self.config.sampling_time_s;
            chain(self.first_step[a], turn, &mut row.steps[..horizon]);
            row.filled = Some(a);
        }
        &row.steps[..horizon]
    }

    /// Whether no candidate of ω sample `a` can beat the score `beat`: G
    /// with stob and dyob at their cap 1 and prog at the row's best, that
    /// of the point of the row's segment of positions nearest the target,
    /// loses by more than rounding. Each candidate of the row would then
    /// lose the first test of [`Scene::assess`], so skipping the row skips
    /// only what that test would have skipped (α, β, ε ≥ 0, validated).
    fn row_loses(&self, a: usize, beat: f64) -> bool {
        let c = self.config;
        let d = (self.to_target + self.nearest_v[a] * self.first_step[a]).length();
        let prog = if self.d_max > 0.0 {
            (-d / self.d_max).max(-1.0)
        } else {
            0.0
        };
        let bound = c.alpha * prog + c.beta + c.epsilon;
        // Far above the rounding of d and prog at any scale of G; a NaN
        // anywhere compares false and keeps the row.
        let margin = 1e-9 * (c.alpha + c.beta + c.epsilon + 1.0);
        bound + margin < beat
    }

    /// Candidate (ω sample `a`, v sample `b`) scored, or why it cannot beat
    /// the score `beat` (a tie still can, by the tie-break order).
    fn candidate(&self, a: usize, b: usize, row: &mut Row, beat: Option<f64>) -> Assessed {
        let control = Control {
            v: self.v_of[b],
            omega: self.omega_of[a],
        };
        self.assess(control, self.first_step[a], || self.steps(a, row), beat)
    }

    /// The window's brake scored like a sample: it is one whenever the
    /// window holds v = 0 and ω = 0 on its grid, and scored afresh otherwise.
    fn brake_candidate(&self) -> Candidate {
        let omega = self.brake.omega;
        let first = self.unit_step_at(omega);
        let mut row = Row::default();
        let horizon = self.config.horizon_steps;
        chain(
            first,
            omega * self.config.sampling_time_s,
            &mut row.steps[..horizon],
        );
        match self.assess(self.brake, first, || &row.steps[..horizon], None) {
            Assessed::Scored(c) => c,
            _ => unreachable!("a candidate with no score to beat is always scored"),
        }
    }

    /// `control` (whose displacement per m/s after one sampling time is
    /// `step`, and after 1..=K sampling times `steps()`) scored, or why it
    /// cannot beat the score `beat`.
    ///
    /// G is non-decreasing in stob and dyob (β, ε ≥ 0) and rounding is
    /// monotone, so G with either term replaced by its cap 1 bounds the true
    /// G: dyob and the map query are skipped as soon as the bound loses.
    fn assess<'r>(
        &self,
        control: Control,
        step: DVec2,
        steps: impl FnOnce() -> &'r [DVec2],
        beat: Option<f64>,
    ) -> Assessed {
        let c = self.config;
        let v = control.v;
        let d = (self.to_target + v * step).length();
        // The clamp only absorbs rounding: d_max is the largest d in exact
        // arithmetic, but was evaluated at the ends of the rows only.
        let prog = if self.d_max > 0.0 {
            (-d / self.d_max).max(-1.0)
        } else {
            0.0
        };
        let g = |stob: f64, dyob: f64| c.alpha * prog + c.beta * stob + c.epsilon * dyob;
        let loses = |bound: f64| beat.is_some_and(|s| bound < s);
        let bound = g(1.0, 1.0);
        if loses(bound) {
            // Far above the rounding of d and prog at any scale of G, as in
            // `row_loses`; a NaN compares false and is only `Loses`.
            let margin = 1e-9 * (c.alpha + c.beta + c.epsilon + 1.0);
            return if loses(bound + margin) {
                Assessed::Hopeless
            } else {
                Assessed::Loses
            };
        }
        let dyob = if self.others == 0 {
            1.0
        } else {
            let mut m2 = f64::INFINITY;
            for (k, step_k) in steps().iter().enumerate() {
                let mine = v * *step_k;
                for r in &self.relative[k * self.others..(k + 1) * self.others] {
                    m2 = m2.min((*r + mine).length_squared());
                }
            }
            (m2.sqrt() / c.safe_distance_m).min(1.0)
        };
        if loses(g(1.0, dyob)) {
            return Assessed::Loses;
        }
        let position = self.here + v * step;
        let clearance = self.map.obstacle_distance(position);
        // An unknown (NaN) distance counts as touching an obstacle.
        let stob = if clearance.is_nan() {
            0.0
        } else {
            (clearance / c.safe_distance_m).clamp(0.0, 1.0)
        };
        Assessed::Scored(Candidate {
            control,
            position,
            prog,
            stob,
            dyob,
            score: g(stob, dyob),
        })
    }
}

/// What [`Scene::assess`] makes of a candidate.
enum Assessed {
    Scored(Candidate),
    /// It cannot beat the score it was asked to.
    Loses,
    /// Even with stob and dyob at their cap, its G loses by more than
    /// rounding: so does that of every candidate of its row farther from
    /// the row's vertex on its side (prog only falls there), against this
    /// score or any higher one found later.
    Hopeless,
}

impl Assessed {
    fn scored(self) -> Option<Candidate> {
        match self {
            Assessed::Scored(c) => Some(c),
            _ => None,
        }
    }
}

/// Fills `out[k]` with the displacement after k + 1 sampling times at a
/// constant control, from `first`, the displacement of the first one, and
/// `turn`, the heading change per sampling time ω·Δt.
///
/// A constant control repeats one rigid motion: each arc is the previous one
/// turned by ω·Δt. That costs one sin_cos for all K steps, where advancing
/// by k·Δt afresh would cost two transcendental calls per step.
fn chain(first: DVec2, turn: f64, out: &mut [DVec2]) {
    let rotation = DVec2::from_angle(turn);
    let (mut arc, mut total) = (first, DVec2::ZERO);
    for slot in out {
        total += arc;
        *slot = total;
        arc = rotation.rotate(arc);
    }
}

fn is_finite(s: &AgvState) -> bool {
    s.pose.position.is_finite()
        && s.pose.theta.is_finite()
        && s.control.v.is_finite()
        && s.control.omega.is_finite()
}

impl LocalPlanner for Dwa {
    fn sampling_time_s(&self) -> f64 {
        self.config.sampling_time_s
    }

    /// [`Dwa::best`]'s control. On input it cannot plan from (no such AGV,
    /// a NaN anywhere) it brakes as hard as the window allows, the one
    /// choice that is always safe, rather than panic.
    fn decide(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
    ) -> Control {
        match self.best(me, fleet, target, map) {
            Ok(c) => c.control,
            Err(_) => fleet
                .get(me)
                .map_or(Control::default(), |s| self.window(s.control).brake()),
        }
    }
}
