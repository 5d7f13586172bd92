//! Regression pins for the planners: fixed maps and point sets, and a
//! fingerprint of everything a plan returns, so that a change meant to make
//! a planner faster is shown to leave every output (cells, their order,
//! objective bits, errors) as it was. Shared by the pin tests of both planner
//! crates (the DP crate includes this file by path).
#![allow(dead_code)]

#[path = "../../benches/paper_map.rs"]
mod paper_map;

use nav_core::raster::RasterPlanningMap;
use nav_core::{Cell, DVec2, GridGeometry, PlanningMap};

pub use paper_map::paper_maps;

/// FNV-1a over 64-bit words: order-sensitive and cheap; collisions do not
/// matter for a pin that should flag any change.
pub struct Fingerprint(u64);

impl Default for Fingerprint {
    fn default() -> Self {
        Fingerprint(0xcbf2_9ce4_8422_2325)
    }
}

impl Fingerprint {
    pub fn word(&mut self, w: u64) {
        for byte in w.to_le_bytes() {
            self.0 = (self.0 ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    pub fn cells(&mut self, cells: &[Cell]) {
        self.word(cells.len() as u64);
        for c in cells {
            self.word(u64::from(c.i) << 32 | u64::from(c.j));
        }
    }

    pub fn float(&mut self, x: f64) {
        self.word(x.to_bits());
    }

    /// An error, by its full debug form (variant and every field).
    pub fn error(&mut self, e: &impl std::fmt::Debug) {
        let text = format!("{e:?}");
        self.word(u64::MAX);
        for b in text.bytes() {
            self.word(u64::from(b));
        }
    }

    pub fn value(&self) -> u64 {
        self.0
    }
}

/// A map with its SE values and the points whose ordered pairs are planned.
pub struct PinMap {
    pub map: RasterPlanningMap,
    pub se: Vec<f64>,
    pub points: Vec<Cell>,
}

/// The paper raster with transport points, corners, the centre, points next
/// to shelves and pillars, a blocked cell (in a shelf) and a wall cell.
pub fn paper_pin_map() -> PinMap {
    let (map, radio) = paper_maps();
    let geometry = *map.geometry();
    let points = [
        (5.0, 5.0),
        (45.0, 45.0),
        (12.5, 15.0),
        (5.0, 45.0),
        (45.0, 5.0),
        (25.0, 25.0),
        (20.3, 7.1),
        (37.6, 31.2),
        (12.5, 25.0),
        (29.0, 44.2),
        (8.5, 15.0),
        (0.1, 30.0),
    ]
    .map(|(x, y)| {
        geometry
            .cell_containing(DVec2::new(x, y))
            .expect("on the lattice")
    })
    .to_vec();
    PinMap {
        map,
        se: nav_core::RadioMap::se_cells(&radio).to_vec(),
        points,
    }
}

/// splitmix64: a fixed, dependency-free generator for the random maps.
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Random lattices of 1 m cells of several shapes and obstacle densities,
/// with SE either in steps of 1/2 (many ties) or arbitrary, and ten points
/// each (a few of them blocked, as they fall).
pub fn random_pin_maps() -> Vec<PinMap> {
    let shapes = [
        (1, 1, 0.0, true),
        (2, 9, 0.1, true),
        (16, 16, 0.0, true),
        (31, 17, 0.2, true),
        (40, 40, 0.3, false),
        (64, 23, 0.15, true),
        (50, 50, 0.4, false),
        (45, 38, 0.05, false),
    ];
    let mut state = 0x5eed_u64;
    shapes
        .iter()
        .map(|&(nx, ny, density, ties)| {
            let geometry =
                GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).expect("a valid lattice");
            let unit = |state: &mut u64| (next(state) >> 11) as f64 / (1u64 << 53) as f64;
            let blocked = (0..geometry.len())
                .map(|_| unit(&mut state) < density)
                .collect();
            let se = (0..geometry.len())
                .map(|_| {
                    if ties {
                        5.0 + 0.5 * (next(&mut state) % 8) as f64
                    } else {
                        5.0 + 6.0 * unit(&mut state)
                    }
                })
                .collect();
            let points = (0..10)
                .map(|_| geometry.cell((next(&mut state) % geometry.len() as u64) as usize))
                .collect();
            PinMap {
                map: RasterPlanningMap::new(geometry, blocked, 0.0),
                se,
                points,
            }
        })
        .collect()
}
