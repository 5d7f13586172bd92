//! Running a binary in the background and stopping it with a signal, waiting
//! on conditions (never on a fixed sleep alone). xtask's tests include this
//! file too.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus};
use std::time::{Duration, Instant};

/// Long enough for any machine, loaded or not; a test that is right never
/// waits that long.
pub const PATIENCE: Duration = Duration::from_secs(120);

/// Polls `ready` until it holds; panics (killing `child`) after [`PATIENCE`].
pub fn wait_until(child: &mut Child, what: &str, mut ready: impl FnMut() -> bool) {
    let deadline = Instant::now() + PATIENCE;
    while !ready() {
        if let Ok(Some(status)) = child.try_wait() {
            panic!("the process ended ({status}) before {what}");
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("gave up waiting for {what}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits for `child` to end; kills it and panics after [`PATIENCE`].
pub fn wait_for_exit(child: &mut Child) -> ExitStatus {
    let deadline = Instant::now() + PATIENCE;
    loop {
        if let Some(status) = child.try_wait().expect("the child can be waited for") {
            return status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the process did not end within {PATIENCE:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Sends `signal` (`TERM`, `INT`) to `child` with the `kill` command.
pub fn send(child: &Child, signal: &str) {
    let status = std::process::Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("the kill command runs");
    assert!(status.success(), "kill -{signal}");
}

/// The names in `dir`, sorted.
pub fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("the directory is readable")
        .map(|e| {
            e.expect("an entry is readable")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    names
}

/// Whether `dir` holds a staging directory of outputs.
pub fn staging_in(dir: &Path) -> bool {
    entries(dir).iter().any(|n| n.starts_with(".staging-"))
}

/// Makes a FIFO with the `mkfifo` command.
pub fn mkfifo(path: &Path) -> PathBuf {
    let status = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("the mkfifo command runs");
    assert!(status.success(), "mkfifo {}", path.display());
    path.to_path_buf()
}
