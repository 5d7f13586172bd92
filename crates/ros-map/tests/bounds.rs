//! A map's place and pixel size against the bounds a user of it states
//! (docs/model.md §8: coordinates within 1e7 m, pixels of at least 1 mm).

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.

use ros_map::{RosMap, load};
use std::path::{Path, PathBuf};

const MAX_M: f64 = 1e7;
const MIN_RESOLUTION_M: f64 = 1e-3;

/// A 4 x 2 white map with this resolution and origin, read from a fresh
/// folder.
fn map(resolution: &str, origin: &str) -> (tempfile::TempDir, PathBuf, RosMap) {
    let dir = tempfile::tempdir().unwrap();
    let mut image = b"P5\n4 2\n255\n".to_vec();
    image.extend_from_slice(&[255; 8]);
    std::fs::write(dir.path().join("map.pgm"), image).unwrap();
    let yaml = dir.path().join("map.yaml");
    let text = format!(
        "image: map.pgm\nresolution: {resolution}\norigin: {origin}\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    );
    std::fs::write(&yaml, text).unwrap();
    let map = load(&yaml, 1 << 20).unwrap();
    (dir, yaml, map)
}

fn refusal(yaml: &Path, map: &RosMap) -> String {
    let e = map
        .check_bounds(yaml, MAX_M, MIN_RESOLUTION_M)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with(&yaml.display().to_string()), "{e}");
    assert!(!e.contains('\n'), "{e}");
    e
}

#[test]
fn an_origin_beyond_the_coordinate_limit_is_refused_by_name() {
    let (_dir, yaml, m) = map("0.5", "[1.0e12, -7.6, 0.0]");
    let e = refusal(&yaml, &m);
    assert!(
        e.ends_with(
            "`origin` (1000000000000, -7.6) m is beyond the coordinate limit of 10000000 m"
        ),
        "{e}"
    );
    let (_dir, yaml, m) = map("0.5", "[0.0, -2.0e7, 0.0]");
    assert!(refusal(&yaml, &m).contains("`origin` (0, -20000000) m is beyond"));
}

#[test]
fn a_map_reaching_past_the_limit_from_a_near_origin_is_refused() {
    // The origin is within the limit, the image's far corner 2 m beyond it.
    let (_dir, yaml, m) = map("0.5", "[9999999.0, 0.0, 0.0]");
    let e = refusal(&yaml, &m);
    assert!(
        e.contains("reach (10000001, 1) m, beyond the coordinate limit"),
        "{e}"
    );
    // At the limit exactly it is accepted.
    let (_dir, yaml, m) = map("0.5", "[9999998.0, -10000000.0, 0.0]");
    assert_eq!(m.check_bounds(&yaml, MAX_M, MIN_RESOLUTION_M), Ok(()));
}

#[test]
fn pixels_finer_than_a_millimetre_are_refused() {
    let (_dir, yaml, m) = map("1e-9", "[0.0, 0.0, 0.0]");
    let e = refusal(&yaml, &m);
    assert!(
        e.ends_with("`resolution` 0.000000001 m is below the smallest pixel of 0.001 m"),
        "{e}"
    );
    let (_dir, yaml, m) = map("0.001", "[0.0, 0.0, 0.0]");
    assert_eq!(m.check_bounds(&yaml, MAX_M, MIN_RESOLUTION_M), Ok(()));
}
