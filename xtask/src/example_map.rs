//! `cargo xtask example-map`: the imported radio map the project ships,
//! made here from a formula rather than downloaded (docs/model.md §1,
//! "Imported maps").
//!
//! A stand-in for a ray-tracing run over the paper's hall, in Sionna RT's
//! radio-map convention: free-space path gain (λ / 4πd)² from an access point
//! 6 m above the hall's centre, less 12 dB for each shelf that the straight
//! line from the access point to the cell crosses in plan view. The array is
//! [cells_y, cells_x] of f32 over 52 m x 52 m at 1 m cells centred on the
//! hall, so the planning lattice (0.5 m) is resampled from it.

type Error = Box<dyn std::error::Error>;
use nav_core::DVec2;
use qosnav::{Scenario, output};
use scenario::Obstacle;
use std::path::{Path, PathBuf};

/// The map's lattice, as `scenarios/imported.json` states it.
pub const CENTER_M: [f64; 2] = [25.0, 25.0];
pub const SIZE_M: [f64; 2] = [52.0, 52.0];
pub const CELL_M: f64 = 1.0;
/// The access point: above the hall's centre, at this height.
pub const AP_HEIGHT_M: f64 = 6.0;
/// The loss of one shelf in the way, dB.
pub const SHELF_LOSS_DB: f64 = 12.0;

#[derive(clap::Args, Debug)]
pub struct ExampleMapArgs {
    /// Where to write the .npy [default: scenarios/maps/paper-blockage.npy of the workspace].
    #[arg(long, value_parser = qosnav::cli::file_path)]
    pub out: Option<PathBuf>,
}

/// Whether the segment a-b crosses the rectangle [lo, hi] (slab test).
fn crosses(a: DVec2, b: DVec2, lo: DVec2, hi: DVec2) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, dp, l, h) in [(a.x, d.x, lo.x, hi.x), (a.y, d.y, lo.y, hi.y)] {
        if dp == 0.0 {
            if p < l || p > h {
                return false;
            }
            continue;
        }
        let (u, v) = ((l - p) / dp, (h - p) / dp);
        t0 = t0.max(u.min(v));
        t1 = t1.min(u.max(v));
    }
    t0 <= t1
}

/// The .npy bytes of the map over the hall of `scenario` (its shelves are
/// its rectangles named `shelf-*`).
pub fn paper_blockage(scenario: &Scenario) -> Vec<u8> {
    let shelves: Vec<(DVec2, DVec2)> = scenario
        .obstacles
        .iter()
        .filter_map(|o| match o {
            Obstacle::Rectangle {
                name,
                min_x_m,
                min_y_m,
                max_x_m,
                max_y_m,
            } if name.starts_with("shelf") => Some((
                DVec2::new(*min_x_m, *min_y_m),
                DVec2::new(*max_x_m, *max_y_m),
            )),
            _ => None,
        })
        .collect();
    let ap = DVec2::from(CENTER_M);
    let dh = AP_HEIGHT_M - scenario.agvs.antenna_height_m;
    let wavelength = 299_792_458.0 / (scenario.radio.carrier_ghz * 1e9);
    let (nx, ny) = ((SIZE_M[0] / CELL_M) as usize, (SIZE_M[1] / CELL_M) as usize);
    let origin = DVec2::from(CENTER_M) - DVec2::from(SIZE_M) / 2.0 + CELL_M / 2.0;
    let mut values = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let c = origin + DVec2::new(i as f64, j as f64) * CELL_M;
            let d = (c.distance_squared(ap) + dh * dh).sqrt();
            let blocked = shelves
                .iter()
                .filter(|(lo, hi)| crosses(ap, c, *lo, *hi))
                .count();
            let gain_db = 20.0 * (wavelength / (4.0 * std::f64::consts::PI * d)).log10()
                - SHELF_LOSS_DB * blocked as f64;
            values.push(10f64.powf(gain_db / 10.0) as f32);
        }
    }
    radio::npy_f32(&[ny as u64, nx as u64], &values)
}

pub fn run(root: &Path, args: &ExampleMapArgs) -> Result<(), Error> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("scenarios/maps/paper-blockage.npy"));
    let scenario = Scenario::load(&root.join("scenarios/paper.json"))?;
    let bytes = paper_blockage(&scenario);
    output::write_atomic(&out, |w| w.write_all(&bytes))?;
    output::stdout(|w| writeln!(w, "wrote {} ({} bytes)", out.display(), bytes.len()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_map_is_this_generator_s() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
        let scenario = Scenario::load(&root.join("scenarios/paper.json")).unwrap();
        let shipped = std::fs::read(root.join("scenarios/maps/paper-blockage.npy")).unwrap();
        assert!(
            shipped == paper_blockage(&scenario),
            "scenarios/maps/paper-blockage.npy is stale: run cargo xtask example-map"
        );
    }

    #[test]
    fn shelves_block_the_line_to_the_access_point() {
        let (lo, hi) = (DVec2::new(8.0, 10.0), DVec2::new(9.0, 20.0));
        assert!(crosses(
            DVec2::new(25.0, 25.0),
            DVec2::new(0.5, 14.0),
            lo,
            hi
        ));
        assert!(!crosses(
            DVec2::new(25.0, 25.0),
            DVec2::new(12.0, 14.0),
            lo,
            hi
        ));
        assert!(!crosses(
            DVec2::new(25.0, 25.0),
            DVec2::new(0.5, 30.0),
            lo,
            hi
        ));
    }
}
