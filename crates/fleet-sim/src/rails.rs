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
    /// fraction of the limits a speed zone allows along the run.
    pub(crate) fn control(
        &self,
        state: &AgvState,
        limits: &MotionLimits,
        dt: f64,
        speed: f64,
        place: impl Fn(Vertex) -> DVec2,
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
            // The AGV stands at `at` (it stops wherever the way turns).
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
        let v = (moving + dv)
            .min((limits.max_speed_mps * speed).max(moving - dv))
            .min(speed_within(room, dv, dt))
            .max(moving - dv)
            .max(0.0);
        Control {
            v: if forwards { v } else { -v },
            omega: 0.0,
        }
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
                let u = rail.control(&state, &limits, dt, 1.0, place);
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
