//! The rules of docs/model.md §5, "Reservations", on cases small enough to
//! count by hand.

use std::ops::ControlFlow;

use nav_core::{AgentId, Cell, GridGeometry, HoldRule, Reservations, Trajectory};
use reservations::{Hold, ReservationTable, ReserveError};

const A: AgentId = AgentId(1);
const B: AgentId = AgentId(2);

fn table(before_s: f64, after_s: f64, clearance_m: f64) -> ReservationTable {
    let geometry = GridGeometry::new(10.0, 10.0, 0.5).expect("a 20 x 20 lattice");
    ReservationTable::new(
        geometry,
        HoldRule::new(before_s, after_s, clearance_m).expect("a valid rule"),
    )
}

fn plan(t0_s: f64, cells: &[(u32, u32)]) -> Trajectory {
    Trajectory {
        cells: cells.iter().map(|&(i, j)| Cell::new(i, j)).collect(),
        t0_s,
        slot_s: 1.0,
        objective: 0.0,
    }
}

/// Offsets of `table`'s footprint around a cell far from the border.
fn footprint(table: &ReservationTable) -> Vec<(i32, i32)> {
    let c = Cell::new(10, 10);
    table
        .footprint(c)
        .map(|o| (o.i as i32 - 10, o.j as i32 - 10))
        .collect()
}

fn safe(table: &ReservationTable, me: AgentId, c: Cell, from: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    table.safe_intervals(me, c, from, &mut |a, b| {
        out.push((a, b));
        ControlFlow::Continue(())
    });
    out
}

#[test]
fn footprints_are_discs_of_cell_centres_diagonals_included() {
    // On 0.5 m cells, offset (di, dj) is 0.5·√(di² + dj²) m away.
    // 0.5 m: the cell and its 4 straight neighbours.
    assert_eq!(footprint(&table(0.0, 0.0, 0.5)).len(), 5);
    // 0.75 m reaches the diagonals at 0.707 m: the 3 x 3 block.
    let f = footprint(&table(0.0, 0.0, 0.75));
    assert_eq!(f.len(), 9);
    assert!(f.contains(&(1, 1)) && f.contains(&(-1, 1)));
    // 1 m: the 3 x 3 block and the 4 cells two steps straight away, 13.
    let f = footprint(&table(0.0, 0.0, 1.0));
    assert_eq!(f.len(), 13);
    assert!(f.contains(&(2, 0)) && f.contains(&(0, -2)) && !f.contains(&(2, 1)));
    // 1.2 m adds (2, 1) and its 7 mirror images at 1.118 m: 21.
    assert_eq!(footprint(&table(0.0, 0.0, 1.2)).len(), 21);
    // 1.5 m, D_hit plus a 0.5 m margin: 29 cells (di² + dj² ≤ 9).
    assert_eq!(footprint(&table(0.0, 0.0, 1.5)).len(), 29);
    // Cut by the lattice at a corner: offsets ≥ 0 only, 6 of the 13.
    assert_eq!(table(0.0, 0.0, 1.0).footprint(Cell::new(0, 0)).count(), 6);
}

#[test]
fn a_whole_number_of_steps_survives_rounding() {
    // 0.3 / 0.1 is 2.9999999999999996 in binary; the cell 0.3 m away counts.
    let geometry = GridGeometry::new(2.0, 2.0, 0.1).expect("a 20 x 20 lattice");
    let table = ReservationTable::new(geometry, HoldRule::new(0.0, 0.0, 0.3).expect("a rule"));
    let f: Vec<Cell> = table.footprint(Cell::new(10, 10)).collect();
    assert!(f.contains(&Cell::new(13, 10)) && f.contains(&Cell::new(10, 7)));
    assert!(!f.contains(&Cell::new(13, 11)));
}

#[test]
fn a_diagonal_neighbour_is_held_with_the_cell() {
    let mut t = table(0.0, 0.0, 0.75);
    t.reserve_plan(A, &plan(0.0, &[(5, 5)])).expect("a plan");
    assert!(t.is_blocked(B, Cell::new(6, 6), 3.0, 4.0));
    assert!(t.is_blocked(B, Cell::new(4, 6), 3.0, 4.0));
    assert!(!t.is_blocked(B, Cell::new(7, 5), 3.0, 4.0));
    let mut cells = Vec::new();
    t.for_each_blocked(B, 0.0, 1.0, &mut |c| cells.push((c.i, c.j)));
    cells.sort();
    let block: Vec<(u32, u32)> = (4..7).flat_map(|i| (4..7).map(move |j| (i, j))).collect();
    assert_eq!(cells, block);
}

#[test]
fn holds_are_half_open_windows_around_the_slots() {
    let mut t = table(0.25, 0.5, 0.0);
    // Slot 1 due at 10, slot 2 at 11, slot 3 (the last) at 12.
    t.reserve_plan(A, &plan(10.0, &[(1, 1), (2, 1), (3, 1)]))
        .expect("a plan");
    let held = |i, from, to| t.is_blocked(B, Cell::new(i, 1), from, to);
    // (1, 1) over [9.75, 11.5).
    assert!(held(1, 9.75, 9.76) && !held(1, 9.5, 9.75));
    assert!(held(1, 11.49, 11.5) && !held(1, 11.5, 20.0));
    // (2, 1) over [10.75, 12.5): the AGV leaving (1, 1) holds both.
    assert!(held(2, 10.75, 10.76) && !held(2, 0.0, 10.75) && !held(2, 12.5, 13.0));
    // (3, 1) from 11.75 on, until the next plan.
    assert!(held(3, 1e9, 1e9 + 1.0) && !held(3, 0.0, 11.75));
    // An empty or NaN window meets nothing.
    assert!(!held(1, 10.0, 10.0) && !held(1, 11.0, 10.0) && !held(1, f64::NAN, 11.0));
    assert_eq!(
        safe(&t, B, Cell::new(2, 1), 0.0),
        [(0.0, 10.75), (12.5, f64::INFINITY)]
    );
    assert_eq!(safe(&t, B, Cell::new(3, 1), 0.0), [(0.0, 11.75)]);
    assert_eq!(safe(&t, B, Cell::new(3, 1), 20.0), []);
}

#[test]
fn a_wait_is_one_hold_and_the_agent_never_sees_itself() {
    let mut t = table(0.0, 0.0, 0.0);
    t.reserve_plan(A, &plan(0.0, &[(1, 1), (1, 1), (1, 1), (2, 1)]))
        .expect("a plan");
    assert_eq!(
        t.holds(A),
        [
            Hold {
                cell: Cell::new(1, 1),
                start_s: 0.0,
                end_s: 3.0
            },
            Hold {
                cell: Cell::new(2, 1),
                start_s: 3.0,
                end_s: f64::INFINITY
            },
        ]
    );
    assert!(!t.is_blocked(A, Cell::new(1, 1), 0.0, 10.0));
    assert_eq!(safe(&t, A, Cell::new(1, 1), 0.0), [(0.0, f64::INFINITY)]);
    let mut seen = 0;
    t.for_each_blocked(A, 0.0, f64::INFINITY, &mut |_| seen += 1);
    assert_eq!(seen, 0);
}

/// Two agents trading neighbouring cells in the same slot.
fn swap(t: &mut ReservationTable, a: (u32, u32), b: (u32, u32)) -> bool {
    t.reserve_plan(A, &plan(0.0, &[a, b, b])).expect("a plan");
    let mine = plan(0.0, &[b, a, a]);
    let rule = t.hold_rule();
    (1..=3).any(|n| {
        let (from, to) = rule.slot_window(0.0, 1.0, n, 3);
        let (i, j) = (mine.cells[n - 1].i, mine.cells[n - 1].j);
        t.is_blocked(B, Cell::new(i, j), from, to)
    })
}

#[test]
fn swaps_are_excluded_by_the_footprint_or_by_the_margins() {
    let straight = ((3, 3), (4, 3));
    let diagonal = ((3, 3), (4, 4));
    // Clearance of at least √2·Δ = 0.707 m: the two cells hold each other,
    // so the slot before the swap already conflicts.
    for (a, b) in [straight, diagonal] {
        assert!(swap(&mut table(0.0, 0.0, 0.75), a, b));
    }
    // A clearance of one step covers the straight neighbour only.
    assert!(swap(&mut table(0.0, 0.0, 0.5), straight.0, straight.1));
    assert!(!swap(&mut table(0.0, 0.0, 0.6), diagonal.0, diagonal.1));
    // Without a footprint, margins make both agents hold the cell they
    // trade during the overlap of their slots.
    for (a, b) in [straight, diagonal] {
        assert!(swap(&mut table(0.1, 0.0, 0.0), a, b));
        assert!(swap(&mut table(0.0, 0.1, 0.0), a, b));
    }
    // With neither, the swap goes unseen: the rule needs one of them.
    for (a, b) in [straight, diagonal] {
        assert!(!swap(&mut table(0.0, 0.0, 0.0), a, b));
    }
}

#[test]
fn a_new_plan_takes_over_from_its_first_window() {
    let mut t = table(0.5, 0.0, 0.0);
    t.reserve_plan(A, &plan(0.0, &[(1, 1), (2, 1), (3, 1)]))
        .expect("a plan");
    // Still short of (3, 1), at 1.5 s the agent replans from (2, 1).
    t.reserve_plan(A, &plan(1.5, &[(2, 1), (2, 2)]))
        .expect("a plan");
    let c = |i, j| Cell::new(i, j);
    assert_eq!(
        t.holds(A),
        [
            // Kept whole: it ended before the takeover at 1.0.
            Hold {
                cell: c(1, 1),
                start_s: -0.5,
                end_s: 1.0
            },
            // Cut at the takeover.
            Hold {
                cell: c(2, 1),
                start_s: 0.5,
                end_s: 1.0
            },
            // (3, 1), held from 1.5 for ever, is gone: it started after.
            Hold {
                cell: c(2, 1),
                start_s: 1.0,
                end_s: 2.5
            },
            Hold {
                cell: c(2, 2),
                start_s: 2.0,
                end_s: f64::INFINITY
            },
        ]
    );
    assert!(!t.is_blocked(B, c(3, 1), f64::NEG_INFINITY, f64::INFINITY));
    assert_eq!(
        safe(&t, B, c(2, 1), 0.0),
        [(0.0, 0.5), (2.5, f64::INFINITY)]
    );

    // A stay takes over the same way, from its start less the margin.
    t.reserve_stay(A, c(5, 5), 2.25).expect("a stay");
    assert!(t.is_blocked(B, c(5, 5), 1.75, 1.76) && !t.is_blocked(B, c(5, 5), 0.0, 1.75));
    // The plan's (2, 1), held from 1.0, is cut at 1.75; its (2, 2), held
    // from 2.0, is gone.
    assert!(t.is_blocked(B, c(2, 1), 1.74, 1.75) && !t.is_blocked(B, c(2, 1), 1.75, 1e9));
    assert!(!t.is_blocked(B, c(2, 2), f64::NEG_INFINITY, f64::INFINITY));

    t.release(A);
    assert!(t.is_empty() && t.holds(A).is_empty());
    assert!(!t.is_blocked(B, c(1, 1), f64::NEG_INFINITY, f64::INFINITY));
}

#[test]
fn pruning_forgets_only_what_ended() {
    let mut t = table(0.0, 0.0, 1.0);
    t.reserve_plan(A, &plan(0.0, &[(1, 1), (2, 1), (3, 1), (4, 1)]))
        .expect("a plan");
    t.reserve_plan(B, &plan(0.0, &[(9, 9), (9, 10)]))
        .expect("a plan");
    let before = t.len();
    t.prune_before(2.0);
    // (0, 1) is 0.5 m from (1, 1) and 1 m from (2, 1), 1.5 m from (3, 1):
    // held over slots 1 and 2, [0, 2), it goes; (1, 1) is 1 m from (3, 1)
    // too, held over [0, 3), it stays whole.
    assert!(t.len() < before);
    assert!(t.holds(A).iter().all(|h| h.end_s > 2.0));
    assert!(!t.is_blocked(AgentId(3), Cell::new(0, 1), 0.0, 2.0));
    assert!(t.is_blocked(AgentId(3), Cell::new(1, 1), 0.0, 0.5));
    assert!(t.is_blocked(AgentId(3), Cell::new(3, 1), 2.0, 2.5));
    t.prune_before(f64::NAN);
    assert!(!t.holds(A).is_empty());
    t.prune_before(f64::INFINITY);
    assert!(t.is_empty());
    assert_eq!((t.len(), t.agents().count()), (0, 0));
}

#[test]
fn bad_plans_are_refused_and_change_nothing() {
    let mut t = table(0.0, 0.0, 1.0);
    t.reserve_plan(A, &plan(0.0, &[(1, 1)])).expect("a plan");
    let kept = t.holds(A).to_vec();
    assert_eq!(
        t.reserve_plan(A, &plan(0.0, &[])),
        Err(ReserveError::EmptyTrajectory)
    );
    let err = t
        .reserve_plan(A, &plan(0.0, &[(1, 1), (19, 1), (20, 1)]))
        .expect_err("off the lattice");
    assert_eq!(
        err,
        ReserveError::CellOutside {
            slot: 3,
            cell: Cell::new(20, 1),
            nx: 20,
            ny: 20
        }
    );
    assert_eq!(
        err.to_string(),
        "slot 3 is cell (20, 1), off the 20 x 20 lattice"
    );
    for (t0_s, slot_s) in [
        (f64::NAN, 1.0),
        (0.0, 0.0),
        (0.0, -1.0),
        (0.0, f64::INFINITY),
    ] {
        let mut p = plan(t0_s, &[(1, 1), (2, 1)]);
        p.slot_s = slot_s;
        assert!(matches!(
            t.reserve_plan(A, &p),
            Err(ReserveError::BadTiming { .. })
        ));
    }
    assert!(matches!(
        t.reserve_stay(A, Cell::new(1, 1), f64::INFINITY),
        Err(ReserveError::BadStayStart(_))
    ));
    assert!(matches!(
        t.reserve_stay(A, Cell::new(1, 20), 0.0),
        Err(ReserveError::CellOutside { slot: 1, .. })
    ));
    assert_eq!(t.holds(A), kept);
    // Off the lattice nobody holds anything.
    assert!(!t.is_blocked(B, Cell::new(20, 0), 0.0, 1.0));
    assert_eq!(safe(&t, B, Cell::new(0, 99), 0.0), [(0.0, f64::INFINITY)]);
}

#[test]
fn safe_intervals_stop_when_asked() {
    let mut t = table(0.0, 0.0, 0.0);
    t.reserve_plan(
        A,
        &plan(1.0, &[(1, 1), (2, 1), (1, 1), (2, 1), (1, 1), (3, 3)]),
    )
    .expect("a plan");
    assert_eq!(
        safe(&t, B, Cell::new(1, 1), 0.0),
        [(0.0, 1.0), (2.0, 3.0), (4.0, 5.0), (6.0, f64::INFINITY)]
    );
    let mut first = Vec::new();
    t.safe_intervals(B, Cell::new(1, 1), 0.5, &mut |a, b| {
        first.push((a, b));
        ControlFlow::Break(())
    });
    assert_eq!(first, [(0.5, 1.0)]);
}
