use std::cmp::Ordering;

use nav_core::{AgvState, Control, DVec2, LocalPlanner, PlanningMap, Pose};

use crate::config::{DwaConfig, DwaError, MAX_HORIZON_STEPS, MAX_SAMPLES};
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
}

impl Dwa {
    /// A planner with a validated configuration.
    pub fn new(config: DwaConfig) -> Result<Self, DwaError> {
        config.validate()?;
        Ok(Self { config })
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
        self.scan(me, fleet, target, map, false, visit).map(|_| ())
    }

    /// The candidate of eq. (12): the maximum of [`Candidate::preference`]
    /// over the window.
    ///
    /// It equals the maximum over [`Dwa::evaluate`], but skips the
    /// obstacle-distance query of every candidate that would lose even with
    /// stob = 1, which is most of them.
    pub fn best(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
    ) -> Result<Candidate, DwaError> {
        self.scan(me, fleet, target, map, true, |_| {})
    }

    /// The shared engine of [`Dwa::best`] and [`Dwa::for_each_candidate`].
    ///
    /// Eq. (9) is linear in v at a fixed ω: the displacement after k·Δt is
    /// v times that at unit speed. So [`Pose::advance`] runs once per ω sample
    /// and step k (not per candidate), and the other AGVs are predicted once
    /// per decision; the candidate loop is then plain arithmetic.
    fn scan(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
        prune: bool,
        mut visit: impl FnMut(&Candidate),
    ) -> Result<Candidate, DwaError> {
        let cfg = &self.config;
        let state = fleet.get(me).ok_or(DwaError::NoSuchAgv {
            me,
            len: fleet.len(),
        })?;
        if let Some(agv) = fleet.iter().position(|s| !is_finite(s)) {
            return Err(DwaError::NonFiniteState { agv });
        }
        if !target.is_finite() {
            return Err(DwaError::NonFiniteTarget(target));
        }

        let window = self.window(state.control);
        let (n_omega, n_v) = (window.omega_samples(), window.v_samples());
        let dt = cfg.sampling_time_s;
        let horizon = cfg.horizon_steps;
        let here = state.pose.position;
        let heading = Pose {
            position: DVec2::ZERO,
            theta: state.pose.theta,
        };
        let unit_step = |omega: f64, k: usize| {
            heading
                .advance(Control { v: 1.0, omega }, k as f64 * dt)
                .position
        };

        let mut v_of = [0.0; MAX_SAMPLES];
        for (b, v) in v_of.iter_mut().take(n_v).enumerate() {
            *v = window.v(b);
        }
        let mut omega_of = [0.0; MAX_SAMPLES];
        let mut first_step = [DVec2::ZERO; MAX_SAMPLES];
        // The denominator of eq. (11a) needs every sample before any prog;
        // the nearest sample seeds the pruned search with a strong candidate.
        let to_target = here - target;
        let (mut d2_max, mut d2_min, mut nearest) = (0.0f64, f64::INFINITY, (0, 0));
        for a in 0..n_omega {
            omega_of[a] = window.omega(a);
            first_step[a] = unit_step(omega_of[a], 1);
            for (b, &v) in v_of[..n_v].iter().enumerate() {
                let d2 = (to_target + v * first_step[a]).length_squared();
                d2_max = d2_max.max(d2);
                if d2 < d2_min {
                    (d2_min, nearest) = (d2, (a, b));
                }
            }
        }
        let d_max = d2_max.sqrt();

        // u_i(t) - u_j(t + kΔt) for every other AGV j, k-major, so that the
        // separation at step k is this plus v times the unit step.
        let others = fleet.len() - 1;
        let needed = others * horizon;
        let mut on_stack = [DVec2::ZERO; OTHERS_ON_STACK];
        let mut on_heap = Vec::new();
        let relative: &mut [DVec2] = if needed <= OTHERS_ON_STACK {
            &mut on_stack[..needed]
        } else {
            on_heap.resize(needed, DVec2::ZERO);
            &mut on_heap
        };
        for (slot, other) in fleet
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != me)
            .map(|(_, s)| s)
            .enumerate()
        {
            for k in 0..horizon {
                let ahead = other.pose.advance(other.control, (k + 1) as f64 * dt);
                relative[k * others + slot] = here - ahead.position;
            }
        }
        let relative = &*relative;

        let mut steps = [DVec2::ZERO; MAX_HORIZON_STEPS];
        let fill_steps = |a: usize, steps: &mut [DVec2; MAX_HORIZON_STEPS]| {
            steps[0] = first_step[a];
            for (k, step) in steps.iter_mut().enumerate().take(horizon).skip(1) {
                *step = unit_step(omega_of[a], k + 1);
            }
        };
        // The candidate (a, b), or None when pruning shows it cannot beat `best`.
        let score = |a: usize,
                     b: usize,
                     steps: &[DVec2; MAX_HORIZON_STEPS],
                     best: Option<&Candidate>|
         -> Option<Candidate> {
            let v = v_of[b];
            let step = steps[0];
            let d = (to_target + v * step).length();
            let prog = if d_max > 0.0 { -d / d_max } else { 0.0 };
            let dyob = if others == 0 {
                1.0
            } else {
                let mut m2 = f64::INFINITY;
                for (k, step_k) in steps[..horizon].iter().enumerate() {
                    let mine = v * *step_k;
                    for r in &relative[k * others..(k + 1) * others] {
                        m2 = m2.min((*r + mine).length_squared());
                    }
                }
                (m2.sqrt() / cfg.safe_distance_m).min(1.0)
            };
            let combine = |stob: f64| cfg.alpha * prog + cfg.beta * stob + cfg.epsilon * dyob;
            // Rounding is monotone, so combine(1) bounds every combine(stob ≤ 1).
            if best.is_some_and(|best| combine(1.0) < best.score) {
                return None;
            }
            let position = here + v * step;
            let clearance = map.obstacle_distance(position);
            // An unknown (NaN) distance is treated as touching an obstacle.
            let stob = if clearance.is_nan() {
                0.0
            } else {
                (clearance / cfg.safe_distance_m).clamp(0.0, 1.0)
            };
            Some(Candidate {
                control: Control {
                    v,
                    omega: omega_of[a],
                },
                position,
                prog,
                stob,
                dyob,
                score: combine(stob),
            })
        };

        let mut best: Option<Candidate> = None;
        if prune {
            fill_steps(nearest.0, &mut steps);
            best = score(nearest.0, nearest.1, &steps, None);
        }
        for a in 0..n_omega {
            fill_steps(a, &mut steps);
            for b in 0..n_v {
                if prune && (a, b) == nearest {
                    continue;
                }
                let bound = if prune { best.as_ref() } else { None };
                if let Some(c) = score(a, b, &steps, bound) {
                    visit(&c);
                    if best
                        .as_ref()
                        .is_none_or(|b| c.preference(b) == Ordering::Greater)
                    {
                        best = Some(c);
                    }
                }
            }
        }
        Ok(best.expect("a window has at least 2 x 2 samples"))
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
