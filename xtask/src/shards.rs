//! A task run as one shard of a study, and the shards read back in trial
//! order for `cargo xtask merge` (docs/model.md §6, "Shards").

use crate::staging::Staging;
use qosnav::experiment::PlanFailures;
use qosnav::output;
use qosnav::shard::{Manifest, Record, RecordReader, RecordWriter, ShardError};
use qosnav::{Error as QError, Method};
use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};

type Error = Box<dyn std::error::Error>;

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
pub struct ShardReader {
    path: PathBuf,
    reader: RecordReader<BufReader<File>>,
    expected: Box<dyn Iterator<Item = (u64, u64)>>,
}

impl ShardReader {
    pub fn open(dir: &Path, manifest: &Manifest) -> Result<Self, ShardError> {
        let shard = manifest.shard().map_err(|e| ShardError::file(dir, e))?;
        let path = dir.join(shard.file_names().0);
        let file = File::open(&path).map_err(|e| ShardError::file(&path, e))?;
        let reader = RecordReader::new(BufReader::new(file), method_names(manifest, &path)?)
            .map_err(|e| ShardError::file(&path, e))?;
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
    pub fn next(&mut self) -> Result<Option<Record>, ShardError> {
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
    let m: Manifest = serde_json::from_str(&text).map_err(|e| ShardError::file(path, e))?;
    if m.format != qosnav::shard::MANIFEST_FORMAT {
        return Err(ShardError::file(
            path,
            format!(
                "manifest format {} is not {}",
                m.format,
                qosnav::shard::MANIFEST_FORMAT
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

/// Runs one shard into `dir`: its records (what `body` writes) and its
/// manifest, staged and committed together like every output. A shard whose
/// files are already complete and valid is skipped.
pub fn run_shard(
    dir: &Path,
    manifest: &Manifest,
    body: impl FnOnce(
        &mut dyn FnMut(u64, u64, &[fleet_sim::TrialDigest], &[PlanFailures]) -> Result<(), QError>,
    ) -> Result<(), Error>,
) -> Result<(), Error> {
    let shard = manifest.shard()?;
    let (records, manifest_name) = shard.file_names();
    if complete(dir, manifest) {
        output::stderr_line(format_args!(
            "shard {}/{}: already complete in {}, skipped",
            shard.index,
            shard.count,
            dir.display()
        ));
        return Ok(());
    }
    let staging = Staging::new(dir, &[&records, &manifest_name])?;
    let path = staging.path(&records)?.to_path_buf();
    let file = File::create(&path).map_err(|e| ShardError::file(&dir.join(&records), e))?;
    let mut writer = RecordWriter::new(BufWriter::new(file))?;
    body(&mut |point, trial, digests, failures| {
        writer
            .write(point, trial, digests, failures)
            .map_err(|e| ShardError::file(&dir.join(&records), e).into())
    })?;
    writer
        .finish()?
        .into_inner()
        .map_err(|e| e.into_error())?
        .sync_all()?;
    staging.write(
        &manifest_name,
        &(serde_json::to_string_pretty(manifest)? + "\n"),
    )?;
    staging.commit()?;
    output::stderr_line(format_args!(
        "shard {}/{}: {} of {} trials; files in {}",
        shard.index,
        shard.count,
        shard.trials_of(manifest.trials),
        manifest.trials,
        dir.display()
    ));
    Ok(())
}

/// The shards of one study found in `dirs`, checked to agree and to be all
/// there exactly once, with their readers in shard order.
pub struct Study {
    pub manifest: Manifest,
    readers: Vec<ShardReader>,
}

impl Study {
    pub fn open(dirs: &[PathBuf]) -> Result<Self, Error> {
        let mut found: Vec<(PathBuf, Manifest)> = Vec::new();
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
                found.push((dir.clone(), m));
            }
        }
        let Some((_, first)) = found.first() else {
            return Err(ShardError::Merge(
                "no shard manifest (shard-*.json) in the folders given".into(),
            )
            .into());
        };
        let first = first.clone();
        let count = first.shard_count;
        let mut by_index: Vec<Option<PathBuf>> = vec![None; usize::try_from(count)?];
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
                ))
                .into());
            }
            let slot = by_index
                .get_mut(usize::try_from(m.shard_index)?)
                .ok_or_else(|| {
                    ShardError::Merge(format!("shard {} of {count} does not exist", m.shard_index))
                })?;
            if let Some(other) = slot {
                return Err(ShardError::Merge(format!(
                    "shard {}/{count} is given twice, in {} and {}",
                    m.shard_index,
                    other.display(),
                    dir.display()
                ))
                .into());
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
            ))
            .into());
        }
        let mut readers = Vec::with_capacity(by_index.len());
        for (i, dir) in by_index.into_iter().enumerate() {
            let dir = dir.ok_or("unreachable: a missing shard")?;
            let m = Manifest {
                shard_index: i as u64,
                ..first.clone()
            };
            readers.push(ShardReader::open(&dir, &m)?);
        }
        Ok(Self {
            manifest: first,
            readers,
        })
    }

    /// Hands every record to `sink` in the order a one-machine run makes
    /// them (point-major, then trial k from shard k mod N), then checks that
    /// every shard is over.
    pub fn replay(
        mut self,
        mut sink: impl FnMut(Record) -> Result<(), Error>,
    ) -> Result<(), Error> {
        let n = self.readers.len() as u64;
        for point in 0..self.manifest.points {
            for trial in 0..self.manifest.trials {
                let reader = &mut self.readers[usize::try_from(trial % n)?];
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
