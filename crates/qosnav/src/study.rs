//! A task run as one shard of a study, and a study's shards read back in
//! trial order for a merge (docs/model.md §6, "Shards"): what `qosnav
//! simulate --shard`, `qosnav merge` and the `cargo xtask` tasks share.

use crate::failures::PlanFailures;
use crate::output::{Inputs, Outputs};
use crate::shard::{
    MANIFEST_FORMAT, Manifest, Record, RecordReader, RecordWriter, Shard, ShardError,
};
use crate::{Error, Method};
use fleet_sim::TrialDigest;
use std::fmt;
use std::fs::File;
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};

/// The methods a manifest names, as the names the records carry.
fn method_names(m: &Manifest, path: &Path) -> Result<Vec<&'static str>, ShardError> {
    m.methods
        .iter()
        .map(|n| {
            Method::by_name(n)
                .map(|m| m.name)
                .ok_or_else(|| ShardError::file(path, format!("unknown method `{n}`")))
        })
        .collect()
}

/// A shard's records, read in the order the manifest says they must come.
struct ShardReader {
    path: PathBuf,
    reader: RecordReader<BufReader<File>>,
    expected: Box<dyn Iterator<Item = (u64, u64)>>,
}

impl ShardReader {
    fn open(dir: &Path, manifest: &Manifest) -> Result<Self, ShardError> {
        let shard = manifest.shard().map_err(|e| ShardError::file(dir, e))?;
        let path = dir.join(shard.file_names().0);
        let file = File::open(&path).map_err(|e| ShardError::file(&path, e))?;
        let reader = RecordReader::new(BufReader::new(file), method_names(manifest, &path)?)
            .map_err(|e| ShardError::file(&path, e))?;
        let fingerprint = manifest
            .fingerprint()
            .map_err(|e| ShardError::file(dir, e))?;
        if reader.manifest_fingerprint() != fingerprint {
            return Err(ShardError::file(
                &path,
                format!(
                    "written with another manifest than {} (edited, or from another run): run the shard again",
                    shard.file_names().1
                ),
            ));
        }
        let expected = manifest
            .expected()
            .map_err(|e| ShardError::file(&path, e))?;
        Ok(Self {
            path,
            reader,
            expected: Box::new(expected),
        })
    }

    /// The next record, which must be (point, trial) = the next the manifest
    /// expects; `None` once the shard is over and its end mark checked.
    fn next(&mut self) -> Result<Option<Record>, ShardError> {
        let err = |e: String| ShardError::file(&self.path, e);
        let got = self.reader.next_record().map_err(|e| err(e.to_string()))?;
        match (self.expected.next(), got) {
            (None, None) => Ok(None),
            (Some((p, t)), None) => Err(err(format!("trial {t} of point {p} is missing"))),
            (None, Some(r)) => Err(err(format!(
                "trial {} of point {} is one more than the manifest holds",
                r.trial, r.point
            ))),
            (Some((p, t)), Some(r)) if (r.point, r.trial) != (p, t) => Err(err(format!(
                "trial {} of point {} where trial {t} of point {p} belongs",
                r.trial, r.point
            ))),
            (Some(_), Some(r)) => Ok(Some(r)),
        }
    }

    /// Reads the rest, checking it all.
    fn verify(mut self) -> Result<(), ShardError> {
        while self.next()?.is_some() {}
        Ok(())
    }
}

pub fn read_manifest(path: &Path) -> Result<Manifest, ShardError> {
    let text = std::fs::read_to_string(path).map_err(|e| ShardError::file(path, e))?;
    // The format first: an older manifest may lack or add fields.
    #[derive(serde::Deserialize)]
    struct Format {
        format: Option<u32>,
    }
    let format = serde_json::from_str::<Format>(&text)
        .map_err(|e| ShardError::file(path, e))?
        .format;
    if format != Some(MANIFEST_FORMAT) {
        let format = format.map_or("none".into(), |f| f.to_string());
        return Err(ShardError::file(
            path,
            format!(
                "manifest format {format} is another qosnav's, this one reads {MANIFEST_FORMAT}: run the shards again"
            ),
        ));
    }
    let m: Manifest = serde_json::from_str(&text).map_err(|e| ShardError::file(path, e))?;
    if !m.scenario_hash_holds() {
        return Err(ShardError::file(
            path,
            format!(
                "scenario_text does not hash to scenario_fnv1a64 {} (it hashes to {}): the manifest was edited; run the shard again",
                m.scenario_fnv1a64,
                crate::shard::fnv1a64(m.scenario_text.as_bytes())
            ),
        ));
    }
    Ok(m)
}

/// Whether `dir` already holds this shard whole: the same manifest and a
/// records file that reads completely (docs/model.md §6, "Resuming").
fn complete(dir: &Path, manifest: &Manifest) -> bool {
    let Ok(shard) = manifest.shard() else {
        return false;
    };
    let path = dir.join(shard.file_names().1);
    match read_manifest(&path) {
        Ok(m) if m == *manifest => {}
        _ => return false,
    }
    ShardReader::open(dir, manifest)
        .and_then(ShardReader::verify)
        .is_ok()
}

/// What [`run_shard`] did, as one line for stderr.
#[derive(Clone, Debug, PartialEq)]
pub struct ShardDone {
    pub shard: Shard,
    /// The trials of the study and how many of them the shard owns.
    pub trials: u64,
    pub owned: u64,
    pub dir: PathBuf,
    /// Its files were complete already and nothing ran.
    pub skipped: bool,
}

impl fmt::Display for ShardDone {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (i, n, dir) = (self.shard.index, self.shard.count, self.dir.display());
        if self.skipped {
            write!(f, "shard {i}/{n}: already complete in {dir}, skipped")
        } else {
            write!(
                f,
                "shard {i}/{n}: {} of {} trials; files in {dir}",
                self.owned, self.trials
            )
        }
    }
}

/// Where a shard's body hands each record: point, trial, and each method's
/// digest and failed plans, in run order.
pub type RecordSink<'a> =
    dyn FnMut(u64, u64, &[TrialDigest], &[PlanFailures]) -> Result<(), Error> + 'a;

/// Runs one shard into `dir`: its records (what `body` writes) and its
/// manifest, staged and committed together like every output (docs/model.md
/// §7, Outputs). A shard whose files are already complete and valid is
/// skipped (§6, "Resuming").
pub fn run_shard(
    dir: &Path,
    manifest: &Manifest,
    body: impl FnOnce(&mut RecordSink<'_>) -> Result<(), Error>,
) -> Result<ShardDone, Error> {
    let shard = manifest.shard().map_err(|e| ShardError::file(dir, e))?;
    let mut done = ShardDone {
        shard,
        trials: manifest.trials,
        owned: shard.trials_of(manifest.trials),
        dir: dir.to_path_buf(),
        skipped: true,
    };
    if complete(dir, manifest) {
        return Ok(done);
    }
    let (records, manifest_name) = shard.file_names();
    // A scenario kept in the shard folder under a shard's name is read, not
    // replaced (docs/model.md §7, Outputs).
    let scenario = manifest.scenario_path();
    let inputs = Inputs::of(scenario.as_deref());
    for name in [&records, &manifest_name] {
        inputs.check("--out", &dir.join(name))?;
    }
    let mut outputs = Outputs::new();
    outputs.create_dir_all(dir)?;
    let records = outputs.stage(&dir.join(records))?;
    let manifest_file = outputs.stage(&dir.join(manifest_name))?;
    let fingerprint = manifest.fingerprint().map_err(|e| manifest_file.error(e))?;
    let mut writer =
        RecordWriter::new(records.create()?, fingerprint).map_err(|e| records.error(e))?;
    body(&mut |point, trial, digests, failures| {
        writer
            .write(point, trial, digests, failures)
            .map_err(|e| records.error(e).into())
    })?;
    writer
        .finish()
        .and_then(|mut w| w.flush())
        .map_err(|e| records.error(e))?;
    let text = serde_json::to_string_pretty(manifest).map_err(|e| manifest_file.error(e))?;
    manifest_file.write(|w| writeln!(w, "{text}"))?;
    outputs.commit()?;
    done.skipped = false;
    Ok(done)
}

/// The shards of one study found in `dirs`, checked to agree and to be all
/// there exactly once, with their readers in shard order.
#[derive(Debug)]
pub struct Study {
    pub manifest: Manifest,
    readers: Vec<ShardReader>,
    /// Every manifest and records file read, for [`Study::inputs`].
    files: Vec<PathBuf>,
}

impl fmt::Debug for ShardReader {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ShardReader")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// A count of a manifest as an index, which no manifest of a real study
/// overflows (its shards are at most `MAX_SHARDS`).
fn index(n: u64) -> Result<usize, ShardError> {
    usize::try_from(n).map_err(|e| ShardError::Merge(format!("{n}: {e}")))
}

impl Study {
    pub fn open(dirs: &[PathBuf]) -> Result<Self, ShardError> {
        let mut found: Vec<(PathBuf, Manifest)> = Vec::new();
        let mut files = Vec::new();
        for dir in dirs {
            let entries = std::fs::read_dir(dir).map_err(|e| ShardError::file(dir, e))?;
            let mut names: Vec<PathBuf> = Vec::new();
            for e in entries {
                let path = e.map_err(|e| ShardError::file(dir, e))?.path();
                let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
                if name.starts_with("shard-") && name.ends_with(".json") {
                    names.push(path);
                }
            }
            // Directory order is the file system's: sort for stable messages.
            names.sort();
            for path in names {
                let m = read_manifest(&path)?;
                files.push(path);
                found.push((dir.clone(), m));
            }
        }
        let Some((_, first)) = found.first() else {
            return Err(ShardError::Merge(
                "no shard manifest (shard-*.json) in the folders given".into(),
            ));
        };
        let first = first.clone();
        let count = first.shard_count;
        let mut by_index: Vec<Option<PathBuf>> = vec![None; index(count)?];
        for (dir, m) in &found {
            let same = Manifest {
                shard_index: first.shard_index,
                ..m.clone()
            };
            if same != first {
                return Err(ShardError::Merge(format!(
                    "{} disagrees with shard {}/{} on {}",
                    dir.join(format!("shard-{}-of-{}.json", m.shard_index, m.shard_count))
                        .display(),
                    first.shard_index,
                    count,
                    disagreement(&first, m)
                )));
            }
            let slot = by_index.get_mut(index(m.shard_index)?).ok_or_else(|| {
                ShardError::Merge(format!("shard {} of {count} does not exist", m.shard_index))
            })?;
            if let Some(other) = slot {
                return Err(ShardError::Merge(format!(
                    "shard {}/{count} is given twice, in {} and {}",
                    m.shard_index,
                    other.display(),
                    dir.display()
                )));
            }
            *slot = Some(dir.clone());
        }
        let missing: Vec<String> = by_index
            .iter()
            .enumerate()
            .filter(|(_, d)| d.is_none())
            .map(|(i, _)| i.to_string())
            .collect();
        if !missing.is_empty() {
            return Err(ShardError::Merge(format!(
                "shards {} of {count} are missing (trials k with k mod {count} among them)",
                missing.join(", ")
            )));
        }
        let mut readers = Vec::with_capacity(by_index.len());
        for (i, dir) in by_index.into_iter().enumerate() {
            let dir = dir.ok_or_else(|| ShardError::Merge(format!("shard {i} is missing")))?;
            let m = Manifest {
                shard_index: i as u64,
                ..first.clone()
            };
            let reader = ShardReader::open(&dir, &m)?;
            files.push(reader.path.clone());
            readers.push(reader);
        }
        Ok(Self {
            manifest: first,
            readers,
            files,
        })
    }

    /// The files the merge reads, every manifest in the folders and the
    /// records: no output of the merge may land on one (docs/model.md §6).
    pub fn inputs(&self) -> Inputs {
        Inputs::of(self.files.iter().map(PathBuf::as_path))
    }

    /// Hands every record to `sink` in the order a one-machine run makes
    /// them (point-major, then trial k from shard k mod N), then checks that
    /// every shard is over.
    pub fn replay<E: From<ShardError>>(
        mut self,
        mut sink: impl FnMut(Record) -> Result<(), E>,
    ) -> Result<(), E> {
        let n = self.readers.len() as u64;
        for point in 0..self.manifest.points {
            for trial in 0..self.manifest.trials {
                let reader = &mut self.readers[index(trial % n)?];
                let r = reader.next()?.ok_or_else(|| {
                    ShardError::file(
                        &reader.path,
                        format!("trial {trial} of point {point} is missing"),
                    )
                })?;
                sink(r)?;
            }
        }
        for r in &mut self.readers {
            r.next()?;
        }
        Ok(())
    }
}

/// The first field on which two manifests differ, for the message.
fn disagreement(a: &Manifest, b: &Manifest) -> &'static str {
    if a.task != b.task {
        "the task"
    } else if a.args != b.args {
        "the command's flags"
    } else if a.code_version != b.code_version {
        "the code version"
    } else if a.scenario_fnv1a64 != b.scenario_fnv1a64 || a.scenario_text != b.scenario_text {
        "the scenario"
    } else if a.seed != b.seed {
        "the seed"
    } else if a.trials != b.trials || a.points != b.points {
        "the trials"
    } else if a.shard_count != b.shard_count {
        "the shard count"
    } else {
        "the methods or format"
    }
}

/// The commit the code comes from, if git can tell from the source tree it
/// was built in; the crate version otherwise. A manifest records it, so
/// that shards of different code are not merged (docs/model.md §6).
pub fn code_version() -> String {
    let git = std::process::Command::new("git")
        .args(["describe", "--always", "--dirty", "--tags"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output();
    match git {
        Ok(o) if o.status.success() => {
            format!(
                "{} ({})",
                String::from_utf8_lossy(&o.stdout).trim(),
                env!("CARGO_PKG_VERSION")
            )
        }
        _ => env!("CARGO_PKG_VERSION").to_string(),
    }
}
