//! The queries of a DP slot with 99 other agents' 100-slot plans reserved on
//! the paper's 100 x 100 lattice, and replacing one plan.
//!
//! The plans are deterministic: each from a pseudo-random cell towards a
//! pseudo-random goal, one 8-connected step per slot, waiting a slot now and
//! then, staying at the goal once there; their t0 spread over 30 s. The rule
//! is illustrative: 1 s early, 1.5 s late (the DWA's lag of about 1 m), and a
//! clearance of D_hit + 0.5 m.

use std::f64::consts::FRAC_1_SQRT_2;
use std::hint::black_box;
use std::ops::ControlFlow;

use criterion::{Criterion, criterion_group, criterion_main};
use nav_core::{AgentId, Cell, GridGeometry, HoldRule, Reservations, Trajectory};
use reservations::ReservationTable;

const SLOTS: usize = 100;
const OTHERS: u32 = 99;
const ME: AgentId = AgentId(OTHERS);
/// The slot asked about: due at 40 s, when every plan is under way or done.
const DUE_S: f64 = 40.0;

/// SplitMix64: enough to scatter plans, and the same on every machine.
struct Mix(u64);

impl Mix {
    fn next(&mut self, n: u32) -> u32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) % u64::from(n)) as u32
    }
}

fn plan(geometry: &GridGeometry, mix: &mut Mix) -> Trajectory {
    let mut c = Cell::new(mix.next(geometry.nx()), mix.next(geometry.ny()));
    let goal = Cell::new(mix.next(geometry.nx()), mix.next(geometry.ny()));
    let mut cells = Vec::with_capacity(SLOTS);
    for _ in 0..SLOTS {
        cells.push(c);
        // One slot in eight waits; the others step towards the goal.
        if mix.next(8) != 0 {
            let (di, dj) = (goal.i.cmp(&c.i) as i32, goal.j.cmp(&c.j) as i32);
            c = Cell::new(c.i.wrapping_add_signed(di), c.j.wrapping_add_signed(dj));
        }
    }
    Trajectory {
        cells,
        t0_s: f64::from(mix.next(30)) + 0.1,
        slot_s: FRAC_1_SQRT_2,
        objective: 0.0,
    }
}

fn scene() -> (ReservationTable, Trajectory) {
    let geometry = GridGeometry::new(50.0, 50.0, 0.5).expect("the paper lattice");
    let rule = HoldRule::new(1.0, 1.5, 1.5).expect("a valid rule");
    let mut table = ReservationTable::new(geometry, rule);
    let mut mix = Mix(11);
    for agent in 0..OTHERS {
        let p = plan(&geometry, &mut mix);
        table
            .reserve_plan(AgentId(agent), &p)
            .expect("a plan on the lattice");
    }
    (table, plan(&geometry, &mut mix))
}

fn queries(c: &mut Criterion) {
    let (table, spare) = scene();
    let geometry = *table.geometry();
    let (from, to) = table
        .hold_rule()
        .slot_window(DUE_S, FRAC_1_SQRT_2, 2, SLOTS);
    let mut mask = vec![false; geometry.len()];
    let mut reported = 0;
    table.for_each_blocked(ME, from, to, &mut |c| {
        reported += 1;
        mask[geometry.index(c)] = true;
    });
    eprintln!(
        "{} holds, at most {} on a cell; window [{from:.3}, {to:.3}) s: {reported} reports, {} cells",
        table.len(),
        table.max_holds_per_cell(),
        mask.iter().filter(|&&m| m).count()
    );

    c.bench_function("for_each_blocked/one_dp_slot_paints_a_mask", |b| {
        b.iter(|| {
            table.for_each_blocked(ME, black_box(from), black_box(to), &mut |c| {
                mask[geometry.index(c)] = true;
            })
        })
    });
    let cells: Vec<Cell> = (0..geometry.len()).map(|k| geometry.cell(k)).collect();
    c.bench_function("is_blocked/every_cell_of_the_lattice", |b| {
        b.iter(|| {
            cells
                .iter()
                .filter(|&&c| table.is_blocked(ME, c, black_box(from), black_box(to)))
                .count()
        })
    });
    c.bench_function("safe_intervals/first_of_every_cell", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for &c in &cells {
                table.safe_intervals(ME, c, black_box(from), &mut |_, end| {
                    sum += end.min(1e3);
                    ControlFlow::Break(())
                });
            }
            sum
        })
    });

    // Agent 0 replans between two plans, so the table keeps its size.
    let mut table = table;
    let mut flip = false;
    let alternatives = [plan(&geometry, &mut Mix(5)), spare];
    c.bench_function("reserve_plan/replace_one_of_99", |b| {
        b.iter(|| {
            flip = !flip;
            table
                .reserve_plan(AgentId(0), &alternatives[usize::from(flip)])
                .expect("a plan on the lattice")
        })
    });
}

criterion_group!(benches, queries);
criterion_main!(benches);
