//! The outputs of one command are all or nothing (docs/model.md §7, Outputs).
//!
//! [`Outputs`] stages every file of a command before the long computation,
//! beside its target, so that an unwritable path fails at once and the final
//! rename is atomic; [`Outputs::commit`] moves them all into place once all
//! are written, and dropping an uncommitted [`Outputs`] removes what it
//! staged. A process-wide registry of staged paths lets
//! [`clean_up_on_signal`] remove them on SIGINT, SIGTERM and SIGHUP as well.
//! [`Inputs`] refuses an output that would land on a file the command reads.
//!
//! Writes to stdout go through [`stdout`], which reports a failed write as an
//! error naming `<stdout>` instead of panicking as `println!` does.

use std::fmt::Display;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {reason}", path.display())]
pub struct OutputError {
    pub path: PathBuf,
    pub reason: String,
}

impl OutputError {
    fn new(path: &Path, err: impl Display) -> Self {
        Self {
            path: path.to_path_buf(),
            reason: err.to_string(),
        }
    }
}

/// What the commands have staged and not yet committed, for a signal to
/// remove. An entry is added and removed under this lock, and commit renames
/// under it, so a signal finds every output either still staged or already
/// in place.
static LEFTOVERS: Mutex<Vec<Leftover>> = Mutex::new(Vec::new());

fn leftovers() -> MutexGuard<'static, Vec<Leftover>> {
    // A panic elsewhere must not stop the cleanup; the list stays valid.
    LEFTOVERS.lock().unwrap_or_else(PoisonError::into_inner)
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Leftover {
    /// A staging directory, removed with everything in it.
    Staging(PathBuf),
    /// An output directory the command created, removed only while empty.
    Created(PathBuf),
}

impl Leftover {
    fn remove(&self) {
        // Best effort: the path may be gone already, and a non-empty created
        // directory holds someone else's files.
        let _ = match self {
            Self::Staging(p) => fs::remove_dir_all(p),
            Self::Created(p) => fs::remove_dir(p),
        };
    }
}

/// How many links [`resolve_links`] follows before giving up, as Linux does.
const MAX_LINKS: usize = 40;

/// The outputs of one command, staged until [`Outputs::commit`].
#[derive(Debug, Default)]
pub struct Outputs {
    /// This command's entries in [`LEFTOVERS`], in the order they were made.
    leftovers: Vec<Leftover>,
    /// The staging directory of each directory that holds targets; `None`
    /// is the spool of the targets written in place.
    staging: Vec<(Option<PathBuf>, PathBuf)>,
    targets: Vec<Target>,
}

#[derive(Debug)]
struct Target {
    /// The path as the user gave it, for messages.
    shown: PathBuf,
    staged: PathBuf,
    place: Place,
}

#[derive(Debug)]
enum Place {
    /// A regular file, or none yet: replaced by a rename. Symbolic links are
    /// resolved, so this is the file the last link points to.
    Replace(PathBuf),
    /// A device, a FIFO or anything else that is not a regular file: it
    /// cannot be replaced, so it is written into at commit. FIFOs are opened
    /// only then, since opening one blocks until a reader comes.
    InPlace { path: PathBuf, opened: Option<File> },
}

/// One staged output: write it through [`Staged::write`], or at
/// [`Staged::path`] with anything that writes to a path.
#[derive(Debug, Clone)]
pub struct Staged {
    shown: PathBuf,
    staged: PathBuf,
}

impl Staged {
    /// Where the output is written until the commit. It keeps the target's
    /// file name, so writers that choose a format by extension still do.
    pub fn path(&self) -> &Path {
        &self.staged
    }

    /// Fills the staged file (from its start) with what `fill` writes.
    pub fn write(
        &self,
        fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<(), OutputError> {
        self.write_seekable(|w| fill(w))
    }

    /// [`Staged::write`] for writers that seek back into what they wrote
    /// (an MCAP file's summary points at its chunks). The staged file is
    /// always a regular file, also for a device or FIFO target, so seeking
    /// works whatever the target is.
    pub fn write_seekable(
        &self,
        fill: impl FnOnce(&mut io::BufWriter<File>) -> io::Result<()>,
    ) -> Result<(), OutputError> {
        let mut w = self.create()?;
        fill(&mut w).map_err(|e| self.error(e))?;
        w.flush().map_err(|e| self.error(e))
    }

    /// The staged file emptied and opened, for a writer that fills it piece
    /// by piece while the computation goes on (a trace written trial by
    /// trial, a shard's records); name its failures with [`Staged::error`]
    /// and flush it before the commit.
    pub fn create(&self) -> Result<io::BufWriter<File>, OutputError> {
        File::create(&self.staged)
            .map(io::BufWriter::new)
            .map_err(|e| self.error(e))
    }

    /// An error of this output, named as the user named its target.
    pub fn error(&self, err: impl Display) -> OutputError {
        OutputError::new(&self.shown, err)
    }
}

impl Outputs {
    pub fn new() -> Self {
        Self::default()
    }

    /// Creates `dir` and its missing parents; those created are removed
    /// again, while empty, if the command does not commit.
    pub fn create_dir_all(&mut self, dir: &Path) -> Result<(), OutputError> {
        let err = |e| OutputError::new(dir, e);
        let missing: Vec<&Path> = dir
            .ancestors()
            .take_while(|d| !d.as_os_str().is_empty() && fs::symlink_metadata(d).is_err())
            .collect();
        let mut registry = leftovers();
        for d in missing.into_iter().rev() {
            fs::create_dir(d).map_err(err)?;
            let created = Leftover::Created(d.to_path_buf());
            registry.push(created.clone());
            self.leftovers.push(created);
        }
        drop(registry);
        if fs::metadata(dir).map_err(err)?.is_dir() {
            Ok(())
        } else {
            Err(err(io::Error::other("not a directory")))
        }
    }

    /// Stages an output for `target`: creates the file it is written into
    /// until the commit, so that a target that cannot be written fails now.
    pub fn stage(&mut self, target: &Path) -> Result<Staged, OutputError> {
        let err = |e| OutputError::new(target, e);
        if names_folder(target) {
            // `results/` would otherwise stage and commit a file `results`.
            return Err(err(io::Error::other(FOLDER_NOT_FILE)));
        }
        let (staged, place) = match place_of(target).map_err(err)? {
            Place::Replace(file) => {
                let dir = match file.parent() {
                    Some(p) if !p.as_os_str().is_empty() => p,
                    _ => Path::new("."),
                };
                let name = file
                    .file_name()
                    .ok_or_else(|| err(io::Error::other("not a file name")))?;
                let dir = fs::canonicalize(dir).map_err(err)?;
                let file = dir.join(name);
                if self
                    .targets
                    .iter()
                    .any(|t| matches!(&t.place, Place::Replace(f) if *f == file))
                {
                    return Err(err(io::Error::other("named twice among the outputs")));
                }
                (
                    self.staging_dir(Some(dir)).map_err(err)?.join(name),
                    Place::Replace(file),
                )
            }
            in_place @ Place::InPlace { .. } => {
                // One spool holds all in-place targets; the number keeps two
                // of the same name (`/dev/null` twice) apart.
                let name = format!(
                    "{}-{}",
                    self.targets.len(),
                    target
                        .file_name()
                        .map_or("out".into(), |n| n.to_string_lossy())
                );
                (self.staging_dir(None).map_err(err)?.join(name), in_place)
            }
        };
        File::create_new(&staged).map_err(err)?;
        self.targets.push(Target {
            shown: target.to_path_buf(),
            staged: staged.clone(),
            place,
        });
        Ok(Staged {
            shown: target.to_path_buf(),
            staged,
        })
    }

    /// The staging directory for targets in `dir` (canonical), or for the
    /// spool when `dir` is `None`, made on first use.
    fn staging_dir(&mut self, dir: Option<PathBuf>) -> io::Result<PathBuf> {
        if let Some((_, staging)) = self.staging.iter().find(|(d, _)| *d == dir) {
            return Ok(staging.clone());
        }
        let (base, prefix) = match &dir {
            Some(d) => (d.clone(), ".staging-"),
            None => (std::env::temp_dir(), "qosnav-spool-"),
        };
        // Made and registered under the lock, so a signal cannot come between.
        let mut registry = leftovers();
        let staging = tempfile::Builder::new()
            .prefix(prefix)
            .tempdir_in(base)?
            .keep();
        registry.push(Leftover::Staging(staging.clone()));
        self.leftovers.push(Leftover::Staging(staging.clone()));
        self.staging.push((dir, staging.clone()));
        Ok(staging)
    }

    /// Moves every staged file into place, then writes the in-place targets
    /// (docs/model.md §7, Outputs, says why in that order). On an error what
    /// is still staged is removed.
    pub fn commit(mut self) -> Result<(), OutputError> {
        // The slow part outside the lock, so that a signal need not wait.
        for t in &self.targets {
            if let Place::Replace(file) = &t.place {
                prepare(&t.staged, file).map_err(|e| OutputError::new(&t.shown, e))?;
            }
        }
        {
            let mut registry = leftovers();
            for t in &self.targets {
                if let Place::Replace(file) = &t.place {
                    fs::rename(&t.staged, file).map_err(|e| OutputError::new(&t.shown, e))?;
                }
            }
            // The files are in place: their staging directories, empty now,
            // go, and created directories are kept. Only the spool is left.
            let spool = self
                .staging
                .iter()
                .find(|(d, _)| d.is_none())
                .map(|(_, s)| Leftover::Staging(s.clone()));
            for l in &self.leftovers {
                if Some(l) != spool.as_ref() {
                    if let Leftover::Staging(_) = l {
                        l.remove();
                    }
                    registry.retain(|r| r != l);
                }
            }
            self.leftovers.retain(|l| Some(l) == spool.as_ref());
        }
        for t in &mut self.targets {
            if let Place::InPlace { path, opened } = &mut t.place {
                write_in_place(&t.staged, path, opened.take())
                    .map_err(|e| OutputError::new(&t.shown, e))?;
            }
        }
        Ok(())
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        let mut registry = leftovers();
        for l in self.leftovers.iter().rev() {
            l.remove();
            registry.retain(|r| r != l);
        }
    }
}

/// Where the output for `target` goes.
fn place_of(target: &Path) -> io::Result<Place> {
    match fs::metadata(target) {
        Ok(m) if m.is_dir() => Err(io::Error::other("is a directory")),
        Ok(m) if !m.is_file() => Ok(Place::InPlace {
            // The system follows links on open, also those (like
            // `/dev/stdout`) whose text names no file.
            path: target.to_path_buf(),
            opened: open_special(target, &m)?,
        }),
        Ok(_) => Ok(Place::Replace(resolve_links(target)?)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Place::Replace(resolve_links(target)?)),
        Err(e) => Err(e),
    }
}

/// Opens a special target now, so that one the user may not write fails
/// before the computation; a FIFO is left for the commit.
fn open_special(target: &Path, m: &fs::Metadata) -> io::Result<Option<File>> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if m.file_type().is_fifo() {
            return Ok(None);
        }
        if m.file_type().is_socket() {
            return Err(io::Error::other(
                "is a socket, which cannot be written as a file",
            ));
        }
    }
    #[cfg(not(unix))]
    let _ = m;
    OpenOptions::new().write(true).open(target).map(Some)
}

/// Why a file output spelt as a folder is refused.
pub const FOLDER_NOT_FILE: &str =
    "names a folder (it ends with a slash or a dot): this output is a file, give its name";

/// Whether `path` is spelt as a folder: it ends with a separator, or its
/// last component is `.` or `..` (`results/`, `results/.`). The path's own
/// components drop a trailing slash, so a file output must ask its text
/// (docs/model.md §7, Outputs).
pub fn names_folder(path: &Path) -> bool {
    let text = path.as_os_str().to_string_lossy();
    text.ends_with(std::path::is_separator)
        || text == "."
        || text.ends_with("/.")
        || matches!(
            path.components().next_back(),
            Some(std::path::Component::ParentDir)
        )
}

/// The file that `path` names once every symbolic link on its last component
/// is followed, also when the last link dangles. A relative link is relative
/// to the directory of the link.
fn resolve_links(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(io::Error::other("too many levels of symbolic links"))
}

/// Readies `staged` to be renamed over `file`: it gets the mode a plainly
/// written file would have (the old file's, or read-write for the owner and
/// readable by others), and its data goes to disk, so that a crash after the
/// rename cannot leave the name on an empty file.
fn prepare(staged: &Path, file: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = fs::metadata(file).map_or(0o644, |m| m.permissions().mode() & 0o7777);
        fs::set_permissions(staged, fs::Permissions::from_mode(mode))?;
    }
    File::open(staged)?.sync_all()
}

fn write_in_place(spooled: &Path, path: &Path, opened: Option<File>) -> io::Result<()> {
    let mut to = match opened {
        Some(f) => f,
        None => OpenOptions::new().write(true).open(path)?,
    };
    io::copy(&mut File::open(spooled)?, &mut to)?;
    to.flush()
}

/// Removes every staged file and staging directory, and every created output
/// directory still empty, when SIGINT, SIGTERM or SIGHUP comes; the process
/// then exits with 128 + the signal's number (130, 143, 129). SIGHUP is what
/// closing the terminal sends, and it too ends the command by default, so it
/// must clean up like the others (docs/model.md §7, Outputs); a process
/// started with SIGHUP ignored (`nohup`) keeps ignoring it, or a handler
/// would end the run `nohup` was asked to keep. Call it once, early in
/// `main`.
#[cfg(unix)]
pub fn clean_up_on_signal() -> io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut handled = vec![SIGINT, SIGTERM];
    if !started_ignoring(SIGHUP) {
        handled.push(SIGHUP);
    }
    let mut signals = signal_hook::iterator::Signals::new(handled)?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                // The lock is held until the exit, so nothing is staged or
                // renamed after the cleanup.
                let registry = leftovers();
                for l in registry.iter().rev() {
                    l.remove();
                }
                std::process::exit(128 + signal);
            }
        })?;
    Ok(())
}

/// Whether the process was started with `signal` ignored, as `nohup` starts
/// its command: Linux lists the ignored signals in `/proc/self/status`
/// (`SigIgn`, a hexadecimal mask, bit k − 1 for signal k). Where it cannot
/// be read the signal is taken as not ignored.
#[cfg(unix)]
fn started_ignoring(signal: i32) -> bool {
    let Ok(status) = fs::read_to_string("/proc/self/status") else {
        return false;
    };
    let mask = status
        .lines()
        .find_map(|l| l.strip_prefix("SigIgn:"))
        .and_then(|m| u64::from_str_radix(m.trim(), 16).ok());
    match (mask, u32::try_from(signal - 1)) {
        (Some(mask), Ok(bit)) => mask.checked_shr(bit).is_some_and(|m| m & 1 == 1),
        _ => false,
    }
}

/// Signals are Unix's; elsewhere the default handling stays.
#[cfg(not(unix))]
pub fn clean_up_on_signal() -> io::Result<()> {
    Ok(())
}

/// The regular files a command reads, by identity, so that none of its
/// outputs replaces one (docs/model.md §7, Outputs): a merge whose `--out`
/// is one of its shards' files, a run whose `--out` is its scenario. A
/// target is the same file as an input when it is, or resolves to, it
/// through `..`, symbolic links or a hard link: on Unix the two have the
/// same device and inode, elsewhere the same canonical path.
#[derive(Debug, Default, Clone)]
pub struct Inputs {
    files: Vec<(PathBuf, FileId)>,
}

#[cfg(unix)]
type FileId = (u64, u64);
#[cfg(not(unix))]
type FileId = PathBuf;

/// The identity of the regular file `path` names (links followed), `None`
/// for anything else: a device or a FIFO is not destroyed by an output.
fn file_id(path: &Path) -> Option<FileId> {
    let m = fs::metadata(path).ok().filter(fs::Metadata::is_file)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        Some((m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = m;
        fs::canonicalize(path).ok()
    }
}

impl Inputs {
    pub fn new() -> Self {
        Self::default()
    }

    /// The inputs `paths`, each added as [`Inputs::add`] does.
    pub fn of<'a>(paths: impl IntoIterator<Item = &'a Path>) -> Self {
        let mut inputs = Self::new();
        for p in paths {
            inputs.add(p);
        }
        inputs
    }

    /// A run's inputs: the scenario file `path` and every file it names (a
    /// Nav2 map's YAML and image, its masks' YAMLs and images, an imported
    /// radio map; docs/model.md §7, Outputs). A scenario or a YAML that
    /// cannot be read adds only what was found: reading it for the run says
    /// why.
    pub fn of_scenario(path: &Path) -> Self {
        let mut inputs = Self::of([path]);
        let Ok(scenario) = scenario::Scenario::load(path) else {
            return inputs;
        };
        for file in scenario.named_files() {
            inputs.add(&file);
            if let Ok(image) = ros_map::image_path(&file) {
                inputs.add(&image);
            }
        }
        inputs
    }

    /// Adds `path` if it is a regular file (one that cannot be read is the
    /// reader's error, not this one's).
    pub fn add(&mut self, path: &Path) {
        if let Some(id) = file_id(path) {
            self.files.push((path.to_path_buf(), id));
        }
    }

    /// Refuses `target`, the value of `flag`, when it is one of the inputs:
    /// one line naming the flag and the input. Call it before staging, so
    /// that nothing is written.
    pub fn check(&self, flag: &str, target: &Path) -> Result<(), OutputError> {
        let Some(id) = file_id(target) else {
            return Ok(());
        };
        match self.files.iter().find(|(_, i)| *i == id) {
            Some((input, _)) => Err(OutputError::new(
                target,
                format!(
                    "{flag} would overwrite {}, which the command reads",
                    input.display()
                ),
            )),
            None => Ok(()),
        }
    }
}

/// Writes to stdout through `fill`; a failed write (a full disk, a closed
/// pipe) is an error naming `<stdout>`.
pub fn stdout(fill: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<(), OutputError> {
    let err = |e| OutputError::new(Path::new("<stdout>"), e);
    let mut w = io::BufWriter::new(io::stdout().lock());
    fill(&mut w).map_err(err)?;
    w.flush().map_err(err)
}

/// Writes one line to stderr. A failure is ignored: stderr is where it would
/// be reported, and a panic would be worse than a lost message.
pub fn stderr_line(line: impl Display) {
    let _ = writeln!(io::stderr().lock(), "{line}");
}

/// Writes `path` atomically with what `fill` writes: a command with one output.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let mut outputs = Outputs::new();
    outputs.stage(path)?.write(fill)?;
    outputs.commit()
}

/// Writes to `path` atomically, or to stdout when `path` is `None`.
pub fn write_to(
    path: Option<&Path>,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    match path {
        Some(p) => write_atomic(p, fill),
        None => stdout(fill),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
    use super::*;

    /// A temporary directory by its canonical path, which is where staging
    /// directories are made and registered.
    struct Dir(#[allow(dead_code)] tempfile::TempDir, PathBuf);

    impl Dir {
        fn path(&self) -> &Path {
            &self.1
        }
    }

    fn tempdir() -> Dir {
        let d = tempfile::tempdir().unwrap();
        let p = fs::canonicalize(d.path()).unwrap();
        Dir(d, p)
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    }

    fn registered(dir: &Path) -> usize {
        leftovers()
            .iter()
            .filter(|l| match l {
                Leftover::Staging(p) | Leftover::Created(p) => p.starts_with(dir),
            })
            .count()
    }

    #[test]
    fn failed_fill_leaves_nothing() {
        let dir = tempdir();
        let path = dir.path().join("out.csv");
        let r = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert!(!path.exists());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_file_target_spelt_as_a_folder_is_refused_and_nothing_is_made() {
        for spelt in ["results/", "results/.", "results/..", ".", "a/b//"] {
            assert!(names_folder(Path::new(spelt)), "{spelt}");
        }
        for spelt in ["results", "results.json", "a/./b", ".hidden", "a/.b"] {
            assert!(!names_folder(Path::new(spelt)), "{spelt}");
        }
        let dir = tempdir();
        let target = PathBuf::from(format!("{}/results/", dir.path().display()));
        let e = Outputs::new().stage(&target).unwrap_err();
        assert_eq!(e.reason, FOLDER_NOT_FILE);
        assert!(names(dir.path()).is_empty());
    }

    #[test]
    fn writes_whole_file() {
        let dir = tempdir();
        let path = dir.path().join("out.csv");
        write_atomic(&path, |w| w.write_all(b"a,b\n1,2\n")).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "a,b\n1,2\n");
        assert_eq!(names(dir.path()), ["out.csv"]);
    }

    #[cfg(unix)]
    #[test]
    fn output_is_readable_like_a_plain_file() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempdir();
        let path = dir.path().join("out.csv");
        write_atomic(&path, |w| w.write_all(b"x")).unwrap();
        let mode = fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644);
        // Rewriting keeps a mode the user chose.
        fs::set_permissions(&path, fs::Permissions::from_mode(0o600)).unwrap();
        write_atomic(&path, |w| w.write_all(b"y")).unwrap();
        assert_eq!(
            fs::metadata(&path).unwrap().permissions().mode() & 0o777,
            0o600
        );
    }

    #[test]
    fn missing_directory_is_an_error() {
        let r = write_atomic(Path::new("no/such/dir/out.csv"), |w| w.write_all(b"x"));
        assert!(
            r.unwrap_err()
                .to_string()
                .starts_with("cannot write no/such/dir/out.csv")
        );
    }

    #[test]
    fn nothing_moves_until_all_are_written() {
        let dir = tempdir();
        let (a, b) = (dir.path().join("a.json"), dir.path().join("b.csv"));
        fs::write(&a, "old a").unwrap();
        let mut outputs = Outputs::new();
        let sa = outputs.stage(&a).unwrap();
        let sb = outputs.stage(&b).unwrap();
        sa.write(|w| w.write_all(b"new a")).unwrap();
        sb.write(|w| w.write_all(b"new b")).unwrap();
        assert_eq!(fs::read_to_string(&a).unwrap(), "old a");
        assert!(!b.exists());
        assert_eq!(registered(dir.path()), 1, "one staging directory");
        outputs.commit().unwrap();
        assert_eq!(fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(names(dir.path()), ["a.json", "b.csv"]);
        assert_eq!(registered(dir.path()), 0);
    }

    #[test]
    fn dropped_outputs_leave_the_old_files_and_nothing_staged() {
        let dir = tempdir();
        let a = dir.path().join("a.json");
        fs::write(&a, "old a").unwrap();
        let mut outputs = Outputs::new();
        let sa = outputs.stage(&a).unwrap();
        sa.write(|w| w.write_all(b"new a")).unwrap();
        assert_eq!(names(dir.path()).len(), 2, "a.json and its staging");
        drop(outputs);
        assert_eq!(fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(names(dir.path()), ["a.json"]);
        assert_eq!(registered(dir.path()), 0);
    }

    #[test]
    fn a_bad_target_fails_at_staging_and_undoes_the_others() {
        let dir = tempdir();
        let a = dir.path().join("a.json");
        let mut outputs = Outputs::new();
        outputs.stage(&a).unwrap();
        let bad = dir.path().join("missing/t.csv");
        let e = outputs.stage(&bad).unwrap_err();
        assert_eq!(e.path, bad);
        assert!(outputs.stage(dir.path()).is_err(), "a directory");
        drop(outputs);
        assert!(names(dir.path()).is_empty());
    }

    #[test]
    fn the_same_file_twice_is_refused() {
        let dir = tempdir();
        let mut outputs = Outputs::new();
        outputs.stage(&dir.path().join("a.json")).unwrap();
        let again = dir.path().join(".").join("a.json");
        let e = outputs.stage(&again).unwrap_err();
        assert!(e.reason.contains("twice"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn links_are_followed_and_kept() {
        use std::os::unix::fs::symlink;
        let dir = tempdir();
        let (links, files) = (dir.path().join("links"), dir.path().join("files"));
        fs::create_dir(&links).unwrap();
        fs::create_dir(&files).unwrap();
        fs::write(files.join("real.json"), "old").unwrap();
        // A chain of two links, the first relative to its own directory,
        // and a dangling one.
        symlink("../files/real.json", links.join("one")).unwrap();
        symlink(links.join("one"), links.join("two")).unwrap();
        symlink("../files/new.json", links.join("dangling")).unwrap();
        let mut outputs = Outputs::new();
        let two = outputs.stage(&links.join("two")).unwrap();
        let dangling = outputs.stage(&links.join("dangling")).unwrap();
        two.write(|w| w.write_all(b"new")).unwrap();
        dangling.write(|w| w.write_all(b"made")).unwrap();
        outputs.commit().unwrap();
        assert_eq!(fs::read_to_string(files.join("real.json")).unwrap(), "new");
        assert_eq!(fs::read_to_string(files.join("new.json")).unwrap(), "made");
        for (link, to) in [
            ("one", PathBuf::from("../files/real.json")),
            ("two", links.join("one")),
            ("dangling", PathBuf::from("../files/new.json")),
        ] {
            assert_eq!(fs::read_link(links.join(link)).unwrap(), to, "{link}");
        }
        assert_eq!(names(&files), ["new.json", "real.json"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_link_loop_is_an_error() {
        use std::os::unix::fs::symlink;
        let dir = tempdir();
        symlink("b", dir.path().join("a")).unwrap();
        symlink("a", dir.path().join("b")).unwrap();
        assert!(Outputs::new().stage(&dir.path().join("a")).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_written_into_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let null = Path::new("/dev/null");
        let mut outputs = Outputs::new();
        let staged = outputs.stage(null).unwrap();
        assert!(!staged.path().starts_with("/dev"), "spooled elsewhere");
        staged.write(|w| w.write_all(b"gone")).unwrap();
        let spool = staged.path().parent().unwrap().to_path_buf();
        outputs.commit().unwrap();
        assert!(fs::metadata(null).unwrap().file_type().is_char_device());
        assert!(!spool.exists(), "the spool is removed");
        // A write that fails at the device is the commit's error.
        let full = Path::new("/dev/full");
        if full.exists() {
            let mut outputs = Outputs::new();
            outputs
                .stage(full)
                .unwrap()
                .write(|w| w.write_all(b"x"))
                .unwrap();
            let e = outputs.commit().unwrap_err();
            assert_eq!(e.path, full);
        }
    }

    #[cfg(unix)]
    #[test]
    fn an_input_is_found_through_dots_links_and_hard_links() {
        use std::os::unix::fs::symlink;
        let dir = tempdir();
        let input = dir.path().join("in.json");
        fs::write(&input, "read").unwrap();
        fs::create_dir(dir.path().join("sub")).unwrap();
        symlink(&input, dir.path().join("link")).unwrap();
        fs::hard_link(&input, dir.path().join("hard")).unwrap();
        let inputs = Inputs::of([input.as_path(), Path::new("/dev/null")]);
        for same in ["sub/../in.json", "link", "hard", "./in.json"] {
            let e = inputs.check("--out", &dir.path().join(same)).unwrap_err();
            assert!(e.reason.starts_with("--out would overwrite"), "{same}: {e}");
            assert!(e.reason.contains("in.json"), "{same}: {e}");
        }
        // A copy is another file, a new name no file, and a device is not
        // destroyed by being written.
        fs::write(dir.path().join("copy"), "read").unwrap();
        for other in ["copy", "new.json"] {
            assert!(
                inputs.check("--out", &dir.path().join(other)).is_ok(),
                "{other}"
            );
        }
        assert!(inputs.check("--out", Path::new("/dev/null")).is_ok());
    }

    #[test]
    fn created_directories_go_unless_committed() {
        let dir = tempdir();
        let out = dir.path().join("a/b");
        let mut outputs = Outputs::new();
        outputs.create_dir_all(&out).unwrap();
        outputs.stage(&out.join("x.csv")).unwrap();
        assert_eq!(registered(dir.path()), 3, "a, a/b and the staging");
        drop(outputs);
        assert!(names(dir.path()).is_empty());

        let mut outputs = Outputs::new();
        outputs.create_dir_all(&out).unwrap();
        outputs
            .stage(&out.join("x.csv"))
            .unwrap()
            .write(|w| w.write_all(b"x"))
            .unwrap();
        outputs.commit().unwrap();
        assert_eq!(names(&out), ["x.csv"]);
        assert_eq!(registered(dir.path()), 0);

        let file = dir.path().join("file");
        fs::write(&file, "").unwrap();
        let e = Outputs::new().create_dir_all(&file).unwrap_err();
        assert!(e.reason.contains("not a directory"), "{e}");
    }
}
