//! Input files read with bounds (docs/model.md §8, "Input files").
//!
//! Every file a user names (a scenario, a Nav2 map's YAML and image, an
//! imported radio map, a shard's manifest and records) is read through this
//! crate, so that none of them can block or exhaust memory:
//!
//! * only a regular file is read: a FIFO would block until a writer comes,
//!   a character device such as `/dev/zero` never ends, a directory has no
//!   bytes. The kind is checked from the path's metadata (symbolic links
//!   followed) before the file is opened, and again on the open file;
//! * a size limit is checked from the metadata before anything is read, and
//!   the read itself stops one byte past the limit, so that a file growing
//!   while it is read cannot exceed it either;
//! * JSON and YAML text can be checked for its nesting of `[` and `{`
//!   ([`check_nesting`]) before a parser, which recurses, sees it.
//!
//! A UTF-8 byte-order mark at the start of a text file is dropped, as
//! yaml-cpp (Nav2's map_server) and RFC 8259 allow.
//!
//! The crate depends on the standard library only.

mod nesting;

pub use nesting::{MAX_NESTING, TooDeep, check_nesting};

use std::fmt;
use std::fs::{File, Metadata};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Why an input file was not read: the file, and what is wrong with it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputError {
    pub file: PathBuf,
    pub problem: Problem,
}

/// What is wrong with an input file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Problem {
    /// Nothing at the path.
    NotFound,
    /// A directory, a FIFO, a device or a socket: what it is.
    NotRegular(&'static str),
    /// More bytes than the limit: the size (at least `limit + 1` when the
    /// file grew while it was read) and the limit.
    TooLarge { bytes: u64, limit: u64 },
    /// A text file that is not UTF-8.
    NotUtf8,
    /// Any other I/O error, in the system's words.
    Io(String),
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::NotFound => write!(f, "no such file"),
            Problem::NotRegular(what) => write!(f, "not a regular file ({what})"),
            Problem::TooLarge { bytes, limit } => {
                write!(f, "{bytes} bytes, more than the limit of ")?;
                if limit % (1 << 20) == 0 {
                    write!(f, "{} MiB", limit >> 20)
                } else {
                    write!(f, "{limit} bytes")
                }
            }
            Problem::NotUtf8 => write!(f, "not UTF-8 text"),
            Problem::Io(reason) => write!(f, "{reason}"),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.problem)
    }
}

impl std::error::Error for InputError {}

impl InputError {
    fn new(file: &Path, problem: Problem) -> Self {
        Self {
            file: file.to_path_buf(),
            problem,
        }
    }

    fn io(file: &Path, e: &std::io::Error) -> Self {
        let problem = match e.kind() {
            std::io::ErrorKind::NotFound => Problem::NotFound,
            _ => Problem::Io(e.to_string()),
        };
        Self::new(file, problem)
    }
}

/// What a file that is not a regular one is, for the message.
fn kind_of(m: &Metadata) -> Option<&'static str> {
    let t = m.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO");
        }
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("neither a file nor a directory")
}

fn regular(path: &Path, m: &Metadata) -> Result<(), InputError> {
    match kind_of(m) {
        None => Ok(()),
        Some(what) => Err(InputError::new(path, Problem::NotRegular(what))),
    }
}

/// Opens `path` for reading if it is a regular file (checked before it is
/// opened, so that a FIFO never blocks the open, and again on the open
/// file), with its size.
pub fn open_regular(path: &Path) -> Result<(File, u64), InputError> {
    let before = std::fs::metadata(path).map_err(|e| InputError::io(path, &e))?;
    regular(path, &before)?;
    let file = File::open(path).map_err(|e| InputError::io(path, &e))?;
    let now = file.metadata().map_err(|e| InputError::io(path, &e))?;
    regular(path, &now)?;
    Ok((file, now.len()))
}

/// The bytes of the regular file at `path`, at most `max_bytes` of them:
/// a larger file is refused from its metadata before it is read, and the
/// read stops one byte past the limit.
pub fn read_bounded(path: &Path, max_bytes: u64) -> Result<Vec<u8>, InputError> {
    let (file, size) = open_regular(path)?;
    let too_large = |bytes| {
        InputError::new(
            path,
            Problem::TooLarge {
                bytes,
                limit: max_bytes,
            },
        )
    };
    if size > max_bytes {
        return Err(too_large(size));
    }
    // The size is at most the limit here; a file that shrank reads shorter.
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| InputError::io(path, &e))?;
    let read = bytes.len() as u64;
    if read > max_bytes {
        return Err(too_large(read));
    }
    Ok(bytes)
}

/// [`read_bounded`] of a UTF-8 text file, a leading byte-order mark dropped.
pub fn read_text_bounded(path: &Path, max_bytes: u64) -> Result<String, InputError> {
    let bytes = read_bounded(path, max_bytes)?;
    let mut text = String::from_utf8(bytes).map_err(|_| InputError::new(path, Problem::NotUtf8))?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

#[cfg(test)]
mod tests;
