#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The committed sample map (scenarios/maps/) is exactly what `cargo xtask
//! sample-map` draws: the map is made by the project, never downloaded.

use std::path::Path;
use std::process::Command;

#[test]
fn committed_sample_map_equals_the_generator_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["sample-map", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/maps");
    for name in ["hall.pgm", "hall.yaml"] {
        let made = std::fs::read(dir.path().join(name)).unwrap();
        let kept = std::fs::read(committed.join(name)).unwrap();
        assert!(
            made == kept,
            "scenarios/maps/{name} differs from `cargo xtask sample-map`'s"
        );
    }
    // Nothing else is written.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}
