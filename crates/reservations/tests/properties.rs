//! The table against a brute-force model of docs/model.md §5, "Reservations":
//! every slot of every plan held on its own, footprint cells found by
//! measuring the distance to every cell of the lattice, and queries answered
//! by intersecting the window with every hold of every other agent.

use std::collections::BTreeMap;
use std::f64::consts::FRAC_1_SQRT_2;
use std::ops::ControlFlow;

use nav_core::{AgentId, Cell, GridGeometry, HoldRule, Reservations, Trajectory};
use proptest::prelude::*;
use reservations::ReservationTable;

/// Times come on a quarter-second lattice (and slots of 1/√2 s off it), so
/// that hold ends and window bounds often coincide exactly.
const QUARTER: f64 = 0.25;

#[derive(Clone, Debug)]
enum Op {
    Plan {
        agent: u32,
        start: (u32, u32),
        moves: Vec<u8>,
        t0_q: i32,
        slot_s: f64,
    },
    Stay {
        agent: u32,
        cell: (u32, u32),
        from_q: i32,
    },
    Release {
        agent: u32,
    },
    Prune {
        now_q: i32,
    },
}

/// The 9 moves of the DP, stay first; off the lattice counts as a stay.
fn walk(geometry: &GridGeometry, start: Cell, moves: &[u8]) -> Vec<Cell> {
    let mut cells = vec![start];
    let mut c = start;
    for &m in moves {
        let (di, dj) = (i32::from(m % 3) - 1, i32::from(m / 3 % 3) - 1);
        if let (Some(i), Some(j)) = (c.i.checked_add_signed(di), c.j.checked_add_signed(dj))
            && i < geometry.nx()
            && j < geometry.ny()
        {
            c = Cell::new(i, j);
        }
        cells.push(c);
    }
    cells
}

fn cell_of(geometry: &GridGeometry, (i, j): (u32, u32)) -> Cell {
    Cell::new(i % geometry.nx(), j % geometry.ny())
}

fn trajectory(geometry: &GridGeometry, op: &Op) -> Option<Trajectory> {
    let Op::Plan {
        start,
        moves,
        t0_q,
        slot_s,
        ..
    } = op
    else {
        return None;
    };
    Some(Trajectory {
        cells: walk(geometry, cell_of(geometry, *start), moves),
        t0_s: f64::from(*t0_q) * QUARTER,
        slot_s: *slot_s,
        objective: 0.0,
    })
}

#[derive(Debug)]
struct Model {
    geometry: GridGeometry,
    rule: HoldRule,
    /// Per agent: (cell, start, end), one per footprint cell per slot.
    holds: BTreeMap<u32, Vec<(Cell, f64, f64)>>,
    /// The latest prune: the model keeps what the table may forget before it.
    horizon: f64,
}

impl Model {
    fn new(geometry: GridGeometry, rule: HoldRule) -> Self {
        Self {
            geometry,
            rule,
            holds: BTreeMap::new(),
            horizon: f64::NEG_INFINITY,
        }
    }

    fn footprint(&self, c: Cell) -> Vec<Cell> {
        let centre = self.geometry.centre(c);
        (0..self.geometry.len())
            .map(|k| self.geometry.cell(k))
            .filter(|&o| self.geometry.centre(o).distance(centre) <= self.rule.clearance_m())
            .collect()
    }

    fn take_over(&mut self, agent: u32, t: f64) -> &mut Vec<(Cell, f64, f64)> {
        let holds = self.holds.entry(agent).or_default();
        holds.retain(|h| h.1 < t);
        for h in holds.iter_mut() {
            h.2 = h.2.min(t);
        }
        holds
    }

    fn hold(&mut self, agent: u32, planned: Cell, start: f64, end: f64) {
        let cells = self.footprint(planned);
        let holds = self.holds.entry(agent).or_default();
        holds.extend(cells.into_iter().map(|c| (c, start, end)));
    }

    fn apply(&mut self, op: &Op) {
        let (before, after) = (self.rule.before_s(), self.rule.after_s());
        match *op {
            Op::Plan { agent, .. } => {
                let Some(t) = trajectory(&self.geometry, op) else {
                    return;
                };
                let n = t.cells.len();
                self.take_over(agent, t.t0_s - before);
                for (k, &c) in t.cells.iter().enumerate() {
                    let start = t.t0_s + k as f64 * t.slot_s - before;
                    let end = if k + 1 == n {
                        f64::INFINITY
                    } else {
                        t.t0_s + (k + 1) as f64 * t.slot_s + after
                    };
                    self.hold(agent, c, start, end);
                }
            }
            Op::Stay {
                agent,
                cell,
                from_q,
            } => {
                let from = f64::from(from_q) * QUARTER - before;
                self.take_over(agent, from);
                self.hold(agent, cell_of(&self.geometry, cell), from, f64::INFINITY);
            }
            Op::Release { agent } => {
                self.holds.remove(&agent);
            }
            Op::Prune { now_q } => {
                let now = f64::from(now_q) * QUARTER;
                for holds in self.holds.values_mut() {
                    holds.retain(|h| h.2 > now);
                }
                self.horizon = self.horizon.max(now);
            }
        }
    }

    fn others(&self, me: AgentId) -> impl Iterator<Item = &(Cell, f64, f64)> {
        self.holds
            .iter()
            .filter(move |(a, _)| **a != me.0)
            .flat_map(|(_, h)| h)
    }

    /// The definition: a hold of another agent shares an instant with the
    /// window.
    fn blocked(&self, me: AgentId, cell: Cell, from: f64, to: f64) -> bool {
        self.others(me)
            .any(|&(c, s, e)| c == cell && s.max(from) < e.min(to))
    }

    /// [from, +∞) cut at every hold end point of the cell into pieces on
    /// which no hold begins or ends, the free ones joined.
    fn safe_intervals(&self, me: AgentId, cell: Cell, from: f64) -> Vec<(f64, f64)> {
        let mut points: Vec<f64> = self
            .others(me)
            .filter(|h| h.0 == cell)
            .flat_map(|h| [h.1, h.2])
            .filter(|&t| t > from && t < f64::INFINITY)
            .chain([from, f64::INFINITY])
            .collect();
        points.sort_by(f64::total_cmp);
        points.dedup();
        let mut free: Vec<(f64, f64)> = Vec::new();
        for piece in points.windows(2) {
            if self.blocked(me, cell, piece[0], piece[1]) {
                continue;
            }
            match free.last_mut() {
                Some(last) if last.1 == piece[0] => last.1 = piece[1],
                _ => free.push((piece[0], piece[1])),
            }
        }
        free
    }
}

fn apply(table: &mut ReservationTable, op: &Op) {
    let geometry = *table.geometry();
    let result = match *op {
        Op::Plan { agent, .. } => {
            trajectory(&geometry, op).map_or(Ok(()), |t| table.reserve_plan(AgentId(agent), &t))
        }
        Op::Stay {
            agent,
            cell,
            from_q,
        } => table.reserve_stay(
            AgentId(agent),
            cell_of(&geometry, cell),
            f64::from(from_q) * QUARTER,
        ),
        Op::Release { agent } => {
            table.release(AgentId(agent));
            Ok(())
        }
        Op::Prune { now_q } => {
            table.prune_before(f64::from(now_q) * QUARTER);
            Ok(())
        }
    };
    assert_eq!(result, Ok(()), "{op:?}");
}

fn safe_intervals(table: &dyn Reservations, me: AgentId, cell: Cell, from: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    table.safe_intervals(me, cell, from, &mut |a, b| {
        out.push((a, b));
        ControlFlow::Continue(())
    });
    out
}

fn blocked_cells(table: &dyn Reservations, me: AgentId, from: f64, to: f64) -> Vec<Cell> {
    let mut out = Vec::new();
    table.for_each_blocked(me, from, to, &mut |c| out.push(c));
    out
}

fn rule() -> impl Strategy<Value = HoldRule> {
    let clearance = prop_oneof![
        prop::sample::select(vec![0.0, 0.5, 0.6, 0.75, 1.0, 1.2, 1.5]),
        0.0..1.8f64,
    ];
    (
        prop::sample::select(vec![0.0, 0.25, 0.3]),
        prop::sample::select(vec![0.0, 0.25, 0.5, 0.8]),
        clearance,
    )
        .prop_map(|(b, a, c)| HoldRule::new(b, a, c).expect("a valid rule"))
}

fn op(agents: u32) -> impl Strategy<Value = Op> {
    let cell = (0..64u32, 0..64u32);
    prop_oneof![
        6 => (
            0..agents,
            cell.clone(),
            prop::collection::vec(0..9u8, 0..12),
            -8..40i32,
            prop::sample::select(vec![0.5, 0.75, 1.0, FRAC_1_SQRT_2]),
        )
            .prop_map(|(agent, start, moves, t0_q, slot_s)| Op::Plan {
                agent,
                start,
                moves,
                t0_q,
                slot_s,
            }),
        1 => (0..agents, cell, -8..40i32)
            .prop_map(|(agent, cell, from_q)| Op::Stay { agent, cell, from_q }),
        1 => (0..agents).prop_map(|agent| Op::Release { agent }),
        1 => (-8..30i32).prop_map(|now_q| Op::Prune { now_q }),
    ]
}

fn scene() -> impl Strategy<Value = (GridGeometry, HoldRule, Vec<Op>)> {
    (3..9u32, 3..9u32, rule(), prop::collection::vec(op(4), 1..8)).prop_map(
        |(nx, ny, rule, ops)| {
            let geometry = GridGeometry::new(f64::from(nx) * 0.5, f64::from(ny) * 0.5, 0.5)
                .expect("a valid lattice");
            (geometry, rule, ops)
        },
    )
}

/// Query windows [from, from + len): bounds on the quarter lattice (where
/// holds begin and end) and off it, empty, and unbounded ones.
fn windows() -> impl Strategy<Value = Vec<(f64, f64)>> {
    let from = prop_oneof![
        (-12..48i32).prop_map(|q| f64::from(q) * QUARTER),
        -3.0..12.0f64,
    ];
    let len = prop_oneof![
        prop::sample::select(vec![0.0, 0.25, 0.5, FRAC_1_SQRT_2, 1.0, 2.5, f64::INFINITY]),
        0.0..3.0f64,
    ];
    prop::collection::vec((from, len), 4)
}

fn check_queries(table: &ReservationTable, model: &Model, windows: &[(f64, f64)]) {
    let geometry = *table.geometry();
    for me in (0..5).map(AgentId) {
        for &(from, len) in windows {
            // What the table forgot before a prune only the model knows.
            let from = from.max(model.horizon);
            let to = from + len;
            let mut expected = Vec::new();
            for k in 0..geometry.len() {
                let c = geometry.cell(k);
                let blocked = model.blocked(me, c, from, to);
                assert_eq!(
                    table.is_blocked(me, c, from, to),
                    blocked,
                    "is_blocked({me:?}, {c:?}, {from}, {to})"
                );
                if blocked {
                    expected.push(c);
                }
            }
            let mut reported = blocked_cells(table, me, from, to);
            reported.sort_by_key(|&c| geometry.index(c));
            reported.dedup();
            assert_eq!(reported, expected, "for_each_blocked({me:?}, {from}, {to})");
        }
        for &(from, _) in windows {
            let from = from.max(model.horizon);
            for k in 0..geometry.len() {
                let c = geometry.cell(k);
                let safe = safe_intervals(table, me, c, from);
                for w in safe.windows(2) {
                    assert!(w[0].1 < w[1].0, "sorted, disjoint, not touching: {safe:?}");
                }
                assert!(safe.iter().all(|&(a, b)| from <= a && a < b));
                assert_eq!(
                    safe,
                    model.safe_intervals(me, c, from),
                    "safe_intervals({me:?}, {c:?}, {from})"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// After every operation, every query equals the brute-force definition
    /// for every agent (those with holds, whose own holds must stay
    /// invisible to them, and one without).
    #[test]
    fn queries_match_the_definition((geometry, rule, ops) in scene(), windows in windows()) {
        let mut table = ReservationTable::new(geometry, rule);
        let mut model = Model::new(geometry, rule);
        for op in &ops {
            apply(&mut table, op);
            model.apply(op);
            check_queries(&table, &model, &windows);
        }
        let agents: Vec<u32> = model
            .holds
            .iter()
            .filter(|(_, h)| !h.is_empty())
            .map(|(a, _)| *a)
            .collect();
        prop_assert_eq!(table.agents().map(|a| a.0).collect::<Vec<_>>(), agents);
    }

    /// Forgetting what ended before `now` changes no answer about instants
    /// from `now` on.
    #[test]
    fn pruning_keeps_every_later_answer(
        (geometry, rule, ops) in scene(),
        now_q in -8..40i32,
        windows in windows(),
    ) {
        let mut table = ReservationTable::new(geometry, rule);
        for op in &ops {
            apply(&mut table, op);
        }
        let now = f64::from(now_q) * QUARTER;
        let mut pruned = table.clone();
        pruned.prune_before(now);
        prop_assert!(pruned.len() <= table.len());
        prop_assert!(pruned.holds(AgentId(0)).iter().all(|h| h.end_s > now));
        for me in (0..5).map(AgentId) {
            for &(from, len) in &windows {
                let from = from.max(now);
                let mut a = blocked_cells(&table, me, from, from + len);
                let mut b = blocked_cells(&pruned, me, from, from + len);
                a.sort();
                a.dedup();
                b.sort();
                b.dedup();
                prop_assert_eq!(a, b);
                for k in 0..geometry.len() {
                    let c = geometry.cell(k);
                    prop_assert_eq!(
                        table.is_blocked(me, c, from, from + len),
                        pruned.is_blocked(me, c, from, from + len)
                    );
                    prop_assert_eq!(
                        safe_intervals(&table, me, c, from),
                        safe_intervals(&pruned, me, c, from)
                    );
                }
            }
        }
    }

    /// The table is a function of each agent's own operations: interleaving
    /// the agents differently changes nothing observable, not even the order
    /// in which `for_each_blocked` reports.
    #[test]
    fn interleaving_agents_changes_nothing(
        (geometry, rule, ops) in scene(),
        windows in windows(),
    ) {
        let ops: Vec<Op> = ops.into_iter().filter(|op| !matches!(op, Op::Prune { .. })).collect();
        let agent = |op: &Op| match op {
            Op::Plan { agent, .. } | Op::Stay { agent, .. } | Op::Release { agent } => *agent,
            Op::Prune { .. } => unreachable!("filtered out"),
        };
        let mut by_agent = ops.clone();
        // Stable: each agent's operations keep their order.
        by_agent.sort_by_key(|op| std::cmp::Reverse(agent(op)));
        let mut a = ReservationTable::new(geometry, rule);
        let mut b = ReservationTable::new(geometry, rule);
        ops.iter().for_each(|op| apply(&mut a, op));
        by_agent.iter().for_each(|op| apply(&mut b, op));
        for me in (0..5).map(AgentId) {
            prop_assert_eq!(a.holds(me), b.holds(me));
            for &(from, len) in &windows {
                prop_assert_eq!(
                    blocked_cells(&a, me, from, from + len),
                    blocked_cells(&b, me, from, from + len)
                );
            }
        }
    }

    /// An agent that plans around the others' holds, slot by slot over its
    /// own slots' windows, keeps its planned cells farther than the clearance
    /// from another agent's planned cells whenever both are held: the
    /// separation the table exists for.
    #[test]
    fn avoiding_blocked_slot_cells_keeps_the_clearance(
        (geometry, rule, ops) in scene(),
        first in (0..64u32, 0..64u32, prop::collection::vec(0..9u8, 0..12), -8..40i32),
        choices in prop::collection::vec(0..1000usize, 1..14),
        t0_q in -8..40i32,
        slot_s in prop::sample::select(vec![0.5, 0.75, 1.0, FRAC_1_SQRT_2]),
    ) {
        let mut table = ReservationTable::new(geometry, rule);
        let (start, moves, a_t0_q) = ((first.0, first.1), first.2, first.3);
        let a_plan = Op::Plan { agent: 0, start, moves, t0_q: a_t0_q, slot_s: FRAC_1_SQRT_2 };
        apply(&mut table, &a_plan);
        // Other agents come and go; agent 0 keeps its plan.
        for op in ops.iter().filter(|op| !matches!(op, Op::Plan { agent: 0, .. }
            | Op::Stay { agent: 0, .. } | Op::Release { agent: 0 } | Op::Prune { .. }))
        {
            apply(&mut table, op);
        }
        let a = trajectory(&geometry, &a_plan).expect("a plan");
        let me = AgentId(7);
        let t0 = f64::from(t0_q) * QUARTER;
        let slots = choices.len();
        let window = |n: usize| rule.slot_window(t0, slot_s, n, slots);
        let free = |c: Cell, n: usize| !table.is_blocked(me, c, window(n).0, window(n).1);
        // Slot by slot, a free cell among the start cells or the moves.
        let mut cells: Vec<Cell> = Vec::new();
        for (n, &choice) in (1..).zip(&choices) {
            let candidates: Vec<Cell> = match cells.last() {
                None => (0..geometry.len()).map(|k| geometry.cell(k)).collect(),
                Some(&c) => std::iter::once(c).chain(geometry.neighbours8(c)).collect(),
            };
            let candidates: Vec<Cell> = candidates.into_iter().filter(|&c| free(c, n)).collect();
            if candidates.is_empty() {
                break;
            }
            cells.push(candidates[choice % candidates.len()]);
        }
        // Cut short, the plan's last slot is held for ever: keep the longest
        // prefix whose last cell is free for ever too.
        let open = |c: Cell, n: usize| {
            !table.is_blocked(me, c, rule.slot_window(t0, slot_s, n, n).0, f64::INFINITY)
        };
        while let Some(&last) = cells.last() {
            if cells.len() == slots || open(last, cells.len()) {
                break;
            }
            cells.pop();
        }
        prop_assume!(!cells.is_empty());
        let b = Trajectory { cells, t0_s: t0, slot_s, objective: 0.0 };
        table.reserve_plan(me, &b).expect("a valid plan");

        let windows = |t: &Trajectory| -> Vec<(Cell, f64, f64)> {
            let n = t.cells.len();
            t.cells.iter().enumerate().map(|(k, &c)| {
                let (s, e) = rule.slot_window(t.t0_s, t.slot_s, k + 1, n);
                (c, s, e)
            }).collect()
        };
        for &(ca, sa, ea) in &windows(&a) {
            for &(cb, sb, eb) in &windows(&b) {
                if sa.max(sb) < ea.min(eb) {
                    let d = geometry.centre(ca).distance(geometry.centre(cb));
                    prop_assert!(
                        d > rule.clearance_m(),
                        "{ca:?} and {cb:?} are {d} m apart over [{}, {})",
                        sa.max(sb),
                        ea.min(eb)
                    );
                }
            }
            // And the other way round: the new plan holds none of the first
            // plan's slot-cells over their windows.
            for h in table.holds(me) {
                prop_assert!(!(h.cell == ca && h.start_s.max(sa) < h.end_s.min(ea)));
            }
        }
    }
}
