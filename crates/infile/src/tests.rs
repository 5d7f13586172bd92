use super::*;
use std::io::Write;

fn problem(r: Result<Vec<u8>, InputError>) -> Problem {
    r.expect_err("refused").problem
}

#[test]
fn a_regular_file_within_the_limit_is_read_whole() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.json");
    std::fs::write(&path, b"{\"a\": 1}").unwrap();
    assert_eq!(read_bounded(&path, 8).unwrap(), b"{\"a\": 1}");
    assert_eq!(
        problem(read_bounded(&path, 7)),
        Problem::TooLarge { bytes: 8, limit: 7 }
    );
}

#[test]
fn an_oversized_file_is_refused_from_its_size() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.json");
    // Sparse: 4 GiB that take no disk, refused without being read.
    let file = File::create(&path).unwrap();
    file.set_len(4 << 30).unwrap();
    let e = read_bounded(&path, 64 << 20).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: 4294967296 bytes, more than the limit of 64 MiB",
            path.display()
        )
    );
}

#[test]
fn a_missing_file_and_a_directory_are_named() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(
        problem(read_bounded(&dir.path().join("none"), 10)),
        Problem::NotFound
    );
    let e = read_bounded(dir.path(), 10).unwrap_err();
    assert_eq!(e.problem, Problem::NotRegular("a directory"));
    assert!(
        e.to_string()
            .ends_with(": not a regular file (a directory)"),
        "{e}"
    );
}

#[cfg(unix)]
#[test]
fn devices_are_refused_before_a_byte_is_read() {
    // /dev/zero never ends; /dev/null would read as empty.
    for dev in ["/dev/zero", "/dev/null"] {
        assert_eq!(
            problem(read_bounded(Path::new(dev), 1 << 30)),
            Problem::NotRegular("a character device"),
            "{dev}"
        );
    }
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    match std::process::Command::new("mkfifo").arg(&fifo).status() {
        Ok(s) if s.success() => {}
        _ => {
            eprintln!("skipped: no mkfifo");
            return;
        }
    }
    // Opening a FIFO for reading blocks until a writer comes: were the kind
    // not checked first, this test would never end.
    assert_eq!(
        problem(read_bounded(&fifo, 10)),
        Problem::NotRegular("a FIFO")
    );
    assert_eq!(
        open_regular(&fifo).unwrap_err().problem,
        Problem::NotRegular("a FIFO")
    );
}

#[cfg(unix)]
#[test]
fn a_symbolic_link_is_followed() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("t.yaml");
    std::fs::write(&target, "a: 1\n").unwrap();
    let link = dir.path().join("l.yaml");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    assert_eq!(read_text_bounded(&link, 100).unwrap(), "a: 1\n");
    let to_dev = dir.path().join("zero");
    std::os::unix::fs::symlink("/dev/zero", &to_dev).unwrap();
    assert_eq!(
        problem(read_bounded(&to_dev, 10)),
        Problem::NotRegular("a character device")
    );
}

#[test]
fn text_drops_a_byte_order_mark_and_refuses_other_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bom.yaml");
    let mut f = File::create(&path).unwrap();
    f.write_all("\u{feff}image: a.pgm\n".as_bytes()).unwrap();
    assert_eq!(read_text_bounded(&path, 100).unwrap(), "image: a.pgm\n");
    // Only the first one is a mark; U+FEFF later is text.
    std::fs::write(&path, "\u{feff}\u{feff}x").unwrap();
    assert_eq!(read_text_bounded(&path, 100).unwrap(), "\u{feff}x");
    std::fs::write(&path, [0xff, 0xfe, b'a', 0]).unwrap();
    assert_eq!(
        read_text_bounded(&path, 100).unwrap_err().problem,
        Problem::NotUtf8
    );
}

#[test]
fn nesting_counts_brackets_outside_strings_and_comments() {
    let deep = |n: usize| format!("{}1{}", "[".repeat(n), "]".repeat(n));
    assert_eq!(check_nesting(&deep(3), 3), Ok(()));
    assert_eq!(
        check_nesting(&deep(4), 3),
        Err(TooDeep {
            line: 1,
            column: 4,
            limit: 3
        })
    );
    // Siblings do not add up.
    assert_eq!(check_nesting("[[1], [2], {\"a\": [3]}]", 3), Ok(()));
    assert!(check_nesting("[[1], [2], {\"a\": [3]}]", 2).is_err());
    // Brackets in JSON and YAML strings and in YAML comments do not count,
    // nor do those a string would hide.
    for text in [
        r#"{"a": "[[[[", "b": "\"[[[["}"#,
        "a: '[[[[ it''s [[[['\n",
        "a: 1 # [[[[\nb: [1]\n",
    ] {
        assert_eq!(check_nesting(text, 1), Ok(()), "{text}");
    }
    // An apostrophe or a hash inside a plain scalar opens nothing, so the
    // brackets after it count.
    for text in [
        "image: it's\norigin: [[[0]]]\n",
        "a: b#c\norigin: [[[0]]]\n",
    ] {
        assert_eq!(
            check_nesting(text, 2),
            Err(TooDeep {
                line: 2,
                column: 11,
                limit: 2
            }),
            "{text}"
        );
    }
    // Where the first bracket beyond the limit opens, across lines.
    let e = check_nesting("{a:\n  {b:\n    {c: 1}}}\n", 2).unwrap_err();
    assert_eq!((e.line, e.column), (3, 5));
    assert_eq!(
        e.to_string(),
        "nested deeper than the limit of 2 levels at line 3, column 5"
    );
}

#[test]
fn nesting_a_hundred_thousand_deep_is_refused_at_the_limit() {
    let n = 100_000;
    let text = format!("{}1{}", "{a: ".repeat(n), "}".repeat(n));
    let e = check_nesting(&text, MAX_NESTING).unwrap_err();
    assert_eq!((e.line, e.column), (1, 4 * MAX_NESTING + 1));
}

#[cfg(target_os = "linux")]
#[test]
fn a_file_larger_than_its_metadata_says_stops_one_byte_past_the_limit() {
    // /proc files report a size of 0 and then hold more, as a file growing
    // while it is read does: the read itself stops at limit + 1.
    let path = Path::new("/proc/self/status");
    assert_eq!(std::fs::metadata(path).unwrap().len(), 0);
    assert_eq!(
        problem(read_bounded(path, 10)),
        Problem::TooLarge {
            bytes: 11,
            limit: 10
        }
    );
    assert!(read_bounded(path, 1 << 20).unwrap().len() > 11);
}
