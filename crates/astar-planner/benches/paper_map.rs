//! The paper scenario (SPEC §5) as raster maps, for the planner benchmarks of
//! both planner crates (the DP bench includes this file by path).
//!
//! Walls, shelves and pillars block every cell whose square they overlap;
//! free cells are 3 m (D_hit + D_safe) from every blocked square. SE is the
//! SPEC §1 path loss without shadowing plus a smooth deterministic ripple of
//! ±0.3 bit/s/Hz, so that the DP has local optima to weigh.
#![allow(dead_code)]

use nav_core::raster::{RasterPlanningMap, RasterRadioMap};
use nav_core::{AgentId, Cell, DVec2, GridGeometry, PlanRequest};

pub const CLEARANCE_M: f64 = 3.0;

/// Corner to corner, the longest task of the scenario.
pub const CORNER_TO_CORNER: PlanRequest = PlanRequest {
    start: DVec2::new(5.0, 5.0),
    goal: DVec2::new(45.0, 45.0),
    t0_s: 0.0,
    agent: AgentId(0),
};

/// A short task between neighbouring transport points.
pub const SHORT: PlanRequest = PlanRequest {
    start: DVec2::new(12.5, 15.0),
    goal: DVec2::new(5.0, 5.0),
    t0_s: 0.0,
    agent: AgentId(0),
};

const RECTANGLES: [[f64; 4]; 12] = [
    // walls: x0, x1, y0, y1
    [0.0, 50.0, 0.0, 0.2],
    [0.0, 50.0, 49.8, 50.0],
    [0.0, 0.2, 0.0, 50.0],
    [49.8, 50.0, 0.0, 50.0],
    // shelves
    [8.0, 9.0, 10.0, 20.0],
    [16.0, 17.0, 10.0, 20.0],
    [33.0, 34.0, 10.0, 20.0],
    [41.0, 42.0, 10.0, 20.0],
    [8.0, 9.0, 30.0, 40.0],
    [16.0, 17.0, 30.0, 40.0],
    [33.0, 34.0, 30.0, 40.0],
    [41.0, 42.0, 30.0, 40.0],
];

const PILLARS: [[f64; 2]; 4] = [[25.0, 12.0], [25.0, 38.0], [12.5, 25.0], [37.5, 25.0]];
const PILLAR_RADIUS_M: f64 = 0.4;

fn blocked(geometry: &GridGeometry, c: Cell) -> bool {
    let h = geometry.step_m();
    let lo = DVec2::new(f64::from(c.i), f64::from(c.j)) * h;
    let hi = lo + DVec2::splat(h);
    let in_rectangle = RECTANGLES
        .iter()
        .any(|r| lo.x < r[1] && hi.x > r[0] && lo.y < r[3] && hi.y > r[2]);
    let in_pillar = PILLARS.iter().any(|p| {
        let centre = DVec2::new(p[0], p[1]);
        centre.clamp(lo, hi).distance(centre) < PILLAR_RADIUS_M
    });
    in_rectangle || in_pillar
}

/// SE at a point, SPEC §1 without shadowing.
fn se_at(p: DVec2) -> f64 {
    let d = (p.distance_squared(DVec2::new(25.0, 25.0)) + 14.0 * 14.0).sqrt();
    let gain_db = -10.0 * 2.3 * d.log10() - 32.4 - 10.0 * 2.0 * 6f64.log10();
    let snr_db = 13.0103 + gain_db + 94.0;
    let ripple = 0.3 * (p.x / 2.3).sin() * (p.y / 3.1).cos();
    nav_core::se_from_snr_db(snr_db) + ripple
}

/// The planning and radio maps of the paper scenario on its 100 x 100 lattice.
pub fn paper_maps() -> (RasterPlanningMap, RasterRadioMap) {
    let geometry = GridGeometry::new(50.0, 50.0, 0.5).expect("the paper lattice");
    let cells = (0..geometry.len()).map(|k| geometry.cell(k));
    let blocked = cells.clone().map(|c| blocked(&geometry, c)).collect();
    let se = cells.map(|c| se_at(geometry.centre(c))).collect();
    (
        RasterPlanningMap::new(geometry, blocked, CLEARANCE_M),
        RasterRadioMap::new(geometry, se),
    )
}
