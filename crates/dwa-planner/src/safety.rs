//! The safety filter of docs/model.md §4 ("Safety filter"): whether a control
//! keeps this AGV brake-safe against obstacles and every other AGV. The rule
//! and the proof of what it guarantees are in the crate documentation; the
//! names below follow it.

use std::convert::Infallible;
use std::ops::ControlFlow;

use nav_core::{AgvState, Control, DVec2, MotionLimits, PlanningMap, Pose};

use crate::config::{DwaConfig, DwaError};
use crate::window::{Window, brake_from, braking};

/// Added to every threshold: the filter predicts the simulator's arcs with
/// the same [`Pose::advance`] but in another order of operations, which
/// moves a position by ~1e-15 m; this keeps such noise from turning a
/// distance exactly at the threshold into a violation.
const ROUNDING_M: f64 = 1e-9;

/// Other AGVs whose envelopes are kept on the stack.
const OTHERS_ON_STACK: usize = 16;

/// Envelope points kept on the stack: three other AGVs within reach at the
/// paper's limits and 10 sub-steps (61 points each).
const POINTS_ON_STACK: usize = 192;

/// A list that lives on the stack up to `N` items and moves to the heap
/// beyond, so that a decision allocates only for crowds it was not sized for.
#[derive(Debug)]
struct Scratch<T, const N: usize> {
    stack: [T; N],
    len: usize,
    heap: Vec<T>,
}

impl<T: Copy + Default, const N: usize> Scratch<T, N> {
    fn new() -> Self {
        Self {
            stack: [T::default(); N],
            len: 0,
            heap: Vec::new(),
        }
    }

    fn len(&self) -> usize {
        self.len
    }

    fn push(&mut self, item: T) {
        if self.len < N && self.heap.is_empty() {
            self.stack[self.len] = item;
        } else {
            if self.heap.is_empty() {
                self.heap.extend_from_slice(&self.stack[..self.len]);
            }
            self.heap.push(item);
        }
        self.len += 1;
    }

    fn pop(&mut self) -> Option<T> {
        let last = self.as_slice().last().copied();
        if last.is_some() {
            self.len -= 1;
            self.heap.truncate(self.len);
        }
        last
    }

    fn as_slice(&self) -> &[T] {
        if self.heap.is_empty() {
            &self.stack[..self.len]
        } else {
            &self.heap
        }
    }

    fn as_mut_slice(&mut self) -> &mut [T] {
        if self.heap.is_empty() {
            &mut self.stack[..self.len]
        } else {
            &mut self.heap
        }
    }
}

/// Where an AGV may be at one sub-step: within `radius` of `centre`,
/// having moved at most at `speed` over the sub-step that ends here.
#[derive(Clone, Copy, Debug, Default)]
struct Point {
    centre: DVec2,
    radius: f64,
    speed: f64,
}

/// One sampling time of another AGV's envelope: its window's midpoint and
/// ends, each braked as many times as sampling times have passed.
#[derive(Clone, Copy, Debug)]
struct Spell {
    /// The midpoint control: the centre of the envelope moves with it.
    mid: Control,
    /// The largest |v - v_mid| over the window's controls, so braked.
    dv: f64,
    /// The largest |ω - ω_mid| over the window's controls, so braked.
    domega: f64,
    /// The largest |v| over the window's controls, so braked.
    speed: f64,
}

/// The spells of an AGV whose window is `window`, until every control of it
/// has braked to a stop. Braking is monotone in v and in ω, so the braked
/// ends of the window still bound every braked control of it.
fn spells<'a>(
    limits: &'a MotionLimits,
    dt_s: f64,
    window: &Window,
) -> impl Iterator<Item = Spell> + 'a {
    let ((v_lo, v_hi), (w_lo, w_hi)) = (window.v_range(), window.omega_range());
    let mut lo = Control {
        v: v_lo,
        omega: w_lo,
    };
    let mut hi = Control {
        v: v_hi,
        omega: w_hi,
    };
    let mut mid = Control {
        v: 0.5 * (v_lo + v_hi),
        omega: 0.5 * (w_lo + w_hi),
    };
    std::iter::from_fn(move || {
        if lo.v == 0.0 && hi.v == 0.0 {
            return None;
        }
        let spell = Spell {
            mid,
            dv: (hi.v - mid.v).max(mid.v - lo.v),
            domega: (hi.omega - mid.omega).max(mid.omega - lo.omega),
            speed: lo.v.abs().max(hi.v.abs()),
        };
        [lo, hi, mid] = [lo, hi, mid].map(|c| brake_from(limits, dt_s, c));
        Some(spell)
    })
}

/// The bound R(τ) on the distance between another AGV and the centre of
/// its envelope, and the bound Θ(τ) on their heading difference it rests on.
#[derive(Clone, Copy, Debug, Default)]
struct Spread {
    heading: f64,
    radius: f64,
}

impl Spread {
    /// Over one sub-step of `h` s: |Δθ| grows by at most domega·h, and the
    /// velocities differ by at most dv + |v_mid|·|e(θ) - e(θ_mid)|, with
    /// |e(a) - e(b)| ≤ min(2, |a - b|). Θ is non-decreasing, so its value at
    /// the end of the sub-step bounds the integrand over all of it.
    fn grow(&mut self, spell: &Spell, h: f64) {
        self.heading += spell.domega * h;
        self.radius += h * (spell.dv + spell.mid.v.abs() * self.heading.min(2.0));
    }
}

/// The unit vector of a heading, kept for the next straight arc: braking
/// takes ω to 0 within a step or two, and then every later arc has the same
/// heading.
#[derive(Clone, Copy, Debug, Default)]
struct Course {
    theta: f64,
    unit: DVec2,
}

/// Holds `control` for `dt_s` from `pose`, calling `at` with the position at
/// each of the `substeps` sub-steps (the last is the end of the arc, as
/// [`Pose::advance`] over the whole of `dt_s` computes it for the
/// simulator), and returns the pose at the end unless `at` stops early.
///
/// A constant control repeats one rigid motion: each sub-arc is the one
/// before turned by ω·h, so an arc costs three transcendental calls, not
/// one per sub-step; a straight one (ω = 0) costs none once `course` holds
/// its heading's unit vector.
fn arc<B>(
    pose: Pose,
    control: Control,
    dt_s: f64,
    substeps: usize,
    course: &mut Option<Course>,
    mut at: impl FnMut(DVec2) -> ControlFlow<B>,
) -> ControlFlow<B, Pose> {
    let h = dt_s / substeps as f64;
    let (end, mut piece, turn) = if control.omega == 0.0 {
        let unit = match *course {
            Some(c) if c.theta == pose.theta => c.unit,
            _ => {
                let unit = DVec2::from_angle(pose.theta);
                *course = Some(Course {
                    theta: pose.theta,
                    unit,
                });
                unit
            }
        };
        // Pose::advance at ω = 0 to the last bit: its sinc is exactly 1
        // and its mid-heading θ itself.
        let end = Pose {
            position: pose.position + (control.v * dt_s) * unit,
            theta: pose.theta,
        };
        (end, (control.v * h) * unit, None)
    } else {
        let heading = Pose {
            position: DVec2::ZERO,
            theta: pose.theta,
        };
        let piece = heading.advance(control, h).position;
        let turn = DVec2::from_angle(control.omega * h);
        (pose.advance(control, dt_s), piece, Some(turn))
    };
    let mut position = pose.position;
    for _ in 1..substeps {
        position += piece;
        at(position)?;
        if let Some(turn) = turn {
            piece = turn.rotate(piece);
        }
    }
    at(end.position)?;
    ControlFlow::Continue(end)
}

/// The length of the path of holding `control` and then braking.
fn path_length(limits: &MotionLimits, dt_s: f64, control: Control) -> f64 {
    braking(limits, dt_s, control)
        .map(|c| c.v.abs() * dt_s)
        .sum()
}

/// What a lower bound is about: obstacles, or the other AGV of that index in
/// [`Safety::others`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Constraint {
    Obstacles,
    Other(usize),
}

impl Constraint {
    fn index(self) -> usize {
        match self {
            Constraint::Obstacles => 0,
            Constraint::Other(k) => k + 1,
        }
    }
}

/// The obstacle test of one decision.
#[derive(Clone, Copy, Debug)]
struct Obstacles {
    /// The map's error bound on its fast distance.
    bound: f64,
    /// The fast distance less `bound` at this AGV's position.
    start: f64,
    threshold: f64,
    /// Whether `start` is already below D: the recovery rule.
    breached: bool,
}

/// Another AGV near enough to matter, with its envelope in
/// `Safety::points[start..start + len]`, one point per sub-step.
#[derive(Clone, Copy, Debug, Default)]
struct Other {
    start: usize,
    len: usize,
    /// Sampling times until every control of its window has stopped.
    spells: usize,
    threshold: f64,
}

/// What the filter takes from the planner's configuration, fixed for the
/// planner's life.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rule {
    limits: MotionLimits,
    dt_s: f64,
    substeps: usize,
    /// D_hit + margin.
    hit: f64,
    /// The path length of braking from full speed: no AGV's braking path is
    /// longer.
    longest: f64,
}

impl Rule {
    /// The rule of `config`, or [`DwaError::NoStop`] when its limits cannot
    /// stop an AGV (whatever `config.safety_filter` says).
    pub(crate) fn new(config: &DwaConfig) -> Result<Self, DwaError> {
        config.stop_steps()?;
        let (limits, dt_s) = (config.limits, config.sampling_time_s);
        Ok(Self {
            limits,
            dt_s,
            substeps: config.safety_substeps,
            hit: config.hit_distance_m + config.safety_margin_m,
            longest: path_length(
                &limits,
                dt_s,
                Control {
                    v: limits.max_speed_mps,
                    omega: 0.0,
                },
            ),
        })
    }

    /// Runs `f` with the filter of AGV `me` of a validated query (`me` in
    /// the fleet, every state finite), for the controls of its window and
    /// `also`.
    ///
    /// The envelopes of the other AGVs live in a buffer of this frame, made
    /// only when some other AGV is within reach: most decisions need none.
    pub(crate) fn with<R>(
        &self,
        me: usize,
        fleet: &[AgvState],
        map: &dyn PlanningMap,
        also: Option<Control>,
        f: impl FnOnce(&Safety<'_>) -> R,
    ) -> R {
        let (limits, dt_s) = (&self.limits, self.dt_s);
        let h = dt_s / self.substeps as f64;
        let own = fleet[me];
        let window = Window::new(limits, dt_s, own.control, 2, 2);
        let (v_lo, v_hi) = window.v_range();
        // Braking is odd in v and monotone in |v|: the fastest end has the
        // longest path.
        let mut top = v_lo.abs().max(v_hi.abs());
        let mut reach = path_length(limits, dt_s, Control { v: top, omega: 0.0 });
        if let Some(c) = also {
            top = top.max(c.v.abs());
            reach = reach.max(path_length(limits, dt_s, c));
        }
        let threshold = self.hit + ROUNDING_M;

        // The exact distance is 1-Lipschitz and the fast one within `bound`
        // of it, so no point within `reach` has a fast distance less `bound`
        // below fast - 3·bound - reach: then no control can fail.
        let fast = map.obstacle_distance(own.pose.position);
        let bound = map.distance_error_bound_m();
        let clear = fast - 3.0 * bound - reach - 0.5 * top * h >= threshold;
        let obstacles = (!clear).then_some(Obstacles {
            bound,
            start: fast - bound,
            threshold,
            breached: fast - bound < self.hit,
        });

        // Another AGV matters unless its envelope lies beyond reach. Every
        // point of it is within its centre's path length plus its radius of
        // where the AGV is now; the radius grows by at most 4 times the
        // speed bound (dv ≤ 2·speed, |v_mid| ≤ speed, min(2, Θ) ≤ 2), so
        // 5 times the longest braking path bounds both before the envelope
        // is even summed up.
        let v_max = limits.max_speed_mps;
        let mut near: Scratch<(usize, usize), OTHERS_ON_STACK> = Scratch::new();
        let mut needed = 0;
        for (j, other) in fleet.iter().enumerate().filter(|&(j, _)| j != me) {
            let apart = own.pose.position.distance(other.pose.position);
            let slack = apart - reach - 0.5 * (top + v_max) * h - threshold;
            if slack - 5.0 * self.longest >= 0.0 {
                continue;
            }
            let window = Window::new(limits, dt_s, other.control, 2, 2);
            let (mut spread, mut length, mut count) = (Spread::default(), 0.0, 0);
            for spell in spells(limits, dt_s, &window) {
                for _ in 0..self.substeps {
                    spread.grow(&spell, h);
                }
                length += spell.mid.v.abs() * dt_s;
                count += 1;
            }
            if slack - length - spread.radius >= 0.0 {
                continue;
            }
            near.push((j, count));
            needed += count * self.substeps + 1;
        }

        // This AGV's own envelope (every control of its window, then
        // braking) shows when no control can pass another AGV at all: the
        // common case when two are about to meet, and the dearest, since
        // every candidate would be walked to its refusal.
        let own_envelope = needed > 0 && also.is_none_or(|c| window.contains(c));
        if own_envelope {
            let count = spells(limits, dt_s, &window).count();
            near.push((me, count));
            needed += count * self.substeps + 1;
        }
        let parts = Parts {
            rule: self,
            map,
            pose: own.pose,
            threshold,
            obstacles,
            brake: window.brake(),
            own_envelope,
        };
        if needed == 0 {
            parts.finish(fleet, near.as_slice(), &mut [], f)
        } else if needed <= POINTS_ON_STACK {
            let mut stack = [Point::default(); POINTS_ON_STACK];
            parts.finish(fleet, near.as_slice(), &mut stack[..needed], f)
        } else {
            let mut heap = vec![Point::default(); needed];
            parts.finish(fleet, near.as_slice(), &mut heap, f)
        }
    }
}

/// A filter before its envelopes are written.
struct Parts<'r, 'm> {
    rule: &'r Rule,
    map: &'m dyn PlanningMap,
    pose: Pose,
    threshold: f64,
    obstacles: Option<Obstacles>,
    brake: Control,
    /// Whether the last of the envelopes is this AGV's own.
    own_envelope: bool,
}

impl Parts<'_, '_> {
    /// Writes the envelopes of the AGVs `near` (index in `fleet`, spells;
    /// the last this AGV's own if `own_envelope`) into `points`, relaxes
    /// what is already breached, and runs `f`.
    fn finish<R>(
        self,
        fleet: &[AgvState],
        near: &[(usize, usize)],
        points: &mut [Point],
        f: impl FnOnce(&Safety<'_>) -> R,
    ) -> R {
        let rule = self.rule;
        let (limits, dt_s, substeps) = (&rule.limits, rule.dt_s, rule.substeps);
        let h = dt_s / substeps as f64;
        let mut others: Scratch<Other, OTHERS_ON_STACK> = Scratch::new();
        let mut start = 0;
        for &(j, spells_count) in near {
            let other = fleet[j];
            let len = spells_count * substeps + 1;
            let envelope = &mut points[start..start + len];
            envelope[0] = Point {
                centre: other.pose.position,
                radius: 0.0,
                speed: 0.0,
            };
            let window = Window::new(limits, dt_s, other.control, 2, 2);
            let (mut spread, mut pose, mut course, mut m) =
                (Spread::default(), other.pose, None, 0);
            for spell in spells(limits, dt_s, &window) {
                let ControlFlow::Continue(next) =
                    arc::<Infallible>(pose, spell.mid, dt_s, substeps, &mut course, |centre| {
                        spread.grow(&spell, h);
                        m += 1;
                        envelope[m] = Point {
                            centre,
                            radius: spread.radius,
                            speed: spell.speed,
                        };
                        ControlFlow::Continue(())
                    });
                pose = next;
            }
            others.push(Other {
                start,
                len,
                spells: spells_count,
                threshold: self.threshold,
            });
            start += len;
        }
        let mut own = None;
        if self.own_envelope {
            own = others.pop();
        }
        let points: &[Point] = points;
        let mut obstacles = self.obstacles;

        // Recovery outside the guarantee: a constraint already nearer than
        // D_hit + margin at the decision's start (which brake-safe motion
        // never reaches, but an AGV stopped outside its window can) is
        // relaxed to "no lower than braking reaches", so that the AGVs may
        // part instead of freezing where they are.
        let here = self.pose.position;
        let breached = |o: &Other| here.distance(points[o.start].centre) < rule.hit;
        let obstacle = obstacles.is_some_and(|o| o.breached);
        if obstacle || others.as_slice().iter().any(breached) {
            let mut lowest: Scratch<f64, OTHERS_ON_STACK> = Scratch::new();
            for _ in 0..=others.len() {
                lowest.push(f64::INFINITY);
            }
            let lows = lowest.as_mut_slice();
            let view = self.view(obstacles, others.as_slice(), points);
            let _ = view.walk(self.brake, |c, bound| {
                let low = &mut lows[c.index()];
                *low = low.min(bound);
                ControlFlow::<()>::Continue(())
            });
            if let Some(o) = obstacles.as_mut().filter(|_| obstacle) {
                o.threshold = o.threshold.min(lows[0]);
            }
            for (k, o) in others.as_mut_slice().iter_mut().enumerate() {
                if breached(o) {
                    o.threshold = o.threshold.min(lows[k + 1]);
                }
            }
        }
        let mut safety = self.view(obstacles, others.as_slice(), points);
        if let Some(own) = own {
            let hopeless = |o: &Other| Self::hopeless(self.rule, &own, o, points);
            safety.hopeless = others.as_slice().iter().any(hopeless);
        }
        f(&safety)
    }

    /// Whether no control of this AGV's window can pass `o`: at some
    /// interval of `o`'s envelope, even the farthest this AGV's envelope
    /// (`own`) lets it be from the disc falls short, whatever its speed over
    /// the interval. Every control's horizon with `o` reaches the end of
    /// `o`'s envelope, so every control fails there.
    fn hopeless(rule: &Rule, own: &Other, o: &Other, points: &[Point]) -> bool {
        let h = rule.dt_s / rule.substeps as f64;
        let at = |e: &Other, m: usize| points[e.start + m.min(e.len - 1)];
        let farthest = |m: usize| {
            let (mine, theirs) = (at(own, m), at(o, m));
            mine.centre.distance(theirs.centre) + mine.radius - theirs.radius
        };
        (1..=rule.substeps * o.spells.max(1)).any(|m| {
            let theirs = if m < o.len { at(o, m).speed } else { 0.0 };
            0.5 * (farthest(m - 1) + farthest(m)) - 0.5 * theirs * h < o.threshold
        })
    }

    fn view<'a>(
        &'a self,
        obstacles: Option<Obstacles>,
        others: &'a [Other],
        points: &'a [Point],
    ) -> Safety<'a> {
        let rule = self.rule;
        Safety {
            limits: rule.limits,
            dt_s: rule.dt_s,
            substeps: rule.substeps,
            map: self.map,
            pose: self.pose,
            obstacles,
            others,
            points,
            hopeless: false,
        }
    }
}

/// The safety filter of one decision of one AGV: the envelopes of the other
/// AGVs within reach, computed once, and the test of any control.
pub(crate) struct Safety<'a> {
    limits: MotionLimits,
    dt_s: f64,
    substeps: usize,
    map: &'a dyn PlanningMap,
    pose: Pose,
    /// None when no control can come near an obstacle.
    obstacles: Option<Obstacles>,
    others: &'a [Other],
    points: &'a [Point],
    /// Some other AGV no control can pass: every control is refused.
    hopeless: bool,
}

impl Safety<'_> {
    /// Whether `control`, held for one sampling time and then braked as hard
    /// as the window allows, keeps every lower bound at its threshold.
    pub(crate) fn admits(&self, control: Control) -> bool {
        if self.hopeless || !(control.v.is_finite() && control.omega.is_finite()) {
            return false;
        }
        if self.obstacles.is_none() && self.others.is_empty() {
            return true;
        }
        let others = self.others;
        let threshold = |c: Constraint| match c {
            Constraint::Obstacles => self.obstacles.map_or(f64::NEG_INFINITY, |o| o.threshold),
            Constraint::Other(k) => others[k].threshold,
        };
        self.walk(control, |c, bound| {
            if bound >= threshold(c) {
                ControlFlow::Continue(())
            } else {
                ControlFlow::Break(())
            }
        })
        .is_continue()
    }

    /// Walks the motion of holding `control` and then braking, sub-step by
    /// sub-step, and hands `judge` the lower bound of every constraint over
    /// every sub-step interval (the rule of the crate documentation); stops
    /// at the first `judge` that breaks.
    ///
    /// Over an interval of `h` s a distance that changes at most at speed s
    /// stays at least the mean of its ends less s·h/2, so the bound covers
    /// the whole arc, not only the sub-steps.
    fn walk(
        &self,
        control: Control,
        mut judge: impl FnMut(Constraint, f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let (limits, dt_s, substeps) = (&self.limits, self.dt_s, self.substeps);
        let h = dt_s / substeps as f64;
        let (own_steps, length) = braking(limits, dt_s, control)
            .fold((0, 0.0), |(n, l), c| (n + 1, l + c.v.abs() * dt_s));
        let top = control.v.abs();
        let (others, points) = (self.others, self.points);
        let here = self.pose.position;
        // Per other AGV: the gap at the last sub-step, and the last sub-step
        // of the pair's horizon (until both have stopped, at least one).
        let mut gaps: Scratch<(f64, usize), OTHERS_ON_STACK> = Scratch::new();
        for o in others {
            let end = substeps * o.spells.max(own_steps).max(1);
            gaps.push((here.distance(points[o.start].centre), end));
        }
        let gaps = gaps.as_mut_slice();
        let horizon = others
            .iter()
            .map(|o| o.spells)
            .fold(own_steps, usize::max)
            .max(1);

        // Obstacles are judged while this AGV moves, and where it rests: at
        // once if it does not move at all.
        let mut obstacles = self.obstacles.map(|o| (o, o.start, length));
        if own_steps == 0
            && let Some((_, start, _)) = obstacles.take()
        {
            judge(Constraint::Obstacles, start)?;
        }

        let mut moves = braking(limits, dt_s, control);
        let (mut pose, mut m, mut course) = (self.pose, 0usize, None);
        for _ in 0..horizon {
            let step = moves.next();
            if step.is_none() {
                obstacles = None;
            }
            let speed = step.map_or(0.0, |c| c.v.abs());
            let mut visit = |p: DVec2| {
                m += 1;
                if let Some((o, last, rest)) = obstacles.as_mut() {
                    let g = self.map.obstacle_distance(p) - o.bound;
                    // The lesser end, not the mean: then every sub-step, and
                    // so where the next decision starts, keeps g itself at
                    // D, and a brake-safe AGV is never taken for a breach.
                    // In a breach, the mean, so that moving away is no worse
                    // than standing still.
                    let end = if o.breached {
                        0.5 * (*last + g)
                    } else {
                        last.min(g)
                    };
                    judge(Constraint::Obstacles, end - 0.5 * speed * h)?;
                    *last = g;
                    *rest -= speed * h;
                    // Every later fast distance less the bound is at least
                    // g - 2·bound - (path still to go): the rest passes.
                    if g - 2.0 * o.bound - *rest - 0.5 * top * h >= o.threshold {
                        obstacles = None;
                    }
                }
                for (k, (o, (last, end))) in others.iter().zip(gaps.iter_mut()).enumerate() {
                    if m > *end {
                        continue;
                    }
                    // Past its envelope the other AGV rests at its last disc.
                    let (point, theirs) = if m < o.len {
                        let point = points[o.start + m];
                        (point, point.speed)
                    } else {
                        (points[o.start + o.len - 1], 0.0)
                    };
                    let gap = p.distance(point.centre) - point.radius;
                    judge(
                        Constraint::Other(k),
                        0.5 * (*last + gap) - 0.5 * (speed + theirs) * h,
                    )?;
                    *last = gap;
                }
                ControlFlow::Continue(())
            };
            match step {
                Some(c) => pose = arc(pose, c, dt_s, substeps, &mut course, &mut visit)?,
                None => {
                    for _ in 0..substeps {
                        visit(pose.position)?;
                    }
                }
            }
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const L: MotionLimits = MotionLimits::PAPER;

    fn state(x: f64, y: f64, theta: f64, v: f64, omega: f64) -> AgvState {
        AgvState {
            pose: Pose::new(x, y, theta),
            control: Control { v, omega },
        }
    }

    #[test]
    fn arc_visits_the_sub_steps_of_eq9() {
        let pose = Pose::new(1.0, -2.0, 0.7);
        let control = Control {
            v: 0.8,
            omega: -0.5,
        };
        let mut seen = Vec::new();
        let ControlFlow::Continue(end) = arc::<Infallible>(pose, control, 1.5, 7, &mut None, |p| {
            seen.push(p);
            ControlFlow::Continue(())
        });
        assert_eq!(end, pose.advance(control, 1.5));
        assert_eq!(seen.len(), 7);
        for (k, p) in seen.iter().enumerate() {
            let want = pose.advance(control, 1.5 * (k + 1) as f64 / 7.0).position;
            assert!(p.distance(want) < 1e-14, "sub-step {k}: {p} vs {want}");
        }
        // It stops where the visitor does.
        let mut calls = 0;
        let stopped = arc(pose, control, 1.0, 10, &mut None, |_| {
            calls += 1;
            if calls == 3 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        assert_eq!((stopped, calls), (ControlFlow::Break(()), 3));
    }

    #[test]
    fn spells_brake_the_window_to_a_stop() {
        // At full speed straight on: v in [0.8, 1], ω in [-Ω, Ω].
        let w = Window::new(&L, 1.0, Control { v: 1.0, omega: 0.0 }, 2, 2);
        let all: Vec<Spell> = spells(&L, 1.0, &w).collect();
        // The fastest end moves for 1.0, 0.8, 0.6, 0.4, 0.2 and a rounding
        // residue (see `window::moving_steps`).
        assert_eq!(all.len(), 6);
        assert!((all[0].mid.v - 0.9).abs() < 1e-15 && all[0].mid.omega == 0.0);
        assert!((all[0].dv - 0.1).abs() < 1e-15 && all[0].speed == 1.0);
        assert_eq!(all[0].domega, L.max_yaw_rate_radps);
        // One braking step takes any |ω| ≤ Ω = A^ω·Δt to 0.
        assert!(
            all[1..]
                .iter()
                .all(|s| s.domega == 0.0 && s.mid.omega == 0.0)
        );
        assert!((all[1].speed - 0.8).abs() < 1e-15);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The envelope's discs hold the other AGV under every control of its
        /// window followed by braking, at every sub-step, and its speed bound
        /// holds: what the proof needs of it.
        #[test]
        fn the_envelope_holds_every_control_of_the_window(
            theta in -4.0..4.0f64,
            v0 in -1.0..1.0f64,
            w0 in -0.698..0.698f64,
            pick in (0.0..=1.0f64, 0.0..=1.0f64),
            dt in 0.3..1.5f64,
            substeps in 1..12usize,
            accel in (0.1..0.6f64, 0.2..1.5f64),
        ) {
            let limits = MotionLimits { max_accel_mps2: accel.0, max_yaw_accel_radps2: accel.1, ..L };
            let other = state(3.0, -1.0, theta, v0, w0);
            let config = DwaConfig {
                limits,
                sampling_time_s: dt,
                safety_substeps: substeps,
                safety_filter: true,
                ..DwaConfig::default()
            };
            prop_assume!(config.validate().is_ok());
            let map = nav_core::raster::RasterPlanningMap::new(
                nav_core::GridGeometry::new(4.0, 4.0, 1.0).expect("valid geometry"),
                vec![false; 16],
                0.0,
            );
            // This AGV on top of the other, so the envelope is never skipped.
            let fleet = [state(3.0, -1.0, 0.0, 0.0, 0.0), other];
            let rule = Rule::new(&config).expect("valid limits");
            let (others, points) =
                rule.with(0, &fleet, &map, None, |s| (s.others.to_vec(), s.points.to_vec()));
            prop_assert_eq!(others.len(), 1);
            let envelope = &points[others[0].start..others[0].start + others[0].len];

            let window = Window::new(&limits, dt, other.control, 2, 2);
            let ((v_lo, v_hi), (w_lo, w_hi)) = (window.v_range(), window.omega_range());
            let w = Control {
                v: v_lo + pick.0 * (v_hi - v_lo),
                omega: w_lo + pick.1 * (w_hi - w_lo),
            };
            let mut pose = other.pose;
            let mut m = 0;
            for c in braking(&limits, dt, w) {
                for k in 1..=substeps {
                    m += 1;
                    let p = pose.advance(c, dt * k as f64 / substeps as f64).position;
                    prop_assert!(m < envelope.len(), "the envelope ends before the AGV stops");
                    let e = envelope[m];
                    prop_assert!(p.distance(e.centre) <= e.radius + 1e-9,
                        "sub-step {}: {} is {} from {}, radius {}", m, p, p.distance(e.centre), e.centre, e.radius);
                    prop_assert!(c.v.abs() <= e.speed + 1e-12);
                }
                pose = pose.advance(c, dt);
            }
            // Where the AGV rests, the last disc holds it.
            let last = envelope[envelope.len() - 1];
            prop_assert!(pose.position.distance(last.centre) <= last.radius + 1e-9);
        }
    }
}
