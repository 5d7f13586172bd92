use super::*;

/// A binary PGM of `w` x `h` grey values, top row first.
fn pgm(w: u32, h: u32, values: &[u8]) -> Vec<u8> {
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    bytes.extend_from_slice(values);
    bytes
}

/// Writes a map (YAML `yaml`, image `image.pgm`) into a fresh folder.
fn map_files(yaml: &str, image: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temporary folder");
    std::fs::write(dir.path().join("image.pgm"), image).expect("image");
    let path = dir.path().join("map.yaml");
    std::fs::write(&path, yaml).expect("yaml");
    (dir, path)
}

fn yaml(extra: &str) -> String {
    format!(
        "image: image.pgm\nresolution: 0.5\norigin: [-2.0, 3.5, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n{extra}"
    )
}

/// Grey values spanning the thresholds: 0 (black), 50, 100, 128, 200, 229,
/// 230, 255 (white). With occ = 1 − v/255: 1, 0.804, 0.608, 0.498, 0.216,
/// 0.102, 0.098, 0.
const GREYS: [u8; 8] = [0, 50, 100, 128, 200, 229, 230, 255];

fn load_greys(extra: &str) -> RosMap {
    // One row of eight: no flip to mind here.
    let (_dir, path) = map_files(&yaml(extra), &pgm(8, 1, &GREYS));
    load(&path, 1 << 20).expect("the map loads")
}

#[test]
fn trinary_cell_by_cell() {
    let map = load_greys("negate: 0\n");
    assert_eq!(map.values, [100, 100, -1, -1, -1, 0, 0, 0]);
    assert_eq!((map.width, map.height), (8, 1));
    assert_eq!(map.origin_m, [-2.0, 3.5]);
    assert_eq!(map.extent_m(), [4.0, 0.5]);
    // mode: trinary spelt out is the default.
    assert_eq!(load_greys("negate: 0\nmode: trinary\n").values, map.values);
}

#[test]
fn trinary_negated() {
    // occ = v/255: 0, 0.196, 0.392, 0.502, 0.784, 0.898, 0.902, 1. 50/255 is
    // 0.19608 > 0.196, so unknown.
    let map = load_greys("negate: 1\n");
    assert_eq!(map.values, [0, -1, -1, -1, 100, 100, 100, 100]);
    assert_eq!(load_greys("negate: true\n").values, map.values);
}

#[test]
fn scale_cell_by_cell() {
    // Between the thresholds: rint((occ − 0.196) / (0.65 − 0.196) · 100).
    let map = load_greys("negate: 0\nmode: scale\n");
    let between = |v: f64| ((1.0 - v / 255.0 - 0.196) / (0.65 - 0.196) * 100.0).round_ties_even();
    assert_eq!(between(100.0), 91.0);
    assert_eq!(between(128.0), 67.0);
    assert_eq!(between(200.0), 4.0);
    assert_eq!(map.values, [100, 100, 91, 67, 4, 0, 0, 0]);
    let negated = load_greys("negate: 1\nmode: scale\n");
    assert_eq!(negated.values, [0, 0, 43, 67, 100, 100, 100, 100]);
}

#[test]
fn raw_ignores_negate_and_thresholds() {
    // round(v) when 0..=100, else unknown.
    let map = load_greys("negate: 0\nmode: raw\n");
    assert_eq!(map.values, [0, 50, 100, -1, -1, -1, -1, -1]);
    assert_eq!(load_greys("negate: 1\nmode: raw\n").values, map.values);
}

#[test]
fn rows_are_flipped() {
    // Top row black (occupied), bottom row white (free), 2 x 3.
    let (_dir, path) = map_files(
        &yaml("negate: 0\n"),
        &pgm(2, 3, &[0, 0, 128, 255, 255, 255]),
    );
    let map = load(&path, 100).expect("loads");
    // values[y·w + x], y = 0 the bottom row.
    assert_eq!(map.values, [0, 0, -1, 0, 100, 100]);
}

#[test]
fn alpha_joins_the_mean_in_trinary_and_makes_unknown_in_scale() {
    let p = |mode| MapParameters {
        image: PathBuf::new(),
        resolution_m: 1.0,
        origin_m: [0.0; 2],
        negate: false,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode,
    };
    let q = |v: u32| v * 257;
    // White, fully transparent: shade (3·255 + 0)/4/255 = 0.75, occ 0.25:
    // unknown in trinary; in scale any transparency is unknown.
    assert_eq!(cell_value([q(255); 3], Some(0), &p(Mode::Trinary)), UNKNOWN);
    assert_eq!(
        cell_value([q(255); 3], Some(q(255)), &p(Mode::Trinary)),
        FREE
    );
    assert_eq!(
        cell_value([q(255); 3], Some(q(254)), &p(Mode::Scale)),
        UNKNOWN
    );
    assert_eq!(cell_value([q(255); 3], Some(q(255)), &p(Mode::Scale)), FREE);
    // Black, transparent: shade 0.25, occ 0.75: occupied in trinary.
    assert_eq!(
        cell_value([0; 3], Some(0), &p(Mode::Trinary)),
        UNKNOWN.max(OCCUPIED)
    );
    // Colour: the mean of the three channels.
    assert_eq!(
        cell_value([q(255), 0, 0], None, &p(Mode::Trinary)),
        OCCUPIED
    );
    assert_eq!(
        cell_value([q(255), q(255), 0], None, &p(Mode::Trinary)),
        UNKNOWN
    );
}

#[test]
fn png_reads_like_pgm() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let img = image::GrayImage::from_raw(8, 1, GREYS.to_vec()).expect("image");
    img.save(dir.path().join("image.png")).expect("png");
    let path = dir.path().join("map.yaml");
    std::fs::write(&path, yaml("negate: 0\n").replace("image.pgm", "image.png")).expect("yaml");
    assert_eq!(
        load(&path, 100).expect("loads").values,
        load_greys("negate: 0\n").values
    );
}

#[test]
fn errors_name_the_key_or_the_file() {
    let image = pgm(8, 1, &GREYS);
    let fails = |text: &str| {
        let (_dir, path) = map_files(text, &image);
        load(&path, 100).expect_err("refused").to_string()
    };
    let e = fails(&yaml("negate: 0\n").replace("0.0]", "0.1]"));
    assert!(e.ends_with("map.yaml: `origin` has a yaw of 0.1 rad: only maps aligned with the map frame (yaw 0) are supported"), "{e}");
    for key in [
        "image",
        "resolution",
        "origin",
        "free_thresh",
        "occupied_thresh",
    ] {
        let text: String = yaml("negate: 0\n")
            .lines()
            .filter(|l| !l.starts_with(key))
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(
            fails(&text).ends_with(&format!("map.yaml: missing key `{key}`")),
            "{key}"
        );
    }
    assert!(fails(&yaml("")).ends_with("missing key `negate`"));
    assert!(fails(&yaml("negate: 0\nmode: fancy\n")).contains("`mode` must be"));
    assert!(
        fails(&yaml("negate: 0\n").replace("image.pgm", "none.pgm"))
            .ends_with("none.pgm: no such file")
    );
    assert!(fails("image: [").contains("malformed YAML"));
    // A file that is no image.
    let (_dir, path) = map_files(&yaml("negate: 0\n"), b"hello, I am text\n");
    let e = load(&path, 100).expect_err("refused").to_string();
    assert!(
        e.contains("image.pgm: not a PNG or PGM/PPM/PBM image"),
        "{e}"
    );
    assert!(!e.contains('\n'));
    // Too many pixels, from the header alone.
    let (_dir, path) = map_files(&yaml("negate: 0\n"), &pgm(8, 1, &GREYS));
    let e = load(&path, 7).expect_err("refused").to_string();
    assert!(
        e.ends_with("8 x 1 pixels is more than the limit of 7"),
        "{e}"
    );
}

#[test]
fn a_byte_order_mark_is_read_as_map_server_reads_it() {
    // yaml-cpp skips the mark; serde_norway alone took it for a first
    // document ("more than one document").
    let plain = load_greys("negate: 0\n");
    let (_dir, path) = map_files(
        &format!("\u{feff}{}", yaml("negate: 0\n")),
        &pgm(8, 1, &GREYS),
    );
    assert_eq!(load(&path, 1 << 20).expect("the map loads"), plain);
}

#[test]
fn deep_flow_nesting_is_refused_before_the_yaml_parser() {
    // 100 000 flow mappings took the parser 33 s; refused at the 65th.
    let n = 100_000;
    let text = format!(
        "{}\nextra: {}1{}\n",
        yaml("negate: 0"),
        "{a: ".repeat(n),
        "}".repeat(n)
    );
    let (_dir, path) = map_files(&text, &pgm(8, 1, &GREYS));
    let e = load(&path, 1 << 20).expect_err("refused").to_string();
    assert!(
        e.ends_with("map.yaml: nested deeper than the limit of 64 levels at line 7, column 264"),
        "{e}"
    );
}

/// A FIFO at `path`, or None where mkfifo is missing.
#[cfg(unix)]
fn fifo(path: &Path) -> Option<()> {
    let made = std::process::Command::new("mkfifo").arg(path).status();
    made.is_ok_and(|s| s.success()).then_some(())
}

#[cfg(unix)]
#[test]
fn only_regular_files_are_read_as_the_yaml_or_the_image() {
    let (dir, path) = map_files(&yaml("negate: 0\n"), &pgm(8, 1, &GREYS));
    let refused = |p: &Path| load(p, 1 << 20).expect_err("refused").to_string();
    // The YAML: a directory, a device and a FIFO (which would block the
    // open until a writer came).
    assert!(refused(dir.path()).ends_with(": not a regular file (a directory)"));
    assert_eq!(
        refused(Path::new("/dev/zero")),
        "/dev/zero: not a regular file (a character device)"
    );
    if fifo(&dir.path().join("fifo.yaml")).is_some() {
        assert!(
            refused(&dir.path().join("fifo.yaml"))
                .ends_with("fifo.yaml: not a regular file (a FIFO)")
        );
        // The image, named by the YAML.
        let with = |image: &str| {
            std::fs::write(&path, yaml("negate: 0\n").replace("image.pgm", image)).expect("yaml");
            refused(&path)
        };
        assert!(with("fifo.yaml").ends_with("fifo.yaml: not a regular file (a FIFO)"));
        assert_eq!(
            with("/dev/zero"),
            "/dev/zero: not a regular file (a character device)"
        );
    } else {
        eprintln!("skipped the FIFOs: no mkfifo");
    }
}

#[test]
fn files_beyond_their_size_limits_are_refused_before_they_are_read() {
    let (dir, path) = map_files(&yaml("negate: 0\n"), &pgm(8, 1, &GREYS));
    // The image: 8 bytes a pixel of the pixel limit and 1 MiB; sparse, so
    // that it takes no disk.
    let image = std::fs::File::options()
        .write(true)
        .open(dir.path().join("image.pgm"))
        .expect("image");
    image.set_len(max_image_bytes(8) + 1).expect("sparse");
    let e = load(&path, 8).expect_err("refused").to_string();
    assert!(
        e.ends_with("image.pgm: 1048641 bytes, more than the limit of 1048640 bytes"),
        "{e}"
    );
    let yaml_file = std::fs::File::options()
        .write(true)
        .open(&path)
        .expect("yaml");
    yaml_file.set_len(MAX_YAML_BYTES + 1).expect("sparse");
    let e = load(&path, 8).expect_err("refused").to_string();
    assert!(
        e.ends_with("map.yaml: 1048577 bytes, more than the limit of 1 MiB"),
        "{e}"
    );
}
