//! Exact execution of the coordinator's moves (docs/model.md §5, "Driving
//! the roadmap"): each AGV drives the roadmap's straight edges and turns only
//! on the spot at a vertex, with controls inside the dynamic window of eqs.
//! (2a)-(2d), so that it is always on an edge it holds, or past the release
//! distance of the vertex it left.
//!
//! Controls are held for Δt and the unicycle integrates them exactly, so a
//! control with ω = 0 moves the AGV along its heading and one with v = 0
//! turns it where it stands: neither leaves the edge.

use lifelong::Vertex;
use nav_core::{AgvState, Control, DVec2, MotionLimits};
use std::collections::VecDeque;

/// Headings closer than this (rad) count as the same: edges this nearly in
/// line are driven through without stopping, and a turn this near its end is
/// done.
const ALIGNED_RAD: f64 = 1e-9;

/// How near a vertex counts as on it, m. A landing step ends on the vertex
/// to f64 rounding; a looser tolerance would take an AGV as arrived while a
/// last, tiny step (of the room's own rounding, say 10⁻⁷ m) is still due, and
/// its stop would then leave the window by that much.
const REACHED_M: f64 = 1e-9;

/// Speeds up to this (m/s) are rounding, not motion: what a landing step's
/// speed leaves after braking by A^v·Δt.
const MOVING_MPS: f64 = 1e-9;

/// The distance covered from speed `v`, held for `dt`, then lowered by
/// `dv` every `dt` down to 0: dt·Σ_k max(v − k·dv, 0). What a control of
/// speed `v` commits the AGV to before it can stand still. [`speed_within`]
/// is its inverse, in closed form; this is its definition, for the tests.
#[cfg(test)]
fn braking_distance(v: f64, dv: f64, dt: f64) -> f64 {
    if v <= 0.0 {
        return 0.0;
    }
    // The terms v, v − dv, …, v − m·dv ≥ 0.
    let m = (v / dv).floor();
    dt * ((m + 1.0) * v - dv * m * (m + 1.0) / 2.0)
}

/// The largest speed whose [`braking_distance`] is at most `room` (0 for no
/// room): B is linear between multiples of `dv`, and B(m·dv) = dt·dv·m(m+1)/2.
pub(crate) fn speed_within(room: f64, dv: f64, dt: f64) -> f64 {
    if room <= 0.0 {
        return 0.0;
    }
    let unit = dt * dv;
    let mut m = ((-1.0 + (1.0 + 8.0 * room / unit).sqrt()) / 2.0).floor();
    // The square root may round across a whole number either way.
    while m > 0.0 && unit * m * (m + 1.0) / 2.0 > room {
        m -= 1.0;
    }
    while unit * (m + 1.0) * (m + 2.0) / 2.0 <= room {
        m += 1.0;
    }
    (room / dt + dv * m * (m + 1.0) / 2.0) / (m + 1.0)
}

/// The angle from `from` to `to`, wrapped into (−π, π].
fn wrapped(angle: f64) -> f64 {
    let a = angle.rem_euclid(std::f64::consts::TAU);
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else {
        a
    }
}

/// One AGV on the roadmap: the vertex it last stood on or passed, and the
/// vertices it has still to pass, the last the head it holds (or none).
#[derive(Clone, Debug)]
pub(crate) struct Rail {
    at: Vertex,
    ahead: VecDeque<Vertex>,
}

impl Rail {
    pub(crate) fn new(at: Vertex) -> Self {
        Self {
            at,
            ahead: VecDeque::new(),
        }
    }

    /// The vertex the AGV last stood on or passed.
    pub(crate) fn at(&self) -> Vertex {
        self.at
    }

    /// How many vertices the AGV has still to pass.
    pub(crate) fn remaining(&self) -> usize {
        self.ahead.len()
    }

    /// The vertex the AGV drives to next, if it moves.
    pub(crate) fn next(&self) -> Option<Vertex> {
        self.ahead.front().copied()
    }

    /// The last vertex it is to reach: its head, or where it is.
    pub(crate) fn last(&self) -> Vertex {
        self.ahead.back().copied().unwrap_or(self.at)
    }

    /// The vertex `v` is added to the way, a neighbour of the last.
    pub(crate) fn push(&mut self, v: Vertex) {
        self.ahead.push_back(v);
    }

    /// How far `position` is along the edge from `at` to the next vertex.
    pub(crate) fn progress_m(&self, position: DVec2, place: impl Fn(Vertex) -> DVec2) -> f64 {
        match self.next() {
            Some(next) => {
                let (a, b) = (place(self.at), place(next));
                let length = a.distance(b);
                if length > 0.0 {
                    (position - a).dot(b - a) / length
                } else {
                    0.0
                }
            }
            None => 0.0,
        }
    }

    /// The vertices still to pass, in order.
    pub(crate) fn ahead(&self) -> impl Iterator<Item = Vertex> + '_ {
        self.ahead.iter().copied()
    }

    /// How far `position` has still to drive along the way to its last
    /// vertex: the rest of the edge it is on and every edge after it.
    pub(crate) fn left_m(&self, position: DVec2, place: impl Fn(Vertex) -> DVec2) -> f64 {
        let Some(next) = self.next() else {
            return 0.0;
        };
        let first = place(self.at).distance(place(next)) - self.progress_m(position, &place);
        let rest: f64 = (self.ahead.iter().zip(self.ahead.iter().skip(1)))
            .map(|(&a, &b)| place(a).distance(place(b)))
            .sum();
        first.max(0.0) + rest
    }

    /// Moves `at` on past every vertex that `position` has reached (to within
    /// [`REACHED_M`]: the steps land on a vertex up to rounding).
    pub(crate) fn pass(&mut self, position: DVec2, place: impl Fn(Vertex) -> DVec2) {
        while let Some(next) = self.next() {
            let length = place(self.at).distance(place(next));
            if self.progress_m(position, &place) < length - REACHED_M {
                break;
            }
            self.at = next;
            self.ahead.pop_front();
        }
    }

    /// The control over the next Δt for the AGV in `state`: on the spot
    /// towards the next edge's heading when it is not along it (it is then
    /// standing at `at`), else along the edge as fast as the window allows
    /// while it can still stop at the end of the straight run it holds: the
    /// last vertex, or the first one where the way turns. `speed` is the
    /// fraction of the limits a speed zone allows along the run. Where the
    /// way turns at a vertex whose `corner` (u, w, x) is above 0, the AGV
    /// may instead drive an arc tangent to both edges, starting at most that
    /// far before w (docs/model.md §5, "Rounded corners").
    pub(crate) fn control(
        &self,
        state: &AgvState,
        limits: &MotionLimits,
        dt: f64,
        speed: f64,
        place: impl Fn(Vertex) -> DVec2,
        corner: impl Fn(Vertex, Vertex, Vertex) -> f64,
    ) -> Control {
        let (dv, dw) = (limits.max_accel_mps2 * dt, limits.max_yaw_accel_radps2 * dt);
        // Standing still is reached within the window: the AGV lands with
        // |v| ≤ A^v·Δt and ends a turn with |ω| ≤ A^ω·Δt, so this is (0, 0).
        let brake = |x: f64, step: f64| (x.abs() - step).max(0.0).copysign(x);
        let Some(next) = self.next() else {
            return Control {
                v: brake(state.control.v, dv),
                omega: brake(state.control.omega, dw),
            };
        };
        let (from, to) = (place(self.at), place(next));
        let heading = (to - from).y.atan2((to - from).x);
        let previous = state.control;
        // In an arc (only arcs move and turn at once; a turn on the spot
        // may keep a speed of rounding, 10⁻¹⁶ m/s, from its landing): the
        // same control until the AGV is along the edge after the corner.
        if previous.v.abs() > MOVING_MPS && previous.omega != 0.0 {
            let path = state.pose.theta
                + if previous.v < 0.0 {
                    std::f64::consts::PI
                } else {
                    0.0
                };
            // Before the AGV passes the corner's vertex it has turned past
            // its edge's heading (the rest of the turn has the other sign);
            // after, the rest is to the edge it is on.
            let rest = wrapped(heading - path);
            let rest = if rest.abs() <= ALIGNED_RAD || rest * previous.omega > 0.0 {
                rest
            } else {
                match self.ahead.get(1) {
                    Some(&after) => {
                        let d = place(after) - to;
                        wrapped(d.y.atan2(d.x) - path)
                    }
                    None => 0.0,
                }
            };
            if rest.abs() > ALIGNED_RAD && rest * previous.omega > 0.0 {
                return previous;
            }
        }
        // An edge is driven forwards or backwards, whichever needs the
        // smaller turn (at most 90°), as the window's −V ≤ v allows. While
        // the AGV turns towards one, that one stays the nearer.
        let off = wrapped(heading - state.pose.theta).abs();
        let forwards = off <= std::f64::consts::FRAC_PI_2;
        let body = if forwards {
            heading
        } else {
            heading + std::f64::consts::PI
        };
        let turn = wrapped(body - state.pose.theta);
        if turn.abs() > ALIGNED_RAD {
            // The AGV stands at `at` (it stops wherever the way turns and
            // no arc starts).
            let cap = limits.max_yaw_rate_radps;
            // The rate towards the turn, signed: a turn that follows one the
            // other way starts from where that one ended (at most A^ω·Δt).
            let spinning = previous.omega * turn.signum();
            let w = (spinning + dw)
                .min(cap * speed)
                .min(speed_within(turn.abs(), dw, dt))
                .max(spinning - dw);
            return Control {
                v: brake(previous.v, dv),
                omega: w * turn.signum(),
            };
        }
        // The straight run: from the AGV to the first turn of the way.
        let mut room = (to - state.pose.position).dot((to - from).normalize_or_zero());
        let mut last = to;
        for &v in self.ahead.iter().skip(1) {
            let p = place(v);
            let h = (p - last).y.atan2((p - last).x);
            if wrapped(h - heading).abs() > ALIGNED_RAD {
                break;
            }
            room += last.distance(p);
            last = p;
        }
        // The speed along the way, signed: after landing on a vertex while
        // driving the other way (a move back along the same line) it starts
        // from minus that landing speed (at most A^v·Δt).
        let moving = if forwards { previous.v } else { -previous.v };
        // An arc starts from a straight drive (ω = 0), so that its rate is
        // one step of the window from the control before.
        let step = Step {
            state,
            limits,
            dt,
            speed,
            place: &place,
            corner: &corner,
        };
        if previous.omega == 0.0
            && let Some(arc) = self.arc(&step, moving)
        {
            return Control {
                v: if forwards { arc.v } else { -arc.v },
                omega: arc.omega,
            };
        }
        let v = (moving + dv)
            .min((limits.max_speed_mps * speed).max(moving - dv))
            .min(speed_within(room, dv, dt))
            .max(moving - dv)
            .max(0.0);
        // The step before a corner: no faster than that, and if it can be,
        // at a speed from which the arc can start at the next step.
        let v = if previous.omega == 0.0 {
            self.approach(&step, moving, v).unwrap_or(v)
        } else {
            v
        };
        Control {
            v: if forwards { v } else { -v },
            omega: 0.0,
        }
    }
}

impl Rail {
    /// The geometry of the corner at the next vertex w, if the way turns
    /// there by a corner the roadmap allows: the distance s still to drive
    /// to w, the turn θ (signed), the corner's length and x.
    fn corner_ahead<P, C>(&self, step: &Step<P, C>) -> Option<(f64, f64, f64, Vertex)>
    where
        P: Fn(Vertex) -> DVec2,
        C: Fn(Vertex, Vertex, Vertex) -> f64,
    {
        let &Step {
            state,
            place,
            corner,
            ..
        } = step;
        let (w, x) = (*self.ahead.front()?, *self.ahead.get(1)?);
        let (pu, pw, px) = (place(self.at), place(w), place(x));
        let (e1, e2) = ((pw - pu).normalize_or_zero(), (px - pw).normalize_or_zero());
        let turn = e1.perp_dot(e2).atan2(e1.dot(e2));
        let length = corner(self.at, w, x);
        (turn.abs() > ALIGNED_RAD && length > 0.0)
            .then(|| ((pw - state.pose.position).dot(e1), turn, length, x))
    }

    /// The fewest steps an arc turning by `turn` may take: its rate within
    /// the limit and one step of the window from 0.
    fn fewest_steps(turn: f64, limits: &MotionLimits, dt: f64, speed: f64) -> u32 {
        let rate = (limits.max_yaw_accel_radps2 * dt).min(limits.max_yaw_rate_radps * speed);
        (turn.abs() / (rate * dt) - 1e-9).ceil().max(1.0) as u32
    }

    /// The fastest speed up to `fastest`, in the window of `moving`, from
    /// which the arc round the corner ahead can start at the next step, or
    /// failing that at the one after (the speed of that step again up to
    /// the fastest that can still stop at w), or failing both no faster
    /// than slowing by A^v·Δt a step reaches the arc's speed at 0.8·ℓ
    /// before w; none if that is no slower than `fastest` or there is no
    /// corner ahead. Every speed returned is at most `fastest`, so the AGV
    /// can still stop at w if no arc starts.
    fn approach<P, C>(&self, step: &Step<P, C>, moving: f64, fastest: f64) -> Option<f64>
    where
        P: Fn(Vertex) -> DVec2,
        C: Fn(Vertex, Vertex, Vertex) -> f64,
    {
        let &Step {
            limits, dt, speed, ..
        } = step;
        let (s, turn, length, _) = self.corner_ahead(step)?;
        let entry = Entry::new(turn, length, limits, dt, speed);
        if let Some(v) = entry.next_step(s, moving, fastest) {
            return Some(v);
        }
        // Two steps ahead: the fastest of a few speeds now from which the
        // next step can reach an arc.
        let dv = limits.max_accel_mps2 * dt;
        let slowest = (moving - dv).max(0.0);
        const TRIES: u32 = 16;
        let two = (0..=TRIES)
            .map(|j| fastest - (fastest - slowest) * f64::from(j) / f64::from(TRIES))
            .filter(|&v| v >= slowest && v * dt < s)
            .find(|&v| {
                let left = s - v * dt;
                let then = (v + dv).min(speed_within(left, dv, dt));
                entry.next_step(left, v, then).is_some()
            });
        if two.is_some() {
            return two;
        }
        // Further out: no faster than braking by A^v·Δt a step reaches the
        // arc's speed at 4/5 of the corner's length before w.
        let target = 0.8 * length;
        let arrive = (entry.c * target / f64::from(entry.first)).min(entry.top);
        let cap = entry.reaching(s - target, arrive);
        (cap < fastest).then(|| cap.max(slowest).min(fastest))
    }

    /// The arc round the next vertex w, if one may start now (docs/model.md
    /// §5, "Rounded corners"): the AGV is along its edge at most the
    /// corner's length s before w, its way goes on from w to x with a turn
    /// θ, and for the fewest steps k (|θ|/k within the rate's limit and
    /// its step) the speed of the arc tangent to both edges at s,
    /// s/tan(|θ|/2)·|θ|/(k·Δt), lies in the window of `moving` and can still
    /// stop within the straight run after the arc. The speed is along the
    /// way (positive), ω the turn's rate, signed.
    fn arc<P, C>(&self, step: &Step<P, C>, moving: f64) -> Option<Control>
    where
        P: Fn(Vertex) -> DVec2,
        C: Fn(Vertex, Vertex, Vertex) -> f64,
    {
        let &Step {
            limits,
            dt,
            speed,
            place,
            ..
        } = step;
        let (s, turn, length, x) = self.corner_ahead(step)?;
        if s <= REACHED_M || s > length {
            return None;
        }
        let (pw, px) = (place(*self.ahead.front()?), place(x));
        let e2 = (px - pw).normalize_or_zero();
        let dv = limits.max_accel_mps2 * dt;
        // The straight run after the arc: from s past w to the next turn.
        let mut room = pw.distance(px) - s;
        let mut last = px;
        for &v in self.ahead.iter().skip(2) {
            let p = place(v);
            if (p - last).normalize_or_zero().perp_dot(e2).abs() > ALIGNED_RAD
                || (p - last).dot(e2) <= 0.0
            {
                break;
            }
            room += last.distance(p);
            last = p;
        }
        let stop = speed_within(room, dv, dt);
        let arc_m = s / (turn.abs() / 2.0).tan() * turn.abs();
        let first = Self::fewest_steps(turn, limits, dt, speed);
        for k in first..first + 64 {
            let v = arc_m / (f64::from(k) * dt);
            if v < moving - dv {
                break;
            }
            if v <= moving + dv && v <= limits.max_speed_mps * speed && v <= stop {
                return Some(Control {
                    v,
                    omega: turn / (f64::from(k) * dt),
                });
            }
        }
        None
    }
}

/// What a control is found from: the AGV's state, the window's limits, Δt,
/// the speed zone's factor, where the vertices are and the corners'
/// lengths.
struct Step<'a, P, C> {
    state: &'a AgvState,
    limits: &'a MotionLimits,
    dt: f64,
    speed: f64,
    place: &'a P,
    corner: &'a C,
}

/// Where an arc round one corner can start: its turn θ, its length L, and
/// the window's limits (docs/model.md §5, "Rounded corners").
struct Entry {
    /// The arc of k steps from s before the vertex drives at c·s/k.
    c: f64,
    length: f64,
    first: u32,
    dv: f64,
    dt: f64,
    top: f64,
}

impl Entry {
    fn new(turn: f64, length: f64, limits: &MotionLimits, dt: f64, speed: f64) -> Self {
        Self {
            c: turn.abs() / (turn.abs() / 2.0).tan() / dt,
            length,
            first: Rail::fewest_steps(turn, limits, dt, speed),
            dv: limits.max_accel_mps2 * dt,
            dt,
            top: limits.max_speed_mps * speed,
        }
    }

    /// The largest speed u from which steps slowing by A^v·Δt down to
    /// `arrive` cover at most `room`: (n+1)·u − A^v·Δt·n(n+1)/2, times Δt,
    /// with n = ⌊(u − arrive)/(A^v·Δt)⌋ (0 without room).
    fn reaching(&self, room: f64, arrive: f64) -> f64 {
        let (dv, dt) = (self.dv, self.dt);
        let covered = |u: f64| {
            let n = ((u - arrive) / dv).floor().max(0.0);
            dt * ((n + 1.0) * u - dv * n * (n + 1.0) / 2.0)
        };
        if room <= 0.0 {
            return 0.0;
        }
        // Covered grows with u: bisection over [0, room/Δt + V].
        let (mut lo, mut hi) = (0.0, room / dt + self.top + dv);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if covered(mid) <= room {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// The fastest speed v in [moving − A^v·Δt, fastest] that brings the
    /// AGV from `s` before the vertex to s' = s − v·Δt in (0, L] with some
    /// k whose arc speed c·s'/k is within A^v·Δt of v and at most V.
    fn next_step(&self, s: f64, moving: f64, fastest: f64) -> Option<f64> {
        // A margin of rounding, so that the arc planned is found again.
        let eps = 1e-9;
        let (dv, dt) = (self.dv, self.dt);
        let mut best: Option<f64> = None;
        for k in self.first..self.first + 16 {
            let a = self.c / f64::from(k);
            // a·(s − v·Δt) within dv of v.
            let lo = ((a * s - dv) / (1.0 + a * dt) + eps)
                .max((s - self.length) / dt + eps)
                .max((s - self.top / a) / dt + eps)
                .max(moving - dv)
                .max(0.0);
            let hi = ((a * s + dv) / (1.0 + a * dt) - eps)
                .min((s - 2.0 * REACHED_M) / dt)
                .min(fastest);
            if lo <= hi {
                best = Some(best.map_or(hi, |b| b.max(hi)));
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nav_core::Pose;
    use proptest::prelude::*;

    #[test]
    fn braking_from_full_speed_takes_three_metres() {
        assert!((braking_distance(1.0, 0.2, 1.0) - 3.0).abs() < 1e-12);
        assert!((speed_within(3.0, 0.2, 1.0) - 1.0).abs() < 1e-12);
        assert_eq!(speed_within(0.0, 0.2, 1.0), 0.0);
        // Below one step of braking the AGV lands in one step.
        assert!((speed_within(0.15, 0.2, 1.0) - 0.15).abs() < 1e-12);
    }

    #[test]
    fn what_is_left_of_a_way_is_the_rest_of_its_edge_and_every_edge_after() {
        let points = [DVec2::ZERO, DVec2::new(2.0, 0.0), DVec2::new(2.0, 3.0)];
        let place = |v: Vertex| points[v as usize];
        let mut rail = Rail::new(0);
        assert_eq!(rail.left_m(DVec2::ZERO, place), 0.0);
        rail.push(1);
        rail.push(2);
        assert!((rail.left_m(DVec2::new(0.5, 0.0), place) - 4.5).abs() < 1e-12);
        rail.pass(DVec2::new(2.0, 0.0), place);
        assert_eq!(rail.at(), 1);
        assert!((rail.left_m(DVec2::new(2.0, 1.0), place) - 2.0).abs() < 1e-12);
        assert_eq!(rail.ahead().collect::<Vec<_>>(), [2]);
    }

    /// Drives `points` as one way from rest at the first, heading `theta0`,
    /// every corner allowed `corner` m: the poses at every step, checking
    /// each control against the window of the one before.
    fn drive(points: &[DVec2], theta0: f64, corner: f64) -> Vec<(Pose, Control)> {
        let limits = MotionLimits::PAPER;
        let dt = 1.0;
        let place = |v: Vertex| points[v as usize];
        let mut rail = Rail::new(0);
        for v in 1..points.len() {
            rail.push(v as Vertex);
        }
        let mut state = AgvState {
            pose: Pose {
                position: points[0],
                theta: theta0,
            },
            control: Control::default(),
        };
        let mut seen = Vec::new();
        for _ in 0..2000 {
            rail.pass(state.pose.position, place);
            let u = rail.control(&state, &limits, dt, 1.0, place, |_, _, _| corner);
            let (dv, dw) = (limits.max_accel_mps2 * dt, limits.max_yaw_accel_radps2 * dt);
            assert!(
                (u.v - state.control.v).abs() <= dv + 1e-9,
                "{u:?} after {:?}",
                state.control
            );
            assert!((u.omega - state.control.omega).abs() <= dw + 1e-9);
            assert!(u.v.abs() <= limits.max_speed_mps + 1e-12);
            assert!(u.omega.abs() <= limits.max_yaw_rate_radps + 1e-12);
            state = AgvState {
                pose: state.pose.advance(u, dt),
                control: u,
            };
            seen.push((state.pose, u));
            if rail.next().is_none() && u == Control::default() {
                break;
            }
        }
        seen
    }

    /// The distance from `p` to the polyline `points`, or 0 inside the
    /// triangle of one of its corners of length `corner` (the vertex and
    /// the points that far before and after it).
    fn off_way(p: DVec2, points: &[DVec2], corner: f64) -> f64 {
        let inside = points.windows(3).any(|w| {
            let a = w[1] + (w[0] - w[1]).normalize() * corner;
            let b = w[1] + (w[2] - w[1]).normalize() * corner;
            let side = |o: DVec2, q: DVec2| (q - o).perp_dot(p - o);
            let (s0, s1, s2) = (side(a, w[1]), side(w[1], b), side(b, a));
            (s0 >= -1e-9 && s1 >= -1e-9 && s2 >= -1e-9) || (s0 <= 1e-9 && s1 <= 1e-9 && s2 <= 1e-9)
        });
        if corner > 0.0 && inside {
            return 0.0;
        }
        points
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                p.distance(a + (b - a) * t)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Corners of 16° and 60° each way, driven forwards and backwards, one
    /// after another: each is one arc (no turn on the spot), the AGV stays
    /// on its edges or inside the corners' triangles, and it stops on the
    /// last vertex.
    #[test]
    fn corners_are_driven_as_arcs_forwards_and_backwards() {
        let pi = std::f64::consts::PI;
        for (theta0, turns) in [
            (0.0, [0.28, -0.28]),
            (pi, [0.28, 0.28]),
            (0.0, [-pi / 3.0, pi / 3.0]),
            (pi, [pi / 3.0, pi / 3.0]),
        ] {
            let mut points = vec![DVec2::ZERO, DVec2::new(4.0, 0.0)];
            let mut heading = 0.0f64;
            for turn in turns {
                heading += turn;
                let last = *points.last().unwrap();
                points.push(last + 4.0 * DVec2::new(heading.cos(), heading.sin()));
            }
            let seen = drive(&points, theta0, 0.5);
            let arcs = seen
                .windows(2)
                .filter(|w| w[0].1.omega == 0.0 && w[1].1.v != 0.0 && w[1].1.omega != 0.0)
                .count();
            let spins = seen
                .iter()
                .filter(|(_, u)| u.v == 0.0 && u.omega != 0.0)
                .count();
            assert_eq!((arcs, spins), (2, 0), "{theta0} {turns:?}");
            for (pose, _) in &seen {
                let off = off_way(pose.position, &points, 0.5);
                assert!(
                    off < 1e-6,
                    "{theta0} {turns:?}: {off} m off at {:?}",
                    pose.position
                );
            }
            let last = seen.last().unwrap().0;
            assert!(last.position.distance(*points.last().unwrap()) < 1e-6);
        }
    }

    proptest! {
        /// The speed found is the largest that can still stop in the room.
        #[test]
        fn speed_within_inverts_braking_distance(
            room in 0.0..50.0f64, dv in 0.01..1.0f64, dt in 0.1..2.0f64,
        ) {
            let v = speed_within(room, dv, dt);
            prop_assert!(braking_distance(v, dv, dt) <= room * (1.0 + 1e-12) + 1e-12);
            prop_assert!(braking_distance(v + 1e-6, dv, dt) > room);
        }

        /// Driving a way of in-line and turning edges: every control lies in
        /// the window of the one before, the AGV never leaves the polyline,
        /// and it stops exactly on the last vertex.
        #[test]
        fn a_way_is_driven_inside_the_window_and_on_its_edges(
            turns in proptest::collection::vec((-2.5..2.5f64, 0.5..4.0f64), 1..6),
            theta0 in -3.0..3.0f64,
        ) {
            let limits = MotionLimits::PAPER;
            let dt = 1.0;
            let mut points = vec![DVec2::ZERO];
            let mut heading = 0.0f64;
            for &(turn, length) in &turns {
                // Turns of zero, so that runs in line occur, and of π, so
                // that the way goes back along its line.
                heading += if turn.abs() < 0.5 {
                    0.0
                } else if turn.abs() > 2.2 {
                    std::f64::consts::PI
                } else {
                    turn
                };
                let last = *points.last().unwrap();
                points.push(last + length * DVec2::new(heading.cos(), heading.sin()));
            }
            let place = |v: Vertex| points[v as usize];
            let mut rail = Rail::new(0);
            for v in 1..points.len() {
                rail.push(v as Vertex);
            }
            let mut state = AgvState {
                pose: Pose { position: DVec2::ZERO, theta: theta0 },
                control: Control::default(),
            };
            for _ in 0..2000 {
                rail.pass(state.pose.position, place);
                let u = rail.control(&state, &limits, dt, 1.0, place, |_, _, _| 0.0);
                let (dv, dw) = (limits.max_accel_mps2 * dt, limits.max_yaw_accel_radps2 * dt);
                prop_assert!((u.v - state.control.v).abs() <= dv + 1e-9);
                prop_assert!((u.omega - state.control.omega).abs() <= dw + 1e-9);
                prop_assert!(u.v.abs() <= limits.max_speed_mps + 1e-12);
                prop_assert!(u.omega.abs() <= limits.max_yaw_rate_radps + 1e-12);
                state = AgvState { pose: state.pose.advance(u, dt), control: u };
                let p = state.pose.position;
                let off = points.windows(2).map(|w| {
                    let (a, b) = (w[0], w[1]);
                    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                    p.distance(a + (b - a) * t)
                }).fold(f64::INFINITY, f64::min);
                prop_assert!(off < 1e-6, "{off} m off the way");
                if rail.next().is_none() && u == Control::default() {
                    break;
                }
            }
            prop_assert_eq!(rail.at() as usize, points.len() - 1);
            prop_assert!(state.pose.position.distance(*points.last().unwrap()) < 1e-6);
        }
    }
}
