//! Studies split over machines (docs/model.md §6, "Shards"): which trials a
//! shard runs, the flags that choose it, and the records file and manifest a
//! shard writes for `cargo xtask merge` to read.
//!
//! Trial k belongs to shard k mod N, and its seeds are functions of (seed,
//! trial) alone, so a trial is the same wherever it runs. A shard keeps a
//! [`TrialDigest`] per trial and method, stored through serde with every f64
//! as its bits (the private `record_codec` format), so a merge adds exactly
//! the numbers a one-machine run adds, in the same order, and writes
//! byte-identical files.

use crate::failures::{PlanFailure, PlanFailures};
use crate::record_codec;
use fleet_sim::TrialDigest;
use serde::{Deserialize, Serialize};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

/// Shard `index` of `count`: trials k with k mod count = index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Default for Shard {
    fn default() -> Self {
        Self::WHOLE
    }
}

/// Errors of shards, their flags and their files; each names the flag or
/// the file.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    #[error("--shard: {0}")]
    Flag(String),
    #[error("--shard-count: {0}")]
    Count(String),
    #[error("{}: {reason}", .path.display())]
    File { path: PathBuf, reason: String },
    #[error("merge: {0}")]
    Merge(String),
}

impl ShardError {
    pub fn file(path: &Path, reason: impl ToString) -> Self {
        ShardError::File {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        }
    }
}

/// The largest shard count: far beyond any job array, and small enough that
/// a merge can keep one open reader per shard.
pub const MAX_SHARDS: u64 = 4096;

impl Shard {
    /// The whole run on one machine.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    pub fn new(index: u64, count: u64) -> Result<Shard, String> {
        if count == 0 || count > MAX_SHARDS {
            return Err(format!(
                "the shard count {count} is not in 1..={MAX_SHARDS}"
            ));
        }
        if index >= count {
            return Err(format!(
                "shard {index} does not exist among {count} (0..{count})"
            ));
        }
        Ok(Shard { index, count })
    }

    /// `I/N`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("`{text}` is not I/N or auto"))?;
        let number = |s: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|_| format!("`{text}` is not I/N or auto"))
        };
        Shard::new(number(i)?, number(n)?)
    }

    pub fn owns(self, trial: u64) -> bool {
        trial % self.count == self.index
    }

    /// How many of trials 0..total the shard owns.
    pub fn trials_of(self, total: u64) -> u64 {
        if total > self.index {
            (total - self.index - 1) / self.count + 1
        } else {
            0
        }
    }

    /// The file names of the shard's records and manifest.
    pub fn file_names(self) -> (String, String) {
        let stem = format!("shard-{}-of-{}", self.index, self.count);
        (format!("{stem}.records"), format!("{stem}.json"))
    }
}

/// The flags that make a run one shard of a study.
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct ShardArgs {
    /// Run only shard I of N (trial k belongs to shard k mod N) and write its
    /// records and manifest into the output folder, for `cargo xtask merge`;
    /// `auto` takes I and N from a Slurm job array or a Kubernetes Indexed Job.
    #[arg(long, allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// N for `--shard auto` under Kubernetes (the Job's completions), which
    /// does not tell a pod how many indices there are.
    #[arg(long)]
    pub shard_count: Option<u64>,
}

impl ShardArgs {
    /// The shard these flags ask for, `None` for the whole run; `auto` reads
    /// the process's environment.
    pub fn resolve(&self) -> Result<Option<Shard>, ShardError> {
        self.resolve_with(|k| std::env::var(k).ok())
    }

    /// [`ShardArgs::resolve`] with the environment given (for tests).
    pub fn resolve_with(
        &self,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Option<Shard>, ShardError> {
        let Some(text) = self.shard.as_deref() else {
            return match self.shard_count {
                Some(_) => Err(ShardError::Count("only with --shard auto".into())),
                None => Ok(None),
            };
        };
        if text != "auto" {
            if self.shard_count.is_some() {
                return Err(ShardError::Count("only with --shard auto".into()));
            }
            return Shard::parse(text).map(Some).map_err(ShardError::Flag);
        }
        let var = |k: &str| -> Result<Option<u64>, ShardError> {
            env(k)
                .map(|v| {
                    v.trim().parse::<u64>().map_err(|_| {
                        ShardError::Flag(format!("auto: {k}={v} is not a whole number"))
                    })
                })
                .transpose()
        };
        let (index, count) = if let Some(id) = var("SLURM_ARRAY_TASK_ID")? {
            if let Some(step) = var("SLURM_ARRAY_TASK_STEP")?
                && step != 1
            {
                return Err(ShardError::Flag(format!(
                    "auto: a Slurm array with step {step}: use --array=A-B without a step"
                )));
            }
            let min = var("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let count = var("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                ShardError::Flag(
                    "auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not".into(),
                )
            })?;
            if let Some(n) = self.shard_count
                && n != count
            {
                return Err(ShardError::Count(format!(
                    "{n} disagrees with SLURM_ARRAY_TASK_COUNT={count}"
                )));
            }
            let index = id.checked_sub(min).ok_or_else(|| {
                ShardError::Flag(format!(
                    "auto: SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}"
                ))
            })?;
            (index, count)
        } else if let Some(index) = var("JOB_COMPLETION_INDEX")? {
            let count = self.shard_count.ok_or_else(|| {
                ShardError::Count(
                    "JOB_COMPLETION_INDEX is set: give the Job's completions as --shard-count"
                        .into(),
                )
            })?;
            (index, count)
        } else {
            return Err(ShardError::Flag(
                "auto: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set; give --shard I/N"
                    .into(),
            ));
        };
        Shard::new(index, count)
            .map(Some)
            .map_err(|e| ShardError::Flag(format!("auto: {e}")))
    }
}

/// FNV-1a's 64-bit offset basis: the state of a hash of no bytes.
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bits, of `bytes` continued from the state `h` (start from
/// [`FNV_OFFSET`]).
fn fnv1a64_from(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// FNV-1a, 64 bits: a fingerprint by which manifests show they ran the same
/// scenario text (not a defence against anyone).
pub fn fnv1a64(bytes: &[u8]) -> String {
    format!("{:016x}", fnv1a64_from(FNV_OFFSET, bytes))
}

/// What a shard ran, written beside its records. Every field but
/// `shard_index` must agree among the shards a merge takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: u32,
    /// `reproduce`, `sweep` or `simulate`.
    pub task: String,
    /// The task's flags as the one-machine command takes them, without
    /// `--shard`, `--shard-count` and `--out`; a merge parses them again.
    pub args: Vec<String>,
    pub code_version: String,
    pub scenario_fnv1a64: String,
    /// The scenario file's text: the merge builds the world from it, so the
    /// file need not exist where the merge runs.
    pub scenario_text: String,
    pub seed: u64,
    pub trials: u64,
    /// Points of a sweep (1 otherwise), each run on every trial of the shard.
    pub points: u64,
    /// The methods of every record, in order.
    pub methods: Vec<String>,
    pub shard_index: u64,
    pub shard_count: u64,
}

/// The manifest format this code writes and reads: 2 since the records it
/// goes with carry checksums and the manifest's fingerprint (docs/model.md
/// §6, "Shards"); shards of format 1 are refused, to be run again.
pub const MANIFEST_FORMAT: u32 = 2;

impl Manifest {
    pub fn shard(&self) -> Result<Shard, String> {
        Shard::new(self.shard_index, self.shard_count)
    }

    /// FNV-1a of the manifest's compact JSON: its records file starts with
    /// it, so that records are merged only beside the manifest they were
    /// written with (an edited manifest, or another run's records, is
    /// refused).
    pub fn fingerprint(&self) -> Result<u64, serde_json::Error> {
        serde_json::to_vec(self).map(|bytes| fnv1a64_from(FNV_OFFSET, &bytes))
    }

    /// Whether `scenario_fnv1a64` is the hash of `scenario_text`: a merge
    /// builds its world from the text, so an edited text with a stale hash
    /// must not pass for the scenario the shards ran.
    pub fn scenario_hash_holds(&self) -> bool {
        fnv1a64(self.scenario_text.as_bytes()) == self.scenario_fnv1a64
    }

    /// The `--scenario` of the stored flags: where the scenario's file was,
    /// which the files it names (a Nav2 map, an imported radio map) are
    /// relative to.
    pub fn scenario_path(&self) -> Option<PathBuf> {
        let k = self.args.iter().position(|a| a == "--scenario")?;
        self.args.get(k + 1).map(PathBuf::from)
    }

    /// The records a complete shard holds, in the order it holds them:
    /// point-major, then its trials in order.
    pub fn expected(&self) -> Result<impl Iterator<Item = (u64, u64)> + use<>, String> {
        let shard = self.shard()?;
        let trials = self.trials;
        Ok((0..self.points).flat_map(move |p| {
            (shard.index..trials)
                .step_by(usize::try_from(shard.count).unwrap_or(usize::MAX))
                .map(move |t| (p, t))
        }))
    }
}

/// The records layout's version: `R4` adds each digest's QoS tallies to
/// `R3`, which framed each part in a checksum (R2,
/// without them, is refused), and stores each digest through serde in
/// [`record_codec`]'s format, the fields in the order of their structs.
const MAGIC: &[u8; 8] = b"QOSNAVR4";
/// What every records file of qosnav starts with, before its version.
const MAGIC_STEM: &[u8; 7] = b"QOSNAVR";
/// The frame tags: the end mark, a record, the head.
const END: u8 = 0;
const BLOCK: u8 = 1;
const HEAD: u8 = 2;

/// Writes one frame: the tag, the payload's length and the FNV-1a of those
/// two, the payload, and the FNV-1a of all before it. The first checksum lets
/// a reader trust the length before it reads that far; the second covers the
/// payload. Each step of FNV-1a is a bijection of its state, so one changed
/// byte always changes the hash: every flipped bit of a frame is found
/// (docs/model.md §6).
fn write_frame(w: &mut impl Write, tag: u8, payload: &[u8]) -> io::Result<()> {
    let mut head = [0; 9];
    head[0] = tag;
    head[1..].copy_from_slice(&(payload.len() as u64).to_le_bytes());
    let h = fnv1a64_from(FNV_OFFSET, &head);
    w.write_all(&head)?;
    w.write_all(&h.to_le_bytes())?;
    w.write_all(payload)?;
    w.write_all(&fnv1a64_from(h, payload).to_le_bytes())
}

/// A value's bytes in the records format.
fn encode<T: Serialize + ?Sized>(value: &T) -> io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    record_codec::write(&mut bytes, value)?;
    Ok(bytes)
}

/// Writes a shard's records: a head with the manifest's fingerprint, one
/// frame per (point, trial) with each method's failed plans and digest, then
/// an end mark with the record count, so that a file cut short is never
/// taken for a complete one.
#[derive(Debug)]
pub struct RecordWriter<W: Write> {
    w: W,
    blocks: u64,
}

impl<W: Write> RecordWriter<W> {
    /// `manifest` is [`Manifest::fingerprint`] of the manifest written
    /// beside the records.
    pub fn new(mut w: W, manifest: u64) -> io::Result<Self> {
        w.write_all(MAGIC)?;
        write_frame(&mut w, HEAD, &manifest.to_le_bytes())?;
        Ok(Self { w, blocks: 0 })
    }

    pub fn write(
        &mut self,
        point: u64,
        trial: u64,
        digests: &[TrialDigest],
        failures: &[PlanFailures],
    ) -> io::Result<()> {
        let mut payload = encode(&(point, trial, digests.len() as u64))?;
        for (d, f) in digests.iter().zip(failures) {
            record_codec::write(&mut payload, &(f.plans, f.failed, &f.first, d))?;
        }
        write_frame(&mut self.w, BLOCK, &payload)?;
        self.blocks += 1;
        Ok(())
    }

    /// Writes the end mark; the file is complete only with it.
    pub fn finish(mut self) -> io::Result<W> {
        write_frame(&mut self.w, END, &self.blocks.to_le_bytes())?;
        self.w.flush()?;
        Ok(self.w)
    }
}

/// One block of a records file.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub point: u64,
    pub trial: u64,
    pub digests: Vec<TrialDigest>,
    pub failures: Vec<PlanFailures>,
}

/// Reads the frames a [`RecordWriter`] wrote, refusing a file that is cut
/// short, has a frame whose checksum fails, has bytes after its end mark,
/// or holds other methods. A frame's length is trusted only once its
/// checksum holds, and its payload is read as far as the file goes, so a
/// corrupt file cannot make the reader allocate more than it holds; no
/// length inside a payload may exceed `record_codec::MAX_LEN` (2^28).
#[derive(Debug)]
pub struct RecordReader<R: Read> {
    r: R,
    methods: Vec<&'static str>,
    manifest: u64,
    /// Where the next frame starts, for messages.
    offset: u64,
    blocks: u64,
    ended: bool,
}

/// A method's part of a block: its plans, failed plans, first failure, and
/// digest.
type MethodPart = (u64, u64, Option<PlanFailure>, TrialDigest);

/// A file that ends where more must come.
fn cut(e: io::Error) -> io::Error {
    match e.kind() {
        io::ErrorKind::UnexpectedEof => io::Error::other("cut short (no end mark)"),
        _ => e,
    }
}

impl<R: Read> RecordReader<R> {
    /// `methods` are the names the records' methods have, in order.
    pub fn new(mut r: R, methods: Vec<&'static str>) -> io::Result<Self> {
        let mut magic = [0; 8];
        r.read_exact(&mut magic).map_err(|e| match e.kind() {
            io::ErrorKind::UnexpectedEof => io::Error::other("cut short (before its magic)"),
            _ => e,
        })?;
        if &magic != MAGIC {
            return Err(io::Error::other(if magic.starts_with(MAGIC_STEM) {
                format!(
                    "records of format {} from another qosnav, this one reads {}: run the shards again",
                    String::from_utf8_lossy(&magic[6..]),
                    String::from_utf8_lossy(&MAGIC[6..])
                )
            } else {
                "not a qosnav records file".into()
            }));
        }
        let mut reader = Self {
            r,
            methods,
            manifest: 0,
            offset: MAGIC.len() as u64,
            blocks: 0,
            ended: false,
        };
        let (tag, head) = reader.frame()?;
        reader.manifest = match (tag, <[u8; 8]>::try_from(&head[..])) {
            (HEAD, Ok(bytes)) => u64::from_le_bytes(bytes),
            _ => return Err(io::Error::other("corrupt (no head after the magic)")),
        };
        Ok(reader)
    }

    /// [`Manifest::fingerprint`] of the manifest the records were written
    /// with.
    pub fn manifest_fingerprint(&self) -> u64 {
        self.manifest
    }

    /// The next frame's tag and payload, both checksums checked.
    fn frame(&mut self) -> io::Result<(u8, Vec<u8>)> {
        let at = self.offset;
        let corrupt = |what: &str| {
            io::Error::other(format!(
                "corrupt: the checksum of the part at byte {at} ({what}) does not match; run the shard again"
            ))
        };
        let mut head = [0; 17];
        self.r.read_exact(&mut head).map_err(cut)?;
        let h = fnv1a64_from(FNV_OFFSET, &head[..9]);
        if head[9..] != h.to_le_bytes() {
            return Err(corrupt("its kind and length"));
        }
        let mut len = [0; 8];
        len.copy_from_slice(&head[1..9]);
        let len = u64::from_le_bytes(len);
        let mut payload = Vec::new();
        // `take` stops at the file's end, so what is allocated is at most
        // what the file holds.
        (&mut self.r).take(len).read_to_end(&mut payload)?;
        let mut sum = [0; 8];
        if (payload.len() as u64) < len {
            return Err(cut(io::ErrorKind::UnexpectedEof.into()));
        }
        self.r.read_exact(&mut sum).map_err(cut)?;
        if sum != fnv1a64_from(h, &payload).to_le_bytes() {
            return Err(corrupt("its contents"));
        }
        self.offset += 17 + len + 8;
        Ok((head[0], payload))
    }

    /// The next block, `None` after the end mark.
    pub fn next_record(&mut self) -> io::Result<Option<Record>> {
        if self.ended {
            return Ok(None);
        }
        let at = self.offset;
        let (tag, payload) = self.frame()?;
        match tag {
            END => {
                let count: u64 = decode_all(&payload, at)?;
                if count != self.blocks {
                    return Err(io::Error::other(format!(
                        "the end mark counts {count} records, the file holds {}",
                        self.blocks
                    )));
                }
                let mut rest = [0; 1];
                if self.r.read(&mut rest)? != 0 {
                    return Err(io::Error::other("bytes after the end mark"));
                }
                self.ended = true;
                Ok(None)
            }
            BLOCK => self.block(&payload, at).map(Some),
            other => Err(io::Error::other(format!(
                "corrupt (a part of kind {other} at byte {at})"
            ))),
        }
    }

    fn block(&mut self, payload: &[u8], at: u64) -> io::Result<Record> {
        let mut r = payload;
        let (point, trial, methods): (u64, u64, u64) = record_codec::read(&mut r)?;
        // A record holds the first methods of the manifest: a sweep's point
        // that shares another's A* trials holds the proposed method alone.
        if methods == 0 || methods > self.methods.len() as u64 {
            return Err(io::Error::other(format!(
                "a record of {methods} methods, the manifest names {}",
                self.methods.len()
            )));
        }
        let methods = &self.methods[..methods as usize];
        let mut digests = Vec::with_capacity(methods.len());
        let mut failures = Vec::with_capacity(methods.len());
        for &method in methods {
            let (plans, failed, first, digest): MethodPart = record_codec::read(&mut r)?;
            failures.push(PlanFailures {
                method,
                plans,
                failed,
                first,
            });
            digests.push(digest);
        }
        if !r.is_empty() {
            return Err(trailing(at));
        }
        self.blocks += 1;
        Ok(Record {
            point,
            trial,
            digests,
            failures,
        })
    }
}

/// A frame whose payload holds more than its value: written by other code.
fn trailing(at: u64) -> io::Error {
    io::Error::other(format!(
        "corrupt (the part at byte {at} holds more than its value)"
    ))
}

/// The one value a frame's payload holds.
fn decode_all<T: serde::de::DeserializeOwned>(payload: &[u8], at: u64) -> io::Result<T> {
    let mut r = payload;
    let value = record_codec::read(&mut r)?;
    if r.is_empty() {
        Ok(value)
    } else {
        Err(trailing(at))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
    use super::*;
    use fleet_sim::TrialMetrics;
    use proptest::prelude::*;

    fn digest(trial: u64) -> TrialDigest {
        TrialDigest {
            trial,
            sampling_time_s: 1.0,
            metrics: TrialMetrics {
                tasks_finished: 3,
                tasks_abandoned: 1,
                tasks_unfinished: 2,
                plan_failures: 1,
                obstacle_violations: 4,
                agv_violations: 5,
                distance_m: 0.1 + 0.2,
                plan_waits: 6,
                replans: 7,
                held_s: 0.0,
                se_sum: 1.0 / 3.0,
                se_samples: 9,
                ..TrialMetrics::EMPTY
            },
            normalised_times: vec![1.25, f64::MIN_POSITIVE],
            running_average_se: vec![2.0; 5],
            qos: None,
        }
    }

    /// A value's bytes in the records format: every f64 by its bits, so
    /// that equal bytes are equal fields, NaNs included.
    fn encoded<T: Serialize>(value: &T) -> Vec<u8> {
        let mut bytes = Vec::new();
        record_codec::write(&mut bytes, value).unwrap();
        bytes
    }

    /// How many 8-byte numbers [`TrialMetrics`] holds, whatever its list.
    fn metric_slots() -> usize {
        encoded(&TrialMetrics::EMPTY).len() / 8
    }

    proptest! {
        /// Every field of a digest comes back from the records exactly:
        /// any f64 by its bits (infinities, -0, NaN payloads), any count.
        /// The metrics are drawn as raw numbers for every field the list
        /// has, so a new metric is covered without editing this test.
        #[test]
        fn a_digest_survives_the_records_exactly(
            trial in any::<u64>(),
            dt in any::<u64>(),
            slots in proptest::collection::vec(any::<u64>(), metric_slots()),
            normalised in proptest::collection::vec(any::<u64>().prop_map(f64::from_bits), 0..8),
            running in proptest::collection::vec(any::<u64>().prop_map(f64::from_bits), 0..8),
            plans in (any::<u64>(), any::<u64>()),
            first in proptest::option::of((any::<u64>(), any::<u64>(), any::<u64>(), ".*")),
            qos in proptest::option::of((
                proptest::collection::vec(any::<u64>(), 11),
                proptest::collection::vec((any::<u64>(), any::<u64>()), 0..6),
            )),
        ) {
            let raw: Vec<u8> = slots.iter().flat_map(|x| x.to_le_bytes()).collect();
            let d = TrialDigest {
                trial,
                sampling_time_s: f64::from_bits(dt),
                metrics: record_codec::read(&mut &raw[..]).unwrap(),
                normalised_times: normalised,
                running_average_se: running,
                // Every field of a QoS tally, by its bits.
                qos: qos.map(|(x, histogram)| qos::Tally {
                    sampling_time_s: f64::from_bits(x[0]),
                    classes: vec![qos::ClassTally {
                        runs: qos::RunTally {
                            samples: x[1],
                            outage_samples: x[2],
                            events: x[3],
                            longest: x[4],
                            beyond_survival: x[5],
                        },
                        rate_sum_mbps: f64::from_bits(x[6]),
                        rate_min_mbps: f64::from_bits(x[7]),
                        histogram,
                        jain_sum: f64::from_bits(x[8]),
                        jain_trials: x[9],
                    }],
                    fleet_jain_sum: f64::from_bits(x[10]),
                    fleet_jain_trials: x[1] ^ x[2],
                }),
            };
            let mut f = PlanFailures::new("m");
            (f.plans, f.failed) = plans;
            f.first = first.map(|(trial, t0, agv, error)| PlanFailure {
                trial,
                t0_s: f64::from_bits(t0),
                agv: agv as usize,
                error,
            });
            let mut w = RecordWriter::new(Vec::new(), 7).unwrap();
            w.write(3, trial, std::slice::from_ref(&d), std::slice::from_ref(&f)).unwrap();
            let bytes = w.finish().unwrap();
            let mut r = RecordReader::new(&bytes[..], vec!["m"]).unwrap();
            let back = r.next_record().unwrap().unwrap();
            prop_assert!(r.next_record().unwrap().is_none());
            prop_assert_eq!((back.point, back.trial), (3, trial));
            prop_assert_eq!(encoded(&back.digests[0].metrics), raw);
            prop_assert_eq!(encoded(&back.digests[0]), encoded(&d));
            let g = &back.failures[0];
            prop_assert_eq!((g.method, g.plans, g.failed), ("m", f.plans, f.failed));
            prop_assert_eq!(encoded(&g.first), encoded(&f.first));
        }
    }

    #[test]
    fn one_agv_keeps_its_infinite_minima_and_a_corrupt_length_is_refused() {
        let lone = TrialDigest {
            metrics: TrialMetrics {
                min_obstacle_distance_m: 0.5,
                ..TrialMetrics::EMPTY
            },
            ..digest(2)
        };
        assert_eq!(lone.metrics.min_agv_distance_m, f64::INFINITY);
        let mut w = RecordWriter::new(Vec::new(), 7).unwrap();
        w.write(0, 2, std::slice::from_ref(&lone), &[PlanFailures::new("m")])
            .unwrap();
        let bytes = w.finish().unwrap();
        let mut r = RecordReader::new(&bytes[..], vec!["m"]).unwrap();
        assert_eq!(r.manifest_fingerprint(), 7);
        assert_eq!(
            r.next_record().unwrap().unwrap().digests,
            vec![lone.clone()]
        );
        // The record's frame follows the magic and the head's 33 bytes. A
        // length past the file's end, with its checksum made to hold, is a
        // cut file, found without allocating what it claims.
        let at = 8 + 33;
        assert_eq!(bytes[at], BLOCK);
        let mut long = bytes.clone();
        long[at + 1..at + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
        let h = fnv1a64_from(FNV_OFFSET, &long[at..at + 9]);
        long[at + 9..at + 17].copy_from_slice(&h.to_le_bytes());
        let mut r = RecordReader::new(&long[..], vec!["m"]).unwrap();
        let e = r.next_record().unwrap_err().to_string();
        assert!(e.contains("cut short"), "{e}");
        // A corrupt length inside a payload whose checksum holds (other code
        // wrote it) is refused by the codec's bound.
        // The length of `normalised_times` sits 8 + 8 f64 and the QoS
        // tally's tag (0, none) before the payload's end: the two of it, and
        // `running_average_se`'s length and five.
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        let mut payload = bytes[at + 17..at + 17 + len].to_vec();
        assert_eq!(payload[len - 1], 0);
        let k = len - 1 - 8 * (2 + 1 + 5) - 8;
        assert_eq!(payload[k..k + 8], 2u64.to_le_bytes());
        payload[k..k + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        let mut odd = bytes[..at].to_vec();
        write_frame(&mut odd, BLOCK, &payload).unwrap();
        let mut r = RecordReader::new(&odd[..], vec!["m"]).unwrap();
        let e = r.next_record().unwrap_err().to_string();
        assert!(e.contains("corrupt"), "{e}");
        // Two methods where the manifest names one.
        let mut w = RecordWriter::new(Vec::new(), 7).unwrap();
        let two = [PlanFailures::new("m"), PlanFailures::new("m")];
        w.write(0, 2, &[lone.clone(), lone], &two).unwrap();
        let bytes = w.finish().unwrap();
        let mut r = RecordReader::new(&bytes[..], vec!["m"]).unwrap();
        let e = r.next_record().unwrap_err().to_string();
        assert!(e.contains("a record of 2 methods"), "{e}");
    }

    /// Reads a whole records file, its first error if any.
    fn read_all(bytes: &[u8]) -> Result<u64, String> {
        let mut r = RecordReader::new(bytes, vec!["m"]).map_err(|e| e.to_string())?;
        let mut n = 0;
        while r.next_record().map_err(|e| e.to_string())?.is_some() {
            n += 1;
        }
        Ok(n)
    }

    #[test]
    fn every_flipped_bit_of_a_records_file_is_refused() {
        let mut w = RecordWriter::new(Vec::new(), 7).unwrap();
        w.write(0, 1, &[digest(1)], &[PlanFailures::new("m")])
            .unwrap();
        w.write(0, 3, &[digest(3)], &[PlanFailures::new("m")])
            .unwrap();
        let bytes = w.finish().unwrap();
        assert_eq!(read_all(&bytes), Ok(2));
        for bit in 0..bytes.len() * 8 {
            let mut flipped = bytes.clone();
            flipped[bit / 8] ^= 1 << (bit % 8);
            let e = read_all(&flipped).expect_err("a flipped bit read as a good file");
            // The magic names the file's kind; every frame has checksums.
            let want = if bit < 64 { "qosnav" } else { "corrupt" };
            assert!(e.contains(want), "bit {bit}: {e}");
        }
        // An older layout is named, with what to do.
        let mut old = bytes.clone();
        old[..8].copy_from_slice(b"QOSNAVR2");
        let e = read_all(&old).unwrap_err();
        assert!(
            e.contains("format R2") && e.contains("run the shards again"),
            "{e}"
        );
    }

    #[test]
    fn records_read_back_bit_for_bit_and_a_cut_file_is_refused() {
        let mut f = PlanFailures::new("m");
        f.plans = 3;
        f.failed = 1;
        f.first = Some(PlanFailure {
            trial: 4,
            t0_s: 2.5,
            agv: 1,
            error: "unreachable ✓".into(),
        });
        let mut w = RecordWriter::new(Vec::new(), 7).unwrap();
        w.write(0, 4, &[digest(4)], std::slice::from_ref(&f))
            .unwrap();
        w.write(1, 8, &[digest(8)], &[PlanFailures::new("m")])
            .unwrap();
        let bytes = w.finish().unwrap();
        let mut r = RecordReader::new(&bytes[..], vec!["m"]).unwrap();
        let a = r.next_record().unwrap().unwrap();
        assert_eq!((a.point, a.trial), (0, 4));
        assert_eq!(a.digests, vec![digest(4)]);
        assert_eq!(a.failures, vec![f]);
        assert_eq!(r.next_record().unwrap().unwrap().trial, 8);
        assert!(r.next_record().unwrap().is_none());
        for short in [0, 5, 8, 20] {
            let e = read_all(&bytes[..short]).unwrap_err();
            assert!(e.contains("cut short"), "{short}: {e}");
        }
        for cut in [bytes.len() - 1, bytes.len() - 9, bytes.len() - 33, 60] {
            let mut r = RecordReader::new(&bytes[..cut], vec!["m"]).unwrap();
            let e = loop {
                match r.next_record() {
                    Ok(Some(_)) => {}
                    Ok(None) => panic!("a file cut at {cut} read as complete"),
                    Err(e) => break e,
                }
            };
            assert!(e.to_string().contains("cut short"), "{e}");
        }
    }

    #[test]
    fn shards_own_trials_modulo_their_count() {
        let s = Shard::parse("1/4").unwrap();
        assert!(s.owns(5) && !s.owns(4));
        assert_eq!(s.trials_of(10), 3); // 1, 5, 9
        assert_eq!(Shard::new(7, 8).unwrap().trials_of(5), 0);
        for bad in ["4/4", "1/0", "x", "-1/4", "1/4097"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn auto_reads_slurm_or_kubernetes_and_says_when_neither() {
        let auto = |count: Option<u64>| ShardArgs {
            shard: Some("auto".into()),
            shard_count: count,
        };
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            auto(None).resolve_with(slurm).unwrap(),
            Some(Shard { index: 2, count: 4 })
        );
        let k8s = env(&[("JOB_COMPLETION_INDEX", "3")]);
        assert_eq!(
            auto(Some(8)).resolve_with(k8s).unwrap(),
            Some(Shard { index: 3, count: 8 })
        );
        let e = auto(None).resolve_with(k8s).unwrap_err().to_string();
        assert!(e.starts_with("--shard-count: "), "{e}");
        let e = auto(None).resolve_with(env(&[])).unwrap_err().to_string();
        assert!(e.starts_with("--shard: auto: neither"), "{e}");
        assert!(!e.contains('\n'));
        let none = ShardArgs::default();
        assert_eq!(none.resolve_with(env(&[])).unwrap(), None);
    }
}
