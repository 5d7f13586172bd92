//! `cargo xtask sample-map`: the Nav2 map of `scenarios/ros-hall.json`,
//! drawn here rather than downloaded (docs/model.md §2, "Maps from Nav2").
//!
//! A 40 m x 34 m hall at 0.1 m per pixel (400 x 340 pixels) whose lower-left
//! corner sits at (-12.3, -7.6) m in the map frame, as a SLAM run leaves it:
//! walls 0.3 m thick, six shelves, a pillar, a few specks of scan noise, an
//! unscanned corner inside the hall and the unscanned band outside the walls
//! (map_saver's grey 205, unknown), free floor in map_saver's 254.
//! `scenarios/maps/hall.pgm` and `hall.yaml` are this function's output; a
//! test checks that they still are.

use crate::staging::Staging;
use std::path::{Path, PathBuf};

pub const WIDTH: usize = 400;
pub const HEIGHT: usize = 340;
pub const RESOLUTION_M: f64 = 0.1;
pub const ORIGIN_M: [f64; 2] = [-12.3, -7.6];

const FREE: u8 = 254;
const OCCUPIED: u8 = 0;
const UNKNOWN: u8 = 205;

#[derive(clap::Args, Debug)]
pub struct SampleMapArgs {
    /// Output folder [default: scenarios/maps/ of the workspace].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The grey value of the pixel whose centre is (x, y) m from the map's
/// lower-left corner.
fn grey(x: f64, y: f64) -> u8 {
    let inside = |x0: f64, y0: f64, x1: f64, y1: f64| x >= x0 && x < x1 && y >= y0 && y < y1;
    // Beyond the walls nothing was scanned.
    if !inside(1.0, 1.0, 39.0, 33.0) {
        return UNKNOWN;
    }
    // Walls, 0.3 m thick.
    if !inside(1.3, 1.3, 38.7, 32.7) {
        return OCCUPIED;
    }
    // Three double rows of shelves, 1 m deep and 7 m long, a cross aisle
    // between their halves; roads 2.7 m and more wide around them.
    for x0 in [10.0, 18.0, 26.0] {
        if inside(x0, 8.0, x0 + 1.0, 15.0) || inside(x0, 18.0, x0 + 1.0, 25.0) {
            return OCCUPIED;
        }
    }
    // A pillar of 0.4 m radius in the far corner.
    if (x - 36.5).hypot(y - 30.0) <= 0.4 {
        return OCCUPIED;
    }
    // A corner the scan never reached.
    if inside(1.3, 28.5, 4.0, 32.7) {
        return UNKNOWN;
    }
    // Specks of scan noise near the walls: single occupied pixels.
    for (sx, sy) in [(2.05, 16.05), (37.95, 16.05), (20.05, 31.95)] {
        if inside(sx - 0.05, sy - 0.05, sx + 0.05, sy + 0.05) {
            return OCCUPIED;
        }
    }
    FREE
}

/// The map as a binary PGM (top row first, as images are stored).
pub fn pgm() -> Vec<u8> {
    let mut bytes =
        format!("P5\n# the sample hall of cargo xtask sample-map\n{WIDTH} {HEIGHT}\n255\n")
            .into_bytes();
    for row in (0..HEIGHT).rev() {
        for col in 0..WIDTH {
            let (x, y) = (
                (col as f64 + 0.5) * RESOLUTION_M,
                (row as f64 + 0.5) * RESOLUTION_M,
            );
            bytes.push(grey(x, y));
        }
    }
    bytes
}

/// The map's YAML file, with the thresholds of ROS's classic maps: free
/// below 0.196, so that map_saver's unknown grey 205 (occ 0.19608) stays
/// unknown, as it would not under a free threshold of 0.25.
pub fn yaml() -> String {
    format!(
        "image: hall.pgm\nmode: trinary\nresolution: {RESOLUTION_M}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        ORIGIN_M[0], ORIGIN_M[1]
    )
}

pub fn run(root: &Path, args: &SampleMapArgs) -> Result<(), Box<dyn std::error::Error>> {
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("scenarios").join("maps"));
    let staging = Staging::new(&dir, &["hall.pgm", "hall.yaml"])?;
    staging.write_bytes("hall.pgm", &pgm())?;
    staging.write("hall.yaml", &yaml())?;
    staging.commit()?;
    Ok(())
}
